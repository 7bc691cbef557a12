"""The run report: the paper's Table 1, counts of bids, policies and recoveries, the trace verdict.

Everything here is computed from the mission log alone, so ``skillweave report LOG``
rebuilds the same report from a saved log as the run wrote at its end.
"""

from __future__ import annotations

import os
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from typing import Iterable

from skillweave.durable import atomic_write
from skillweave.events import (AUCTION_AWARD, AUCTION_BID, Event, ITERATION_COMPLETED, LogContents,
                               KNOWLEDGE_OBSERVED, LABELS_CHANGED, RUN_INTERRUPTED, RUN_POLICIES,
                               RUN_STARTED, RUN_VERDICT, RUNGS, read_log)
from skillweave.shell.outfolder import OutFolder, Refused, refusals
from skillweave.userfiles import Problem, UserFileError

RUNG_NAMES = {1: "state retry", 2: "behaviour recovery branch",
              3: "policy executor (retry, alternative, re-plan)", 4: "team re-auction"}

# What a check found; other values (unknown after a reset, loaded) are not checks.
STATUS_TEXT = {"r": "product ready", "b": "station busy"}
NEED_TEXT = {"s1": "need s1", "s2": "need s2", "n": "no demand"}


def clock_text(t: float) -> str:
    """Mission time as m:ss, like the paper's Table 1."""
    t = max(0.0, t)
    return f"{int(t // 60)}:{int(t % 60):02d}"


@dataclass
class Cell:
    """One event of one iteration: who checked, what was found, who delivered."""

    checker: str = ""
    checked_at: float = 0.0
    found: str = ""
    deliverer: str = ""
    delivered_at: float | None = None


@dataclass
class Summary:
    """What the report says, computed from the events."""

    iteration_ends: list[float] = field(default_factory=list)
    columns: list[str] = field(default_factory=list)
    rows: list[dict[str, Cell]] = field(default_factory=list)
    bids: Counter = field(default_factory=Counter)
    awards: Counter = field(default_factory=Counter)
    rungs: Counter = field(default_factory=Counter)
    policies: dict = field(default_factory=dict)
    verdict: dict = field(default_factory=dict)
    duration: float = 0.0
    scenario: str = ""
    compare: str | None = None    # the reference run to set this one next to (scenario key)
    seed: int | None = None
    planned: float | None = None  # the duration the run was asked for
    interrupted: dict = field(default_factory=dict)  # run.interrupted: the signal
    interrupted_at: float | None = None
    torn: int = 0  # torn lines skipped when the log was read

    def incomplete(self) -> str | None:
        """What is missing from the story, or ``None`` for a run that ran to its verdict."""
        if self.interrupted_at is not None:
            signal = self.interrupted.get("signal", "a signal")
            planned = f" of the planned {clock_text(self.planned)}" if self.planned else ""
            return f"interrupted at {clock_text(self.interrupted_at)}{planned} by {signal}"
        if not self.verdict:
            return (f"the log ends at {clock_text(self.duration)} without a verdict: "
                    "interrupted, or still running")
        return None
    found: Counter = field(default_factory=Counter)   # (column kind, what a check found) -> checks


def _column(variable: str) -> str | None:
    if variable.startswith("status_"):
        return "Product at " + variable[len("status_"):]
    if variable == "need" or variable.startswith("need_"):
        return "Supplies"
    return None


def _delivery(prop: str, stations) -> str | None:
    """The Table-1 column a delivery proposition belongs to: ``delivered_<target>_<station>``
    is a product of that station, ``delivered_<station>_<supply>`` a supply to it."""
    if not prop.startswith("delivered_"):
        return None
    rest = prop[len("delivered_"):]
    for station in sorted(stations, key=len, reverse=True):
        if rest.endswith("_" + station):
            return "Product at " + station
    for station in stations:
        if rest.startswith(station + "_"):
            return "Supplies"
    return None


