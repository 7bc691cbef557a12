"""What a robot file describes, as plain values: its variables and its actions with their
effects and durations.

Apart from ``mdp`` (which compiles them with numpy and scipy), so that a robot file is
read and checked without importing either.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Variable:
    """A finite state variable. ``shared`` ones are team knowledge; ``transient`` ones
    return to ``initial`` with every successful action that does not set them;
    ``estimate`` (``role.attribute``) names a component reading that overrides the
    model's value whenever it is one of the domain's values."""

    name: str
    domain: tuple[str, ...]
    initial: str
    shared: bool = False
    reset: str | None = None  # "iteration": the team resets it when a task iteration completes
    transient: bool = False
    estimate: str | None = None
    forget_on: tuple[str, ...] = ()  # the team resets it when a letter makes one of these true


@dataclass(frozen=True)
class Effect:
    """One outcome of an action: with ``probability`` the behaviour ends with ``outcome``
    and the variables in ``assign`` take their values (empty: the state is unchanged)."""

    probability: float
    outcome: str
    assign: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True)
class Duration:
    """A fixed duration, or ``role.method(**args)`` of a component, where each argument
    is a variable name (its value in the state) or a literal; ``plus`` more terms that
    add up (an arm's move and then its gripper)."""

    value: float | None = None
    function: str | None = None  # "base.travel_time"
    args: tuple[tuple[str, str], ...] = ()
    plus: tuple["Duration", ...] = ()

    def terms(self) -> tuple["Duration", ...]:
        return (Duration(self.value, self.function, self.args),) + tuple(
            t for p in self.plus for t in p.terms())


@dataclass(frozen=True)
class Action:
    """An MDP action: a skill's behaviour run with fixed parameters. A ``preemptible``
    one may be cut short when the option is stopped; others finish first."""

    name: str
    skill: str
    behavior: str
    params: tuple[tuple[str, Any], ...]
    precondition: str | None
    effects: tuple[Effect, ...]
    duration: Duration
    preemptible: bool = True

    @property
    def parameters(self) -> dict[str, Any]:
        return dict(self.params)

    def effect(self, outcome: str) -> Effect | None:
        """The effect that a behaviour outcome stands for; ``None``: a failure."""
        for e in self.effects:
            if e.outcome == outcome and e.assign:
                return e
        return None
