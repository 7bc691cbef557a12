"""Containers: a StateMachine follows transitions, a Concurrency ticks children together,
a Priority pauses its concurrent siblings while it runs. They nest to any depth.

Each container is itself a State, so the runner ticks only the root and each tick walks
down the active branch; nothing is allocated on a tick that ends without an outcome.
Recovery rung 1 lives here: per child, ``retry`` N times on given outcomes, then go to a
``recovery`` sibling or follow the outcome's transition; an outcome without one is the
container's own outcome when it declares that outcome (rung 2 is the same rule one
level up).
"""

from __future__ import annotations

from typing import Iterable, Iterator, Mapping, Sequence

from skillweave.errors import RunError
from skillweave.events import STATE_ENTERED, STATE_ERROR, STATE_EXITED, STATE_RECOVERY, STATE_RETRY
from skillweave.states.base import PREEMPTED, State
from skillweave.states.userdata import Userdata, UserdataError

AUTONOMY = {"off": 0, "low": 1, "high": 2, "full": 3}


class BehaviorError(RunError, RuntimeError):
    """A behaviour did something validation should have caught (e.g. an undeclared outcome)."""


def autonomy_level(level: int | str) -> int:
    """``"high"`` -> 2; ints pass through (0 = off ... 3 = full)."""
    if isinstance(level, str):
        if level not in AUTONOMY:
            raise ValueError(f"unknown autonomy level {level!r}: expected one of {', '.join(AUTONOMY)}")
        return AUTONOMY[level]
    if not 0 <= int(level) <= 3:
        raise ValueError(f"autonomy level {level} out of range 0..3")
    return int(level)


# -- the lifecycle of one state, as its container drives it ----------------------------

def enter(state: State, view: Userdata) -> bool:
    """Enter a state; False if its ``on_enter`` raised (reported by :func:`guarded`)."""
    state.context.run.emit(STATE_ENTERED, state.path, {})
    return guarded(state, "on_enter", state.on_enter, view) is not FAILED_RUN


def execute(state: State, view: Userdata) -> str | None:
    """One tick of a state; an exception in it becomes its ``failed`` outcome."""
    outcome = guarded(state, "execute", state.execute, view)
    return FAILED if outcome is FAILED_RUN else outcome


FAILED = "failed"
FAILED_RUN = object()  # what guarded() returns when the call raised


def guarded(state: State, stage: str, call, view):
    """FlexBE's policy for runtime errors: an exception inside a state (not a container,
    whose children are guarded themselves) is a ``state.error`` event and the state's
    ``failed`` outcome, so the recovery ladder handles it and the mission goes on. A
    state without a ``failed`` outcome has nowhere to go, and a behaviour that misuses
    its userdata is wrong as written: those errors propagate."""
    if isinstance(state, Container) or FAILED not in state.outcomes:
        return call(view)
    try:
        return call(view)
    except (UserdataError, BehaviorError):
        raise
    except Exception as e:  # noqa: BLE001 - any error of user or component code
        state.context.run.emit(STATE_ERROR, state.path,
                               {"stage": stage, "error": f"{type(e).__name__}: {e}"})
        return FAILED_RUN


def leave(state: State, view: Userdata, outcome: str) -> None:
    state.on_exit(view)
    state.context.run.emit(STATE_EXITED, state.path, {"outcome": outcome})


def stop(state: State, view: Userdata) -> None:
    """Preempt a running state: first what runs inside it, then the state itself."""
    state.stop_active(view)
    leave(state, view, PREEMPTED)


def walk(state: State) -> Iterator[State]:
    """The state and everything nested in it, parents first."""
    yield state
    for child in state.children():
        yield from walk(child)


def active(state: State, view: Userdata) -> Iterator[tuple[State, Userdata]]:
    """The running states inside ``state`` (parents first) with their views."""
    for child, child_view in state.active_children():
        yield child, child_view
        yield from active(child, child_view)


def structure(state: State) -> dict:
    """The shape of a behaviour for an operator's view, sent once (as FlexBE does): each
    state's name, type and outcomes; each container's kind, initial state and children
    with their transitions, recovery sibling and the autonomy their outcomes need."""
    node = {"name": state.name, "type": state.type_name or type(state).__name__,
            "outcomes": list(state.all_outcomes())}
    if isinstance(state, Container):
        node["kind"] = type(state).__name__
        node["behavior"] = getattr(state, "behavior_name", "")
        node["initial"] = getattr(state, "initial", None) or next(iter(state._children), None)
        node["children"] = [{**structure(c.state), "transitions": dict(c.transitions),
                             "recovery": c.recovery, "autonomy": dict(c.autonomy)}
                            for c in state._children.values()]
    return node


