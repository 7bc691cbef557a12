"""The policy executor: follows one option's policy, one skill behaviour at a time.

In each MDP state it takes the policy's action, runs that skill's behaviour with the
action's parameters through a behaviour ``Runner``, and applies the effect of the
outcome the behaviour ended with. The option ends when a goal state is reached
(succeeded), the constraint set is left or a state is reached from which the goal is
out of reach (violated: "dead end", one of the option's priced outcomes, as its
policy covers every state), or the option fails.

Recovery, rungs 3 and 4 of the layered ladder (paper 7.1) -- rungs 1 and 2 are the
behaviour's own retries and recovery branches:

* a failure outcome (one with no effect) retries the action up to ``retries`` times;
* then the action is blocked in every state that agrees with this one on the variables
  the action reads or writes, and the option is re-planned around it: the best
  remaining action with a positive chance (``executor.alternative``) -- for a blocked
  path, a route through another region;
* a state whose action the model does not enable (a policy of another model) is
  re-planned from (``executor.replan``);
* when nothing is left, the option fails and ``on_done`` is told why; the task layer
  records that as ``option.failed`` (it also emits ``option.started``/``finished``,
  naming the option, so the executor itself emits only ``executor.*`` events).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np

from skillweave.behaviors.containers import autonomy_level
from skillweave.behaviors.runner import Runner
from skillweave.events import (EXECUTOR_ACTION, EXECUTOR_ALTERNATIVE, EXECUTOR_REPLAN,
                               EXECUTOR_RETRY, Event, EventBus)
from skillweave.policy.mdp import CompiledMDP
from skillweave.policy.planner import Option, plan

SUCCEEDED, VIOLATED, FAILED, STOPPED = "succeeded", "violated", "failed", "stopped"


@dataclass(frozen=True)
class ExecutionResult:
    """How an option ended, and in which MDP state."""

    status: str  # succeeded | violated | failed | stopped
    reason: str
    state: int


@dataclass(frozen=True)
class ExecutorSettings:
    """How an executor follows an option: how often a failed action is tried again
    before it is blocked and the option re-planned around it, and how many times a
    second its skills' behaviours tick."""

    retries: int = 2
    rate: float = 10.0

    def __post_init__(self):
        if self.retries < 0:
            raise ValueError("retries must be >= 0")


