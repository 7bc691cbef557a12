"""States that drive a mobile base (resource ``base``): go to a region, back off to a recovery waypoint."""

from __future__ import annotations

from skillweave.events import LOG
from skillweave.robots.gridmap import Unreachable
from skillweave.states.base import ParameterError, State, register


def _positive(name: str, value: float) -> float:
    if not value > 0:
        raise ParameterError(name, "must be positive")
    return float(value)


@register("nav.goto")
class GoTo(State):
    """Drive to the centre of a region: ``arrived``; ``blocked`` when something stands on the
    path; ``failed`` when no path exists or the drive takes longer than ``timeout``."""

    outcomes = ("arrived", "blocked", "failed")

    def __init__(self, region: str, timeout: float = 300.0):
        if not region:
            raise ParameterError("region", "names a region of the map")
        self.region = region
        self.timeout = _positive("timeout", timeout)
        self._deadline = 0.0
        self._paused_at = 0.0
        self._refused: str | None = None

    def on_enter(self, userdata) -> None:
        self._deadline = self.context.clock.now() + self.timeout
        self._refused = None
        self.feedback(f"driving to {self.region}")
        try:
            self.context.resources["base"].goto(self.region)
        except (KeyError, Unreachable) as exc:
            self._refused = str(exc.args[0]) if exc.args else str(exc)

    def execute(self, userdata) -> str | None:
        base = self.context.resources["base"]
        if self._refused is not None:
            self.context.emit(LOG, level="warning", message=self._refused)
            return "failed"
        if base.status == "moving":
            if self.context.clock.now() < self._deadline:
                return None
            base.stop()
            self.context.emit(LOG, level="warning", message=f"navigation timed out after {self.timeout:g} s")
            return "failed"
        if base.status == "blocked":
            self.context.emit(LOG, level="warning", message=f"path to {self.region} blocked")
        return {"arrived": "arrived", "blocked": "blocked"}.get(base.status, "failed")

    def on_pause(self) -> None:
        """The operator holds the robot: brake; the time paused does not count."""
        self._paused_at = self.context.clock.now()
        base = self.context.resources["base"]
        if base.status == "moving":
            base.stop()
        self.feedback(f"paused on the way to {self.region}")

    def on_resume(self, userdata) -> None:
        self._deadline += self.context.clock.now() - self._paused_at
        if self._refused is None and self.context.resources["base"].status != "arrived":
            self.context.resources["base"].goto(self.region)
        self.feedback(f"driving to {self.region}")

    def on_exit(self, userdata) -> None:
        base = self.context.resources["base"]
        if base.status == "moving":  # preempted mid-drive
            base.stop()


@register("nav.recovery_waypoint")
class RecoveryWaypoint(State):
    """Back off along the path just driven by ``distance`` metres, then wait ``wait`` seconds
    for the way to clear: ``done``; ``failed`` if the base cannot get there."""

    outcomes = ("done", "failed")

    def __init__(self, distance: float = 1.0, wait: float = 10.0, timeout: float = 60.0):
        self.distance = _positive("distance", distance)
        if wait < 0:
            raise ParameterError("wait", "must not be negative")
        self.wait = float(wait)
        self.timeout = _positive("timeout", timeout)
        self._deadline = 0.0
        self._until: float | None = None

    def on_enter(self, userdata) -> None:
        self._deadline = self.context.clock.now() + self.timeout
        self._until = None
        self.feedback(f"backing off {self.distance:g} m")
        self.context.resources["base"].back_off(self.distance)

    def execute(self, userdata) -> str | None:
        base = self.context.resources["base"]
        now = self.context.clock.now()
        if self._until is not None:
            return "done" if now >= self._until - 1e-9 else None
        if base.status == "moving":
            if now < self._deadline:
                return None
            base.stop()
            return "failed"
        if base.status != "arrived":
            return "failed"
        self._until = now + self.wait
        self.feedback(f"waiting {self.wait:g} s for the way to clear")
        return None if self.wait > 0 else "done"

    def on_exit(self, userdata) -> None:
        base = self.context.resources["base"]
        if base.status == "moving":
            base.stop()