class _Child:
    """A state as a container holds it: its transitions, remapping, retry and autonomy."""

    __slots__ = ("name", "state", "transitions", "remap", "retry_times", "retry_on", "retry_delay",
                 "recovery", "autonomy", "view", "tries", "pending", "broken", "wait_until")

    def __init__(self, name, state, transitions, remap, retry, recovery, autonomy):
        self.name = name
        self.state = state
        self.transitions = dict(transitions or {})
        self.remap = dict(remap or {})
        times, on, *delay = retry if retry else (0, ())
        self.retry_times = int(times)
        self.retry_on = frozenset(on) - {PREEMPTED}
        self.retry_delay = float(delay[0]) if delay else 0.0  # seconds before each retry
        self.recovery = recovery
        self.autonomy = {k: autonomy_level(v) for k, v in (autonomy or {}).items()}
        self.view: Userdata | None = None
        self.tries = 0
        self.pending: str | None = None
        self.broken = False  # its on_enter raised: its first tick is its failed outcome
        self.wait_until: float | None = None  # a retry waiting for its delay

    def enter(self) -> None:
        self.broken = not enter(self.state, self.view)

    def stop(self) -> None:
        """Preempt the child. One waiting for a delayed retry has left already (its failed
        attempt ran ``on_exit``): the wait is dropped, and the state is not left twice."""
        if self.wait_until is None:
            stop(self.state, self.view)
        self.wait_until = None

    def tick(self) -> str | None:
        """The child's outcome this tick, or None while it runs (or waits to retry)."""
        if self.wait_until is not None:
            if self.state.context.run.clock.now() + 1e-9 < self.wait_until:
                return None
            self.wait_until = None
            self.enter()
        if self.broken:
            self.broken = False
            return FAILED
        state = self.state
        if isinstance(state, Container):   # guards its own children: no guard around it
            return state.execute(self.view)
        return execute(state, self.view)


class Container(State):
    """Common to all containers: children, a userdata scope, binding and lifecycle.

    A *scoped* container (a behaviour) has its own userdata dict: on entry it copies its
    input keys from its parent and its defaults, on exit it copies its output keys back.
    An unscoped one (a container written inline in a behaviour) shares its parent's.
    """

    def __init__(self, outcomes: Sequence[str], input_keys: Sequence[str] = (),
                 output_keys: Sequence[str] = (), userdata: Mapping | None = None,
                 scoped: bool = True):
        self.outcomes = tuple(outcomes)
        self.input_keys = tuple(input_keys)
        self.output_keys = tuple(output_keys)
        self.defaults = dict(userdata or {})
        self.scoped = scoped
        self._children: dict[str, _Child] = {}
        self._data: dict = {}

    def add(self, name: str, state: State, transitions: Mapping[str, str] | None = None, *,
            remap: Mapping[str, str] | None = None, retry: tuple[int, Iterable[str]] | None = None,
            recovery: str | None = None, autonomy: Mapping[str, int | str] | None = None) -> State:
        """Add a child. ``transitions`` map its outcomes to siblings or to container outcomes."""
        if name in self._children:
            raise ValueError(f"a state named {name!r} is already in this container")
        if "/" in name or not name:
            raise ValueError(f"state names are non-empty and have no '/': {name!r}")
        state.name = name
        self._children[name] = _Child(name, state, transitions, remap, retry, recovery, autonomy)
        return state

    def __getitem__(self, name: str) -> State:
        return self._children[name].state

    def replace(self, name: str, state: State) -> State:
        """Put ``state`` where child ``name`` is, keeping its transitions, retry and
        recovery: how a test substitutes a scripted state (before the run starts)."""
        state.name = name
        self._children[name].state = state
        return state

    def children(self) -> Iterator[State]:
        return (c.state for c in self._children.values())

    def bind(self, run, path: str, userdata: Userdata) -> None:
        super().bind(run, path, userdata)
        for c in self._children.values():
            child_path = f"{path}/{c.name}"
            s = c.state
            if self.scoped:
                c.view = Userdata(self._data, s.input_keys, s.output_keys, c.remap, child_path)
            else:
                c.view = userdata.child(s.input_keys, s.output_keys, c.remap, child_path)
            s.bind(run, child_path, c.view)

    def on_enter(self, userdata: Userdata) -> None:
        if self.scoped:
            data = self._data
            data.clear()
            data.update(self.defaults)
            for key in self.input_keys:
                if key in userdata:
                    data[key] = userdata[key]
                elif key not in data:
                    raise UserdataError(self.path, key, "an input of this behaviour that nothing provided")

    def on_exit(self, userdata: Userdata) -> None:
        if self.scoped:
            for key in self.output_keys:
                if key in self._data:
                    userdata[key] = self._data[key]

    def _check(self, c: _Child, outcome: str) -> None:
        if outcome not in c.state.outcomes and outcome != PREEMPTED:
            raise BehaviorError(f"{c.state.path}: returned {outcome!r}, which is not one of its "
                                f"outcomes {', '.join(c.state.all_outcomes())}")

    def _retry(self, c: _Child, outcome: str) -> bool:
        """Rung 1: re-enter the child if it may retry this outcome."""
        if outcome in c.retry_on and c.tries < c.retry_times:
            leave(c.state, c.view, outcome)
            c.tries += 1
            self.context.run.emit(STATE_RETRY, c.state.path,
                                  {"outcome": outcome, "attempt": c.tries, "times": c.retry_times,
                                   "delay": c.retry_delay})
            if c.retry_delay > 0:
                c.wait_until = self.context.run.clock.now() + c.retry_delay
            else:
                c.enter()
            return True
        return False

    def child_outcome(self, name: str, outcome: str) -> str | None:
        """A child ended with ``outcome`` (the runner uses this to preempt at depth)."""
        raise NotImplementedError

    def pause_active(self) -> None:
        for child, _ in self.active_children():
            child.pause_active()
            child.on_pause()

    def resume_active(self) -> None:
        for child, view in self.active_children():
            child.on_resume(view)
            child.resume_active()

    def active_path(self) -> str:
        paths = [child.active_path() for child, _ in self.active_children()]
        return ", ".join(paths) if paths else self.path


