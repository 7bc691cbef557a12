"""The instance and the model-level team simulation every allocator is judged in.

The team is Experiment I: TIAGo bases whose skill MDP is compiled from
``robots/tiago_base.yaml`` with travel times from the real harmonic-field planner on
the shipped lab map, and the task automaton of ``scenarios/tasks/phi1.yaml`` (or the
patterns of a subset of its stations). Durations are rounded to a time unit (1 s),
so that the centralized optimum (`joint`) is exact for this very simulation.

Executing an MDP action takes its duration; its outcome is drawn by the MDP's
probabilities, except that a station check reports the station's hidden status,
drawn per task iteration with the probabilities of the check's own effects (so the
MDP's prior is exact). A product taken from a station leaves it busy for the rest
of the iteration. An action whose precondition no longer holds when it ends (another
robot loaded the product first) fails. The task automaton's `Monitor` reads one
letter per change of the team's labels and decides when an iteration completes; the
team then resets its iteration knowledge, as the agents do. As for the agents, a
transient proposition ("just delivered") is in the letter of its own event only. An allocator may stop
a robot's action (the runtime stops an option that a new allocation takes away):
its MDP state stays, and a base that was driving stands where it stopped, its next
drive planned from there by the same planner, as `MobileBase.goto` does.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Protocol

import numpy as np

from skillweave.coordinator.automata import Monitor
from skillweave.coordinator.taskspec import load_task, task_from_data
from skillweave.policy.mdp import CompiledMDP, Duration, SkillMDP
from skillweave.policy.robotfile import WorldNames, load_robot
from skillweave.robots import component_schema
from skillweave.robots.mapfile import load_map
from skillweave.shell.scenario import load_scenario
from skillweave.robots.navigation import Navigation, Trajectory

ROOT = Path(__file__).resolve().parents[2]
ROBOT_FILE = ROOT / "robots" / "tiago_base.yaml"
MAP_FILE = ROOT / "robots" / "maps" / "lab.yaml"
TASK_FILE = ROOT / "scenarios" / "tasks" / "phi1.yaml"
DAY = 24 * 3600.0
DECIMALS = 6   # simulated times are rounded to a microsecond, so that equal times are equal


class RoundedTravel:
    """The base's travel time on the map (its planner and limits), rounded to ``unit``."""

    DURATIONS = ("travel_time",)

    def __init__(self, navigation: Navigation, max_speed: float, max_acceleration: float,
                 unit: float):
        self.navigation, self.unit = navigation, unit
        self.max_speed, self.max_acceleration = max_speed, max_acceleration

    def travel_time(self, origin: str, goal: str) -> float:
        return self._rounded(self.navigation.travel_time(origin, goal, self.max_speed,
                                                         self.max_acceleration))

    def path(self, start, goal: str) -> np.ndarray:
        """The planned path to a region from a region's centre or from a point."""
        if isinstance(start, str):
            return self.navigation.route(start, goal)
        return self.navigation.path_from(start, goal)

    def path_time(self, path: np.ndarray) -> float:
        return self._rounded(Trajectory(path, self.max_speed, self.max_acceleration).duration)

    def stop_point(self, path: np.ndarray, elapsed: float) -> tuple[float, float]:
        """Where a base following ``path`` from rest is after ``elapsed`` seconds."""
        trajectory = Trajectory(path, self.max_speed, self.max_acceleration)
        return trajectory.point(trajectory.at(elapsed)[0])

    def _rounded(self, t: float) -> float:
        return 0.0 if t == 0 else max(1, round(t / self.unit)) * self.unit


@dataclass(frozen=True, eq=False)
class Instance:
    """Who plays, where they start, what the task is and how likely products are."""

    mdp: CompiledMDP
    model: object                    # the robot file (policy.robotfile.RobotModel)
    resources: dict                  # the components the MDP's durations come from
    task: object                     # the task spec (coordinator.taskspec.Task)
    robots: tuple[str, ...]
    starts: tuple[int, ...]          # MDP state of each robot at the start
    automaton: object                # the task's product automaton
    stations: tuple[str, ...]
    ready: dict                      # station -> P(product ready) per iteration
    check_failure: dict              # station -> P(a check fails)
    unit: float
    name: str = ""

    def action(self, behavior: str, **params) -> int:
        """The MDP action running ``behavior`` with ``params`` (the interface's names)."""
        for i, a in enumerate(self.mdp.actions):
            if a.behavior == behavior and a.parameters == params:
                return i
        raise KeyError(f"no action runs {behavior}({params})")

    def region(self, state: int) -> str:
        return self.mdp.state(state)["loc"]

    @cached_property
    def dynamics(self) -> "Dynamics":
        return Dynamics(self)


