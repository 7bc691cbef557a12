"""``skillweave world``: the simulator of a team whose robots run in processes of their own.

It holds what a real team would not carry: the pybullet world, its products, workers
and faults, every robot's body and sensors (served to the robots by `skillweave.shell.bodies`),
and the simulated clock, which it publishes tick by tick (`skillweave.shell.lockstep`). It
writes the team's mission log — its own events and those every robot sends it — and at
the end the report, the timeline and the trace's verdict, as ``skillweave run`` does,
into an output folder held the same way.
"""

from __future__ import annotations

import signal
import sys
import time

from skillweave.clock import SimClock
from skillweave.coordinator import feasibility
from skillweave.events import Event, EventBus, ITERATION_COMPLETED, JsonlSink, RUN_INTERRUPTED
from skillweave.robots.world import World
from skillweave.shell.bodies import Bodies
from skillweave.shell.lockstep import Lockstep
from skillweave.shell.outfolder import OutFolder
from skillweave.shell.report import write_report
from skillweave.shell.simulation import (Poses, RunResult, StopSignals, checked, first_event, judge, pace,
                                   team_bodies)
from skillweave.shell.watch import Display

BYE_WAIT = 10.0       # wall s the world waits for the robots' last events


def run_world(path: str, connection, duration: float | None = None, seed: int | None = None,
              out: str = "out", progress: bool = True, behavior_dirs=(), waiting=None,
              realtime: float | None = None) -> RunResult:
    """Validate, wait for the team, simulate in lockstep, then write log, report, timeline.

    ``connection(team, events, clock)`` opens the bus once everything is checked (a
    `lockstep.Connection`; ``team`` is the scenario's name); ``waiting(names)`` is told which robots are awaited
    (default: a line on stderr). ``realtime``: simulated seconds per wall second, at
    most (default: as fast as the team goes)."""
    with StopSignals() as stop:
        return _world(path, connection, duration, seed, out, progress, behavior_dirs, waiting,
                      realtime, stop)


def _world(path, connection, duration, seed, out, progress, behavior_dirs, waiting, realtime,
           stop: StopSignals) -> RunResult:
    began = time.perf_counter()
    scenario, duration, seed = checked(path, duration, seed, out, behavior_dirs, stop)
    tick = float(scenario.run["tick"])
    task = scenario.task
    team = [m.name for m in scenario.team]
    settings = {"executor_retries": scenario.run["retries"],
                "failure_penalty": scenario.run["failure_penalty"]}
    events, clock = EventBus(), SimClock()
    link = connection(scenario.name, events, clock)  # before the folder: a busy port leaves it as it was
    with OutFolder(out) as folder:
        first = first_event(scenario, seed, duration)
        log_path = folder.start_log(first.to_json())
        world = World(scenario.map_file, seed=seed, config=scenario.world, events=events)
        sink = JsonlSink(log_path, fsync=False)
        try:
            components, _ = team_bodies(scenario, world, scenario.behavior_dirs)
            bodies = Bodies(components)
            lockstep = Lockstep(link.bus, link.wait, team, bodies, events, clock,
                                alive=lambda r: r in link.alive(),
                                welcome=lambda r: {
                                    "scenario": scenario.name, "seed": seed, "tick": tick,
                                    "settings": settings, "shape": bodies.shape(r)})
            events.emit(first)  # already the log's first line: the sink subscribes after it
            events.subscribe(sink)
            say = waiting or (lambda names: print(f"waiting for {', '.join(names)}", file=sys.stderr))
            gathered = lockstep.gather(lambda: stop.signum is not None, say)
            if gathered:
                producible = frozenset().union(*(frozenset(v) for v in lockstep.ready.values()))
                try:
                    feasibility.check(task.automaton(), producible)
                except feasibility.TaskInfeasible as e:
                    lockstep.abort(str(e))
                    raise
            poses = Poses(world, events, clock)
            display = Display(duration, watch=False, enabled=progress)
            interrupted = None if gathered else stop.signum
            with display:
                loop_started = time.perf_counter()
                if gathered:
                    lockstep.tick(bodies.changes, start=True)
                for _ in range(int(round(duration / tick)) if gathered else 0):
                    if stop.signum is not None:
                        interrupted = stop.signum
                        break
                    clock.advance(tick)
                    world.step(tick)
                    lockstep.tick(bodies.changes)
                    poses.sample()
                    display.update(clock.now())
                    if realtime:
                        pace(loop_started, clock.now(), realtime)
                loop = time.perf_counter() - loop_started
            if interrupted is not None:
                events.emit(Event(clock.now(), RUN_INTERRUPTED, "", "",
                                  {"signal": signal.Signals(interrupted).name}))
            lockstep.finish(BYE_WAIT)
            logged, verdict = judge(task, log_path, events, clock.now())
        finally:
            sink.close()
            world.close()
            link.close()
        report_path, timeline_path = write_report(logged, out)
    iterations = len({e.data.get("iteration") for e in logged if e.kind == ITERATION_COMPLETED})
    return RunResult(scenario.name, log_path, report_path, timeline_path, iterations,
                     verdict.data["holds"], clock.now(), time.perf_counter() - began, loop, interrupted)
