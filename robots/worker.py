"""The human workers: they load and unload the robots by hand and point at what they need.

Every region of the map has a worker (at a product station, a supply shelf, the
delivery bench). A handover completes after a random delay; sometimes the worker
does not come at all, and a robot that waits for them runs into its timeout. A worker
at an assembly station also has an arm (shoulder, elbow, hand bodies in pybullet) that
rests, or points at a supply indicator while the station needs that supply.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from skillweave.robots.physics import pb

SHOULDER_HEIGHT = 1.4
UPPER_ARM, FOREARM = 0.3, 0.3


@dataclass
class Handover:
    """One loading or unloading a robot asked for; ``status`` is pending, done, refused or cancelled."""

    kind: str              # "load" or "unload"
    robot: str
    item: str
    due: float             # when the worker gets to it (inf: the worker does not come)
    status: str = "pending"
    reason: str = ""
    base: object = field(default=None, repr=False)

    def cancel(self) -> None:
        if self.status == "pending":
            self.status = "cancelled"


class Worker:
    """The worker of one region: serves handovers in order and, at assembly stations, gestures."""

    def __init__(self, world, region, rng: np.random.Generator, delay=(3.0, 8.0), absent: float = 0.0):
        self.world = world
        self.region = region
        self.rng = rng
        self.delay = tuple(delay)
        self.absent = absent
        self.pending: list[Handover] = []
        self.pointing: str | None = None   # the supply the worker points at, if any
        self._bodies: list[int] = []
        if region.worker is not None:
            shape = pb.createCollisionShape(pb.GEOM_SPHERE, radius=0.05, physicsClientId=world.physics)
            self._bodies = [pb.createMultiBody(0, shape, basePosition=p, physicsClientId=world.physics)
                            for p in self.arm_pose(None)]

    # --- handovers -----------------------------------------------------------------

    def request(self, kind: str, base, item: str) -> Handover:
        """Ask the worker to load ``item`` onto the base or take it off; see ``Handover.status``."""
        now = self.world.time
        h = Handover(kind, base.name, item, math.inf, base=base)
        if kind not in ("load", "unload"):
            raise ValueError(f"unknown handover kind '{kind}'")
        if base.region != self.region.name:
            h.status, h.reason = "refused", f"the robot is not at {self.region.name}"
        elif kind == "unload" and base.carrying != item:
            h.status, h.reason = "refused", f"the robot carries {base.carrying or 'nothing'}, not {item}"
        elif kind == "load" and base.carrying is not None:
            h.status, h.reason = "refused", f"the robot already carries {base.carrying}"
        elif kind == "load" and not self.world.can_supply(self.region.name):
            h.status, h.reason = "refused", f"nothing to load at {self.region.name}"
        elif self.rng.random() >= self.absent:
            h.due = now + self.rng.uniform(*self.delay)
        if h.status == "pending":
            self.pending.append(h)
        return h

    def step(self) -> None:
        if not self.pending:
            return
        now = self.world.time
        still = []
        for h in self.pending:
            if h.status != "pending":
                continue
            if now >= h.due and h.base.region == self.region.name and self._serve(h):
                h.status = "done"
            else:
                still.append(h)
        self.pending = still

    def _serve(self, h: Handover) -> bool:
        region = self.region.name
        if h.kind == "load":
            cargo = self.world.take(region, h.robot)
            if cargo is None:      # no product yet: the worker loads as soon as there is one
                return False
            h.base.carrying, h.base.cargo = h.item, cargo
        else:
            cargo, h.base.carrying, h.base.cargo = h.base.cargo, None, None
            self.world.deliver(region, cargo, h.robot)
        return True

    # --- gestures ------------------------------------------------------------------

    def point_at(self, supply: str | None) -> None:
        """Start pointing at a supply indicator (or rest the arm with ``None``)."""
        self.pointing = supply
        if self._bodies:
            for body, p in zip(self._bodies, self.arm_pose(supply)):
                pb.resetBasePositionAndOrientation(body, p, (0, 0, 0, 1), physicsClientId=self.world.physics)

    @property
    def shoulder(self) -> tuple[float, float, float]:
        x, y = self.region.worker
        return (x, y, SHOULDER_HEIGHT)

    def arm_pose(self, supply: str | None) -> list[tuple[float, float, float]]:
        """Shoulder, elbow and hand positions; pointing is a little off, as a person's is."""
        s = np.array(self.shoulder)
        indicators = dict(self.region.indicators)
        if supply is None or supply not in indicators:
            direction = np.array([0.08, 0.0, -1.0])
        else:
            direction = np.array(indicators[supply]) - s
            direction = direction / np.linalg.norm(direction) + self.rng.normal(0.0, 0.04, 3)
        direction = direction / np.linalg.norm(direction)
        return [tuple(s), tuple(s + UPPER_ARM * direction), tuple(s + (UPPER_ARM + FOREARM) * direction)]

    @property
    def bodies(self) -> tuple[int, ...]:
        """The pybullet bodies of shoulder, elbow and hand (empty where no worker stands)."""
        return tuple(self._bodies)