class PolicyExecutor:
    """Runs options of one robot; all its mutable state lives here.

    ``library`` instantiates a skill's behaviour, ``resources`` are the robot's components
    by role; ``cache`` (a policy cache, or None) keeps re-planned policies."""

    def __init__(self, mdp: CompiledMDP, library, resources: Mapping[str, Any], clock,
                 events: EventBus, robot: str, settings: ExecutorSettings = ExecutorSettings(),
                 rng=None, cache=None):
        self.mdp = mdp
        self.library = library
        self.resources = resources
        self.clock = clock
        self.events = events
        self.robot = robot
        self.retries = settings.retries
        self.rng = rng if rng is not None else np.random.default_rng()
        self.cache = cache
        self.rate = settings.rate
        self.state = mdp.initial
        self.option: Option | None = None
        self._on_done: Callable[[ExecutionResult], None] | None = None
        self._runner: Runner | None = None
        self._action = -1
        self._action_state = -1
        self._failures = 0
        self._blocked: set[tuple[int, int]] = set()
        self._stopping = False
        self._partial = False
        self._listeners: list[Callable[[int], None]] = []
        self._estimated = [v for v in mdp.variables.values() if v.estimate]
        self._autonomy: int | str = "full"
        self.paused = False

    # -- public -----------------------------------------------------------------

    @property
    def busy(self) -> bool:
        return self.option is not None

    @property
    def action(self) -> str | None:
        """The name of the action whose behaviour is running, if any."""
        return self.mdp.actions[self._action].name if self._runner is not None else None

    @property
    def runner(self) -> Runner | None:
        """The behaviour running now, if any: the operator's approvals and preempts go to it."""
        return self._runner

    @property
    def autonomy(self) -> int:
        """The operator's autonomy level for this robot, given to every behaviour it runs."""
        return autonomy_level(self._autonomy)

    @autonomy.setter
    def autonomy(self, level: int | str) -> None:
        self._autonomy = autonomy_level(level)
        if self._runner is not None:
            self._runner.autonomy = self._autonomy

    def pause(self) -> None:
        """Hold the robot: its behaviour pauses, and so does every behaviour it starts until ``resume``."""
        self.paused = True
        if self._runner is not None:
            self._runner.pause()

    def resume(self) -> None:
        self.paused = False
        if self._runner is not None:
            self._runner.resume()

    def on_state(self, callback: Callable[[int], None]) -> Callable[[], None]:
        """Call ``callback(state)`` after every skill outcome; returns an unsubscribe."""
        self._listeners.append(callback)
        return lambda: self._listeners.remove(callback)

    def observe(self, assignment: Mapping[str, str]) -> None:
        """Overwrite shared variables with what the team knows."""
        for name in assignment:
            if name not in self.mdp.shared_variables:
                raise KeyError(f"{name!r} is not a shared variable of this robot "
                               f"(shared: {', '.join(self.mdp.shared_variables) or 'none'})")
        self.state = self.mdp.with_values(self.state, assignment)

    def start(self, option: Option, on_done: Callable[[ExecutionResult], None],
              partial: bool = False) -> None:
        """Follow ``option`` from the current state; ``on_done`` gets the result.
        ``partial``: follow it only as far as its policy acts (a preparation for later):
        where it has no enabled action the option ends succeeded, not re-planned."""
        if self.busy:
            raise RuntimeError("the executor is already running an option; stop() it first")
        if option.digest and option.digest != self.mdp.digest:
            raise ValueError("the option was planned for another MDP")
        self.option, self._on_done, self._partial = option, on_done, partial
        self._blocked, self._failures, self._stopping = set(), 0, False
        if self._sense():
            for callback in list(self._listeners):
                callback(self.state)
        self._next()

    def tick(self) -> None:
        """Advance the running behaviour; take the next action when it ends."""
        if self._runner is None:
            return
        outcome = self._runner.tick()
        if outcome is None:
            return
        self._runner = None
        self._outcome(self._action, outcome)

    def stop(self) -> None:
        """End the option as ``stopped``: at once if the running skill is preemptible (its
        behaviour is preempted), else once its behaviour has ended and its outcome is
        applied -- a base stopped between regions would be where the model cannot say."""
        if not self.busy:
            return
        if self._runner is None:
            self._finish(STOPPED, "stopped")
            return
        if not self._stopping and self.mdp.actions[self._action].preemptible:
            self._runner.preempt()
        self._stopping = True

    # -- internals --------------------------------------------------------------

    def _emit(self, kind: str, **data) -> None:
        self.events.emit(Event(self.clock.now(), kind, self.robot, "", data))

    def _next(self) -> None:
        """Decide in the current state: done, or which action to run."""
        option, s = self.option, self.state
        if self.mdp.holds(option.goal, s):
            self._finish(SUCCEEDED, "goal reached")
            return
        if not self.mdp.holds(option.constraint, s):
            self._finish(VIOLATED, "constraint left: " + ", ".join(sorted(self.mdp.labels(s))))
            return
        if self._stopping:
            self._finish(STOPPED, "stopped")
            return
        action = option.action(s)
        if (action < 0 or action not in self.mdp.enabled(s)) and self._partial:
            self._finish(SUCCEEDED, "prepared")
            return
        if action < 0:  # solved for every state: the goal is out of reach from here
            self._finish(VIOLATED, "dead end: " + ", ".join(sorted(self.mdp.labels(s))))
            return
        if action not in self.mdp.enabled(s):
            self._emit(EXECUTOR_REPLAN, state=s, reason="state not covered by the policy",
                       labels=sorted(self.mdp.labels(s)))
            replanned = self._plan(s)
            if replanned is None:
                self._finish(FAILED, f"no option from state {s} ({', '.join(sorted(self.mdp.labels(s)))})")
                return
            self.option = replanned
            action = replanned.action(s)
        self._run(action)

    def _plan(self, s: int) -> Option | None:
        option = self.option
        if self._blocked:
            return plan(self.mdp, s, option.goal, option.constraint, blocked=frozenset(self._blocked))
        return plan(self.mdp, s, option.goal, option.constraint, cache=self.cache)

    def _run(self, action: int) -> None:
        a = self.mdp.actions[action]
        self._action, self._action_state = action, self.state
        self._emit(EXECUTOR_ACTION, action=a.name, skill=a.skill, behavior=a.behavior,
                   params=a.parameters, state=self.state, attempt=self._failures + 1)
        root = self.library.instantiate(a.behavior, a.parameters)
        self._runner = runner = Runner(root, self.clock, self.events, self.resources, robot=self.robot,
                                       rate=self.rate, rng=self.rng)
        runner.autonomy = self._autonomy
        runner.start()
        if self.paused:
            runner.pause()

    def _sense(self) -> bool:
        """Overwrite estimated variables with the components' readings; True if the state
        changed. A reading outside the domain (a base between regions) changes nothing."""
        readings = {}
        for v in self._estimated:
            role, attribute = v.estimate.split(".")
            value = getattr(self.resources[role], attribute, None)
            if value in v.domain and value != self.mdp.state(self.state)[v.name]:
                readings[v.name] = value
        if not readings:
            return False
        try:
            self.state = self.mdp.with_values(self.state, readings)
        except KeyError:
            return False
        return True

    def _outcome(self, action: int, outcome: str) -> None:
        try:
            succ = self.mdp.successor(self.state, action, outcome)
        except KeyError as e:
            self._finish(FAILED, f"outcome {outcome!r} of {self.mdp.actions[action].name} "
                         f"leads outside the model: {e}")
            return
        if succ is not None:
            self.state, self._failures = succ, 0
        self._sense()
        for callback in list(self._listeners):
            callback(self.state)
        if succ is not None:
            self._next()
            return
        s = self.state
        if self._stopping:
            self._finish(STOPPED, "stopped")
            return
        if s != self._action_state:  # the team changed what we know meanwhile: decide afresh
            self._failures = 0
            self._next()
            return
        name = self.mdp.actions[action].name
        self._failures += 1
        if self._failures <= self.retries:
            self._emit(EXECUTOR_RETRY, action=name, outcome=outcome, attempt=self._failures,
                       retries=self.retries, state=s)
            self._run(action)
            return
        # the action failed in this situation: not again wherever the situation is the same
        self._blocked.update((int(t), action) for t in self.mdp.alike(s, self.mdp.context(action)))
        self._failures = 0
        alternative = self._plan(s)
        if alternative is None:
            self._finish(FAILED, f"{name} ended with {outcome!r} {self.retries + 1} times and no "
                         f"other action can still reach the goal")
            return
        self.option = alternative
        self._emit(EXECUTOR_ALTERNATIVE, failed=name, outcome=outcome, state=s,
                   action=self.mdp.actions[alternative.action(s)].name,
                   success_probability=alternative.success_probability,
                   expected_duration=alternative.expected_duration)
        self._run(alternative.action(s))

    def _finish(self, status: str, reason: str) -> None:
        on_done = self._on_done
        self.option, self._on_done, self._runner, self._stopping = None, None, None, False
        if on_done is not None:
            on_done(ExecutionResult(status, reason, self.state))
