"""Seeded fault injection: blocked paths, failed grasps, missed detections, on demand.

Each (robot, kind) pair draws from its own generator derived from the world's seed,
so one robot's faults do not depend on how often another robot asked.
"""

from __future__ import annotations

import zlib
from typing import Callable

import numpy as np

from skillweave.events import WORLD_FAULT
from skillweave.robots import FAULT_KINDS as KINDS


class FaultInjector:
    """``should_fail(robot, kind)`` is true with the configured rate, or when forced."""

    def __init__(self, rates: dict | None = None, per_robot: dict | None = None, seed: int = 0,
                 emit: Callable[..., None] | None = None):
        self.rates = {kind: 0.0 for kind in KINDS} | dict(rates or {})
        self.per_robot = {robot: dict(r) for robot, r in (per_robot or {}).items()}
        self._seed = seed
        self._rngs: dict[tuple[str, str], np.random.Generator] = {}
        self._forced: dict[tuple[str, str], int] = {}
        self._emit = emit

    def rate(self, robot: str, kind: str) -> float:
        return self.per_robot.get(robot, {}).get(kind, self.rates.get(kind, 0.0))

    def force(self, robot: str, kind: str, times: int = 1) -> None:
        """Make the next ``times`` checks of this robot and kind fail, whatever the rate."""
        self._check(kind)
        self._forced[(robot, kind)] = self._forced.get((robot, kind), 0) + times

    def should_fail(self, robot: str, kind: str) -> bool:
        self._check(kind)
        key = (robot, kind)
        if self._forced.get(key, 0) > 0:
            self._forced[key] -= 1
            fail = True
        else:
            rate = self.rate(robot, kind)
            fail = rate > 0 and bool(self._rng(key).random() < rate)
        if fail:
            if self._emit:
                self._emit(WORLD_FAULT, robot=robot, fault=kind)
        return fail

    def _rng(self, key: tuple[str, str]) -> np.random.Generator:
        if key not in self._rngs:
            salt = zlib.crc32("/".join(key).encode())
            self._rngs[key] = np.random.default_rng([self._seed, salt])
        return self._rngs[key]

    @staticmethod
    def _check(kind: str) -> None:
        if kind not in KINDS:
            raise ValueError(f"unknown fault kind '{kind}' (known: {', '.join(KINDS)})")
