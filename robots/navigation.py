"""Global planning on the factory grid with harmonic potential fields (paper section 3.2.1).

The potential u solves Laplace's equation on the free cells with the obstacles and the
map boundary held at 1 and the goal cell at 0. A discrete harmonic function has no
local extremum away from its boundary values, so descending u from any free cell
connected to the goal ends at the goal: there are no local minima to get stuck in.

We store phi = 1 - u instead of u. Far from the goal u is 1 - (something tiny), which
doubles cannot hold, while phi keeps its full relative precision. The five-point
Laplacian is an M-matrix; factorized with diagonal pivots its triangular solves add
only non-negative terms, so even phi = 1e-30 deep in a dead end is accurate. One
factorization serves every goal: phi for the goal cell g is column g of the inverse,
scaled so that phi(g) = 1.

Paths follow the steepest ascent of phi over the eight neighbour cells (never cutting
an obstacle's corner); a line-of-sight pass then keeps only the corners. Durations
come from a time-optimal profile along that path under a speed and an acceleration
limit, the same profile the mobile base executes (``Trajectory``).
"""

from __future__ import annotations

import math
from bisect import bisect_right

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from skillweave.memo import Memo
from skillweave.robots.gridmap import GridMap, Unreachable

PATHS_KEPT = 256  # paths remembered per navigation: bases shuttle between the same points
_STEPS = ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1))


