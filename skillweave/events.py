"""Execution events: what every layer reports, delivered to subscribers and to durable sinks."""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator

from skillweave.memo import lazy


# -- The catalogue of event kinds ------------------------------------------------------
# Every layer emits these names and nothing else; the report, ``--watch`` and the monitor
# read them. ``source`` is the robot (``world`` for the world, empty for the run), ``path``
# the state's path where a behaviour emitted it. The text says what ``data`` holds.

RUN_STARTED = "run.started"
RUN_POLICIES = "run.policies"
RUN_VERDICT = "run.verdict"
RUN_POSES = "run.poses"
RUN_INTERRUPTED = "run.interrupted"
BEHAVIOR_STARTED = "behavior.started"
BEHAVIOR_FINISHED = "behavior.finished"
STATE_ENTERED = "state.entered"
STATE_EXITED = "state.exited"
STATE_RETRY = "state.retry"
STATE_RECOVERY = "state.recovery"
STATE_FEEDBACK = "state.feedback"
STATE_ERROR = "state.error"
LOG = "log"
OPERATOR_REQUEST = "operator.request"
OPERATOR_COMMAND = "operator.command"
EXECUTOR_ACTION = "executor.action"
EXECUTOR_RETRY = "executor.retry"
EXECUTOR_ALTERNATIVE = "executor.alternative"
EXECUTOR_REPLAN = "executor.replan"
OPTION_STARTED = "option.started"
OPTION_FINISHED = "option.finished"
OPTION_FAILED = "option.failed"
AUCTION_BID = "auction.bid"
AUCTION_AWARD = "auction.award"
TASK_LETTER = "task.letter"
PROGRESS_CHANGED = "progress.changed"
ITERATION_COMPLETED = "iteration.completed"
KNOWLEDGE_OBSERVED = "knowledge.observed"
LABELS_CHANGED = "labels.changed"
WORLD_PRODUCT_READY = "world.product_ready"
WORLD_PRODUCT_TAKEN = "world.product_taken"
WORLD_NEED = "world.need"
WORLD_NEED_MET = "world.need_met"
WORLD_SUPPLY_TAKEN = "world.supply_taken"
WORLD_DELIVERED = "world.delivered"
WORLD_BLOCKED = "world.blocked"
WORLD_BASE_STOPPED = "world.base_stopped"
WORLD_PART_ASSEMBLED = "world.part_assembled"
WORLD_FAULT = "world.fault"
TEAM_MEMBER_LOST = "team.member_lost"
TEAM_MEMBER_JOINED = "team.member_joined"
TRANSPORT_REJECTED = "transport.rejected"