def experiment1(stations=("A1", "A2", "A3"), robots=("tiago1", "tiago2"), start="home",
                unit: float = 1.0, robot_file=ROBOT_FILE, map_file=MAP_FILE, world=None) -> Instance:
    """Experiment I on the shipped files; ``stations`` picks a subset of phi1's patterns
    (or, with another robot and map file, names the stations of a larger instance).
    ``world``: the names the robot file is read for (default: the lab's, as Experiment IV
    has them)."""
    world = world or load_scenario(ROOT / "scenarios" / "experiment4.yaml").names
    model = load_robot(robot_file, world=world)
    model = dataclasses.replace(model, mdp=_whole(model.mdp, unit))
    settings = {k: d for k, (_, d) in component_schema(model.kind).items()} | model.components
    navigation = Navigation(load_map(map_file), settings["radius"])
    base = RoundedTravel(navigation, settings["max_speed"], settings["max_acceleration"], unit)
    resources = {"base": base}
    mdp = model.mdp.compile(resources, initial={"loc": start})
    task = load_task(TASK_FILE)
    if tuple(stations) != tuple(p.params["station"] for p in task.patterns):
        data = {"task": {"name": "phi1_" + "_".join(stations),
                         "patterns": [{"pattern": "check_and_deliver", "station": s, "target": "F"}
                                      for s in stations]}}
        task = task_from_data(data, str(TASK_FILE))
    ready, failure = {}, {}
    for s in stations:
        check = next(a for a in mdp.actions
                     if a.behavior == "check_station" and a.parameters == {"station": s})
        p = {e.outcome: e.probability for e in check.effects}
        ready[s] = p["ready"] / (p["ready"] + p["busy"])
        failure[s] = 1.0 - p["ready"] - p["busy"]
    return Instance(mdp, model, resources, task, tuple(robots), (mdp.initial,) * len(robots),
                    task.automaton(),
                    tuple(stations), ready, failure, unit,
                    f"Experiment I, {len(robots)} TIAGo bases, stations {', '.join(stations)}")


ALLOC = Path(__file__).resolve().parent


def larger() -> Instance:
    """The larger instance: three bases, four stations (A4 added to the lab hall)."""
    hall = ALLOC / "lab4.yaml"
    return experiment1(("A1", "A2", "A3", "A4"), ("tiago1", "tiago2", "tiago3"),
                       robot_file=ALLOC / "tiago4.yaml", map_file=hall,
                       world=WorldNames(tuple(load_map(hall).regions)))


def _whole(mdp: SkillMDP, unit: float) -> SkillMDP:
    """The skill model with its fixed durations rounded to whole time units."""
    def rounded(d: Duration) -> Duration:
        if d.value is None:
            return d
        return dataclasses.replace(d, value=max(1, round(d.value / unit)) * unit)
    return dataclasses.replace(mdp, actions=tuple(dataclasses.replace(a, duration=rounded(a.duration))
                                                  for a in mdp.actions))


# --------------------------------------------------------------------------- world

