"""Preparing the next task iteration (paper 6.2: robots "prepare future iterations").

A robot with nothing left to do in the present iteration may start on the next one,
but only with actions that keep every label it has: then the team's letter stays the
same, so no progress, no constraint and no knowledge of the present iteration moves
(the HEBI arm picks and places the next part while this iteration's supplies are
still on their way; it may not complete the routine, which would assemble the next
product before this iteration is over).

The next iteration is imagined as the team's iteration reset makes it: the shared
per-iteration variables back at their initial values, the progress moved by that
letter. The option planned there is followed, state by state, at the state the reset
would make of the robot's own (`Preparation.action`), for as long as its action is
enabled and label-preserving here; the executor ends it there (``partial``).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Callable

from skillweave.coordinator import guards
from skillweave.coordinator.auction import Context
from skillweave.coordinator.knowledge import Profile, derived
from skillweave.policy.planner import Option


@dataclass(frozen=True, eq=False)
class Preparation(Option):
    """An option of the next iteration, followed now as far as it keeps the labels.

    ``view`` maps a state to the one the iteration reset makes of it (where the policy
    was planned); ``keeps(state, action)`` says whether the action is enabled there and
    every one of its outcomes keeps the state's labels."""

    view: Callable[[int], int] | None = None
    keeps: Callable[[int, int], bool] | None = None

    @staticmethod
    def of(option: Option, view, keeps) -> "Preparation":
        base = {f.name: getattr(option, f.name) for f in fields(Option)}
        # never the goal, never outside the constraint: it ends where it stops acting
        base.update(goal=(guards.FALSE_DNF,), constraint=())
        return Preparation(**base, view=view, keeps=keeps)

    def action(self, state: int) -> int:
        action = int(self.policy[self.view(state)])
        return action if action >= 0 and self.keeps(state, action) else -1


def next_iteration(context: Context, team: Profile, automaton) -> Context:
    """The context as the team's iteration reset would leave it."""
    knowledge = {**context.knowledge, **{v: team.initial[v] for v in team.reset}}
    letter = frozenset().union(*context.labels.values()) | derived(team, knowledge)
    progress = tuple(next(iter(c.successors(s, letter & c.props)), s)
                     for c, s in zip(automaton.components, context.progress))
    return Context(progress, context.labels, knowledge)
