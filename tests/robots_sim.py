"""A small simulation loop for the robots tests: one world, robots in it, behaviours run on a SimClock."""

from __future__ import annotations

from skillweave.behaviors.library import BehaviorLibrary
from skillweave.behaviors.runner import Runner
from skillweave.clock import SimClock
from skillweave.events import EventBus
from skillweave.robots import build_components
from skillweave.robots.world import World

DT = 0.1
LIBRARY = BehaviorLibrary()


def drive(runner: Runner, clock: SimClock, world: World, limit: float, dt: float = DT) -> str | None:
    """Step clock, world and a started runner, like the shell's loop, until the runner
    is done or ``limit`` simulated seconds have passed; the runner's outcome."""
    end = clock.now() + limit
    while not runner.done and clock.now() < end:
        clock.advance(dt)
        world.step(dt)
        runner.tick()
    return runner.outcome


class Sim:
    def __init__(self, seed: int = 1, **world_config):
        self.clock = SimClock()
        self.events = EventBus()
        self.log = []
        self.events.subscribe(self.log.append)
        world_config.setdefault("supplies", {"s1": "S1", "s2": "S2"})  # the lab's pick-up regions
        self.world = World(seed=seed, config=world_config, events=self.events, clock=self.clock)
        self.robots: dict[str, dict] = {}

    def add(self, kind: str, name: str, **config) -> dict:
        self.robots[name] = build_components(kind, name, self.world, config)
        return self.robots[name]

    def advance(self, seconds: float) -> None:
        end = self.clock.now() + seconds
        while self.clock.now() < end - 1e-9:
            self.clock.advance(DT)
            self.world.step(DT)

    def run(self, robot: str, behavior: str, limit: float = 600.0, **params) -> str | None:
        root = LIBRARY.instantiate(behavior, params)
        runner = Runner(root, self.clock, self.events, self.robots[robot], robot=robot, rate=1 / DT)
        runner.start()
        outcome = drive(runner, self.clock, self.world, limit)
        self.userdata = runner.userdata
        return outcome

    def kinds(self, prefix: str = "") -> list[str]:
        return [e.kind for e in self.log if e.kind.startswith(prefix)]
