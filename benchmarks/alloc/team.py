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
team then resets its iteration knowledge, as the agents do. Actions are atomic: a
new allocation takes effect when a robot's current action ends.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from skillweave.coordinator.automata import Monitor
from skillweave.coordinator.taskspec import load_task, task_from_data
from skillweave.policy.mdp import CompiledMDP
from skillweave.policy.robotfile import load_robot
from skillweave.robots import component_schema
from skillweave.robots.gridmap import load_map
from skillweave.robots.navigation import Navigation

ROOT = Path(__file__).resolve().parents[2]
ROBOT_FILE = ROOT / "robots" / "tiago_base.yaml"
MAP_FILE = ROOT / "robots" / "maps" / "lab.yaml"
TASK_FILE = ROOT / "scenarios" / "tasks" / "phi1.yaml"


class RoundedTravel:
    """The base's travel time on the map (its planner and limits), rounded to ``unit``."""

    DURATIONS = ("travel_time",)

    def __init__(self, navigation: Navigation, max_speed: float, max_acceleration: float,
                 unit: float):
        self.navigation, self.unit = navigation, unit
        self.max_speed, self.max_acceleration = max_speed, max_acceleration

    def travel_time(self, origin: str, goal: str) -> float:
        t = self.navigation.travel_time(origin, goal, self.max_speed, self.max_acceleration)
        return 0.0 if t == 0 else max(1, round(t / self.unit)) * self.unit


@dataclass(frozen=True, eq=False)
class Instance:
    """Who plays, where they start, what the task is and how likely products are."""

    mdp: CompiledMDP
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


def experiment1(stations=("A1", "A2", "A3"), robots=("tiago1", "tiago2"), start="home",
                unit: float = 1.0) -> Instance:
    """Experiment I on the shipped files; ``stations`` picks a subset of phi1's patterns."""
    model = load_robot(ROBOT_FILE)
    settings = {k: d for k, (_, d) in component_schema(model.kind).items()} | model.components
    navigation = Navigation(load_map(MAP_FILE), settings["radius"])
    base = RoundedTravel(navigation, settings["max_speed"], settings["max_acceleration"], unit)
    mdp = model.mdp.compile({"base": base}, initial={"loc": start})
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
    return Instance(mdp, tuple(robots), (mdp.initial,) * len(robots), task.automaton(),
                    tuple(stations), ready, failure, unit,
                    f"Experiment I, {len(robots)} TIAGo bases, stations {', '.join(stations)}")


# --------------------------------------------------------------------------- world

def outcome_distribution(inst: Instance, state: int, action: int, taken: frozenset,
                         hidden: dict | None = None) -> list[tuple[float, str]]:
    """The behaviour outcomes of ``action`` ending in MDP state ``state``.

    ``hidden`` (station -> ready?) known: the world's truth; None: the prior over it.
    """
    mdp = inst.mdp
    a = mdp.actions[action]
    if action not in mdp.enabled(state):
        return [(1.0, "failed")]
    if a.behavior == "check_station":
        s = a.parameters["station"]
        fail = inst.check_failure[s]
        if s in taken or (hidden is not None and not hidden[s]):
            ready = 0.0
        else:
            ready = 1.0 if hidden is not None else inst.ready[s]
        out = [((1 - fail) * ready, "ready"), ((1 - fail) * (1 - ready), "busy"), (fail, "failed")]
        return [(p, o) for p, o in out if p > 0]
    merged: dict[str, float] = {}
    for e in a.effects:
        merged[e.outcome] = merged.get(e.outcome, 0.0) + e.probability
    return [(p, o) for o, p in merged.items() if p > 0]


def apply_outcome(inst: Instance, states: tuple, robot: int, action: int, outcome: str,
                  taken: frozenset) -> tuple[tuple, frozenset]:
    """The team's MDP states after one robot's action ended with ``outcome``: its own
    successor, and the shared knowledge it changed copied to every other robot."""
    mdp = inst.mdp
    nxt = mdp.successor(states[robot], action, outcome) if action in mdp.enabled(states[robot]) else None
    if nxt is None:
        return states, taken
    a = mdp.actions[action]
    if a.behavior == "load_item" and outcome == "loaded" and a.parameters["station"] in inst.stations:
        taken = taken | {a.parameters["station"]}
    out = list(states)
    out[robot] = nxt
    shared = _shared(mdp, nxt)
    for j, s in enumerate(states):
        if j != robot and _shared(mdp, s) != shared:
            out[j] = mdp.with_values(s, shared)
    return tuple(out), taken


def _shared(mdp: CompiledMDP, state: int) -> dict:
    values = mdp.state(state)
    return {v: values[v] for v in mdp.shared_variables}


def team_letter(inst: Instance, states) -> frozenset:
    """The team's labels: the union of every robot's labels (knowledge included)."""
    out = frozenset()
    for s in states:
        out |= inst.mdp.labels(s)
    return out


