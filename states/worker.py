"""States that wait for the worker to load or unload the robot by hand (resource ``base``)."""

from __future__ import annotations

from skillweave.events import LOG
from skillweave.states.base import ParameterError, State, register


class _Handover(State):
    kind = ""
    done = ""

    def __init__(self, item: str, station: str, timeout: float = 60.0):
        if not timeout > 0:
            raise ParameterError("timeout", "must be positive")
        self.item, self.station, self.timeout = item, station, float(timeout)
        self.outcomes = (self.done, "timeout", "failed")
        self._handover = None
        self._deadline = 0.0

    def on_enter(self, userdata) -> None:
        base = self.context.resources["base"]
        self._deadline = self.context.clock.now() + self.timeout
        self._handover = base.handover(self.kind, self.item, self.station)
        self.feedback(f"waiting for the worker to {self.kind} {self.item} at {self.station}")

    def execute(self, userdata) -> str | None:
        h = self._handover
        if h.status == "done":
            return self.done
        if h.status == "refused":
            self.context.emit(LOG, level="warning", message=h.reason)
            return "failed"
        if self.context.clock.now() >= self._deadline:
            self.context.emit(LOG, level="warning",
                              message=f"no worker came to {self.kind} {self.item} within {self.timeout:g} s")
            return "timeout"
        return None

    def on_exit(self, userdata) -> None:
        if self._handover is not None:
            self._handover.cancel()


@register("worker.wait_load")
class WaitLoad(_Handover):
    """Ask the worker at ``station`` to put ``item`` on the robot and wait: ``loaded``, ``timeout``
    or ``failed`` (wrong place, already loaded, nothing to load there)."""

    kind, done = "load", "loaded"


@register("worker.wait_unload")
class WaitUnload(_Handover):
    """Ask the worker at ``station`` to take ``item`` off the robot and wait: ``unloaded``,
    ``timeout`` or ``failed`` (wrong place, not carrying the item)."""

    kind, done = "unload", "unloaded"
