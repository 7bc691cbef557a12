"""The simulated factory: map, regions, stochastic processes, physics objects, faults.

One ``World`` per run, shared by every robot in it. Everything random draws from a
named generator derived from the world's seed, so a process's draws never depend on
another's; every world has its own pybullet client (DIRECT), so two worlds in one
process do not see each other's objects.

Processes: each product station makes a product after a random interval (a box
appears in its scan area, where a robot's scanner sees it); a worker takes it off the
station when loading it onto a robot, and the next one is started. Each assembly
station with a supply need process asks for a supply after a random interval and
points at its indicator until the supply is delivered. A blocked path (a fault) is a
disc on a robot's route that clears after a random duration.
"""

from __future__ import annotations

import math
import weakref
import zlib
from dataclasses import dataclass

import numpy as np
from skillweave.robots.physics import pb

from skillweave.events import (Event, WORLD_BLOCKED, WORLD_DELIVERED, WORLD_NEED, WORLD_NEED_MET,
                               WORLD_PRODUCT_READY, WORLD_PRODUCT_TAKEN, WORLD_SUPPLY_TAKEN)
from skillweave.robots.faults import FaultInjector
from skillweave.robots.mapfile import load_map
from skillweave.robots.navigation import Navigation
from skillweave.robots.worker import Worker
from skillweave.robots.worldfile import (DEFAULT_MAP, MAPS_DIR, PACES, WORLD_KEYS,  # noqa: F401  (the checks of
                                         resolve_map, validate_world_config, world_stations)  # a world: section)

PRODUCT_SIZE = (0.5, 0.4, 0.6)

DEFAULTS = {
    "product_interval": (90.0, 240.0),
    "need_interval": (60.0, 240.0),
    "handover_delay": (3.0, 8.0),
    "blockage_duration": (5.0, 40.0),
    "blockage_radius": 0.4,
}


@dataclass(eq=False)
class Blockage:
    """Something standing on a robot's path (a pallet, a person) until ``until``."""

    x: float
    y: float
    radius: float
    until: float
    robot: str = ""


class ProductStation:
    """A station that finishes a product after a random interval; ``ready`` until it is taken."""

    def __init__(self, world: "World", region, interval, ready: bool):
        self.world, self.region, self.interval = world, region, tuple(interval)
        self.rng = world.rng("products/" + region.name)
        self.ready = False
        self.body = -1
        self.next_at = math.inf
        if ready:
            self._finish()
        else:
            self._schedule()

    def _schedule(self) -> None:
        self.next_at = self.world.time + self.rng.uniform(*self.interval)

    def _finish(self) -> None:
        (cx, cy), (w, h) = self.region.scan
        dx = max(0.0, (w - PRODUCT_SIZE[0]) / 2)
        dy = max(0.0, (h - PRODUCT_SIZE[1]) / 2)
        x, y = cx + self.rng.uniform(-dx, dx), cy + self.rng.uniform(-dy, dy)
        self.body = pb.createMultiBody(0, self.world.product_shape, basePosition=(x, y, PRODUCT_SIZE[2] / 2),
                                       physicsClientId=self.world.physics)
        self.ready = True
        self.next_at = math.inf
        self.world.emit(WORLD_PRODUCT_READY, station=self.region.name)

    def step(self) -> None:
        if not self.ready and self.world.time >= self.next_at:
            self._finish()

    def take(self, robot: str):
        if not self.ready:
            return None
        pb.removeBody(self.body, physicsClientId=self.world.physics)
        self.ready, self.body = False, -1
        self._schedule()
        self.world.emit(WORLD_PRODUCT_TAKEN, station=self.region.name, robot=robot)
        return ("product", self.region.name)


class SupplyNeed:
    """The worker of an assembly station needs a supply now and then, and says so by pointing."""

    def __init__(self, world: "World", worker: Worker, interval, supplies, initial: str | None):
        self.world, self.worker, self.interval, self.supplies = world, worker, tuple(interval), tuple(supplies)
        self.rng = world.rng("needs/" + worker.region.name)
        self.need: str | None = None
        self.next_at = math.inf
        if initial:
            self._ask(initial)
        else:
            self._schedule()

    def _schedule(self) -> None:
        self.next_at = self.world.time + self.rng.uniform(*self.interval)

    def _ask(self, supply: str) -> None:
        self.need, self.next_at = supply, math.inf
        self.worker.point_at(supply)
        self.world.emit(WORLD_NEED, station=self.worker.region.name, supply=supply)

    def step(self) -> None:
        if self.need is None and self.world.time >= self.next_at:
            self._ask(self.supplies[int(self.rng.integers(len(self.supplies)))])

    def deliver(self, supply: str) -> bool:
        if self.need != supply:
            return False
        self.need = None
        self.worker.point_at(None)
        self._schedule()
        self.world.emit(WORLD_NEED_MET, station=self.worker.region.name, supply=supply)
        return True


