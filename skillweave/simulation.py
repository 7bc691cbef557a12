"""The main job: a team executing a task in the simulated factory, on the simulated clock.

One ``Run`` owns everything of one mission — clock, world, transport, agents, event bus
and log — so two runs can share a process without touching each other.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from skillweave.clock import SimClock
from skillweave.events import Event, EventBus, JsonlSink, read_jsonl
from skillweave.scenario import Scenario, load_scenario


@dataclass
class RunResult:
    scenario: str
    log_path: str
    report_path: str
    timeline_path: str
    iterations: int
    task_holds: bool
    simulated: float
    wall: float  # the whole command: validation, set-up, loop, report
    loop: float  # the simulation loop alone


class Run:
    """Builds the team of a scenario and steps it; ``events`` sees everything that happens."""

    def __init__(self, scenario: Scenario, seed: int, out: str, cache: str | None = None):
        """``cache``: the folder of the policy cache the team shares (None: in memory)."""
        from skillweave.behaviors.library import BehaviorLibrary
        from skillweave.coordinator.agent import Agent, Team
        from skillweave.coordinator.taskspec import load_task
        from skillweave.coordinator.transport import LocalBus
        from skillweave.policy.cache import PolicyCache
        from skillweave.policy.robotfile import load_robot
        from skillweave.robots import build_components, component_schema
        from skillweave.robots.world import World

        self.scenario = scenario
        self.seed = seed
        self.tick = float(scenario.run["tick"])
        self.clock = SimClock()
        self.events = EventBus()
        self.world = World(scenario.map_file, seed=seed, config=scenario.world, events=self.events)
        self.task = load_task(scenario.task_file)
        self.transport = LocalBus()
        library = BehaviorLibrary()
        settings = {"executor_retries": scenario.run["retries"],
                    "failure_penalty": scenario.run["failure_penalty"]}
        agents = []
        self.cache = PolicyCache(folder=cache)
        self.caches: dict = {}
        models: dict = {}  # robot file -> its model, loaded once for the team
        for member in scenario.team:
            if member.robot_file not in models:
                models[member.robot_file] = load_robot(member.robot_file)
            model = models[member.robot_file]
            config = {**model.components, **member.components}
            if member.start and "start" in component_schema(model.kind):
                config["start"] = member.start
            resources = build_components(model.kind, member.name, self.world, config)
            view = self.caches[member.name] = self.cache.view()
            names = {v.name for v in model.mdp.variables}
            initial = {"loc": member.start} if member.start and "loc" in names else None
            agents.append(Agent(member.name, model, resources, self.task, self.transport,
                                self.clock, self.events, library, cache=view, settings=settings,
                                initial=initial, rng=self.world.rng("robots/" + member.name)))
        self.agents = agents
        self.team = Team(agents, self.transport)

    def step(self) -> None:
        self.clock.advance(self.tick)
        self.world.step(self.tick)
        self.team.tick()

    def policy_stats(self) -> None:
        """One ``run.policies`` event per robot, so a saved log rebuilds the report
        (``cached`` and ``bytes`` are the team's shared cache)."""
        self.cache.close()
        for name, view in self.caches.items():
            self.events.emit(Event(self.clock.now(), "run.policies", name, "",
                                   {"planned": view.misses, "cached": self.cache.count,
                                    "bytes": self.cache.bytes, "hits": view.hits,
                                    "misses": view.misses}))


def check_trace(task, events: list[Event]) -> dict:
    """Replay the team's recorded letters through a fresh task automaton: no safety part
    may break, and each completed iteration is an accepting visit.

    Every agent logs every letter it reads (``task.letter``); they all read the same
    sequence, so one robot's record is the trace. The replay is independent of the
    agents' own monitors: it starts from the initial state and reads the log only.
    """
    from skillweave.coordinator.automata import Monitor

    monitor = Monitor(task.automaton())
    reader = min((e.source for e in events if e.kind == "task.letter"), default=None)
    letters = 0
    violated_at = None
    for e in events:
        if e.kind != "task.letter" or e.source != reader:
            continue
        monitor.step(frozenset(e.data.get("letter", ())))
        letters += 1
        if monitor.violated and violated_at is None:
            violated_at = e.time
    return {"holds": violated_at is None, "letters": letters, "reader": reader,
            "accepting_visits": monitor.iterations,
            **({"violated_at": violated_at} if violated_at is not None else {})}


def run_scenario(path: str, duration: float | None = None, seed: int | None = None,
                 out: str = "out", watch: bool = False, progress: bool = True,
                 cache: str | None = None) -> RunResult:
    """``skillweave run``: validate, build, simulate, then write the log, report and timeline.

    ``cache``: the policy cache's folder, kept across runs (None: this run's memory only)."""
    import time

    from skillweave.report import write_report
    from skillweave.watch import Display

    started = time.perf_counter()
    scenario = load_scenario(path)
    duration = float(duration if duration is not None else scenario.run["duration"])
    seed = int(seed if seed is not None else scenario.run["seed"])
    os.makedirs(out, exist_ok=True)
    log_path = os.path.join(out, "mission.jsonl")
    if os.path.exists(log_path):
        os.unlink(log_path)
    run = Run(scenario, seed, out, cache)
    sink = JsonlSink(log_path, fsync=False)
    run.events.subscribe(sink)
    display = Display(duration, watch=watch, enabled=progress)
    if watch:  # only the live view reads the events; the progress bar needs the clock alone
        run.events.subscribe(display.view)
    run.events.emit(Event(0.0, "run.started", "", "", {"scenario": scenario.name, "seed": seed,
                                                       "duration": duration}))
    try:
        with display:
            loop_started = time.perf_counter()
            run.team.start()
            steps = int(round(duration / run.tick))
            for _ in range(steps):
                run.step()
                display.update(run.clock.now())
            loop = time.perf_counter() - loop_started
        run.policy_stats()
        events = list(read_jsonl(log_path))
        verdict = Event(run.clock.now(), "run.verdict", "", "", check_trace(run.task, events))
        run.events.emit(verdict)
        events.append(verdict)  # the log now ends with it: no need to read the file again
    finally:
        sink.close()
        run.world.close()
    report_path, timeline_path = write_report(events, out)
    wall = time.perf_counter() - started
    iterations = len({e.data.get("iteration") for e in events if e.kind == "iteration.completed"})
    return RunResult(scenario.name, log_path, report_path, timeline_path, iterations,
                     verdict.data["holds"], run.clock.now(), wall, loop)