CATALOGUE: dict[str, str] = {
    RUN_STARTED: "the run began: scenario, seed, duration (simulated s), stations, map (its file), "
                 "behaviors (the user's behaviour folders, searched before the package's)",
    RUN_POLICIES: "per robot at the end: policies planned, cached, bytes, hits, misses",
    RUN_VERDICT: "the trace check at the end: holds, letters, reader, accepting_visits[, violated_at]",
    RUN_INTERRUPTED: "a signal stopped the run before its duration: signal (SIGINT, SIGTERM)",
    RUN_POSES: "robots' positions, sampled by the run: poses {robot: [x, y]} (only those that moved)",
    BEHAVIOR_STARTED: "a runner started a behaviour: behavior (its name); path is its root",
    BEHAVIOR_FINISHED: "a runner's behaviour ended: behavior, outcome",
    STATE_ENTERED: "a state became active (path)",
    STATE_EXITED: "a state left with outcome (also preempted)",
    STATE_RETRY: "recovery rung 1: a state re-entered after outcome; attempt, times",
    STATE_RECOVERY: "recovery rung 2: a state's retries ran out, recovery (sibling) runs; outcome, attempts",
    STATE_ERROR: "an exception inside a state, which then ends with its failed outcome: stage "
                 "(on_enter, execute, on_exit), error",
    STATE_FEEDBACK: "an active state's short feedback message changed: message",
    LOG: "a message from a state or a layer: level (info, warning, error), message",
    OPERATOR_REQUEST: "a behaviour waits for the operator: request (approval: outcome, target, required, "
                      "autonomy; input: prompt, choices)",
    OPERATOR_COMMAND: "an operator's command and its answer: command, robot, by (who sent it), ok, "
                      "error when refused, and the command's own fields (path, level, ...)",
    EXECUTOR_ACTION: "the policy executor started an action's behaviour: action, skill, behavior, params, "
                     "state, attempt",
    EXECUTOR_RETRY: "recovery rung 3: a failed action is tried again: action, outcome, attempt",
    EXECUTOR_ALTERNATIVE: "recovery rung 3: another action replaces a failed one: failed, outcome, state",
    EXECUTOR_REPLAN: "recovery rung 3: the executor re-plans from a state its policy does not cover",
    OPTION_STARTED: "a robot began an awarded option: option, transition",
    OPTION_FINISHED: "an option ended: option, status (succeeded, violated, failed, stopped), duration",
    OPTION_FAILED: "recovery rung 4: an option failed and goes back to the team's auction: option, reason",
    AUCTION_BID: "a robot's bid: round, option, transition, expected_duration, value",
    AUCTION_AWARD: "a robot won a round: round, winner, option, transition, value",
    TASK_LETTER: "the team's letter a robot fed to its task monitor: letter, progress, iteration",
    PROGRESS_CHANGED: "the task automaton moved: from, to, letter, iteration",
    ITERATION_COMPLETED: "a task iteration completed (an accepting visit): iteration",
    KNOWLEDGE_OBSERVED: "a robot observed a shared variable: variable, value",
    LABELS_CHANGED: "a robot's own labels changed: labels",
    WORLD_PRODUCT_READY: "a station's product is ready: station",
    WORLD_PRODUCT_TAKEN: "a robot took a station's product: station, robot",
    WORLD_NEED: "a station's worker needs a supply: station, supply",
    WORLD_NEED_MET: "a station's need was met: station, supply",
    WORLD_SUPPLY_TAKEN: "a robot picked up a supply: supply, region, robot",
    WORLD_DELIVERED: "a robot delivered cargo: region, cargo, robot",
    WORLD_BLOCKED: "something blocks the floor: robot, x, y, until",
    WORLD_BASE_STOPPED: "a mobile base stopped before its goal: robot, status, x, y",
    WORLD_PART_ASSEMBLED: "an arm assembled a part: robot, completed",
    WORLD_FAULT: "an injected fault: robot, fault",
    TEAM_MEMBER_LOST: "a robot left the team (its process is gone): member; its option goes back "
                      "to the auction",
    TEAM_MEMBER_JOINED: "a robot (re)joined the team with the team's state: member",
    TRANSPORT_REJECTED: "datagrams dropped on arrival: reason (unsigned, bad signature, misaddressed, "
                        "replayed, stale), sender (as claimed), count",
}

# Which kinds belong to which rung of the recovery ladder (DESIGN.md section 3).
RUNGS = {STATE_RETRY: 1, STATE_RECOVERY: 2, EXECUTOR_RETRY: 3, EXECUTOR_ALTERNATIVE: 3,
         EXECUTOR_REPLAN: 3, OPTION_FAILED: 4}


@dataclass(frozen=True)
class Event:
    """One thing that happened. ``kind`` is a dotted name such as ``state.entered`` or ``auction.award``."""

    time: float
    kind: str
    source: str = ""
    path: str = ""
    data: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> str:
        """The event as one log line. Encoded once: the log and the monitor's page are sent
        the same text (the event is frozen, and ``data`` is not changed once emitted)."""
        return self._line

    @lazy
    def _line(self) -> str:
        return _encode({"time": round(self.time, 6), "kind": self.kind, "source": self.source,
                        "path": self.path, "data": self.data})

    @staticmethod
    def from_json(line: str) -> "Event":
        return _event(json.loads(line))


def _jsonable(value: Any) -> Any:
    if isinstance(value, (set, frozenset, tuple)):
        return sorted(value) if isinstance(value, (set, frozenset)) else list(value)
    if hasattr(value, "item"):  # numpy scalars
        return value.item()
    if hasattr(value, "tolist"):
        return value.tolist()
    return str(value)


# one encoder for every line (``json.dumps`` with options builds a new one per call)
_encode = json.JSONEncoder(sort_keys=True, separators=(",", ":"), default=_jsonable).encode

Subscriber = Callable[[Event], None]


class EventBus:
    """Fan-out of events to subscribers. One bus per robot or per run: never a global."""

    def __init__(self):
        # a tuple, replaced on (un)subscribing: an emit goes to those subscribed when it began
        self._subscribers: tuple[Subscriber, ...] = ()

    def subscribe(self, callback: Subscriber) -> Callable[[], None]:
        self._subscribers += (callback,)
        return lambda: self._unsubscribe(callback)

    def _unsubscribe(self, callback: Subscriber) -> None:
        subscribers = list(self._subscribers)
        subscribers.remove(callback)
        self._subscribers = tuple(subscribers)

    def emit(self, event: Event) -> None:
        for callback in self._subscribers:
            callback(event)


