"""The Runner ticks one behaviour at a fixed rate on a Clock and reports what happens.

Everything that changes while a behaviour runs (autonomy, approvals, operator input,
the priority stack, preempt requests) lives in the runner's ``BehaviorRun``, so two robots'
runners in one process share nothing but, perhaps, the clock.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Mapping, Sequence

import numpy as np

from skillweave.behaviors.containers import (BehaviorError, Container, active, autonomy_level,
                                             enter, leave, stop, walk)
from skillweave.events import (BEHAVIOR_FINISHED, BEHAVIOR_STARTED, Event, EventBus, LOG,
                               OPERATOR_REQUEST)
from skillweave.states.base import NOTHING, PREEMPTED, State
from skillweave.states.userdata import Userdata


@dataclass(frozen=True)
class Approval:
    """A transition waiting for the operator: it needs more autonomy than the runner has."""

    path: str
    outcome: str
    target: str
    required: int


@dataclass(frozen=True)
class InputRequest:
    """A state waiting for a value from the operator."""

    path: str
    prompt: str
    choices: tuple


class BehaviorRun:
    """The mutable side of one runner, shared by all states of its behaviour."""

    def __init__(self, clock, events: EventBus, resources: Mapping[str, Any], robot: str, rng):
        self.clock = clock
        self.events = events
        self.resources = MappingProxyType(dict(resources))
        self.robot = robot
        self.rng = rng
        self.autonomy = autonomy_level("full")
        self.priority: list[str] = []
        self.approvals: dict[str, Approval] = {}
        self._approved: dict[str, str] = {}
        self._denied: set[str] = set()
        self.inputs: dict[str, InputRequest] = {}
        self._given: dict[str, Any] = {}

    def emit(self, kind: str, path: str, data: dict) -> None:
        self.events.emit(Event(self.clock.now(), kind, self.robot, path, data))

    # -- autonomy
    def request_approval(self, path: str, outcome: str, target: str, required: int) -> None:
        self.approvals[path] = Approval(path, outcome, target, required)
        self.emit(OPERATOR_REQUEST, path, {"request": "approval", "outcome": outcome,
                                             "target": target, "required": required,
                                             "autonomy": self.autonomy})

    def take_approval(self, path: str, outcome: str) -> bool:
        if self._approved.get(path) == outcome:
            del self._approved[path]
            self.approvals.pop(path, None)
            return True
        return False

    def approve(self, path: str, outcome: str) -> None:
        self._approved[path] = outcome

    def deny(self, path: str) -> None:
        self._denied.add(path)

    def take_denial(self, path: str) -> bool:
        if path in self._denied:
            self._denied.discard(path)
            self.approvals.pop(path, None)
            return True
        return False

    def drop_approval(self, path: str) -> None:
        self.approvals.pop(path, None)
        self._approved.pop(path, None)
        self._denied.discard(path)

    # -- operator input
    def request_input(self, path: str, prompt: str, choices: Sequence = ()) -> None:
        self.inputs[path] = InputRequest(path, prompt, tuple(choices))
        self._given.pop(path, None)
        self.emit(OPERATOR_REQUEST, path, {"request": "input", "prompt": prompt,
                                             "choices": list(choices)})

    def give_input(self, path: str, value: Any) -> None:
        self._given[path] = value

    def take_input(self, path: str) -> Any:
        """The operator's value for ``path`` once given, else ``NOTHING``."""
        value = self._given.pop(path, NOTHING)
        if value is not NOTHING:
            self.inputs.pop(path, None)
        return value

    def drop_input(self, path: str) -> None:
        self.inputs.pop(path, None)
        self._given.pop(path, None)


