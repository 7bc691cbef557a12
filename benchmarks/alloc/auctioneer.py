"""The project's own allocation: the team runtime's agents, on the model-level world.

Each robot is a real `coordinator.agent.Agent` -- task model, sequential auctions,
learned values, its `PolicyExecutor` following the awarded option's policy -- on a
real in-process bus, in one `Team`. Only the skills differ: the behaviour library
handed to the agents makes every behaviour a `_Skill` state that ends when the
model-level simulation says its action ended, with the outcome the simulation drew.
So the auctions run whenever the runtime runs them (an option ends, progress
changes), with its message rounds, keep/stop rules and recovery, and nothing of the
coordinator is re-implemented here.

Time: the agents are ticked at the shell's step (`TICK`) while anything is in
flight (messages, a stop being processed); otherwise the simulation jumps to the
next action end. An option the new allocation takes away is stopped as the runtime
stops it: the running action is cut short (`Simulation.preempt`). A skill's outcome
is handed to its executor before the messages of the same instant are handled.
"""

from __future__ import annotations

from skillweave.clock import SimClock
from skillweave.coordinator.agent import Agent, Team, TeamContext
from skillweave.coordinator.transport import LocalBus
from skillweave.events import EventBus
from skillweave.policy.cache import PolicyCache
from skillweave.states.base import State

from benchmarks.alloc.team import Instance, Simulation

TICK = 0.1   # s, the step of `skillweave run` (a scenario's run.tick)


class _Skill(State):
    """One MDP action as the model-level world runs it."""

    def __init__(self, harness: "Auction", robot: int, action: int, outcomes: tuple[str, ...]):
        self.harness, self.robot, self.action = harness, robot, action
        self.outcomes = outcomes
        self.result: str | None = None

    def on_enter(self, userdata) -> None:
        self.harness.entered(self)

    def execute(self, userdata) -> str | None:
        return self.result

    def on_exit(self, userdata) -> None:
        self.harness.left(self)


class _Library:
    """A behaviour library whose behaviours are the model-level world's skills."""

    def __init__(self, harness: "Auction", robot: int):
        self.harness, self.robot = harness, robot

    def instantiate(self, name: str, params: dict) -> State:
        inst = self.harness.inst
        action = inst.action(name, **params)
        effects = inst.mdp.actions[action].effects
        outcomes = tuple(dict.fromkeys([e.outcome for e in effects] + ["failed"]))
        return _Skill(self.harness, self.robot, action, outcomes)


class Auction:
    """The runtime's agents deciding; `cache` is shared across runs (plans are pure)."""

    name = "auction"

    def __init__(self, inst: Instance, cache: PolicyCache | None = None, settings=None):
        self.inst, self.settings = inst, settings
        self.cache = cache if cache is not None else PolicyCache(capacity=100_000)

    def start(self, sim: Simulation) -> None:
        inst = self.inst
        self.clock = SimClock(0.0)
        self.events = EventBus()
        self.bus = LocalBus()
        self.running: dict[int, _Skill] = {}
        self.started: dict[int, _Skill] = {}   # entered since the last decision
        self.stopped: set[int] = set()
        self.auctions = 0
        self.log: list = []              # every event of the run, for the tests
        self.events.subscribe(self._count)
        self.events.subscribe(self.log.append)
        start = inst.mdp.state(inst.mdp.initial)["loc"]
        self.agents = [Agent(name, inst.model, inst.resources,
                             TeamContext(inst.task, self.bus, self.clock, self.events, _Library(self, i),
                                         self.settings),
                             cache=self.cache, initial={"loc": start})
                       for i, name in enumerate(inst.robots)]
        self.team = Team(self.agents, self.bus)
        self.team.start()
        self._sent = -1

    def _count(self, event) -> None:
        if event.kind == "auction.award" and event.data.get("round") == 1 \
                and event.source == self.inst.robots[0]:
            self.auctions += 1

    # -- the skills' side ----------------------------------------------------

    def entered(self, skill: _Skill) -> None:
        self.running[skill.robot] = skill
        self.started[skill.robot] = skill

    def left(self, skill: _Skill) -> None:
        if self.running.get(skill.robot) is skill:
            del self.running[skill.robot]
            if skill.result is None:  # stopped: never begun in the simulation, or cut short
                if self.started.get(skill.robot) is skill:
                    del self.started[skill.robot]
                else:
                    self.stopped.add(skill.robot)

    # -- the allocator's side ------------------------------------------------

    def decide(self, sim: Simulation, idle: list[int]) -> dict[int, int | None]:
        self.clock.set(sim.time)
        for i in sim.finished:  # a skill's outcome comes before the messages of its instant
            skill = self.running.get(i)
            if skill is not None:
                skill.result = sim.outcome(i)
                self.agents[i].executor.tick()
        self._sent = self.bus.sent
        self.team.tick()
        for i in sorted(self.stopped):
            sim.preempt(i)
        self.stopped.clear()
        started, self.started = self.started, {}
        self._check(sim)
        return {i: skill.action for i, skill in started.items()}

    def _check(self, sim: Simulation) -> None:
        """Each executor must see its robot where the simulation has it (knowledge may lag
        by a message; transient variables the agent may settle before the next option)."""
        mdp = self.inst.mdp
        private = [v.name for v in mdp.variables.values() if not (v.shared or v.transient)]
        for i, agent in enumerate(self.agents):
            mine, truth = mdp.state(agent.executor.state), mdp.state(sim.states[i])
            if any(mine[v] != truth[v] for v in private):
                raise RuntimeError(f"robot {i} at t={sim.time}: its executor has {mine}, "
                                   f"the simulation {truth}")

    def wakeup(self, sim: Simulation) -> float | None:
        """Tick again soon while anything is in flight; else wait for an action's end."""
        busy_without_skill = any(a.executor.busy != (i in self.running and self.running[i].result is None)
                                 for i, a in enumerate(self.agents))
        in_flight = self.bus.sent != self._sent or not all(a.endpoint.idle for a in self.agents)
        return sim.time + TICK if in_flight or busy_without_skill else None