class JsonlSink:
    """Appends each event as one JSON line, flushed (and with ``fsync``, synced) per event.

    A line goes out in one ``os.write`` of the whole line, so a crash leaves either the
    full line or a torn last line that ``read_log`` skips and counts. A failed write (disk
    full, file too large) raises ``OSError`` naming the log; the lines before it stay.
    """

    def __init__(self, path: str | os.PathLike, fsync: bool = True):
        self.path = os.fspath(path)
        try:
            os.makedirs(os.path.dirname(os.path.abspath(self.path)), exist_ok=True)
            self._fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o666)
        except OSError as e:
            raise OSError(e.errno, f"cannot write the log: {e.strerror}", self.path) from None
        self._fsync = fsync

    def __call__(self, event: Event) -> None:
        line = (event.to_json() + "\n").encode()
        try:
            while line:  # a short write (the disk filling up) is finished or fails loudly
                line = line[os.write(self._fd, line):]
            if self._fsync:
                os.fsync(self._fd)
        except OSError as e:
            raise OSError(e.errno, f"cannot write the log: {e.strerror}", self.path) from None

    def close(self) -> None:
        """Sync what was written and close; a log that cannot be synced is still closed."""
        if self._fd >= 0:
            fd, self._fd = self._fd, -1
            try:
                os.fsync(fd)
            except OSError:
                pass  # the write that failed has been reported already
            finally:
                os.close(fd)

    def __enter__(self) -> "JsonlSink":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


@dataclass
class LogContents:
    """What a mission log holds: its events, how many torn lines were skipped, and every
    line that is not an event as ``(line, col, key path, message)``, 1-based."""

    events: list[Event] = field(default_factory=list)
    torn: int = 0
    problems: list[tuple[int, int, str, str]] = field(default_factory=list)


def parse_log(data: bytes) -> LogContents:
    """Read JSONL bytes strictly: only the last line may be cut short (a write killed
    half-way); any other line that is not one event is a problem."""
    out = LogContents()
    if b"\0" in data[:8192]:
        out.problems.append((1, 1, "(document)", "binary data, not a mission log"))
        return out
    lines = data.split(b"\n")
    last = len(lines) - 1  # lines[last] is what follows the final newline ("" if none)
    for number, raw in enumerate(lines, 1):
        if not raw.strip():
            continue
        try:
            text = raw.decode("utf-8")
            event = _event(json.loads(text))
        except UnicodeDecodeError as e:
            problem = (number, e.start + 1, "(line)", "not UTF-8 text")
        except json.JSONDecodeError as e:
            problem = (number, e.colno, "(line)", f"not JSON: {e.msg}")
        except _NotAnEvent as e:
            problem = (number, 1, e.key, e.message)
        else:
            out.events.append(event)
            continue
        if number - 1 == last:  # no newline after it: the torn end of a killed write
            out.torn += 1
        else:
            out.problems.append(problem)
    return out


def read_log(path: str | os.PathLike) -> LogContents:
    """``parse_log`` of a file; ``OSError`` if it cannot be read."""
    with open(path, "rb") as f:
        return parse_log(f.read())


def read_jsonl(path: str | os.PathLike) -> Iterator[Event]:
    """The events of a JSONL log; a torn last line is skipped, any other bad line is a ``ValueError``."""
    contents = read_log(path)
    if contents.problems:
        line, col, key, message = contents.problems[0]
        raise ValueError(f"{os.fspath(path)}:{line}:{col}: {key}: {message}")
    yield from contents.events


class _NotAnEvent(ValueError):
    def __init__(self, key: str, message: str):
        super().__init__(message)
        self.key, self.message = key, message


def _event(d: Any) -> Event:
    """An event from one decoded line, or ``_NotAnEvent`` saying which field is wrong."""
    if not isinstance(d, dict):
        raise _NotAnEvent("(line)", f"not an event: a JSON {_json_type(d)}, expected an object")
    time = d.get("time")
    if "time" not in d:
        raise _NotAnEvent("time", "missing: every event has a time")
    if isinstance(time, bool) or not isinstance(time, (int, float)) or not math.isfinite(time):
        raise _NotAnEvent("time", f"must be a finite number, not {json.dumps(time)}")
    if not isinstance(d.get("kind"), str) or not d["kind"]:
        raise _NotAnEvent("kind", "missing: every event has a kind" if "kind" not in d
                          else f"must be a non-empty text, not {json.dumps(d['kind'])}")
    for key in ("source", "path"):
        if not isinstance(d.get(key, ""), str):
            raise _NotAnEvent(key, f"must be a text, not {json.dumps(d[key])}")
    if not isinstance(d.get("data", {}), dict):
        raise _NotAnEvent("data", f"must be an object, not a JSON {_json_type(d['data'])}")
    return Event(time, d["kind"], d.get("source", ""), d.get("path", ""), d.get("data", {}))


def _json_type(value: Any) -> str:
    return {dict: "object", list: "array", str: "text", bool: "boolean",
            type(None): "null"}.get(type(value), "number")