class StateMachine(Container):
    """One child runs at a time; its outcome picks the next child or the machine's outcome."""

    def __init__(self, outcomes: Sequence[str], initial: str | None = None, **kw):
        super().__init__(outcomes, **kw)
        self.initial = initial
        self._current: _Child | None = None

    def active_children(self):
        c = self._current
        return ((c.state, c.view),) if c is not None else ()

    def bind(self, run, path: str, userdata: Userdata) -> None:
        for c in self._children.values():
            for target in [*c.transitions.values(), *([c.recovery] if c.recovery else [])]:
                if target not in self._children and target not in self.outcomes and target != PREEMPTED:
                    raise BehaviorError(f"{path}/{c.name}: {target!r} is neither a state of "
                                        f"{path} nor one of its outcomes")
        super().bind(run, path, userdata)

    def on_enter(self, userdata: Userdata) -> None:
        super().on_enter(userdata)
        name = self.initial if self.initial is not None else next(iter(self._children), None)
        if name not in self._children:
            raise BehaviorError(f"{self.path}: initial state {name!r} is not one of its states")
        self._activate(self._children[name])

    def on_exit(self, userdata: Userdata) -> None:
        self._current = None
        super().on_exit(userdata)

    def _activate(self, c: _Child) -> None:
        c.tries = 0
        c.pending = None
        c.wait_until = None
        self._current = c
        c.enter()

    def execute(self, userdata: Userdata) -> str | None:
        c = self._current
        if c.pending is not None:
            return self._follow(c, c.pending)
        outcome = c.tick()
        if outcome is None:
            return None
        return self._handle(c, outcome)

    def child_outcome(self, name: str, outcome: str) -> str | None:
        c = self._children[name]
        if outcome == PREEMPTED:
            self.context.run.drop_approval(c.state.path)
            c.pending = None
            c.stop()
            return self._after(c, outcome)
        return self._handle(c, outcome)

    def _handle(self, c: _Child, outcome: str) -> str | None:
        self._check(c, outcome)
        if self._retry(c, outcome):
            return None
        if outcome in c.retry_on and c.recovery is not None:
            leave(c.state, c.view, outcome)
            self.context.run.emit(STATE_RECOVERY, c.state.path,
                                  {"outcome": outcome, "recovery": c.recovery, "attempts": c.tries})
            self._activate(self._children[c.recovery])
            return None
        return self._follow(c, outcome)

    def _follow(self, c: _Child, outcome: str) -> str | None:
        need = c.autonomy.get(outcome, 0)
        run = self.context.run
        if need > run.autonomy and outcome != PREEMPTED and not run.take_approval(c.state.path, outcome):
            if run.take_denial(c.state.path):   # the operator said no: the state runs again
                c.pending = None
                leave(c.state, c.view, outcome)
                enter(c.state, c.view)
                return None
            if c.pending is None:
                c.pending = outcome
                run.request_approval(c.state.path, outcome, c.transitions.get(outcome, outcome), need)
            return None
        c.pending = None
        leave(c.state, c.view, outcome)
        return self._after(c, outcome)

    def _after(self, c: _Child, outcome: str) -> str | None:
        target = c.transitions.get(outcome)
        if target is not None and target in self._children:
            self._activate(self._children[target])
            return None
        self._current = None
        result = target if target is not None else outcome
        if result in self.outcomes or result == PREEMPTED:
            return result
        raise BehaviorError(f"{c.state.path}: outcome {outcome!r} has no transition and "
                            f"{self.path} has no outcome {result!r} to pass it up as")

    def stop_active(self, userdata: Userdata) -> None:
        c = self._current
        if c is not None:
            self.context.run.drop_approval(c.state.path)
            c.pending = None
            c.stop()
            self._current = None