def iteration_reset(inst: Instance, states) -> tuple:
    """Every robot's state once the team forgot the iteration's knowledge."""
    reset = inst.mdp.iteration_reset()
    return tuple(inst.mdp.with_values(s, reset) for s in states)


# ---------------------------------------------------------------------- simulation

class Allocator(Protocol):
    """Decides, whenever something happened, what each idle robot does next."""

    name: str

    def start(self, sim: "Simulation") -> None: ...

    def decide(self, sim: "Simulation", idle: list[int]) -> dict[int, int | None]:
        """An MDP action per idle robot (None: wait for the next event)."""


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


class Simulation:
    """One seeded run of the team until ``iterations`` task iterations complete.

    Station statuses come from their own random stream, so every allocator meets the
    same products for the same seed (common random numbers); action failures from a
    second stream.
    """

    def __init__(self, inst: Instance, allocator: Allocator, seed: int, iterations: int = 1,
                 horizon: float = 24 * 3600.0):
        self.inst, self.allocator, self.iterations, self.horizon = inst, allocator, iterations, horizon
        worlds, actions = np.random.SeedSequence(seed).spawn(2)
        self._world_rng = np.random.default_rng(worlds)
        self.rng = np.random.default_rng(actions)
        self.time = 0.0
        self.states = tuple(inst.starts)
        self.busy: list[tuple[float, int] | None] = [None] * len(inst.robots)
        self.taken: frozenset = frozenset()
        self.monitor = Monitor(inst.automaton)
        self.letter = team_letter(inst, self.states)
        self.monitor.step(self.letter)
        self.completions: list[float] = []
        self.trace: list[Step] = []
        self.finished: list[int] = []          # robots whose action ended at this event
        self.progress_changed = True           # whether the last event moved the progress
        self._running: dict[int, int] = {}     # robot -> its step in the trace
        self._draw_world()

    def _draw_world(self) -> None:
        self.hidden = {s: bool(self._world_rng.random() < self.inst.ready[s]) for s in self.inst.stations}

    def run(self) -> list[float]:
        """The completion times of the task iterations."""
        self.allocator.start(self)
        self._decide()
        while len(self.completions) < self.iterations:
            ends = [b[0] for b in self.busy if b is not None]
            if not ends:
                raise Deadlock(f"{self.allocator.name}: every robot idle at t={self.time:.1f}s, "
                               f"progress {self.monitor.state}")
            self.time = min(ends)
            if self.time > self.horizon:
                raise Deadlock(f"{self.allocator.name}: no completed iteration within the horizon")
            before = self.monitor.state
            self.finished = [i for i, b in enumerate(self.busy) if b is not None and b[0] == self.time]
            for i in self.finished:
                self._complete(i)
            self.progress_changed = self.monitor.state != before
            self._decide()
        return self.completions

    def _complete(self, i: int) -> None:
        _, action = self.busy[i]
        self.busy[i] = None
        dist = outcome_distribution(self.inst, self.states[i], action, self.taken, self.hidden)
        probs = np.array([p for p, _ in dist])
        outcome = dist[int(self.rng.choice(len(dist), p=probs / probs.sum()))][1]
        self.trace[self._running[i]].outcome = outcome
        self.states, self.taken = apply_outcome(self.inst, self.states, i, action, outcome, self.taken)
        self._observe()

    def _observe(self) -> None:
        letter = team_letter(self.inst, self.states)
        if letter == self.letter:
            return
        self.letter = letter
        done = self.monitor.iterations
        self.monitor.step(letter)
        if self.monitor.violated:
            raise RuntimeError(f"{self.allocator.name} violated the task at t={self.time:.1f}s")
        if self.monitor.iterations > done:
            self.completions.append(self.time)
            self.states = iteration_reset(self.inst, self.states)
            self.taken = frozenset()
            self._draw_world()
            self._observe()

    def _decide(self) -> None:
        if len(self.completions) >= self.iterations:
            return
        idle = [i for i, b in enumerate(self.busy) if b is None]
        if not idle:
            return
        choice = self.allocator.decide(self, idle)
        for i in idle:
            action = choice.get(i)
            if action is None:
                continue
            if action not in self.inst.mdp.enabled(self.states[i]):
                raise RuntimeError(f"{self.allocator.name} chose {self.inst.mdp.actions[action].name} "
                                   f"for robot {i}, not enabled in its state")
            d = self.inst.mdp.duration(self.states[i], action)
            self.busy[i] = (self.time + d, action)
            self._running[i] = len(self.trace)
            self.trace.append(Step(i, self.inst.mdp.actions[action].name, self.time, self.time + d))


def mean_iteration_time(inst: Instance, make_allocator, seeds, iterations: int = 1) -> np.ndarray:
    """Per seed, the mean time of one task iteration under a fresh allocator."""
    out = []
    for seed in seeds:
        times = Simulation(inst, make_allocator(), seed, iterations).run()
        out.append(times[-1] / len(times))
    return np.array(out)