class Dynamics:
    """What the model-level world does with an action; memoized (one per instance)."""

    def __init__(self, inst: "Instance"):
        self.inst, self.mdp = inst, inst.mdp
        self._labels: dict = {}
        self._enabled: dict = {}
        self._shared: dict = {}
        self._outcomes: dict = {}
        self._apply: dict = {}
        self._letters: dict = {}
        self._settled: dict = {}
        self._transient_initial = {v: x.initial for v, x in self.mdp.variables.items() if x.transient}

    def duration(self, state: int, action: int) -> float:
        """The action's duration from ``state``; if the knowledge there disables it (the
        allocator acted on older news), its duration under knowledge that enables it."""
        if action in self.enabled(state):
            return self.mdp.duration(state, action)
        assignment = self.mdp.state(state)
        private = {v: x for v, x in assignment.items() if v not in self.mdp.shared_variables}
        for other in range(self.mdp.n_states):
            if action in self.enabled(other):
                values = self.mdp.state(other)
                if all(values[v] == x for v, x in private.items()):
                    return self.mdp.duration(other, action)
        raise ValueError(f"{self.mdp.actions[action].name} is never enabled where robot state {state} is")

    def labels(self, state: int) -> frozenset:
        got = self._labels.get(state)
        if got is None:
            got = self._labels[state] = self.mdp.labels(state)
        return got

    def enabled(self, state: int) -> frozenset:
        got = self._enabled.get(state)
        if got is None:
            got = self._enabled[state] = frozenset(self.mdp.enabled(state))
        return got

    def shared(self, state: int) -> tuple:
        got = self._shared.get(state)
        if got is None:
            values = self.mdp.state(state)
            got = self._shared[state] = tuple((v, values[v]) for v in self.mdp.shared_variables)
        return got

    def letter(self, states: tuple) -> frozenset:
        """The team's labels: the union of every robot's labels (knowledge included)."""
        got = self._letters.get(states)
        if got is None:
            got = frozenset().union(*(self.labels(s) for s in states))
            self._letters[states] = got
        return got

    def outcomes(self, state: int, action: int, taken: frozenset,
                 hidden: dict | None = None) -> list[tuple[float, str]]:
        """The behaviour outcomes of ``action`` ending in MDP state ``state``.

        ``hidden`` (station -> ready?) given: the world's truth; None: the prior over it.
        """
        a = self.mdp.actions[action]
        station = a.parameters.get("station") if a.behavior == "check_station" else None
        station = station if station in self.inst.stations else None  # others: the MDP's own
        truth = None if hidden is None or station is None else hidden[station]
        key = (state, action, station in taken, truth)
        got = self._outcomes.get(key)
        if got is not None:
            return got
        if action not in self.enabled(state):
            got = [(1.0, "failed")]
        elif station is not None:
            fail = self.inst.check_failure[station]
            ready = 0.0 if station in taken or truth is False else \
                1.0 if truth else self.inst.ready[station]
            got = [(p, o) for p, o in (((1 - fail) * ready, "ready"), ((1 - fail) * (1 - ready), "busy"),
                                       (fail, "failed")) if p > 0]
        else:
            merged: dict[str, float] = {}
            for e in a.effects:
                merged[e.outcome] = merged.get(e.outcome, 0.0) + e.probability
            got = [(p, o) for o, p in merged.items() if p > 0]
        self._outcomes[key] = got
        return got

    def apply(self, states: tuple, robot: int, action: int, outcome: str,
              taken: frozenset) -> tuple[tuple, frozenset]:
        """The team's MDP states after one robot's action ended with ``outcome``: its own
        successor, the shared knowledge it changed copied to every other robot, and every
        other robot `settled`."""
        key = (states, robot, action, outcome, taken)
        got = self._apply.get(key)
        if got is not None:
            return got
        mdp = self.mdp
        nxt = mdp.successor(states[robot], action, outcome) if action in self.enabled(states[robot]) else None
        out = [self.settled(s) for s in states]   # earlier events are over, as for the agents
        if nxt is not None:
            a = mdp.actions[action]
            station = a.parameters.get("station")
            if a.behavior == "load_item" and outcome == "loaded" and station in self.inst.stations:
                taken = taken | {station}
            out[robot] = nxt
            shared = self.shared(nxt)
            for j, s in enumerate(out):
                if j != robot and self.shared(s) != shared:
                    out[j] = mdp.with_values(s, dict(shared))
        got = (tuple(out), taken)
        self._apply[key] = got
        return got

    def settled(self, state: int) -> int:
        """``state`` with its transient variables (what was just unloaded) back at their
        initial values: they belong to the letter of the event that set them only, as in
        the agents' `Replica`; kept longer, an old delivery would meet a later check."""
        got = self._settled.get(state)
        if got is None:
            got = self._settled[state] = self.mdp.with_values(state, self._transient_initial)
        return got

    def iteration_reset(self, states: tuple) -> tuple:
        """Every robot's state once the team forgot the iteration's knowledge (the
        completing letter's transient propositions are over too)."""
        reset = self.mdp.iteration_reset()
        return tuple(self.mdp.with_values(self.settled(s), reset) for s in states)