class World:
    """The shared factory of one run. ``step(dt)`` advances it by dt simulated seconds.

    ``config`` is a scenario's ``world:`` section (see ``validate_world_config``); events go
    to ``events``, stamped with ``clock`` when given (else with the world's own time).
    """

    def __init__(self, map_path: str | None = None, seed: int = 0, config: dict | None = None,
                 events=None, clock=None):
        config = dict(config or {})
        self.seed = int(seed)
        self.events = events
        self.clock = clock
        self.time = float(clock.now()) if clock is not None else 0.0
        self.map = load_map(map_path or resolve_map(config.get("map", DEFAULT_MAP)))
        self.grid = self.map.grid
        self.regions = self.map.regions
        self.physics = pb.connect(pb.DIRECT)
        self._release = weakref.finalize(self, _disconnect, self.physics)  # runs at most once
        self.product_shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[s / 2 for s in PRODUCT_SIZE],
                                                     physicsClientId=self.physics)
        faults = dict(config.get("faults", {}))
        per_robot = faults.pop("robots", {})
        self.faults = FaultInjector(faults, per_robot, seed=self.seed, emit=self.emit)
        blockage = config.get("blockage", {})
        self.blockage_duration = tuple(blockage.get("duration", DEFAULTS["blockage_duration"]))
        self.blockage_radius = float(blockage.get("radius", DEFAULTS["blockage_radius"]))
        self.blockages: list[Blockage] = []
        handover = config.get("handover", {})
        self.workers = {name: Worker(self, region, self.rng("workers/" + name),
                                     handover.get("delay", DEFAULTS["handover_delay"]),
                                     handover.get("absent", 0.0))
                        for name, region in self.regions.items()}
        self._indicators = {}
        for region in self.regions.values():
            shape = None
            for supply, pos in region.indicators:
                shape = shape or pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[0.08] * 3,
                                                         physicsClientId=self.physics)
                self._indicators[(region.name, supply)] = pb.createMultiBody(
                    0, shape, basePosition=pos, physicsClientId=self.physics)
        self.supplies = dict(config.get("supplies", {}))
        rates = {**DEFAULTS, **PACES.get(config.get("pace"), {})}
        products = config.get("products")
        if products is None:
            products = {name: {} for name, r in self.regions.items() if r.scan is not None}
        self.stations = {name: ProductStation(self, self.regions[name],
                                              (spec or {}).get("interval", rates["product_interval"]),
                                              bool((spec or {}).get("ready", False)))
                         for name, spec in products.items()}
        self.needs = {}
        for name, spec in config.get("needs", {}).items():
            spec = spec or {}
            self.needs[name] = SupplyNeed(self, self.workers[name], spec.get("interval", rates["need_interval"]),
                                          spec.get("supplies", sorted(self.supplies)), spec.get("initial"))
        self._bodies: list = []
        self._navigation: dict[float, Navigation] = {}

    # --- what components use -----------------------------------------------------------

    def rng(self, name: str) -> np.random.Generator:
        """A generator of its own for one process or component, fixed by the seed and the name."""
        return np.random.default_rng([self.seed, zlib.crc32(name.encode())])

    def navigation(self, radius: float) -> Navigation:
        """The planner for bases of this footprint radius (built once, shared)."""
        key = round(float(radius), 3)
        if key not in self._navigation:
            self._navigation[key] = Navigation(self.map, key)
        return self._navigation[key]

    def add_body(self, component) -> None:
        """Register a component whose ``step(dt)`` the world calls every step."""
        self._bodies.append(component)

    def poses(self) -> dict[str, tuple[float, float]]:
        """Where each mobile robot stands now (metres): for views of the run."""
        return {b.name: (float(b.position[0]), float(b.position[1]))
                for b in self._bodies if hasattr(b, "position") and hasattr(b, "name")}

    def indicator(self, station: str, supply: str) -> int:
        return self._indicators[(station, supply)]

    def emit(self, kind: str, **data) -> None:
        if self.events is not None:
            now = self.clock.now() if self.clock is not None else self.time
            self.events.emit(Event(now, kind, "world", "", data))

    def block(self, x: float, y: float, robot: str = "") -> Blockage:
        """Put something on the floor at (x, y) for a random while."""
        until = self.time + self.rng("blockages").uniform(*self.blockage_duration)
        b = Blockage(x, y, self.blockage_radius, until, robot)
        self.blockages.append(b)
        self.emit(WORLD_BLOCKED, robot=robot, x=round(x, 2), y=round(y, 2), until=round(until, 2))
        return b

    # --- handovers (called by the workers) -------------------------------------------

    def can_supply(self, region: str) -> bool:
        return region in self.stations or region in self.supplies.values()

    def take(self, region: str, robot: str):
        """What a worker at ``region`` hands to a robot: a finished product or a supply."""
        if region in self.stations:
            return self.stations[region].take(robot)
        for supply, pickup in self.supplies.items():
            if pickup == region:
                self.emit(WORLD_SUPPLY_TAKEN, supply=supply, region=region, robot=robot)
                return ("supply", supply)
        return None

    def deliver(self, region: str, cargo, robot: str) -> None:
        """A worker took ``cargo`` off a robot at ``region``."""
        self.emit(WORLD_DELIVERED, region=region, cargo=list(cargo) if cargo else None, robot=robot)
        if cargo and cargo[0] == "supply" and region in self.needs:
            self.needs[region].deliver(cargo[1])

    # --- time ---------------------------------------------------------------------------

    def step(self, dt: float) -> None:
        """Advance every process and every registered component by dt seconds."""
        self.time += dt
        for station in self.stations.values():
            station.step()
        for need in self.needs.values():
            need.step()
        for worker in self.workers.values():
            worker.step()
        if self.blockages:
            self.blockages = [b for b in self.blockages if b.until > self.time]
        for body in self._bodies:
            body.step(dt)

    def close(self) -> None:
        """Release the physics client now rather than when the world is collected.

        pybullet reuses client ids, so the release must never run twice: a second
        disconnect would cut off a newer world that got the same id."""
        self._release()


def _disconnect(client: int) -> None:
    if pb.isConnected(physicsClientId=client):
        pb.disconnect(physicsClientId=client)

