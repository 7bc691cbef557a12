"""The first library of states: wait, log, decide on userdata, set userdata, operator input."""

from __future__ import annotations

from typing import Any

from skillweave.events import LOG
from skillweave.states.base import NOTHING, ParameterError, State, register
from skillweave.states.expressions import ExpressionError, compile_expression

LOG_LEVELS = ("debug", "info", "warning", "error")


@register("utility.wait")
class Wait(State):
    """Ends with ``done`` once ``duration`` seconds of clock time have passed since entry."""

    outcomes = ("done",)

    def __init__(self, duration: float):
        if duration < 0:
            raise ParameterError("duration", f"must not be negative, got {duration}")
        self.duration = float(duration)
        self._until = 0.0

    def on_enter(self, userdata) -> None:
        self._until = self.context.clock.now() + self.duration

    def execute(self, userdata) -> str | None:
        return "done" if self.context.clock.now() >= self._until - 1e-9 else None


@register("utility.log")
class Log(State):
    """Emits a ``log`` event; ``{key}`` in the message is replaced by userdata ``keys``."""

    outcomes = ("done",)

    def __init__(self, message: str, level: str = "info", keys: list[str] = ()):
        if level not in LOG_LEVELS:
            raise ParameterError("level", f"must be one of {', '.join(LOG_LEVELS)}, not {level!r}")
        self.message = message
        self.level = level
        self.input_keys = tuple(keys)

    def execute(self, userdata) -> str | None:
        text = self.message
        for key in self.input_keys:
            text = text.replace("{" + key + "}", str(userdata[key]))
        self.context.emit(LOG, level=self.level, message=text)
        return "done"


@register("utility.decide")
class Decide(State):
    """Picks the first outcome whose expression over userdata holds, else ``otherwise``.

    ``cases`` maps outcomes to expressions such as ``"count >= 3 and mode == 'fast'"``;
    the names in them are the state's input keys.
    """

    def __init__(self, cases: dict[str, str], otherwise: str):
        self.cases = []
        names: set[str] = set()
        for outcome, text in cases.items():
            try:
                expr = compile_expression(text)
            except ExpressionError as e:
                raise ParameterError("cases", f"{outcome}: {e}") from None
            self.cases.append((outcome, expr))
            names |= expr.names
        self.otherwise = otherwise
        self.outcomes = tuple(dict.fromkeys([*cases, otherwise]))
        self.input_keys = tuple(sorted(names))

    def execute(self, userdata) -> str | None:
        values = {k: userdata[k] for k in self.input_keys}
        for outcome, expr in self.cases:
            if expr.evaluate(values):
                return outcome
        return self.otherwise


@register("utility.set")
class SetUserdata(State):
    """Writes the given values to userdata."""

    outcomes = ("done",)

    def __init__(self, values: dict[str, Any]):
        self.values = dict(values)
        self.output_keys = tuple(self.values)

    def execute(self, userdata) -> str | None:
        for key, value in self.values.items():
            userdata[key] = value
        return "done"


@register("utility.operator_input")
class OperatorInput(State):
    """Asks the operator for a value (``Runner.give_input``) and stores it in ``key``."""

    outcomes = ("received",)

    def __init__(self, prompt: str, key: str, choices: list = ()):
        if not key.isidentifier():
            raise ParameterError("key", f"must be a userdata key name, not {key!r}")
        self.prompt = prompt
        self.key = key
        self.choices = tuple(choices)
        self.output_keys = (key,)

    def on_enter(self, userdata) -> None:
        self.context.run.request_input(self.path, self.prompt, self.choices)

    def execute(self, userdata) -> str | None:
        value = self.context.run.take_input(self.path)
        if value is NOTHING:
            return None
        userdata[self.key] = value
        return "received"

    def on_exit(self, userdata) -> None:
        self.context.run.drop_input(self.path)


@register("utility.increment")
class Increment(State):
    """Adds ``by`` to the number in userdata ``key`` (a counter for loops and retries)."""

    outcomes = ("done",)

    def __init__(self, key: str, by: int = 1):
        if not key.isidentifier():
            raise ParameterError("key", f"must be a userdata key name, not {key!r}")
        self.key = key
        self.by = by
        self.input_keys = self.output_keys = (key,)

    def execute(self, userdata) -> str | None:
        userdata[self.key] = userdata[self.key] + self.by
        return "done"
