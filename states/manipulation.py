"""States that drive a station's arm and gripper (resources ``arm`` and ``gripper``).

Each starts its command on entry and polls the component's status; the
component's ``error`` goes into a ``log`` event so the mission log says why a
step failed."""

from __future__ import annotations

from skillweave.events import LOG
from skillweave.states.base import ParameterError, State, register


class _Component(State):
    """A command to one component, finished when its status leaves the busy ones."""

    role = ""
    doing = ""                    # the command in words, for the operator
    busy: tuple[str, ...] = ()

    def __init__(self, timeout: float = 60.0):
        if not timeout > 0:
            raise ParameterError("timeout", "must be positive")
        self.timeout = float(timeout)
        self._deadline = 0.0
        self._refused: str | None = None

    @property
    def component(self):
        return self.context.resources[self.role]

    def command(self, component) -> None:
        raise NotImplementedError

    def on_enter(self, userdata) -> None:
        self._deadline = self.context.clock.now() + self.timeout
        self._refused = None
        self.feedback(f"{self.role}: {self.doing}")
        try:
            self.command(self.component)
        except KeyError as exc:
            self._refused = str(exc.args[0]) if exc.args else str(exc)

    def outcome(self, component) -> str:
        raise NotImplementedError

    def execute(self, userdata) -> str | None:
        component = self.component
        if self._refused is not None:
            self.context.emit(LOG, level="warning", message=self._refused)
            return "failed"
        if component.status in self.busy:
            if self.context.clock.now() >= self._deadline:
                self.context.emit(LOG, level="warning", message=f"{self.role} timed out after {self.timeout:g} s")
                return "failed"
            return None
        result = self.outcome(component)
        if component.error:
            self.context.emit(LOG, level="warning", message=f"{self.role}: {component.error}")
        return result


@register("arm.move_to")
class MoveTo(_Component):
    """Move the arm to a named configuration (home, pick, place, ...)."""

    outcomes = ("done", "collision", "failed")
    role = "arm"
    busy = ("moving",)

    def __init__(self, configuration: str, timeout: float = 60.0):
        super().__init__(timeout)
        if not configuration:
            raise ParameterError("configuration", "names one of the arm's configurations")
        self.configuration = configuration

    @property
    def doing(self) -> str:
        return f"moving to {self.configuration}"

    def command(self, arm) -> None:
        arm.move_to(self.configuration)

    def outcome(self, arm) -> str:
        if arm.status == "done":
            return "done"
        return "collision" if (arm.error or "").startswith("collision") else "failed"

    def on_exit(self, userdata) -> None:
        self.component.stop()  # a no-op unless preempted mid-motion


@register("arm.grasp")
class Grasp(_Component):
    """Close the gripper on the part at the tool point."""

    outcomes = ("grasped", "failed")
    role = "gripper"
    doing = "closing on the part"
    busy = ("closing",)

    def command(self, gripper) -> None:
        gripper.grasp()

    def outcome(self, gripper) -> str:
        return "grasped" if gripper.status == "done" and gripper.holding else "failed"


@register("arm.release")
class Release(_Component):
    """Open the gripper and let go of the held part."""

    outcomes = ("released", "failed")
    role = "gripper"
    doing = "opening"
    busy = ("opening",)

    def command(self, gripper) -> None:
        gripper.release()

    def outcome(self, gripper) -> str:
        return "released" if gripper.status == "done" else "failed"