class Runner:
    """Ticks ``root`` at ``rate`` Hz of ``clock`` time; emits events on ``events``."""

    def __init__(self, root: State, clock, events: EventBus, resources: Mapping[str, Any] | None = None,
                 robot: str = "", rate: float = 10.0, rng=None):
        if rate <= 0:
            raise ValueError(f"rate must be positive, got {rate}")
        self.root = root
        self.clock = clock
        self.events = events
        self.period = 1.0 / rate
        self.run = BehaviorRun(clock, events, resources or {}, robot,
                               rng if rng is not None else np.random.default_rng())
        self.userdata: dict[str, Any] = {}
        self.done = False
        self.started = False
        self.outcome: str | None = None
        self.paused = False
        self._view: Userdata | None = None
        self._next = 0.0
        self._preempt: list[str] = []
        self._states: dict[str, State] = {}

    # -- lifecycle
    def start(self, userdata: Mapping[str, Any] | None = None) -> None:
        """Bind the behaviour, call every state's ``on_start`` and enter the root."""
        if self.started and not self.done:
            raise BehaviorError("this runner is already running its behaviour")
        root = self.root
        name = root.name or getattr(root, "behavior_name", "") or type(root).__name__
        root.name = name
        path = "/" + name
        self.userdata = dict(userdata or {})
        self._view = Userdata(self.userdata, root.input_keys, root.output_keys, None, path)
        root.bind(self.run, path, self._view)
        self._states = {s.path: s for s in walk(root)}
        self.done, self.outcome, self.paused, self.started = False, None, False, True
        self._preempt.clear()
        self.run.priority.clear()
        for s in self._states.values():
            s.on_start()
        self.run.emit(BEHAVIOR_STARTED, path, {"behavior": name})
        enter(root, self._view)
        self._next = self.clock.now()

    def tick(self) -> str | None:
        """One tick if the clock reached the next tick time; the root's outcome once finished."""
        if self.done:
            return self.outcome
        if not self.started:
            raise BehaviorError("start() the runner before ticking it")
        now = self.clock.now()
        if now + 1e-9 < self._next:
            return None
        behind = now - self._next
        self._next += self.period * (math.floor(behind / self.period + 1e-9) + 1)
        if self._preempt:
            outcome = self._do_preempt()
            if outcome is not None:
                return self._finish(outcome)
        if self.paused:
            return None
        outcome = self.root.execute(self._view)
        if outcome is not None:
            if outcome not in self.root.all_outcomes():
                raise BehaviorError(f"{self.root.path}: returned {outcome!r}, which is not one of "
                                    f"its outcomes {', '.join(self.root.all_outcomes())}")
            leave(self.root, self._view, outcome)
            return self._finish(outcome)
        return None

    @property
    def next_tick(self) -> float:
        """Clock time of the next tick."""
        return self._next

    def run_until_done(self, userdata: Mapping[str, Any] | None = None,
                       timeout: float | None = None) -> str | None:
        """Start and tick until the behaviour ends, sleeping on the clock between ticks.

        For one behaviour on its own (a wall clock, a test); a simulation with several
        runners on one clock calls ``tick`` itself. ``None`` if ``timeout`` (clock
        seconds) passed first; the behaviour is then preempted.
        """
        self.start(userdata)
        deadline = None if timeout is None else self.clock.now() + timeout
        timed_out = False
        while not self.done:
            if deadline is not None and self._next > deadline and not timed_out:
                timed_out = True
                self.preempt()
            self.clock.sleep_until(self._next)
            self.tick()
        return None if timed_out else self.outcome

    def _finish(self, outcome: str) -> str:
        self.done, self.outcome = True, outcome
        for s in self._states.values():
            s.on_stop()
        self.run.priority.clear()
        self.run.approvals.clear()
        self.run.inputs.clear()
        self.run.emit(BEHAVIOR_FINISHED, self.root.path, {"behavior": self.root.name, "outcome": outcome})
        return outcome

    # -- control
    def preempt(self, path: str | None = None) -> None:
        """End ``path`` (default: the whole behaviour) with ``preempted`` at the next tick.

        A nested state's ``preempted`` then follows its container's transitions, or
        passes up like any other unhandled outcome.
        """
        path = path or (self.root.path if self.started else None)
        if path is None or path not in self._states:
            raise KeyError(f"no state {path!r} in this behaviour")
        self._preempt.append(path)

    def _do_preempt(self) -> str | None:
        requests, self._preempt = self._preempt, []
        for path in requests:
            running = {s.path for s, _ in active(self.root, self._view)} | {self.root.path}
            if path not in running:
                continue
            if path == self.root.path:
                stop(self.root, self._view)
                return PREEMPTED
            state, outcome = self._states[path], PREEMPTED
            while True:
                parent = self._parent(state)
                outcome = parent.child_outcome(state.name, outcome)
                if outcome is None:
                    break
                if parent is self.root:
                    leave(self.root, self._view, outcome)
                    return outcome
                state = parent
        return None

    def _parent(self, state: State) -> Container:
        return self._states[state.path.rsplit("/", 1)[0]]

    def pause(self) -> None:
        """Stop ticking; every running state gets ``on_pause`` (innermost first)."""
        if self.paused or self.done:
            return
        self.paused = True
        self.root.pause_active()
        self.root.on_pause()
        self.run.emit(LOG, self.root.path, {"level": "info", "message": "paused"})

    def resume(self) -> None:
        if not self.paused or self.done:
            return
        self.paused = False
        self.root.on_resume(self._view)
        self.root.resume_active()
        self.run.emit(LOG, self.root.path, {"level": "info", "message": "resumed"})

    def active_path(self) -> str:
        """The running leaf (comma-separated when a concurrency runs several)."""
        if not self.started or self.done:
            return ""
        return self.root.active_path()

    def active_paths(self) -> list[str]:
        """Every running state, outermost first."""
        if not self.started or self.done:
            return []
        return [self.root.path] + [s.path for s, _ in active(self.root, self._view)]

    # -- operator
    @property
    def autonomy(self) -> int:
        return self.run.autonomy

    @autonomy.setter
    def autonomy(self, level: int | str) -> None:
        self.run.autonomy = autonomy_level(level)

    def pending_approvals(self) -> list[Approval]:
        return list(self.run.approvals.values())

    def approve(self, path: str) -> None:
        """Let the transition waiting at ``path`` go ahead at the next tick."""
        approval = self.run.approvals.get(path)
        if approval is None:
            raise KeyError(f"no transition waits for approval at {path!r}")
        self.run.approve(path, approval.outcome)

    def deny(self, path: str) -> None:
        """Refuse the transition waiting at ``path``: the state runs again from its start."""
        if path not in self.run.approvals:
            raise KeyError(f"no transition waits for approval at {path!r}")
        self.run.deny(path)

    def pending_inputs(self) -> list[InputRequest]:
        return list(self.run.inputs.values())

    def give_input(self, path: str, value: Any) -> None:
        """Answer the operator-input state at ``path``."""
        request = self.run.inputs.get(path)
        if request is None:
            raise KeyError(f"no state waits for operator input at {path!r}")
        if request.choices and value not in request.choices:
            raise ValueError(f"{value!r} is not one of {', '.join(map(str, request.choices))}")
        self.run.give_input(path, value)
