"""Test doubles for the engine tests: a scripted state that records its lifecycle."""

from __future__ import annotations

from skillweave.behaviors.runner import Runner
from skillweave.clock import SimClock
from skillweave.events import EventBus


class Script:
    """Makes states whose outcomes follow a script; every lifecycle call goes to ``log``."""

    def __init__(self):
        self.log: list[tuple[str, str]] = []

    def state(self, *plan, outcomes=("done", "failed"), inputs=(), outputs=(), write=None):
        """``plan``: per entry, (ticks to run, outcome); the last entry repeats."""
        from skillweave.states.base import State

        log = self.log

        class Scripted(State):
            def __init__(self):
                self.outcomes = tuple(outcomes)
                self.input_keys = tuple(inputs)
                self.output_keys = tuple(outputs)
                self.entries = 0
                self.ticks = 0

            def on_start(self):
                log.append(("start", self.path))

            def on_enter(self, ud):
                log.append(("enter", self.path))
                self.entries += 1
                self.ticks = 0

            def execute(self, ud):
                log.append(("execute", self.path))
                n, outcome = plan[min(self.entries, len(plan)) - 1]
                self.ticks += 1
                if self.ticks >= n:
                    for k, v in (write or {}).items():
                        ud[k] = v
                    return outcome
                return None

            def on_exit(self, ud):
                log.append(("exit", self.path))

            def on_pause(self):
                log.append(("pause", self.path))

            def on_resume(self, ud):
                log.append(("resume", self.path))

            def on_stop(self):
                log.append(("stop", self.path))

        return Scripted()

    def calls(self, kind: str) -> list[str]:
        return [p for k, p in self.log if k == kind]


def make_runner(root, name="b", robot="r1", rate=10.0, clock=None, **kw):
    clock = clock or SimClock()
    bus = EventBus()
    events = []
    bus.subscribe(events.append)
    root.name = name
    runner = Runner(root, clock, bus, {}, robot=robot, rate=rate, **kw)
    return runner, clock, events


def run_to_end(runner, clock, dt=0.1, limit=10_000):
    for _ in range(limit):
        out = runner.tick()
        if runner.done:
            return out
        clock.advance(dt)
    raise AssertionError("behaviour did not finish")


def kinds(events, *only):
    return [(e.kind, e.path, e.data.get("outcome")) for e in events if not only or e.kind in only]
