"""The main job: a team executing a task in the simulated factory, on the simulated clock.

One ``Run`` owns everything of one mission — clock, world, transport, agents, event bus
and log — so two runs can share a process without touching each other.
"""

from __future__ import annotations

import math
import os
import signal
import sys
import threading
import time
from dataclasses import dataclass

from skillweave.behaviors.library import BehaviorLibrary
from skillweave.clock import SimClock
from skillweave.coordinator.agent import Agent, Team, TeamContext
from skillweave.coordinator.automata import Monitor
from skillweave.coordinator.transport import LocalBus
from skillweave.errors import RunError
from skillweave.events import (LOG, Event, EventBus, ITERATION_COMPLETED, JsonlSink, RUN_INTERRUPTED,
                               RUN_POLICIES, RUN_POSES, RUN_STARTED, RUN_VERDICT, TASK_LETTER,
                               read_jsonl)
from skillweave.policy.cache import PolicyCache
from skillweave.policy.robotfile import load_robot
from skillweave.robots import build_components, component_schema
from skillweave.robots.world import World
from skillweave.shell.outfolder import OutFolder, Refused, refusals
from skillweave.shell.report import write_report
from skillweave.shell.scenario import Scenario, load_scenario
from skillweave.shell.watch import Display

POSE_PERIOD = 0.5  # simulated seconds between samples of the robots' positions
SEED_MAX = 2 ** 64 - 1  # numpy seeds its generators from unsigned 64-bit words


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
    interrupted: int | None = None  # the signal that stopped the loop early, if one did


def duration_problem(value: float) -> str | None:
    """Why ``value`` cannot be a run's duration in simulated seconds, or ``None``."""
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    if not number or not math.isfinite(value) or value <= 0:
        return f"must be a finite number of seconds > 0, not {value!r}"
    return None


def seed_problem(value: int) -> str | None:
    """Why ``value`` cannot seed a run, or ``None``."""
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= SEED_MAX:
        return f"must be an integer from 0 to {SEED_MAX}, not {value!r}"
    return None


class StoppedEarly(RunError):
    """A signal came while the scenario was being checked: the run stops before it touches
    its output folder, so the previous run's outputs stay as they were."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


class StopSignals:
    """While entered, SIGINT and SIGTERM ask the loop to stop at its next tick (``signum``
    says which came first); a second one stops at once. Only the main thread can take
    signals, so elsewhere this does nothing."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self):
        self.signum: int | None = None
        self._previous: dict = {}

    def _handle(self, signum, frame) -> None:
        if self.signum is not None:
            raise KeyboardInterrupt
        self.signum = signum

    def __enter__(self) -> "StopSignals":
        if threading.current_thread() is threading.main_thread():
            self._previous = {s: signal.signal(s, self._handle) for s in self.SIGNALS}
        return self

    def __exit__(self, *exc) -> None:
        for s, handler in self._previous.items():
            signal.signal(s, handler)


class Poses:
    """Where the robots stand, for views and replays: every `POSE_PERIOD` simulated
    seconds, a ``run.poses`` event with those that moved since the last."""

    def __init__(self, world, events: EventBus, clock: SimClock):
        self.world, self.events, self.clock = world, events, clock
        self._last: dict[str, list[float]] = {}
        self._next = 0.0

    def sample(self) -> None:
        if self.clock.now() < self._next - 1e-9:
            return
        self._next += POSE_PERIOD
        moved = {}
        for name, (x, y) in self.world.poses().items():
            pose = [round(x, 2), round(y, 2)]
            if self._last.get(name) != pose:
                self._last[name] = moved[name] = pose
        if moved:
            self.events.emit(Event(self.clock.now(), RUN_POSES, "", "", {"poses": moved}))


def first_event(scenario: Scenario, seed: int, duration: float) -> Event:
    """The first line of a run's log."""
    return Event(0.0, RUN_STARTED, "", "", {"scenario": scenario.name, "seed": seed,
                                            "duration": duration, "stations": list(scenario.stations),
                                            "compare": scenario.compare,
                                            "map": os.path.abspath(scenario.map_file),
                                            "behaviors": [os.path.abspath(d) for d in
                                                          scenario.behavior_dirs]})


