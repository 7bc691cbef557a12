"""The main job: a team executing a task in the simulated factory, on the simulated clock.

One ``Run`` owns everything of one mission — clock, world, transport, agents, event bus
and log — so two runs can share a process without touching each other.
"""

from __future__ import annotations

import os
import shutil
from dataclasses import dataclass

from skillweave.clock import SimClock
from skillweave.events import (Event, EventBus, ITERATION_COMPLETED, JsonlSink, RUN_POLICIES,
                               RUN_POSES, RUN_STARTED, RUN_VERDICT, TASK_LETTER, read_jsonl)
from skillweave.scenario import Scenario, load_scenario

POSE_PERIOD = 0.5  # simulated seconds between samples of the robots' positions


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

    def __init__(self, scenario: Scenario, seed: int, out: str):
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
        self.library = library = BehaviorLibrary()
        settings = {"executor_retries": scenario.run["retries"],
                    "failure_penalty": scenario.run["failure_penalty"]}
        agents = []
        self.caches: dict = {}
        for member in scenario.team:
            model = load_robot(member.robot_file)
            config = {**model.components, **member.components}
            if member.start and "start" in component_schema(model.kind):
                config["start"] = member.start
            resources = build_components(model.kind, member.name, self.world, config)
            cache = PolicyCache(folder=os.path.join(out, "policies", member.name))
            names = {v.name for v in model.mdp.variables}
            initial = {"loc": member.start} if member.start and "loc" in names else None
            self.caches[member.name] = cache
            agents.append(Agent(member.name, model, resources, self.task, self.transport,
                                self.clock, self.events, library, cache=cache, settings=settings,
                                initial=initial, rng=self.world.rng("robots/" + member.name)))
        self.agents = agents
        self.team = Team(agents, self.transport)
        self._poses: dict[str, list[float]] = {}
        self._next_poses = 0.0

    def step(self) -> None:
        self.clock.advance(self.tick)
        self.world.step(self.tick)
        self.team.tick()
        if self.clock.now() >= self._next_poses - 1e-9:
            self._next_poses += POSE_PERIOD
            self._emit_poses()

    def _emit_poses(self) -> None:
        """Where the robots stand, for views and replays: those that moved since the last."""
        moved = {}
        for name, (x, y) in self.world.poses().items():
            pose = [round(x, 2), round(y, 2)]
            if self._poses.get(name) != pose:
                self._poses[name] = moved[name] = pose
        if moved:
            self.events.emit(Event(self.clock.now(), RUN_POSES, "", "", {"poses": moved}))

    def policy_stats(self) -> None:
        """One ``run.policies`` event per robot, so a saved log rebuilds the report."""
        for name, cache in self.caches.items():
            cache.close()
            self.events.emit(Event(self.clock.now(), RUN_POLICIES, name, "",
                                   {"planned": cache.misses, "cached": cache.count,
                                    "bytes": cache.bytes, "hits": cache.hits,
                                    "misses": cache.misses}))


def check_trace(task, events: list[Event]) -> dict:
    """Replay the team's recorded letters through a fresh task automaton: no safety part
    may break, and each completed iteration is an accepting visit.

    Every agent logs every letter it reads (``task.letter``); they all read the same
    sequence, so one robot's record is the trace. The replay is independent of the
    agents' own monitors: it starts from the initial state and reads the log only.
    """
    from skillweave.coordinator.automata import Monitor

    monitor = Monitor(task.automaton())
    reader = min((e.source for e in events if e.kind == TASK_LETTER), default=None)
    letters = 0
    violated_at = None
    for e in events:
        if e.kind != TASK_LETTER or e.source != reader:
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
                 monitor: str | None = None, realtime: float | None = None,
                 announce=None) -> RunResult:
    """``skillweave run``: validate, build, simulate, then write the log, report and timeline.

    ``monitor`` ([HOST:]PORT) serves the live page while the team runs; ``announce(url)``
    is told where (default: printed on stderr). ``realtime`` paces the simulated clock at
    that many simulated seconds per wall second (default: as fast as it can).
    """
    import sys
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
    shutil.rmtree(os.path.join(out, "policies"), ignore_errors=True)

    run = Run(scenario, seed, out)
    sink = JsonlSink(log_path, fsync=False)
    run.events.subscribe(sink)
    display = Display(duration, watch=watch, enabled=progress)
    if watch:  # only the live view reads the events; the progress bar needs the clock alone
        run.events.subscribe(display.view)
    live = None
    if monitor is not None:
        from skillweave.monitor.live import LiveMonitor
        from skillweave.monitor.server import parse_address

        live = LiveMonitor(run, *parse_address(monitor)).start()
        (announce or (lambda url: print(f"monitor:  {url}", file=sys.stderr)))(live.server.url)
    run.events.emit(Event(0.0, RUN_STARTED, "", "", {"scenario": scenario.name, "seed": seed,
                                                       "duration": duration,
                                                       "map": os.path.abspath(scenario.map_file)}))
    try:
        with display:
            loop_started = time.perf_counter()
            run.team.start()
            steps = int(round(duration / run.tick))
            for _ in range(steps):
                run.step()
                display.update(run.clock.now())
                if live is not None:
                    live.apply()
                if realtime:
                    ahead = loop_started + run.clock.now() / realtime - time.perf_counter()
                    if ahead > 0:
                        time.sleep(ahead)
            loop = time.perf_counter() - loop_started
        run.policy_stats()
        events = list(read_jsonl(log_path))
        verdict = Event(run.clock.now(), RUN_VERDICT, "", "", check_trace(run.task, events))
        run.events.emit(verdict)
        events.append(verdict)  # the log now ends with it: no need to read the file again
    finally:
        if live is not None:  # after the verdict, so that pages see it
            live.close()
        sink.close()
        run.world.close()
    report_path, timeline_path = write_report(events, out)
    wall = time.perf_counter() - started
    iterations = len({e.data.get("iteration") for e in events if e.kind == ITERATION_COMPLETED})
    return RunResult(scenario.name, log_path, report_path, timeline_path, iterations,
                     verdict.data["holds"], run.clock.now(), wall, loop)