def summarize(events: Iterable[Event]) -> Summary:
    """Table 1 and the counts from a stream of mission events."""
    s = Summary()
    observations: list[tuple[float, str, str, str]] = []  # time, column, robot, found
    deliveries: list[tuple[float, str, str]] = []  # time, column, robot
    seen_iterations: set[int] = set()
    last_labels: dict[str, frozenset] = {}
    stations: list[str] = []  # the task's, from run.started; an older log: the status variables'
    for e in events:
        s.duration = max(s.duration, e.time)
        kind = e.kind
        if kind == AUCTION_BID:
            s.bids[e.source] += 1
        elif kind == AUCTION_AWARD:
            if e.data.get("winner", e.source) == e.source:  # every agent logs the award; count it once
                s.awards[e.source] += 1
        elif kind in RUNGS:
            s.rungs[RUNGS[kind]] += 1
        elif kind == ITERATION_COMPLETED:
            n = int(e.data.get("iteration", len(seen_iterations) + 1))
            if n not in seen_iterations:
                seen_iterations.add(n)
                s.iteration_ends.append(e.time)
        elif kind == KNOWLEDGE_OBSERVED:
            variable = str(e.data.get("variable", ""))
            if variable.startswith("status_") and variable[len("status_"):] not in stations:
                stations.append(variable[len("status_"):])
            column = _column(variable)
            if column:
                text = (NEED_TEXT if column == "Supplies" else STATUS_TEXT).get(str(e.data.get("value")))
                if text:
                    observations.append((e.time, column, e.source, text))
                    s.found[(column == "Supplies", text)] += 1
        elif kind == LABELS_CHANGED:
            labels = frozenset(e.data.get("labels", ()))
            new = labels - last_labels.get(e.source, frozenset())
            last_labels[e.source] = labels
            for prop in sorted(new):
                column = _delivery(prop, stations)
                if column:
                    deliveries.append((e.time, column, e.source))
        elif kind == RUN_POLICIES:
            s.policies[e.source] = dict(e.data)
        elif kind == RUN_VERDICT:
            s.verdict = dict(e.data)
        elif kind == RUN_STARTED:
            s.scenario = str(e.data.get("scenario", ""))
            s.compare = e.data.get("compare") or None
            s.seed, s.planned = e.data.get("seed"), e.data.get("duration")
            stations.extend(str(x) for x in e.data.get("stations", ()) if str(x) not in stations)
        elif kind == RUN_INTERRUPTED:
            s.interrupted, s.interrupted_at = dict(e.data), e.time
    s.iteration_ends.sort()
    s.columns = sorted({c for _, c, _, _ in observations} | {c for _, c, _ in deliveries},
                       key=lambda c: (c == "Supplies", c))
    s.rows = _rows(s.iteration_ends, observations, deliveries)
    return s


def _rows(ends, observations, deliveries) -> list[dict[str, Cell]]:
    """One row per iteration: the last check of each column before the iteration ended,
    and the delivery that answered a check (which may come in a later iteration)."""
    bounds = list(ends) + ([float("inf")] if not ends or observations and observations[-1][0] > ends[-1] else [])
    rows: list[dict[str, Cell]] = [dict() for _ in bounds]

    def row_of(t: float) -> int:
        for i, end in enumerate(bounds):
            if t <= end:
                return i
        return len(bounds) - 1

    pending: dict[str, list[Cell]] = defaultdict(list)
    events = sorted([(t, 0, c, r, f) for t, c, r, f in observations]
                    + [(t, 1, c, r, "") for t, c, r in deliveries])
    for t, is_delivery, column, robot, found in events:
        if is_delivery:
            if pending[column]:
                cell = pending[column].pop(0)
                cell.deliverer, cell.delivered_at = robot, t
            continue
        cell = Cell(checker=robot, checked_at=t, found=found)
        rows[row_of(t)][column] = cell
        if found in ("product ready", "need s1", "need s2"):
            pending[column].append(cell)
    return [row for row in rows if row]