class HarmonicPlanner:
    """Harmonic fields and descent paths on one grid (already inflated by the robot's radius)."""

    def __init__(self, grid: GridMap):
        self.grid = grid
        free = ~grid.blocked
        rows, cols = free.shape
        self._index = np.full(free.shape, -1, dtype=np.int64)
        self._index[free] = np.arange(int(free.sum()))
        n = int(free.sum())
        pairs = []
        for dr, dc in ((1, 0), (0, 1)):
            a = free[:rows - dr, :cols - dc] & free[dr:, dc:]
            pairs.append((self._index[:rows - dr, :cols - dc][a], self._index[dr:, dc:][a]))
        i = np.concatenate([p[0] for p in pairs])
        j = np.concatenate([p[1] for p in pairs])
        ones = -np.ones(i.size)
        laplacian = sp.coo_matrix((np.concatenate([ones, ones, np.full(n, 4.0)]),
                                   (np.concatenate([i, j, np.arange(n)]),
                                    np.concatenate([j, i, np.arange(n)]))), shape=(n, n)).tocsc()
        self._n = n
        self._lu = splu(laplacian, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                        options={"SymmetricMode": True}) if n else None
        self._fields: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}

    def field(self, goal: tuple[int, int]) -> np.ndarray:
        """phi = 1 - u for the goal cell: 1 at the goal, 0 on obstacles, harmonic elsewhere."""
        return self._descent(goal)[0]

    def _descent(self, goal: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
        """The field and, per cell, the index of the neighbour step of steepest ascent (-1: none)."""
        cached = self._fields.get(goal)
        if cached is not None:
            return cached
        if not self.grid.inside(*goal) or self.grid.blocked[goal]:
            raise Unreachable(f"goal cell {goal} is blocked or outside the map")
        rhs = np.zeros(self._n)
        rhs[self._index[goal]] = 1.0
        solution = self._lu.solve(rhs)
        phi = np.zeros(self.grid.shape)
        phi[self._index >= 0] = solution / solution[self._index[goal]]
        phi[goal] = 1.0
        free = ~self.grid.blocked
        padded = np.pad(np.where(free, phi, -np.inf), 1, constant_values=-np.inf)
        open_ = np.pad(free, 1, constant_values=False)
        rows, cols = phi.shape
        # the first steepest step, as argmax over the eight slopes would find it (no slope
        # is NaN), one slope at a time: no (8, rows, cols) array to reduce across
        step = np.zeros(phi.shape, dtype=np.intp)
        best = None
        for k, (dr, dc) in enumerate(_STEPS):
            neighbour = padded[1 + dr:1 + dr + rows, 1 + dc:1 + dc + cols]
            slope = (neighbour - phi) / math.hypot(dr, dc)
            if dr and dc:  # a diagonal step needs both orthogonal cells free
                corner = (open_[1 + dr:1 + dr + rows, 1:1 + cols] & open_[1:1 + rows, 1 + dc:1 + dc + cols])
                slope = np.where(corner, slope, -np.inf)
            if best is None:
                best = slope
            else:
                steeper = slope > best
                step[steeper] = k
                best = np.where(steeper, slope, best)
        step[~(best > 0) | ~free] = -1
        step[goal] = -1
        self._fields[goal] = (phi, step)
        return phi, step

    def cell_path(self, start: tuple[int, int], goal: tuple[int, int]) -> list[tuple[int, int]]:
        """The cells of the steepest ascent from start to goal (both included)."""
        phi, step = self._descent(goal)
        if not self.grid.inside(*start) or self.grid.blocked[start] or phi[start] <= 0:
            raise Unreachable(f"no free path from cell {start} to the goal cell {goal}")
        path = [start]
        cell = start
        while cell != goal:
            k = step[cell]
            if k < 0:  # only possible if the field lost its precision
                raise Unreachable(f"the field of goal {goal} is flat at cell {cell}")
            cell = (cell[0] + _STEPS[k][0], cell[1] + _STEPS[k][1])
            path.append(cell)
        return path

    def path(self, start: tuple[float, float], goal: tuple[float, float]) -> np.ndarray:
        """Waypoints (k, 2) in metres from the start point to the goal point, corners only."""
        grid = self.grid
        cells = self.cell_path(grid.cell(*start), grid.cell(*goal))
        points = [tuple(start)] + [grid.point(r, c) for r, c in cells[1:-1]] + [tuple(goal)]
        return self._shortcut(np.asarray(points, dtype=float))

    def visible(self, a, b) -> bool:
        """Whether the straight segment a-b stays on free cells (sampled every quarter cell).

        The samples are ``np.linspace(0, 1, n)`` of the way, computed as linspace does
        (``k * (1 / (n - 1))``, the last exactly 1) on plain floats: the segments of a
        path's shortcut are many and short, and numpy's cost per call was most of it. A
        coordinate moves monotonically along the segment, so the samples' extreme cells
        are the two ends' and only they are checked against the grid's bounds."""
        grid = self.grid
        ax, ay = float(a[0]), float(a[1])
        dx, dy = float(b[0]) - ax, float(b[1]) - ay
        n = max(2, int(math.ceil(np.hypot(dx, dy) / grid.resolution * 4)) + 1)
        t = np.arange(n) * (1.0 / (n - 1))
        t[-1] = 1.0
        cols = np.floor((ax + t * dx - grid.origin[0]) / grid.resolution).astype(int)
        rows = np.floor((ay + t * dy - grid.origin[1]) / grid.resolution).astype(int)
        h, w = grid.shape
        r0, r1, c0, c1 = int(rows[0]), int(rows[-1]), int(cols[0]), int(cols[-1])
        if min(r0, r1) < 0 or min(c0, c1) < 0 or max(r0, r1) >= h or max(c0, c1) >= w:
            return False
        return not grid.blocked[rows, cols].any()

    def _shortcut(self, points: np.ndarray) -> np.ndarray:
        """Keep a point only where the straight line from the previous kept one would hit
        an obstacle; the far end is found by galloping, then halving, over the path."""
        keep = [0]
        i, last = 0, len(points) - 1
        pts = points.tolist()
        while i < last:
            j, step = i + 1, 1
            while j + step <= last and self.visible(pts[i], pts[j + step]):
                j += step
                step *= 2
            while step > 1:
                step //= 2
                if j + step <= last and self.visible(pts[i], pts[j + step]):
                    j += step
            keep.append(j)
            i = j
        return points[keep]


class Trajectory:
    """The time-optimal motion along a polyline under a speed and an acceleration limit.

    The base starts and ends at rest and slows down for corners: through a corner that
    turns by theta it moves at most ``max_speed * cos(theta)`` (a right angle is a stop).
    The motion is a list of phases of constant acceleration, so ``at(t)`` is exact.
    """

    def __init__(self, waypoints: np.ndarray, max_speed: float, max_acceleration: float):
        pts = np.asarray(waypoints, dtype=float)
        keep = np.concatenate([[True], np.hypot(*np.diff(pts, axis=0).T) > 1e-9])
        self.waypoints = pts = pts[keep]
        self.max_speed, self.max_acceleration = vmax, acc = float(max_speed), float(max_acceleration)
        seg = np.diff(pts, axis=0)
        lengths = np.hypot(seg[:, 0], seg[:, 1])
        self.arc = np.concatenate([[0.0], np.cumsum(lengths)])
        self.length = float(self.arc[-1])
        corner = np.zeros(len(pts))
        for k in range(1, len(pts) - 1):
            cos = float(np.dot(seg[k - 1], seg[k]) / (lengths[k - 1] * lengths[k]))
            corner[k] = vmax * max(0.0, cos)
        for k in range(len(pts) - 2, -1, -1):  # what the base can still brake from
            corner[k] = min(corner[k], math.sqrt(corner[k + 1] ** 2 + 2 * acc * lengths[k]))
        speed = corner.copy()
        for k in range(len(lengths)):  # what it can reach by accelerating
            speed[k + 1] = min(corner[k + 1], math.sqrt(speed[k] ** 2 + 2 * acc * lengths[k]))
        self.corner_speeds = speed
        phases = []  # (t0, s0, v0, a)
        t = 0.0
        for k, length in enumerate(lengths):
            v0, v1 = speed[k], speed[k + 1]
            peak = min(vmax, math.sqrt(max(0.0, (2 * acc * length + v0 ** 2 + v1 ** 2) / 2)))
            d_up = (peak ** 2 - v0 ** 2) / (2 * acc)
            d_down = (peak ** 2 - v1 ** 2) / (2 * acc)
            cruise = max(0.0, length - d_up - d_down)
            s = self.arc[k]
            for dt, a, dist in (((peak - v0) / acc, acc, d_up), (cruise / peak if peak > 0 else 0.0, 0.0, cruise),
                                ((peak - v1) / acc, -acc, d_down)):
                if dt > 1e-12:
                    phases.append((t, s, (v0 if a > 0 else peak), a))
                    t += dt
                    s += dist
        # plain floats and lists: at() and point() run every tick, where numpy's cost per
        # call is many times the lookup's (same values: the same double arithmetic)
        self._phases = [tuple(map(float, phase)) for phase in phases]
        self._phase_starts = [phase[0] for phase in self._phases]
        self._arc = self.arc.tolist()
        self._points = [tuple(p) for p in pts.tolist()]
        self.duration = t

    def at(self, t: float) -> tuple[float, float]:
        """Arc length and speed at time t after the start (clamped to the end)."""
        if t >= self.duration or not self._phases:
            return self.length, 0.0
        k = bisect_right(self._phase_starts, t) - 1
        t0, s0, v0, a = self._phases[max(k, 0)]
        tau = t - t0
        return min(self.length, s0 + v0 * tau + 0.5 * a * tau * tau), max(0.0, v0 + a * tau)

    def point(self, s: float) -> tuple[float, float]:
        """The position at arc length s."""
        s = min(max(s, 0.0), self.length)
        arc = self._arc
        k = min(bisect_right(arc, s) - 1, len(arc) - 2)
        if k < 0:
            return self._points[0]
        frac = (s - arc[k]) / (arc[k + 1] - arc[k])
        (x0, y0), (x1, y1) = self._points[k], self._points[k + 1]
        return x0 + frac * (x1 - x0), y0 + frac * (y1 - y0)

    def points(self, s: np.ndarray) -> np.ndarray:
        """The positions (n, 2) at the arc lengths ``s``: ``point`` for many at once, by
        the same arithmetic (so the very same values)."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        if len(self.arc) < 2:
            return np.repeat(self.waypoints[:1], len(s), axis=0)
        k = np.minimum(np.searchsorted(self.arc, s, side="right") - 1, len(self.arc) - 2)
        frac = (s - self.arc[k]) / (self.arc[k + 1] - self.arc[k])
        a = self.waypoints[k]
        return a + frac[:, None] * (self.waypoints[k + 1] - a)


class Navigation:
    """Routes between the regions of one map for robots of one footprint radius.

    One factorization and one field per goal region, shared by every base of that size
    in the world; the paths planned are remembered as well.
    """

    def __init__(self, factory_map, radius: float):
        self.regions = factory_map.regions
        self.planner = HarmonicPlanner(factory_map.grid.inflated(radius))
        self.radius = radius
        self._paths = Memo(PATHS_KEPT)  # (point, region) -> waypoints, read-only

    def goal(self, region: str) -> tuple[float, float]:
        """The centre of a region; an unknown name is a KeyError that lists the known ones."""
        if region not in self.regions:
            raise KeyError(f"unknown region '{region}' (known: {', '.join(sorted(self.regions))})")
        return self.regions[region].center

    def path_from(self, point: tuple[float, float], region: str) -> np.ndarray:
        """Waypoints (read-only) from any free point to the centre of a region;
        remembered, since a base that arrived somewhere leaves from the same point."""
        start = (float(point[0]), float(point[1]))
        return self._paths.get((start, region), lambda: self._plan(start, region))

    def _plan(self, start: tuple[float, float], region: str) -> np.ndarray:
        path = self.planner.path(start, self.goal(region))
        path.setflags(write=False)
        return path

    def route(self, origin: str, goal: str) -> np.ndarray:
        """Waypoints from the centre of one region to the centre of another."""
        return self.path_from(self.goal(origin), goal)

    def travel_time(self, origin: str, goal: str, max_speed: float, max_acceleration: float) -> float:
        """Seconds from region centre to region centre along the planned path, from rest to rest."""
        if origin == goal:
            return 0.0
        return Trajectory(self.route(origin, goal), max_speed, max_acceleration).duration