def checked(path: str, duration, seed, out: str, behavior_dirs=(), stop: "StopSignals | None" = None):
    """The scenario at ``path`` with its run's duration and seed (the scenario's unless
    given), once every check passed: Refused with one line per problem, else StoppedEarly
    if a signal came meanwhile. Nothing is touched before."""
    scenario = load_scenario(path, behavior_dirs)
    duration = duration if duration is not None else scenario.run["duration"]
    seed = seed if seed is not None else scenario.run["seed"]
    problems = [f"{path}: run.{key}: {p}" for key, p in (("duration", duration_problem(duration)),
                                                          ("seed", seed_problem(seed))) if p]
    problems += refusals(out)
    if problems:
        raise Refused(problems)
    if stop is not None and stop.signum is not None:
        raise StoppedEarly(stop.signum)
    return scenario, float(duration), int(seed)


class Run:
    """Builds the team of a scenario and steps it; ``events`` sees everything that happens."""

    def __init__(self, scenario: Scenario, seed: int, behavior_dirs=(), cache: str | None = None):
        """``behavior_dirs``: folders of behaviours after the scenario's own; ``cache``: the
        folder of the policy cache the team shares (None: in memory)."""
        self.scenario = scenario
        self.seed = seed
        self.tick = float(scenario.run["tick"])
        self.clock = SimClock()
        self.events = EventBus()
        self.world = World(scenario.map_file, seed=seed, config=scenario.world, events=self.events)
        self.task = scenario.task
        self.transport = LocalBus()
        dirs = (*scenario.behavior_dirs, *behavior_dirs)  # the scenario's, then the caller's
        self.library = library = BehaviorLibrary(search_dirs=dirs)
        settings = {"executor_retries": scenario.run["retries"],
                    "failure_penalty": scenario.run["failure_penalty"]}
        agents = []
        self.cache = PolicyCache(folder=cache)
        self.caches: dict = {}
        bodies, models = team_bodies(scenario, self.world, dirs)
        # members alike share one MDP (`SkillMDP.compile`); the validation's memo (a copy:
        # runs of one scenario do not share MDPs) lends them the states it found reachable
        shared = TeamContext(self.task, self.transport, self.clock, self.events, library, settings,
                             compiled=dict(scenario.compiled))
        for member in scenario.team:
            model, resources = models[member.robot_file], bodies[member.name]
            view = self.caches[member.name] = self.cache.view()
            names = {v.name for v in model.mdp.variables}
            initial = {"loc": member.start} if member.start and "loc" in names else None
            agents.append(Agent(member.name, model, resources, shared, cache=view, initial=initial,
                                rng=self.world.rng("robots/" + member.name)))
        self.agents = agents
        self.team = Team(agents, self.transport)
        self.poses = Poses(self.world, self.events, self.clock)

    def step(self) -> None:
        self.clock.advance(self.tick)
        self.world.step(self.tick)
        self.team.tick()
        self.poses.sample()

    def policy_stats(self) -> None:
        policy_stats(self.cache, self.caches, self.events, self.clock.now())


def team_bodies(scenario: Scenario, world, behavior_dirs) -> tuple[dict, dict]:
    """Every member's components in ``world`` by name, and the robot models by robot
    file (each loaded once for the team; those validation read, for the same behaviour
    folders, as it read them): what the in-process run and the world process both build."""
    bodies, models = {}, {}
    if tuple(behavior_dirs) == scenario.behavior_dirs:
        models.update(scenario.models)
    for member in scenario.team:
        if member.robot_file not in models:
            models[member.robot_file] = load_robot(member.robot_file, behavior_dirs, scenario.names)
        model = models[member.robot_file]
        config = {**model.components, **member.components}
        if member.start and "start" in component_schema(model.kind):
            config["start"] = member.start
        bodies[member.name] = build_components(model.kind, member.name, world, config)
    return bodies, models


def policy_stats(cache, views: dict, events: EventBus, now: float) -> None:
    """Close ``cache`` and emit one ``run.policies`` event per robot's view of it, so a
    saved log rebuilds the report (``cached`` and ``bytes`` are the shared cache's)."""
    cache.close()
    if cache.disk_error:
        events.emit(Event(now, LOG, "", "", {
            "level": "warning", "message": f"policy cache: {cache.disk_error}; plans were kept in memory"}))
    for name, view in views.items():
        events.emit(Event(now, RUN_POLICIES, name, "",
                          {"planned": view.misses, "cached": cache.count, "bytes": cache.bytes,
                           "hits": view.hits, "misses": view.misses}))