# ---------------------------------------------------------------------- simulation

class Allocator(Protocol):
    """Decides, whenever something happened, what each idle robot does next."""

    name: str

    def start(self, sim: "Simulation") -> None: ...

    def decide(self, sim: "Simulation", idle: list[int]) -> dict[int, int | None]:
        """An MDP action per idle robot (None: wait for the next event); it may also
        `Simulation.preempt` a busy robot and give it a new action."""

    def wakeup(self, sim: "Simulation") -> float | None:
        """When to be asked again although no action ends (None: at the next end)."""


@dataclass
class Step:
    """One executed action, for traces and tests."""

    robot: int
    action: str
    start: float
    end: float
    outcome: str = ""


class Deadlock(RuntimeError):
    """Every robot is idle, the iteration is not complete and nobody gets an action."""


class Horizon(RuntimeError):
    """The iterations did not complete within the simulation's horizon."""


class Simulation:
    """One seeded run of the team until ``iterations`` task iterations complete.

    Station statuses come from their own random stream, so every allocator meets the
    same products for the same seed (common random numbers); action failures from a
    second stream.
    """

    def __init__(self, inst: Instance, allocator: Allocator, seed: int, iterations: int = 1,
                 horizon: float = DAY):
        self.inst, self.allocator, self.iterations, self.horizon = inst, allocator, iterations, horizon
        worlds, actions = np.random.SeedSequence(seed).spawn(2)
        self._world_rng = np.random.default_rng(worlds)
        self.rng = np.random.default_rng(actions)
        self.time = 0.0
        self.states = tuple(inst.starts)
        self.busy: list[tuple[float, int] | None] = [None] * len(inst.robots)
        self.taken: frozenset = frozenset()
        self.monitor = Monitor(inst.automaton)
        self.world = inst.dynamics
        self.letter = self.world.letter(self.states)
        self.monitor.step(self.letter)
        self.completions: list[float] = []
        self.trace: list[Step] = []
        self.finished: list[int] = []          # robots whose action ended at this event
        self.progress_changed = True           # whether the last event moved the progress
        self._running: dict[int, int] = {}     # robot -> its step in the trace
        self._paths: dict[int, np.ndarray] = {}   # robot -> the path it drives (if stopped before)
        self.stopped_at: dict[int, tuple] = {}    # robot -> where its base stopped, off its region
        self._draw_world()

    def _draw_world(self) -> None:
        self.hidden = {s: bool(self._world_rng.random() < self.inst.ready[s]) for s in self.inst.stations}

    def run(self) -> list[float]:
        """The completion times of the task iterations."""
        self.allocator.start(self)
        self._decide()
        while len(self.completions) < self.iterations:
            ends = [b[0] for b in self.busy if b is not None]
            wake = self.allocator.wakeup(self)
            if wake is not None:
                ends.append(max(wake, self.time))
            if not ends:
                raise Deadlock(f"{self.allocator.name}: every robot idle at t={self.time:.1f}s, "
                               f"progress {self.monitor.state}")
            self.time = round(min(ends), DECIMALS)
            if self.time > self.horizon:
                raise Horizon(f"{self.allocator.name}: {len(self.completions)} of {self.iterations} "
                              f"iterations within {self.horizon:.0f} s")
            before = self.monitor.state
            self.finished = [i for i, b in enumerate(self.busy) if b is not None and b[0] == self.time]
            for i in self.finished:
                if len(self.completions) < self.iterations:
                    self._complete(i)
            self.progress_changed = self.monitor.state != before
            self._decide()
        return self.completions

    def preempt(self, i: int) -> None:
        """Cut robot i's action short, as the runtime stops an option: its MDP state
        stays; a base that was driving stops where it is and later drives on from there."""
        if self.busy[i] is not None:
            self.busy[i] = None
            step = self.trace[self._running[i]]
            step.end, step.outcome = self.time, "preempted"
            if i in self._paths:
                self.stopped_at[i] = self.inst.resources["base"].stop_point(self._paths.pop(i),
                                                                           step.end - step.start)

    def outcome(self, i: int) -> str:
        """The outcome of robot i's latest action."""
        return self.trace[self._running[i]].outcome

    def _complete(self, i: int) -> None:
        _, action = self.busy[i]
        self.busy[i] = None
        dist = self.world.outcomes(self.states[i], action, self.taken, self.hidden)
        probs = np.array([p for p, _ in dist])
        outcome = dist[int(self.rng.choice(len(dist), p=probs / probs.sum()))][1]
        self.trace[self._running[i]].outcome = outcome
        if self._paths.pop(i, None) is not None and outcome != "failed":
            self.stopped_at.pop(i, None)
        self.states, self.taken = self.world.apply(self.states, i, action, outcome, self.taken)
        self._observe()

    def _observe(self) -> None:
        letter = self.world.letter(self.states)
        if letter == self.letter:
            return
        self.letter = letter
        done = self.monitor.iterations
        self.monitor.step(letter)
        if self.monitor.violated:
            raise RuntimeError(f"{self.allocator.name} violated the task at t={self.time:.1f}s")
        if self.monitor.iterations > done:
            self.completions.append(self.time)
            self.states = self.world.iteration_reset(self.states)
            self.taken = frozenset()
            self._draw_world()
            self._observe()

    def _decide(self) -> None:
        if len(self.completions) >= self.iterations:
            return
        idle = [i for i, b in enumerate(self.busy) if b is None]
        choice = self.allocator.decide(self, idle)
        for i, action in sorted(choice.items()):
            if action is None:
                continue
            if self.busy[i] is not None:
                raise RuntimeError(f"{self.allocator.name} gave robot {i} an action while it is busy")
            d = self._duration(i, action)
            self.busy[i] = (round(self.time + d, DECIMALS), action)
            self._running[i] = len(self.trace)
            self.trace.append(Step(i, self.inst.mdp.actions[action].name, self.time, self.time + d))

    def _duration(self, i: int, action: int) -> float:
        """The model's duration; a drive from where a stopped base stands is planned anew."""
        a = self.inst.mdp.actions[action]
        if a.behavior != "navigate_to":
            return self.world.duration(self.states[i], action)
        base, goal = self.inst.resources["base"], a.parameters["region"]
        if i not in self.stopped_at:
            self._paths[i] = base.path(self.inst.region(self.states[i]), goal)
            return self.world.duration(self.states[i], action)
        self._paths[i] = path = base.path(self.stopped_at[i], goal)
        return base.path_time(path)


