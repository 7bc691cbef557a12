"""A TIAGo Base-like mobile platform: follows planned paths within its limits, stops at obstacles.

The local planner here is simpler than the paper's Time Elastic Band: the base runs the
time-optimal profile of its path (``navigation.Trajectory``) and watches the path
ahead; when something stands on it within braking distance (plus a margin) it brakes
at its acceleration limit and reports ``blocked``. A new ``goto`` plans again from
wherever it stopped; ``back_off`` retraces the path it came along, which is known free.
"""

from __future__ import annotations

import math

import numpy as np

from skillweave.events import WORLD_BASE_STOPPED
from skillweave.robots.navigation import Trajectory
from skillweave.robots.worker import Handover

MARGIN = 0.2          # metres kept between the base and what blocks it
SAMPLE = 0.1          # metres between the path samples checked against blockages


class MobileBase:
    """One mobile base in the world. ``status``: idle, moving, arrived or blocked."""

    DURATIONS = ("travel_time",)

    def __init__(self, world, name: str, start: str = "home", max_speed: float = 0.8,
                 max_acceleration: float = 0.5, radius: float = 0.3):
        if start not in world.regions:
            raise ValueError(f"unknown start region '{start}'")
        self.world, self.name = world, name
        self.max_speed, self.max_acceleration, self.radius = max_speed, max_acceleration, radius
        self.navigation = world.navigation(radius)
        self.position = world.regions[start].center
        self.speed = 0.0
        self.status = "idle"
        self.carrying: str | None = None       # the item label the robot's model uses
        self.cargo = None                      # what the world handed over: ("product", "A1"), ("supply", "s1")
        self._trajectory: Trajectory | None = None
        self._t = 0.0
        self._s = 0.0
        self._braking = False
        self._samples = None
        self._stop_status = "blocked"
        self._then = None                      # a command waiting for the base to stop
        self._blocking: dict = {}
        world.add_body(self)

    # --- the skill MDP's duration ---------------------------------------------------

    def travel_time(self, origin: str, goal: str) -> float:
        """Expected seconds from one region's centre to another's, from this base's planner."""
        return self.navigation.travel_time(origin, goal, self.max_speed, self.max_acceleration)

    # --- commands -------------------------------------------------------------------

    @property
    def region(self) -> str | None:
        """The region the base stands in, if any."""
        for name, region in self.world.regions.items():
            if region.contains(*self.position):
                return name
        return None

    def goto(self, region: str) -> None:
        """Plan from here to the centre of ``region`` and start moving (after braking to a stop
        if the base is moving). With the ``navigation_blocked`` fault, something is put on
        the path ahead."""
        self.navigation.goal(region)  # an unknown region is an error now, not when stopped
        self._after_stop(lambda: self._goto(region))

    def back_off(self, distance: float = 1.0) -> None:
        """Retrace the current path backwards by up to ``distance`` metres (a recovery waypoint)."""
        self._after_stop(lambda: self._back_off(distance))

    def _goto(self, region: str) -> None:
        path = self.navigation.path_from(self.position, region)
        self._start(Trajectory(path, self.max_speed, self.max_acceleration))
        trajectory = self._trajectory
        if trajectory.length > 1.0 and self.world.faults.should_fail(self.name, "navigation_blocked"):
            s = max(0.5, 0.6 * trajectory.length)
            self.world.block(*trajectory.point(s), robot=self.name)

    def _back_off(self, distance: float) -> None:
        if self._trajectory is None or self._s <= 1e-6:
            self.status = "arrived"
            return
        arc = self._trajectory.arc
        back_to = max(0.0, self._s - distance)
        inner = [self._trajectory.waypoints[k] for k in range(len(arc) - 1, -1, -1) if back_to < arc[k] < self._s]
        path = np.array([self.position] + inner + [self._trajectory.point(back_to)])
        self._start(Trajectory(path, self.max_speed, self.max_acceleration))

    def _after_stop(self, command) -> None:
        """Run a motion command now if the base stands still, else once it has braked."""
        if self.status == "moving" and self.speed > 0:
            self._braking, self._then = True, command
        else:
            command()

    def handover(self, kind: str, item: str, station: str):
        """Ask the worker at ``station`` to ``load`` or ``unload`` the item (a ``worker.Handover``)."""
        if station not in self.world.workers:
            return Handover(kind, self.name, item, math.inf, "refused", f"no worker at '{station}'")
        return self.world.workers[station].request(kind, self, item)

    def stop(self) -> None:
        """Brake to a standstill; the status becomes idle."""
        self._then = None
        if self.status == "moving":
            self._braking = True
            self._stop_status = "idle"
        else:
            self.status = "idle"

    def _start(self, trajectory: Trajectory) -> None:
        self._trajectory, self._t, self._s = trajectory, 0.0, 0.0
        self._braking = False
        self._stop_status = "blocked"
        self._blocking = {}
        n = max(2, int(math.ceil(trajectory.length / SAMPLE)) + 1)
        arcs = np.linspace(0.0, trajectory.length, n)
        self._samples = (arcs, trajectory.points(arcs))
        self.speed = 0.0
        self.status = "moving" if trajectory.length > 1e-6 else "arrived"

    # --- simulation -----------------------------------------------------------------

    def step(self, dt: float) -> None:
        if self.status != "moving":
            return
        trajectory = self._trajectory
        if not self._braking:
            ahead = self._obstacle_ahead()
            stopping = self.speed ** 2 / (2 * self.max_acceleration) + self.speed * dt + MARGIN
            if ahead - self._s <= stopping:
                self._braking = True
        if self._braking:
            v = max(0.0, self.speed - self.max_acceleration * dt)
            s = min(trajectory.length, self._s + 0.5 * (self.speed + v) * dt)
        else:
            self._t += dt
            s, v = trajectory.at(self._t)
            if self._t >= trajectory.duration:
                s, v = trajectory.length, 0.0
                self.status = "arrived"
        self._s, self.speed = s, v
        self.position = trajectory.point(s)
        if self._braking and v == 0.0:
            command, self._then = self._then, None
            if command is not None:
                command()
            else:
                self.status = self._stop_status
                self.world.emit(WORLD_BASE_STOPPED, robot=self.name, status=self.status,
                                x=round(self.position[0], 2), y=round(self.position[1], 2))

    def _obstacle_ahead(self) -> float:
        """Arc length on the current path of the nearest blockage ahead (inf if none)."""
        nearest = math.inf
        if not self.world.blockages:
            return nearest
        arcs, points = self._samples
        for b in self.world.blockages:
            if b not in self._blocking:
                close = np.hypot(points[:, 0] - b.x, points[:, 1] - b.y) < b.radius + self.radius
                hits = arcs[close & (arcs >= self._s - self.radius)]
                self._blocking[b] = float(hits[0]) if hits.size else math.inf
            nearest = min(nearest, self._blocking[b])
        return nearest