def check_trace(task, events: list[Event]) -> dict:
    """Replay the team's recorded letters through a fresh task automaton: no safety part
    may break, and each completed iteration is an accepting visit.

    Every agent logs every letter it reads (``task.letter``); they all read the same
    sequence, so one robot's record is the trace. The replay is independent of the
    agents' own monitors: it starts from the initial state and reads the log only.
    """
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


def pace(started: float, simulated: float, realtime: float) -> None:
    """Sleep until ``simulated`` s at ``realtime`` simulated s per wall s have passed
    since the wall time ``started`` (``time.perf_counter``)."""
    ahead = started + simulated / realtime - time.perf_counter()
    if ahead > 0:
        time.sleep(ahead)


def judge(task, log_path: str, events: EventBus, now: float) -> tuple[list[Event], Event]:
    """The log's events and the trace's verdict, which is emitted as the log's last line."""
    logged = list(read_jsonl(log_path))
    verdict = Event(now, RUN_VERDICT, "", "", check_trace(task, logged))
    events.emit(verdict)
    logged.append(verdict)  # the log now ends with it: no need to read the file again
    return logged, verdict


def run_scenario(path: str, duration: float | None = None, seed: int | None = None,
                 out: str = "out", watch: bool = False, progress: bool = True,
                 behavior_dirs=(), monitor: str | None = None, realtime: float | None = None,
                 announce=None, cache: str | None = None) -> RunResult:
    """``skillweave run``: validate, build, simulate, then write the log, report and timeline.

    Every check is made before the output folder is touched; the folder is locked for
    the whole run and cleared of the previous run's outputs (see ``skillweave.shell.outfolder``).
    ``monitor`` ([HOST:]PORT) serves the live page while the team runs; ``announce(url)``
    is told where (default: printed on stderr). ``realtime`` paces the simulated clock at
    that many simulated seconds per wall second (default: as fast as it can). ``cache``:
    the policy cache's folder, kept across runs (None: this run's memory only).
    """
    with StopSignals() as stop:
        return _run(path, duration, seed, out, watch, progress, behavior_dirs, monitor, realtime,
                    announce, cache, stop)


def _run(path, duration, seed, out, watch, progress, behavior_dirs, monitor, realtime, announce,
         cache, stop: StopSignals) -> RunResult:
    started = time.perf_counter()
    scenario, duration, seed = checked(path, duration, seed, out, behavior_dirs, stop)
    with OutFolder(out) as folder:
        first = first_event(scenario, seed, duration)
        log_path = folder.start_log(first.to_json())
        run = Run(scenario, seed, cache=cache)
        sink = JsonlSink(log_path, fsync=False)
        display = Display(duration, watch=watch, enabled=progress)
        if watch:  # only the live view reads the events; the progress bar needs the clock alone
            run.events.subscribe(display.view)
        live = None
        if monitor is not None:
            from skillweave.shell.monitor.live import LiveMonitor  # its server, only when asked for
            from skillweave.shell.monitor.server import parse_address

            live = LiveMonitor(run, *parse_address(monitor)).start()
            (announce or (lambda url: print(f"monitor:  {url}", file=sys.stderr)))(live.server.url)
        run.events.emit(first)  # already the log's first line: the sink subscribes after it
        run.events.subscribe(sink)
        try:
            with display:
                loop_started = time.perf_counter()
                run.team.start()
                steps = int(round(duration / run.tick))
                interrupted = None  # a signal after the last tick lets the run finish its outputs
                for _ in range(steps):
                    if stop.signum is not None:
                        interrupted = stop.signum
                        break
                    run.step()
                    display.update(run.clock.now())
                    if live is not None:
                        live.apply()
                    if realtime:
                        pace(loop_started, run.clock.now(), realtime)
                loop = time.perf_counter() - loop_started
            if interrupted is not None:
                run.events.emit(Event(run.clock.now(), RUN_INTERRUPTED, "", "",
                                      {"signal": signal.Signals(interrupted).name}))
            run.policy_stats()
            events, verdict = judge(run.task, log_path, run.events, run.clock.now())
        finally:
            if live is not None:  # after the verdict, so that pages see it
                live.close()
            sink.close()
            run.world.close()
        report_path, timeline_path = write_report(events, out)
    wall = time.perf_counter() - started
    iterations = len({e.data.get("iteration") for e in events if e.kind == ITERATION_COMPLETED})
    return RunResult(scenario.name, log_path, report_path, timeline_path, iterations,
                     verdict.data["holds"], run.clock.now(), wall, loop, interrupted)
