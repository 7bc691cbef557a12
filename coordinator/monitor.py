"""The run-time monitor: follows a deterministic automaton (the team's task) one letter
at a time, tells when the task can no longer be met and counts its iterations.
"""

from __future__ import annotations

from skillweave.coordinator.buchi import BuchiAutomaton, State

__all__ = ["Monitor"]


class Monitor:
    """Follows a deterministic automaton one letter (event) at a time.

    ``violated`` turns true as soon as no accepting continuation exists (a safety
    part broke); ``iterations`` counts rounds in which every acceptance set was
    visited."""

    def __init__(self, aut: BuchiAutomaton):
        if not aut.is_deterministic:
            raise ValueError("a monitor needs a deterministic automaton")
        self.aut = aut
        self.state = aut.initial
        self.iterations = 0
        self.violated = not aut.is_live(aut.initial)
        self._visited: set[int] = set()
        self._need = len(aut.acceptance)

    def step(self, true_props) -> State:
        if self.violated:
            return self.state
        nxt = self.aut.successors(self.state, frozenset(true_props))
        if not nxt:
            self.violated = True
            return self.state
        self.state = nxt[0]
        if not self.aut.is_live(self.state):
            self.violated = True
            return self.state
        self._visited |= self.aut.accepting_marks(self.state)
        if len(self._visited) == self._need:
            self.iterations += 1
            self._visited = set()
        return self.state

    @property
    def pending(self) -> frozenset[int]:
        """Acceptance sets not yet visited in the current round."""
        return frozenset(range(self._need)) - self._visited

    def copy(self) -> "Monitor":
        other = Monitor.__new__(Monitor)
        other.__dict__.update(self.__dict__)
        other._visited = set(self._visited)
        return other
