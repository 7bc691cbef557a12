"""The team's progress and knowledge as every agent replicates it.

Every agent applies the same *reports* (a robot's private labels after a skill
outcome, the shared variables it observed, the end of its option) in the same total
order, so every `Replica` holds the same letter, progress, knowledge and learned
values without a leader. What the agent around it does with that (auctions, its own
executor) it learns through the callbacks.
"""

from __future__ import annotations

from typing import Callable, Mapping

from skillweave.coordinator.auction import Context, decode, encode
from skillweave.coordinator.automata import Monitor
from skillweave.coordinator.knowledge import Profile, derived
from skillweave.coordinator.values import ValueTable
from skillweave.events import ITERATION_COMPLETED, LOG, PROGRESS_CHANGED, TASK_LETTER


class Replica:
    """Letter, progress, knowledge and values of one team, fed by ordered reports.

    ``emit(kind, **data)`` logs an event; ``observe(values)`` tells the agent's own
    robot what the team now knows of shared variables; ``moved(before, after)`` is
    called when progress changes."""

    def __init__(self, automaton, values: ValueTable, profile: Profile, transients: frozenset,
                 emit: Callable[..., None], observe: Callable[[Mapping[str, str]], None],
                 moved: Callable[[tuple, tuple], None]):
        self.automaton, self.values = automaton, values
        self.monitor = Monitor(automaton)
        self.team = profile                  # the team's knowledge profile, once all are known
        self.transients = transients         # propositions that belong to one letter only
        self.knowledge: dict[str, str] = dict(profile.initial)
        self.labels: dict[str, frozenset] = {}   # robot -> its reported private labels
        self.joining: set[str] = set()           # robots let in whose first report is due
        self._emit, self._observe, self._moved = emit, observe, moved

    @property
    def letter(self) -> frozenset:
        """The team's propositions: reported private labels of every robot and what the
        shared knowledge makes true."""
        return frozenset().union(*self.labels.values()) | derived(self.team, self.knowledge)

    def context(self, durations: Mapping[str, Mapping[int, float]] | None = None) -> Context:
        """Where an auction starts from; ``durations``: what each robot's next moves take
        (`Context`)."""
        return Context(self.monitor.state, dict(self.labels), dict(self.knowledge),
                       durations=durations or {})

    def apply(self, robot: str, body: dict, team_size: int) -> bool:
        """Apply one robot's report; True when a new auction is due."""
        first = robot not in self.labels or robot in self.joining
        self.joining.discard(robot)
        if "labels" in body:
            self.labels[robot] = frozenset(body["labels"])
        observed = body.get("observed", {})
        self.knowledge.update(observed)
        self._observe(observed)
        complete = len(self.labels) == team_size
        moved = complete and ("labels" in body or bool(observed)) and self._step()
        if robot in self.labels:   # the event is over: its transient propositions too
            self.labels[robot] -= self.transients
        ended = body.get("ended")
        if ended and not ended.get("prepared"):   # a preparation is no sample of V
            completed = self.monitor.iterations > ended["iteration"]
            self.values.update(decode(ended["from"]), ended["pending"], ended["duration"],
                               self.monitor.state, completed)
        # news that changes no label still changes where plans start (a product seen
        # ready is now loaded): the options awarded from the old facts may not start
        return complete and (first or moved or "ended" in body or bool(observed))

    def leave(self, robot: str) -> None:
        """``robot`` is gone: nothing it held counts in the team's letter any more."""
        self.labels.pop(robot, None)
        self.joining.discard(robot)

    def join(self, robot: str) -> None:
        """``robot`` is let in: it holds nothing until its first report, which starts an auction."""
        self.labels[robot] = frozenset()
        self.joining.add(robot)

    def snapshot(self) -> dict:
        """Everything a robot that joins needs to replicate from here on (JSON data)."""
        m = self.monitor
        return {"progress": encode(m.state), "iterations": m.iterations, "violated": m.violated,
                "pending": sorted(m.pending), "knowledge": dict(self.knowledge),
                "labels": {r: sorted(ls) for r, ls in self.labels.items()},
                "joining": sorted(self.joining),
                "values": [[encode(q), None if p is None else sorted(p), v]
                           for (q, p), v in self.values.learned.items()],
                "values_pending": None if self.values.pending is None else sorted(self.values.pending)}

    def restore(self, body: dict) -> None:
        """Take over a `snapshot` of another replica."""
        m = self.monitor
        m.state, m.iterations, m.violated = decode(body["progress"]), body["iterations"], body["violated"]
        m._visited = set(range(len(self.automaton.acceptance))) - set(body["pending"])
        self.knowledge = dict(body["knowledge"])
        self.labels = {r: frozenset(ls) for r, ls in body["labels"].items()}
        self.joining = set(body["joining"])
        self.values.learned = {(decode(q), None if p is None else frozenset(p)): v
                               for q, p, v in body["values"]}
        if body["values_pending"] is not None:
            self.values.set_pending(body["values_pending"])

    def _step(self) -> bool:
        """Feed the team's letter to the monitor; True if progress changed."""
        letter, monitor = self.letter, self.monitor
        before, iterations = monitor.state, monitor.iterations
        after = monitor.step(letter)
        self._emit(TASK_LETTER, letter=sorted(letter), progress=self.automaton.state_name(after),
                   iteration=monitor.iterations)
        for robot in self.labels:  # they belonged to this letter only
            self.labels[robot] -= self.transients
        self.values.set_pending(self.automaton.owner[k] for k in monitor.pending)
        if monitor.violated:
            self._emit(LOG, level="error", message=f"the task is violated at {sorted(letter)}")
        if after != before:
            self._moved(before, after)
            self._emit(PROGRESS_CHANGED, **{"from": self.automaton.state_name(before),
                                              "to": self.automaton.state_name(after),
                                              "letter": sorted(letter),
                                              "iteration": monitor.iterations})
        team = self.team
        stale = {v: team.initial[v] for v, props in team.forget.items() if props & letter}
        if monitor.iterations > iterations:
            self._emit(ITERATION_COMPLETED, iteration=monitor.iterations)
            stale.update({v: team.initial[v] for v in team.reset})
        stale = {v: x for v, x in stale.items() if self.knowledge.get(v) != x}
        if stale:
            self.knowledge.update(stale)
            self._observe(stale)
            self._step()                 # the team forgot: that is a letter of its own
        return monitor.state != before
