"""V(q), the team's expected time to finish the current task iteration (paper 6.2).

Every agent holds one `ValueTable` and applies the same temporal-difference updates in
the same order (the transport's total order), so the values that price bids agree
across the team without being sent. A bid is priced by `makespan`: when the team is
done if the robots, each free at its own time, take the work that is left.
"""

from __future__ import annotations

from typing import Iterable, Sequence

import numpy as np


def schedule(free: Sequence[float], jobs: Iterable[Sequence[float]]) -> list[float]:
    """When each robot is done, by list scheduling: the longest job first (by its
    shortest duration), each to the robot that would finish it first. ``free``: when
    each robot is free; ``jobs``: per job, its duration on each robot (in the order of
    ``free``). With equal durations everywhere this is Graham's LPT rule, within
    4/3 of the best schedule of independent jobs."""
    jobs = list(jobs)
    if len(free) >= VECTOR_FROM and jobs:   # a large team: the same rule, in numpy
        return _schedule_array(free, jobs)
    finish = list(free)
    for job in sorted(jobs, key=lambda d: -min(d)):
        r = min(range(len(finish)), key=lambda k: (finish[k] + job[k], k))
        finish[r] += job[r]
    return finish


VECTOR_FROM = 32  # robots from which numpy's cost per job pays off (benchmarks/auction.py)


def _schedule_array(free: Sequence[float], jobs: list) -> list[float]:
    """`schedule` with arrays: the same order (a stable sort), the same ties (the first
    robot of the earliest finish) and the same sums, so the same figures."""
    finish = np.array(free, dtype=float)
    table = np.array(jobs, dtype=float).reshape(len(jobs), len(finish))
    for job in table[np.argsort(-table.min(axis=1), kind="stable")]:
        r = int(np.argmin(finish + job))
        finish[r] += job[r]
    return finish.tolist()


def makespan(free: Sequence[float], jobs: Iterable[float]) -> float:
    """The team's finish time (`schedule`) when every robot takes each job equally long."""
    free = list(free) or [0.0]
    return max(schedule(free, [(d,) * len(free) for d in jobs]))


SCALE_MAX = 4.0   # learned values stretch the estimated work at most this much (either way)
_ALL = object()   # `estimate`'s default: the components pending now


class ValueTable:
    """V(q): the expected time to finish the current task iteration from progress q.

    An iteration ends when every component has visited its acceptance set, so the
    value is kept per (q, components still *pending* in this iteration). It starts
    from the team's list-scheduled finish time (`estimate`: each pending component's
    moves to acceptance times a typical option duration, over ``robots`` robots) and
    is learned online by temporal differences from observed option durations (every
    agent applies the same updates in the same order). `prior` is the summed work,
    which says whether an option brings the iteration's end closer.
    """

    def __init__(self, automaton, typical: float = 30.0, rate: float = 0.3, robots: int = 1):
        self.automaton, self.typical, self.rate = automaton, float(typical), float(rate)
        self.robots = robots
        self.learned: dict = {}
        self.pending: frozenset | None = None     # component indices; None: all
        self._rows: list | None = None
        self._last: tuple = (None, 0.0)           # the last progress valued, and its prior

    def set_pending(self, components) -> None:
        """The components that still have to visit their acceptance set this iteration."""
        pending = frozenset(components)
        if pending != self.pending:
            self.pending, self._rows, self._last = pending, None, (None, 0.0)

    def _table(self) -> list:
        """Per component and state, its moves to acceptance (0 unless pending)."""
        if self._rows is None:
            self._rows = [c.moves() if self.pending is None or i in self.pending
                          else (0.0,) * len(c.states) for i, c in enumerate(self.automaton.components)]
        return self._rows

    def work(self, i: int, s) -> float:
        """The work left on component ``i`` from state ``s`` (0 unless pending): its moves
        to acceptance times the typical option duration."""
        return self.typical * self._table()[i][s]

    def scale(self, q, estimate: float) -> float:
        """How much longer than ``estimate`` (the list-scheduled work of q) the team
        learned it takes to finish from q (1 while nothing is learned)."""
        v = self.learned.get((q, self.pending))
        return 1.0 if v is None or estimate <= 0.0 else min(SCALE_MAX, max(1 / SCALE_MAX, v / estimate))

    def estimate(self, q, pending=_ALL) -> float:
        """The team's finish time from q, all robots free, typical durations (`makespan`)."""
        pending = self.pending if pending is _ALL else pending
        comps = self.automaton.components
        jobs = [self.typical * float(c.moves_to_accept(s)) for i, (c, s) in enumerate(zip(comps, q))
                if pending is None or i in pending]
        return makespan([0.0] * max(1, self.robots), [w for w in jobs if w > 0.0])

    def prior(self, q) -> float:
        """The summed work of q: each pending component's moves times the typical duration."""
        if q is not self._last[0]:
            self._last = (q, self.typical * sum(map(tuple.__getitem__, self._table(), q)))
        return self._last[1]

    def moved(self, q, changes, nq) -> float:
        """V(nq) for nq = q with ``changes`` ((i, s') pairs): the prior is updated, not summed
        (``nq`` may be None while nothing is learned yet)."""
        v = self.learned.get((nq, self.pending)) if nq is not None else None
        if v is not None:
            return v
        rows = self._table()
        return self.prior(q) + self.typical * sum(rows[i][s] - rows[i][q[i]] for i, s in changes)

    def __call__(self, q) -> float:
        v = self.learned.get((q, self.pending))
        return self.estimate(q) if v is None else v

    def update(self, q, pending, duration: float, q_next, completed: bool) -> float:
        """TD(0) for (q, pending then) towards ``duration + V(q_next)`` (pending now), or
        just ``duration`` if an iteration ended meanwhile."""
        key = (q, None if pending is None else frozenset(pending))
        v = self.learned.get(key)
        if v is None:
            v = self.estimate(q, key[1])
        target = float(duration) + (0.0 if completed else self(q_next))
        self.learned[key] = v + self.rate * (target - v)
        return self.learned[key]
