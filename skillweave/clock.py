"""Clocks: simulated time moves only when stepped, so many runners share one timeline."""

from __future__ import annotations

import time
from typing import Protocol


class Clock(Protocol):
    """What the engine needs of time: a reading in seconds and a way to wait."""

    def now(self) -> float: ...

    def sleep_until(self, t: float) -> None: ...


class SimClock:
    """Simulated time. ``advance`` moves it; ``sleep_until`` never blocks (the loop steps it)."""

    def __init__(self, start: float = 0.0):
        self._t = float(start)

    def now(self) -> float:
        return self._t

    def advance(self, dt: float) -> float:
        if dt < 0:
            raise ValueError(f"cannot move simulated time backwards by {dt}")
        self._t += dt
        return self._t

    def set(self, t: float) -> None:
        if t < self._t:
            raise ValueError(f"cannot move simulated time back from {self._t} to {t}")
        self._t = float(t)

    def sleep_until(self, t: float) -> None:
        if t > self._t:
            self._t = float(t)


class WallClock:
    """Real time, monotonic, counted from construction."""

    def __init__(self):
        self._t0 = time.monotonic()

    def now(self) -> float:
        return time.monotonic() - self._t0

    def sleep_until(self, t: float) -> None:
        delay = t - self.now()
        if delay > 0:
            time.sleep(delay)