def table1(s: Summary) -> str:
    """Markdown in the layout of the paper's Table 1."""
    if not s.rows:
        return "_No observations were made._\n"
    lines = ["| iteration | " + " | ".join(s.columns) + " |",
             "|---|" + "---|" * len(s.columns)]
    for i, row in enumerate(s.rows, 1):
        cells = []
        for column in s.columns:
            cell = row.get(column)
            if cell is None:
                cells.append("–")
                continue
            needs = cell.found in ("product ready", "need s1", "need s2")
            d = (f"D: {cell.deliverer} ({clock_text(cell.delivered_at)})" if cell.deliverer
                 else ("D: pending" if needs else "D: -"))
            cells.append(f"{cell.found}<br>C: {cell.checker} ({clock_text(cell.checked_at)})<br>{d}")
        end = f" ({clock_text(s.iteration_ends[i - 1])})" if i <= len(s.iteration_ends) else " (open)"
        lines.append(f"| {i}{end} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def render(s: Summary, timeline: str | None = None) -> str:
    """The whole report.md."""
    out = [f"# Mission report: {s.scenario}" if s.scenario else "# Mission report", ""]
    if s.seed is not None:
        out += [f"Seed {s.seed}, planned duration {clock_text(s.planned or 0)}.", ""]
    if s.incomplete():
        out += [f"**Incomplete:** {s.incomplete()}; this report covers the mission until then.", ""]
    if s.torn:
        out += [f"{s.torn} torn line at the end of the log (a write cut short) was skipped.", ""]
    out.append(f"Simulated time: {clock_text(s.duration)} ({s.duration:.0f} s). "
               f"Iterations completed: **{len(s.iteration_ends)}**"
               + (" at " + ", ".join(clock_text(t) for t in s.iteration_ends) if s.iteration_ends else "") + ".")
    out.append("")
    v = s.verdict
    if v:
        holds = "holds" if v.get("holds") else "is VIOLATED"
        out.append(f"**Task check on the recorded trace:** the LTL task {holds}: "
                   f"{v.get('letters', 0)} letters read, no safety part violated"
                   if v.get("holds") else
                   f"**Task check on the recorded trace:** the LTL task {holds} "
                   f"at {clock_text(v.get('violated_at', 0))}")
        out[-1] += (f"; {v.get('accepting_visits', 0)} accepting visits (completed iterations) on the trace.")
        out.append("")
    if timeline:
        out += [f"![timeline]({timeline})", ""]
    out += ["## Table 1: observed events and assignments per iteration", "",
            "C: the robot that checked, D: the robot that delivered; times are completions (m:ss).", "",
            table1(s)]
    out += ["## Auctions", "", "| robot | bids sent | options awarded |", "|---|---|---|"]
    for robot in sorted(set(s.bids) | set(s.awards)):
        out.append(f"| {robot} | {s.bids[robot]} | {s.awards[robot]} |")
    out.append("")
    out += ["## Policies", "", "| robot | planned | cached | cache bytes | hits | misses |",
            "|---|---|---|---|---|---|"]
    for robot, p in sorted(s.policies.items()):
        out.append(f"| {robot} | {p.get('planned', 0)} | {p.get('cached', 0)} | {p.get('bytes', 0)} "
                   f"| {p.get('hits', 0)} | {p.get('misses', 0)} |")
    out.append("")
    out += ["## Recovery", "", "| rung | what | events |", "|---|---|---|"]
    for rung in (1, 2, 3, 4):
        out.append(f"| {rung} | {RUNG_NAMES[rung]} | {s.rungs[rung]} |")
    out.append("")
    if s.compare in REFERENCES:
        out += REFERENCES[s.compare](s)
    return "\n".join(out)


# The paper's Experiment IV run (section 8.2, Fig. 15 and Table 1), for the side by side.
PAPER_RUN = {"iterations": 6, "duration": 920.0,        # last iteration ended at 15:20
             "products": (3, 18), "supplies": (4, 6)}   # (checks that found it, checks)
PAPER_TABLE1 = """\
| iteration | Product at A1 | Product at A2 | Product at A3 | Supplies |
|---|---|---|---|---|
| 1 | station busy<br>C: M1 (2:04)<br>D: - | station busy<br>C: M1 (1:20)<br>D: - | station busy<br>C: M2 (1:31)<br>D: - | need s2<br>C: AS (1:09)<br>D: M2 (3:09) |
| 2 | station busy<br>C: M1 (3:19)<br>D: - | station busy<br>C: M1 (3:43)<br>D: - | station busy<br>C: M2 (4:22)<br>D: - | need s2<br>C: AS (3:27)<br>D: M2 (5:32) |
| 3 | product ready<br>C: M2 (6:07)<br>D: M1 (10:08) | product ready<br>C: M1 (5:36)<br>D: M1 (8:21) | station busy<br>C: M2 (7:27)<br>D: - | need s1<br>C: AS (5:47)<br>D: M2 (9:39) |
| 4 | product ready<br>C: M2 (10:42)<br>D: M2 (12:03) | station busy<br>C: M2 (10:27)<br>D: - | station busy<br>C: M1 (11:01)<br>D: - | no demand<br>C: AS (10:20)<br>D: - |
| 5 | station busy<br>C: M1 (12:49)<br>D: - | station busy<br>C: M2 (13:10)<br>D: - | station busy<br>C: M1 (12:06)<br>D: - | no demand<br>C: AS (12:18)<br>D: - |
| 6 | station busy<br>C: M1 (13:48)<br>D: - | station busy<br>C: M2 (13:45)<br>D: - | station busy<br>C: M1 (14:16)<br>D: - | need s2<br>C: AS (13:41)<br>D: M1 (15:20) |
"""


def side_by_side(s: Summary) -> list[str]:
    """This run's figures next to the paper's Experiment IV run, and the paper's Table 1.

    Iteration counts differ by design: simulated robots do not wait for each other's
    actions to end before an auction, nor for wifi, and checks take seconds where the
    lab's took tens of seconds (docs/coordination.md)."""
    def share(supplies: bool, hit) -> str:
        checks = sum(n for (kind, _), n in s.found.items() if kind == supplies)
        found = sum(n for (kind, text), n in s.found.items() if kind == supplies and text in hit)
        return f"{found} of {checks}"

    n, p = len(s.iteration_ends), PAPER_RUN
    each = f" (about {s.iteration_ends[-1] / n:.0f} s each)" if n else ""
    return ["## Next to the paper's Experiment IV run", "",
            "| | this run | paper (section 8.2, Fig. 15, Table 1) |", "|---|---|---|",
            f"| iterations | {n} in {clock_text(s.duration)}{each} | {p['iterations']} in about "
            f"15 min (about {p['duration'] / p['iterations']:.0f} s each) |",
            f"| product checks that found a product ready | {share(False, ('product ready',))} "
            f"| {p['products'][0]} of {p['products'][1]} |",
            f"| supply checks that found a need | {share(True, ('need s1', 'need s2'))} "
            f"| {p['supplies'][0]} of {p['supplies'][1]} |", "",
            "Iteration counts differ: the simulated robots bid while they act (the lab's "
            "auction waited for every robot's action to end, and for wifi), so iterations "
            "are shorter; the world's `pace: paper` setting sets the stations' and the "
            "worker's rates so that checks find products and needs about as often as in "
            "the paper's run (docs/coordination.md).", "",
            "The paper's Table 1:", "", PAPER_TABLE1]


# The reference runs a scenario may name with its ``compare`` key (docs/scenarios.md).
REFERENCES = {"paper-experiment4": side_by_side}


def write_report(events: list[Event], folder: str, s: Summary | None = None) -> list[str]:
    """report.md and timeline.png in ``folder`` (timeline first: the report points at it);
    returns their paths. ``s`` is the events' summary if it is already made."""
    # Pillow's import (15-40 ms) waits until a run is over, not in every run's set-up
    from skillweave.shell.timeline import plot_timeline

    s = s or summarize(events)
    png = os.path.join(folder, "timeline.png")
    plot_timeline(events, s.iteration_ends, png)
    md = os.path.join(folder, "report.md")
    atomic_write(md, render(s, timeline="timeline.png"))
    return [md, png]


MAX_PROBLEMS = 20  # lines listed of a log that is not one; a count says how many more


@dataclass
class Rebuilt:
    """What ``skillweave report`` made of a log: the files written and what the log says."""

    paths: list[str]
    summary: Summary


def load_log(log: str) -> LogContents:
    """A saved mission log, read as a user file like any other: every line that is not an
    event is a problem (``UserFileError``); a torn last line is skipped and counted."""
    def refuse(message: str):
        return UserFileError([Problem(log, 1, 1, "(document)", message)])

    try:
        contents = read_log(log)
    except FileNotFoundError:
        raise refuse("no such mission log") from None
    except IsADirectoryError:
        raise refuse("is a folder, not a mission log") from None
    except OSError as e:
        raise refuse(f"cannot read: {e.strerror}") from None
    shown = contents.problems[:MAX_PROBLEMS]
    problems = [Problem(log, line, col, key, message) for line, col, key, message in shown]
    if len(contents.problems) > len(shown):
        line = contents.problems[len(shown)][0]
        problems.append(Problem(log, line, 1, "(document)",
                                f"{len(contents.problems) - len(shown)} more lines that are not events"))
    if not problems and not contents.events:
        problems.append(Problem(log, 1, 1, "(document)", "the log holds no event"
                                + (f" (only {contents.torn} torn line)" if contents.torn else "")))
    if problems:
        raise UserFileError(problems)
    return contents


def report_from_log(log: str, out: str | None = None) -> Rebuilt:
    """``skillweave report LOG``: rebuild report.md and timeline.png from a saved mission log
    (a log that is not one is refused by :func:`load_log` and nothing is written)."""
    contents = load_log(log)
    folder = out or os.path.dirname(os.path.abspath(log))
    refused = refusals(folder, log=False)
    if refused:
        raise Refused(refused)
    summary = summarize(contents.events)
    summary.torn = contents.torn
    with OutFolder(folder):  # a running run owns its folder: write the report elsewhere
        return Rebuilt(write_report(contents.events, folder, summary), summary)