def mean_iteration_time(inst: Instance, make_allocator, seeds, iterations: int = 1,
                        horizon: float = DAY, inspect=None) -> np.ndarray:
    """Per seed, the mean time of one task iteration under a fresh allocator
    (``inf``: the run did not complete its iterations within the horizon);
    ``inspect(sim)`` sees every finished run."""
    out = []
    for seed in seeds:
        sim = Simulation(inst, make_allocator(), seed, iterations, horizon)
        try:
            times = sim.run()
            out.append(times[-1] / len(times))
        except Horizon:
            out.append(np.inf)
        if inspect is not None:
            inspect(sim)
    return np.array(out)


def undelivered(sim: Simulation) -> int:
    """Products loaded but not unloaded by the last completed iteration."""
    end = sim.completions[-1] if sim.completions else sim.time
    done = [s for s in sim.trace if s.end <= end]
    return (sum(s.outcome == "loaded" and s.action.startswith("load_p") for s in done)
            - sum(s.outcome == "unloaded" and s.action.startswith("unload_p") for s in done))


def effort(sim: Simulation) -> tuple[int, float]:
    """Drives started, and robot-seconds spent idle, before the last completed iteration."""
    end = sim.completions[-1] if sim.completions else sim.time
    steps = [s for s in sim.trace if s.start < end]
    busy = sum(min(s.end, end) - s.start for s in steps)
    return sum(s.action.startswith("goto_") for s in steps), len(sim.inst.robots) * end - busy