class Priority(StateMachine):
    """A state machine that pauses every concurrent branch outside it while it runs."""

    def on_enter(self, userdata: Userdata) -> None:
        self.context.run.priority.append(self.path)
        super().on_enter(userdata)

    def on_exit(self, userdata: Userdata) -> None:
        super().on_exit(userdata)
        run = self.context.run
        if self.path in run.priority:
            run.priority.remove(self.path)


class Concurrency(Container):
    """Children run together; the first condition over their outcomes that holds ends it.

    ``conditions`` is an ordered list of ``(outcome, mode, {child: outcomes})`` with mode
    ``all`` (every listed child ended with one of its outcomes) or ``any`` (one did).
    Children still running when a condition holds are preempted.
    """

    def __init__(self, outcomes: Sequence[str],
                 conditions: Sequence[tuple[str, str, Mapping[str, str | Sequence[str]]]] = (), **kw):
        super().__init__(outcomes, **kw)
        self.conditions = []
        for outcome, mode, when in conditions:
            if mode not in ("all", "any"):
                raise ValueError(f"condition mode must be 'all' or 'any', not {mode!r}")
            self.conditions.append((outcome, mode, {k: frozenset([v] if isinstance(v, str) else v)
                                                    for k, v in when.items()}))
        self._running: tuple[_Child, ...] = ()
        self._results: dict[str, str] = {}
        self._held: set[str] = set()

    def active_children(self):
        return tuple((c.state, c.view) for c in self._running)

    def on_enter(self, userdata: Userdata) -> None:
        super().on_enter(userdata)
        self._results.clear()
        self._held.clear()
        self._running = tuple(self._children.values())
        for c in self._running:
            c.tries = 0
            c.wait_until = None
            c.enter()

    def on_exit(self, userdata: Userdata) -> None:
        self._running = ()
        self._held.clear()
        super().on_exit(userdata)

    def execute(self, userdata: Userdata) -> str | None:
        priority = self.context.run.priority
        if priority or self._held:
            self._hold_for(priority)
        for c in self._running:
            if c.name in self._held:
                continue
            outcome = c.tick()
            if outcome is not None:
                result = self._ended(c, outcome)
                if result is not None:
                    return result
        return None

    def _hold_for(self, priority: list[str]) -> None:
        """Pause the children outside the innermost running Priority; resume them after."""
        holder = priority[-1] if priority else None
        for c in self._running:
            inside = holder is not None and (holder == c.state.path or holder.startswith(c.state.path + "/"))
            if holder is not None and not inside and holder.startswith(self.path + "/"):
                if c.name not in self._held:
                    self._held.add(c.name)
                    c.state.pause_active()
                    c.state.on_pause()
            elif c.name in self._held:
                self._held.discard(c.name)
                c.state.on_resume(c.view)
                c.state.resume_active()

    def pause_active(self) -> None:
        for c in self._running:
            if c.name not in self._held:  # a held child is paused already
                c.state.pause_active()
                c.state.on_pause()

    def resume_active(self) -> None:
        for c in self._running:
            if c.name not in self._held:  # a held child waits for the priority to end
                c.state.on_resume(c.view)
                c.state.resume_active()

    def child_outcome(self, name: str, outcome: str) -> str | None:
        c = self._children[name]
        if outcome == PREEMPTED:
            c.stop()
            return self._record(c, outcome)
        return self._ended(c, outcome)

    def _ended(self, c: _Child, outcome: str) -> str | None:
        self._check(c, outcome)
        if self._retry(c, outcome):
            return None
        leave(c.state, c.view, outcome)
        return self._record(c, outcome)

    def _record(self, c: _Child, outcome: str) -> str | None:
        self._running = tuple(r for r in self._running if r is not c)
        self._held.discard(c.name)
        self._results[c.name] = outcome
        result = self._match()
        if result is None and not self._running:
            if PREEMPTED in self._results.values():
                result = PREEMPTED
            else:
                raise BehaviorError(f"{self.path}: every child ended ({self._describe()}) "
                                    "and no condition holds")
        if result is not None:
            for other in self._running:
                other.stop()
            self._running = ()
        return result

    def _match(self) -> str | None:
        results = self._results
        for outcome, mode, when in self.conditions:
            hits = (results.get(name) in wanted for name, wanted in when.items())
            if (all(hits) if mode == "all" else any(hits)):
                return outcome
        return None

    def _describe(self) -> str:
        return ", ".join(f"{k}={v}" for k, v in self._results.items())

    def stop_active(self, userdata: Userdata) -> None:
        for c in self._running:
            c.stop()
        self._running = ()
        self._held.clear()
