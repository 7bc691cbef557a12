"""Planning one option: reach the goal set while staying in the constraint set.

Lexicographic objective (paper section 6.1): first the maximal probability of reaching
a goal state without leaving the constraint set, then, among the policies attaining it,
the minimal expected duration until the option ends. One solve serves every start
state (`solve` returns a `Solution`; a bid reads its values at the robot's state), and
it runs on the option's own variables only: the MDP's states are grouped by the
variables that the goal, the constraint and the actions able to change them depend on
(`CompiledMDP.depends`), which is exact, so the cost grows with the option and not with
every station's status in the robot's model. On those groups:

1. value iteration from below for the maximal reach probability, to ``TOLERANCE``; it
   runs until the set of states with a positive value stops growing, so the states
   with no path to the goal are found exactly and end the option as dead ends; where
   it has not settled after ``REACH_SWEEPS`` (a loop of several steps that may reach
   the goal), policy iteration from a nearly greedy policy that steps toward the goal;
2. among the probability-optimal actions, value iteration on expected durations (a
   stochastic shortest path; every action takes time) and its greedy policy, then
   policy iteration from it where that has not settled after ``TIME_SWEEPS`` (or from
   a proper policy when the greedy one is not);
3. the success probability and expected duration of every state under the final
   policy: summed along its chain, each self-loop divided out, where that is acyclic
   (the chains of nearly deterministic models mostly are), else from one
   factorization; the outcomes from one start (`Solution.at`) from the expected visits
   (paper section 4) on the chain that start reaches in the full MDP, found likewise
   by moving the start's mass along it.

Both iterations run with each row's self-loop divided out (a failed action that leaves
the state as it was: same fixed points, no sweeps spent on retries), and the options
one bid asks for are solved together (`solve_many`), as one stacked system.
"""

from __future__ import annotations

import copy
import hashlib
from dataclasses import dataclass, replace
from itertools import accumulate

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import shortest_path
from scipy.sparse.linalg import splu

from skillweave.memo import lazy
from skillweave.policy.mdp import CompiledMDP, scipy_index, spans

TOLERANCE = 1e-10  # on reach probabilities; actions within it of the best count as optimal
MAX_SWEEPS = 100_000
REACH_SWEEPS = 24  # value iteration on reach probabilities; beyond, policy iteration takes over
NEAR_GREEDY = 1e-6  # relative: the rows policy iteration on reach probabilities may start from
MAX_IMPROVEMENTS = 1_000
TIME_SWEEPS = 24  # value iteration on durations; beyond, policy iteration takes over
DURATION_TOLERANCE = 1e-10  # relative
STAY_FLOOR = 1e-12  # a row that leaves its state with less probability only stays
OUTCOME_FLOOR = 1e-12  # absorbing states reached with less probability are left out
GRID_ROWS = 4096  # `_Grid`s of more rows take their products from scipy's CSR loop
SERIES_TERMS = 64  # terms of `_series` before a chain counts as cyclic
DENSE_CHAIN = 64  # chains up to this many states are solved densely (larger dense solves
# go multithreaded in BLAS, which a shared machine punishes; sparse LU does not)


@dataclass(frozen=True, eq=False)
class Option:
    """A planned policy and what it is worth from ``start``."""

    policy: np.ndarray  # per MDP state: the action to take, -1 where the option does not act
    expected_duration: float
    success_probability: float
    outcomes: list[tuple[float, int]]  # (probability, absorbing state) reached
    goal: tuple
    constraint: tuple
    start: int
    digest: str = ""  # of the MDP it was planned for

    def action(self, state: int) -> int:
        return int(self.policy[state])


class Solution:
    """One option solved for every state of its MDP.

    Held per class of the projection onto ``variables`` (``policy``, ``success`` and
    ``duration`` of each class); the properties give them per MDP state. Where the
    option cannot start (outside the constraint set, no path to the goal) success is 0
    and duration infinite; in the goal both are trivial (1 and 0).
    """

    def __init__(self, mdp: CompiledMDP, goal, constraint, variables: tuple[str, ...],
                 policy: np.ndarray, success: np.ndarray, duration: np.ndarray,
                 planned: tuple | None = None):
        self.mdp, self.goal, self.constraint, self.variables = mdp, goal, constraint, tuple(variables)
        self.digest = mdp.digest
        self.projection = mdp.projection(self.variables)
        size = self.projection.size
        if not (policy.shape == success.shape == duration.shape == (size,)):
            raise ValueError(f"a solution over {size} classes needs arrays of that length")
        self.class_policy, self.class_success, self.class_duration = policy, success, duration
        self._options: dict[int, Option | None] = {}  # per start; at most one per state
        # per start, the option as first asked of this solution or of one it was `posed`
        # from or as (the same figures: the conditions only differ); and the goal it was
        # planned for, whose states its outcomes are counted in (that goal's mask is
        # memoized when it is keyed, where a posed goal is often written otherwise)
        self._planned: dict[int, Option | None]
        self._planned, self._planned_goal = ({}, goal) if planned is None else planned

    @lazy
    def policy(self) -> np.ndarray:
        return self.class_policy[self.projection.index]

    @lazy
    def success(self) -> np.ndarray:
        return self.class_success[self.projection.index]

    @lazy
    def duration(self) -> np.ndarray:
        return self.class_duration[self.projection.index]

    def posed(self, goal, constraint) -> "Solution":
        """This solution for an option with the same key (`option_key`) posed by other
        conditions: the same figures, its options carry the conditions asked for (the
        executor tests them)."""
        if (goal, constraint) == (self.goal, self.constraint):
            return self
        return Solution(self.mdp, goal, constraint, self.variables, self.class_policy,
                        self.class_success, self.class_duration, (self._planned, self._planned_goal))

    def can_start(self, state: int) -> bool:
        """The option reaches its goal from ``state`` with positive probability."""
        return bool(self.class_success[self.projection.index[state]] > 0.0)

    def at(self, start: int) -> Option | None:
        """The option from ``start``, with its outcomes; ``None`` if it cannot start there."""
        start = int(start)
        if start not in self._options:
            if start not in self._planned:
                self._planned[start] = self._option(start)
            found = self._planned[start]
            if found is not None and not (found.goal is self.goal and found.constraint is self.constraint):
                found = replace(found, outcomes=list(found.outcomes), goal=self.goal, constraint=self.constraint)
            self._options[start] = found
        return self._options[start]

    def _option(self, start: int) -> Option | None:
        mdp = self.mdp
        in_goal = mdp.mask(self._planned_goal)
        if in_goal[start]:
            idle = np.full(mdp.n_states, -1, dtype=_policy_dtype(len(mdp.actions)))
            return Option(idle, 0.0, 1.0, [(1.0, start)], self.goal, self.constraint, start, self.digest)
        if not self.can_start(start):
            return None
        found = _flow(mdp, self.policy, start)
        absorbed, duration = _by_visits(mdp, self.policy, start) if found is None else found
        success = float(sum(p for s, p in absorbed.items() if in_goal[s]))
        outcomes = [(p, s) for s, p in sorted(absorbed.items()) if p > OUTCOME_FLOOR]
        return Option(self.policy, duration, success, outcomes, self.goal, self.constraint, start, self.digest)

    @property
    def nbytes(self) -> int:
        return int(self.class_policy.nbytes + self.class_success.nbytes + self.class_duration.nbytes)


def option_key(mdp: CompiledMDP, goal, constraint) -> str:
    """The cache key of an option: its MDP's content, the states of its goal set and
    the states it acts in -- those of the constraint set, outside the goal, from which
    a path inside the constraint set reaches the goal. No start. Everywhere else the
    option ends at once (violation or dead end), so every solution is a function of
    these two sets: conditions written differently, or constraint sets that differ only
    in dead ends, are the same option."""
    in_goal = mdp.mask(goal)
    h = hashlib.sha256(mdp.digest.encode())
    h.update(b"goal, acting")
    for states in (in_goal, mdp.acting(goal, constraint)):
        h.update(np.packbits(states).tobytes())
    return h.hexdigest()


def solve(mdp: CompiledMDP, goal, constraint, cache=None, blocked: frozenset = frozenset(),
          project: bool = True) -> Solution:
    """The option for every state of ``mdp``.

    ``blocked`` holds (state, action) pairs not to use (actions that just failed there);
    such solutions are planned on the whole MDP and not cached. ``project=False``
    plans on the whole MDP too (the reference the projection is tested against). An
    MDP too large to enumerate (`regions.OpenMDP`) plans its options itself.
    """
    if not isinstance(mdp, CompiledMDP):
        return mdp.solve(goal, constraint, blocked)
    if cache is None or blocked or not project:
        return solve_stacked(mdp, [(goal, constraint, blocked, project and not blocked, None)])[0]
    return solve_many(mdp, [(goal, constraint)], cache)[0]


def solve_many(mdp: CompiledMDP, conditions, cache=None) -> list[Solution]:
    """`solve` for several options of one MDP, ``(goal, constraint)`` each: those not
    in ``cache`` are solved together, as one stacked system (one value iteration over
    all their rows, one pass over all their chains), since on small models a solve
    costs its library calls rather than its arithmetic. Each solution is the one
    `solve` gives alone: the options' rows do not mix, each stops iterating at its own
    tolerance. Lookups and stores are those of solving one after another."""
    conditions = list(conditions)
    if not isinstance(mdp, CompiledMDP):
        return [mdp.solve(g, c, frozenset()) for g, c in conditions]
    if cache is None:
        return solve_stacked(mdp, [(g, c, frozenset(), True, None) for g, c in conditions])
    mdp.acting_many(conditions)  # what each key holds, found in one search
    keys = [option_key(mdp, g, c) for g, c in conditions]
    out: list = [None] * len(conditions)
    first: dict[str, int] = {}  # key -> the condition solved for it
    for i, key in enumerate(keys):
        if key in first:
            continue
        found = cache.lookup(key, mdp)
        if found is None:
            first[key] = i
        else:
            out[i] = found.posed(*conditions[i])
    todo = list(first.values())
    tasks = [(*conditions[i], frozenset(), True, mdp.acting(*conditions[i])) for i in todo]  # as keyed
    for i, solution in zip(todo, solve_stacked(mdp, tasks)):
        cache.store(keys[i], solution)
        out[i] = solution
    for i, key in enumerate(keys):
        if out[i] is None:  # a key met twice: found now, as it would be one after another
            out[i] = cache.lookup(key, mdp).posed(*conditions[i])
    return out


def plan(mdp: CompiledMDP, start: int, goal, constraint, cache=None,
         blocked: frozenset = frozenset()) -> Option | None:
    """The best option from ``start``, or ``None`` if the goal cannot be reached
    (the per-start view of `solve`)."""
    return solve(mdp, goal, constraint, cache, blocked).at(start)


def propositions(condition) -> frozenset[str]:
    return frozenset(p for dnf in condition for cube in dnf for p, _ in cube)


@dataclass(frozen=True, eq=False)
class _Problem:
    """One option to solve: its classes (``projection`` onto ``names``), which of them
    are goal and transient, and the rows (choices) it may use."""

    goal: tuple
    constraint: tuple
    names: tuple[str, ...]
    projection: object
    goal_l: np.ndarray
    trans_l: np.ndarray
    rows: np.ndarray


def solve_stacked(mdp: CompiledMDP, tasks) -> list[Solution]:
    """Solutions of ``(goal, constraint, blocked, project, acting)`` tasks (`_pose`), the
    nontrivial ones solved stacked (`_Stack`)."""
    out: list = [None] * len(tasks)
    problems = []
    for i, task in enumerate(tasks):
        posed = _pose(mdp, *task)
        if isinstance(posed, Solution):
            out[i] = posed
        else:
            problems.append((i, posed))
    if problems:
        figures = _Stack(mdp, [p for _, p in problems]).solve()
        for (i, p), (policy, success, duration) in zip(problems, figures):
            out[i] = Solution(mdp, p.goal, p.constraint, p.names, policy, success, duration)
    return out


def _pose(mdp: CompiledMDP, goal, constraint, blocked, project: bool, acting=None):
    """The option as a `_Problem`, or its `Solution` when that is trivial (no transient
    state, no goal state, no row to use). ``acting``, where known (`CompiledMDP.acting`,
    which the cache key computes): the states with a path to the goal inside the
    constraint; the others' rows are left out, as their values stay 0 in every iteration
    (no row of theirs reaches a class with a positive one), so the figures are the same."""
    in_goal, inside = mdp.mask(goal), mdp.mask(constraint)
    names, usable = mdp.variable_names, None
    if project:
        names, usable = mdp.depends(propositions((*goal, *constraint)))
    proj, goal_l, trans_l = _classes_of(mdp, names, in_goal, inside)
    if usable is not None and not _resets_harmless(proj, trans_l):  # then on every variable
        names, usable = mdp.variable_names, None
        proj, goal_l, trans_l = _classes_of(mdp, names, in_goal, inside)
    reps = proj.representative
    if np.count_nonzero(trans_l) and np.count_nonzero(goal_l):  # (C calls; .any() is not)
        # the choices of the transient classes (their representatives' rows), but for
        # the actions the option cannot use and the blocked ones; all values are >= 0,
        # so a row left out counts as 0 for the maximum and +inf for the minimum
        allowed = (trans_l if acting is None else acting[reps])[proj.row_state]
        if usable is not None:
            allowed &= usable[proj.row_action]
        if blocked:
            width = len(mdp.actions)
            codes = np.array([s * width + a for s, a in blocked], dtype=np.int64)
            allowed &= ~np.isin(reps[proj.row_state] * width + proj.row_action, codes)
        rows = allowed.nonzero()[0]
        if rows.size:
            return _Problem(goal, constraint, names, proj, goal_l, trans_l, rows)
    policy = np.full(proj.size, -1, dtype=_policy_dtype(len(mdp.actions)))
    return Solution(mdp, goal, constraint, names, policy, goal_l.astype(float),
                    np.where(goal_l, 0.0, np.inf))


def _classes_of(mdp: CompiledMDP, names, in_goal: np.ndarray, inside: np.ndarray):
    """The projection onto ``names``, and per class whether it is a goal one and whether
    a transient one (inside the constraint, not a goal)."""
    proj = mdp.projection(names)
    goal_l = in_goal[proj.representative]
    return proj, goal_l, inside[proj.representative] & ~goal_l


def _improving(todo: np.ndarray, owner: np.ndarray, better: np.ndarray) -> np.ndarray:
    """``todo`` left with the options some of whose classes (``owner`` per class) found
    a ``better`` row: policy iteration goes on for those only."""
    changed = np.zeros(todo.size, dtype=bool)
    changed[owner[better]] = True
    return todo & changed


class _Stack:
    """Several options of one MDP solved as one system: their classes side by side
    (option j's class c is ``offset[j] + c``), the rows each may use one after another,
    so no row of one option reads another's classes. A sweep updates every option with
    the same few library calls, and an option whose iteration has settled is no longer
    updated: its figures are those of solving it alone."""

    def __init__(self, mdp: CompiledMDP, problems: list[_Problem]):
        self.mdp, self.problems = mdp, problems
        counts = [p.rows.size for p in problems]
        # (running sums of lists in Python: np.cumsum converts a list by a slow path)
        self.sizes = np.array([p.projection.size for p in problems], dtype=np.int64)
        self.offset = np.array([0, *accumulate(self.sizes.tolist())], dtype=np.int64)
        self.row_offset = np.array([0, *accumulate(counts)], dtype=np.int64)
        # the options' projections (often shared) one after another, as one: each
        # option's rows are then gathered from it by the same few calls
        projections = list({id(p.projection): p.projection for p in problems}.values())
        matrices = [q.matrix for q in projections]
        first_row = dict(zip(map(id, projections), accumulate([0] + [m.shape[0] for m in matrices])))
        first_entry = np.array([0, *accumulate(int(m.indptr[-1]) for m in matrices)], dtype=np.int64)
        indptr = np.concatenate([m.indptr[:-1] + e for m, e in zip(matrices, first_entry)] + [first_entry[-1:]])
        rows = np.concatenate([p.rows + first_row[id(p.projection)] for p in problems])
        lo = indptr[rows]
        width = indptr[rows + 1] - lo
        at = spans(lo, width)
        shift = self.offset[:-1].repeat(counts)  # per stacked row, its option's first class
        self.row = np.arange(rows.size).repeat(width)
        self.col = np.concatenate([m.indices for m in matrices])[at] + shift[self.row]
        self.value = np.concatenate([m.data for m in matrices])[at]
        self.entries = _Rows(self.row, self.col, self.value, rows.size)  # every stacked row
        self.state = np.concatenate([q.row_state for q in projections])[rows] + shift
        self.duration = np.concatenate([q.row_duration for q in projections])[rows]
        self.action = np.concatenate([q.row_action for q in projections])[rows]
        self.goal = np.concatenate([p.goal_l for p in problems])
        self.trans = np.concatenate([p.trans_l for p in problems])

    def solve(self) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Per option, its (policy, success, duration) per class."""
        first = self.offset[:-1]
        # 1. maximal reach probability by value iteration from below; it also finds the
        # states with no path to the goal: they stay at 0 once the positive set stops growing
        loopless, scale = self._loopless()
        x = self.goal.astype(float)
        grid = _Grid(loopless, self.state, x.size)
        settled = _reach(grid, x, first, REACH_SWEEPS)
        live = self.trans & (x > 0.0)  # the rest end the option: goal, violation or dead end
        if not settled.all():
            self._exact_reach(grid, x, live, settled)
        optimal = (live[self.state] & (self.entries @ x >= x[self.state] - TOLERANCE)).nonzero()[0]

        # 2. minimal expected duration among those rows: value iteration, then the exact
        # figures of its greedy policy (proper, as every action takes time); policy
        # iteration on an option's optimal rows alone where that does not settle
        pick, settled = _fastest(grid.restricted(optimal), self.duration[optimal] * scale[optimal],
                                 first, x.size)
        figures = self._figures(optimal[pick], live)
        pick = self._improve(optimal, pick, live, figures, settled)
        chosen = optimal[pick]

        # 3. every state's figures from the final policy's chain, for all options at once
        # (each solution holds its slice of the stacked arrays)
        policy = np.full(live.size, -1, dtype=_policy_dtype(len(self.mdp.actions)))
        policy[live] = self.action[chosen]
        success, duration = self.goal.astype(float), np.where(self.goal, 0.0, np.inf)
        bounds = self.offset.tolist()
        solved = [f is not None for f in figures]
        if any(solved):
            mask = live if all(solved) else live & np.array(solved).repeat(self.sizes)
            success[mask] = np.concatenate([f[0] for f in figures if f is not None])
            duration[mask] = np.concatenate([f[1] for f in figures if f is not None])
        out = []
        for j, p in enumerate(self.problems):
            part = slice(bounds[j], bounds[j + 1])
            if not solved[j] and live[part].any():  # its greedy chain loops: policy iteration
                mine = optimal[(optimal >= self.row_offset[j]) & (optimal < self.row_offset[j + 1])]
                policy_rows, found = _improved(p, p.rows[mine - self.row_offset[j]], live[part])
                policy[part][live[part]] = p.projection.row_action[policy_rows]
                success[part][live[part]], duration[part][live[part]] = found
            out.append((policy[part], success[part], duration[part]))
        return out

    def _exact_reach(self, grid: "_Grid", x: np.ndarray, live: np.ndarray,
                     settled: np.ndarray) -> None:
        """The reach probabilities of the options whose iteration did not settle, in
        ``x``: policy iteration from the rows greedy in ``x`` (it settles slowly where a
        loop of several steps may reach the goal, as checking a station until it is
        busy), each step taking a row that reaches the goal more surely under the exact
        figures of the present ones. From a policy that reaches the goal from every live
        class a step keeps one, so it ends at the least fixed point, the optimum. An
        option whose greedy rows loop without end iterates on values instead."""
        live_classes, owner, bounds = self._groups(live)
        rows = live[self.state].nonzero()[0]
        acting, starts = _segments(self.state[rows])  # acting == live_classes
        mine = self.entries.rows(rows)
        todo = ~settled
        pick, lost = self._toward_goal(rows, mine @ x, starts, live_classes, owner)
        todo &= ~lost
        if lost.any():
            _reach(grid, x, self.offset[:-1], active=lost & ~settled)
        for _ in range(MAX_IMPROVEMENTS):
            if not todo.any():
                break
            lost = np.zeros(todo.size, dtype=bool)
            found = self._figures(rows[pick[todo[owner]]], live & todo.repeat(self.sizes))
            for j in np.flatnonzero(todo):
                y = None if found[j] is None else found[j][0]
                if y is None or not (y > 0.0).all():  # a loop that never ends the option
                    lost[j], todo[j] = True, False
                else:
                    x[live_classes[bounds[j]:bounds[j + 1]]] = y
            if lost.any():
                _reach(grid, x, self.offset[:-1], active=lost)
            if not todo.any():
                break
            value = mine @ x
            best = _argmax_rows(value, starts)
            better = todo[owner] & (value[best] > value[pick] + TOLERANCE * 1e-2)
            todo = _improving(todo, owner, better)
            if not todo.any():
                break
            pick = np.where(better, best, pick)

    def _groups(self, live: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The ``live`` classes, the option each is of, and where each option's begin
        among them."""
        live_classes = live.nonzero()[0]
        return (live_classes, self.offset.searchsorted(live_classes, side="right") - 1,
                live_classes.searchsorted(self.offset))

    def _toward_goal(self, rows: np.ndarray, value: np.ndarray, starts: np.ndarray,
                     live_classes: np.ndarray, owner: np.ndarray):
        """Per live class one of ``rows`` (a position) that is nearly greedy in ``value``
        and steps closer to the goal along such rows, so the policy reaches the goal
        from every live class (greedy rows alone tie in loops: where reaching is as
        sure from two states, each may point to the other); and per option whether
        some class has no such row."""
        best = np.repeat(np.maximum.reduceat(value, starts), np.diff(starts, append=value.size))
        near = ((value > 0.0) & (value >= best * (1.0 - NEAR_GREEDY))).nonzero()[0]
        kept = self.entries.rows(rows[near])
        M = sp.csr_matrix((kept.value, (kept.row, kept.col)), shape=(near.size, self.goal.size))
        choice = _proper_policy(M, self.state[rows[near]], self.goal, self.goal.size)[live_classes]
        lost = np.zeros(self.offset.size - 1, dtype=bool)
        lost[owner[choice < 0]] = True
        return near[np.maximum(choice, 0)], lost

    def _improve(self, optimal: np.ndarray, pick: np.ndarray, live: np.ndarray,
                 figures: list, settled: np.ndarray) -> np.ndarray:
        """Policy iteration on the rows ``optimal`` of the stack from the greedy ones
        ``pick`` (positions in ``optimal``, one per live class) for the options whose iteration on durations did not settle but
        whose greedy chain is proper: each step takes, per class, a row that is faster
        under the present figures, until none is; it stays proper (every action takes
        time), so it ends at the optimum. ``figures`` are updated in place."""
        todo = ~settled & np.array([f is not None for f in figures])
        if not todo.any():
            return pick
        rows = self.entries.rows(optimal)
        live_classes, owner, bounds = self._groups(live)
        _, starts = _segments(self.state[optimal])
        dur = self.duration[optimal]
        for _ in range(MAX_IMPROVEMENTS):
            if not todo.any():
                break
            t = np.zeros(live.size)
            for j in np.flatnonzero(todo):
                t[live_classes[bounds[j]:bounds[j + 1]]] = figures[j][1]
            cost = dur + rows @ t
            best = _argmin_rows(cost, starts)
            better = todo[owner] & (cost[pick] > cost[best] + 1e-9 * np.maximum(1.0, np.abs(cost[best])))
            todo = _improving(todo, owner, better)
            if not todo.any():
                break
            pick = np.where(better, best, pick)
            mine = todo[owner]
            found = self._figures(optimal[pick[mine]], live & todo.repeat(self.sizes))
            for j in np.flatnonzero(todo):
                figures[j] = found[j]
                todo[j] = found[j] is not None
        return pick

    def _loopless(self) -> tuple["_Rows", np.ndarray]:
        """The rows without their self-loops, and per row the factor ``1 / (1 - p)`` by
        which that scales the rest (``p`` the row's probability of staying put; inf for a
        row that only stays). A row's value ``v = p v + r`` is ``r / (1 - p)`` at the
        fixed point, for reach probabilities and durations alike, so both iterations
        have the same fixed points and optimal rows, but a retry (a failure that leaves
        the state as it was) costs no sweeps: they settle in about as many sweeps as the
        longest path of the policy has steps."""
        stay = self.col == self.state[self.row]
        p = np.bincount(self.row[stay], weights=self.value[stay], minlength=self.state.size)
        left = 1.0 - p
        scale = np.divide(1.0, left, out=np.full(left.size, np.inf), where=left > STAY_FLOOR)
        keep = ~stay & np.isfinite(scale[self.row])
        row = self.row[keep]
        return _Rows(row, self.col[keep], self.value[keep] * scale[row], self.state.size), scale

    def _figures(self, chosen: np.ndarray, live: np.ndarray) -> list:
        """Per option, the success probability and expected duration of its ``live``
        classes under the rows ``chosen`` (one per live class, in order), from one
        `_absorption` for all; None for an option not in ``live`` or whose chain is
        singular (a loop that never ends it)."""
        bounds = live.nonzero()[0].searchsorted(self.offset)  # live classes per option
        if not chosen.size:
            return [None] * len(self.problems)
        chain = self.entries.rows(chosen)
        x = _absorption(chain, live, self.goal, self.duration[chosen])
        if x is None:  # some option's chain is singular: find which, one by one
            x = np.full((chosen.size, 2), np.nan)
            for j in range(len(self.problems)):
                lo, hi = bounds[j], bounds[j + 1]
                if hi > lo:
                    part = self.entries.rows(chosen[lo:hi])
                    mask = np.zeros(live.size, dtype=bool)
                    mask[self.offset[j]:self.offset[j + 1]] = live[self.offset[j]:self.offset[j + 1]]
                    found = _absorption(part, mask, self.goal, self.duration[chosen[lo:hi]])
                    if found is not None:
                        x[lo:hi] = found
        success, times = x[:, 0].clip(0.0, 1.0), x[:, 1]
        # per option at once: whether some duration is not finite or negative
        bad = np.concatenate(([0], (~(np.isfinite(times) & (times >= 0.0))).cumsum()))
        out = []
        for lo, hi in zip(bounds[:-1].tolist(), bounds[1:].tolist()):
            out.append(None if hi == lo or bad[hi] > bad[lo] else (success[lo:hi], times[lo:hi]))
        return out


def _reach(grid: "_Grid", x: np.ndarray, first: np.ndarray,
           sweeps: int = MAX_SWEEPS, active: np.ndarray | None = None) -> np.ndarray:
    """Value iteration from below for the maximal reach probability of the stacked
    options over the rows of ``grid`` (classes from ``first[j]`` on are option j's;
    ``x`` holds the goal's 1s), in place, for the ``active`` options (default all).
    Each stops once its change is below tolerance and its positive set has stopped
    growing, or after ``sweeps`` once that set has stopped growing (it never grows
    again then: the states with a path to the goal are found exactly). Per option,
    whether its values settled."""
    acting = grid.states
    owner = first.searchsorted(acting, side="right") - 1
    bounds = acting.searchsorted(first)  # every option acts somewhere
    active = np.ones(first.size, dtype=bool) if active is None else active.copy()
    settled = ~active
    everyone = bool(np.logical_and.reduce(active))
    was = x[acting]
    for sweep in range(MAX_SWEEPS):
        best = grid.most(x)
        step = np.abs(best - was)
        last = sweep + 1 >= sweeps
        if everyone:
            x[acting] = best
            if not last:
                moved = np.count_nonzero(step)
                if not _small_steps(step, TOLERANCE * 1e-2, moved):
                    if moved:
                        was = best
                        continue
                    return np.ones(first.size, dtype=bool)
        else:
            moving = active[owner]
            x[acting[moving]] = best[moving]
        grown = np.logical_or.reduceat((best > 0.0) & (was <= 0.0), bounds)
        done = active & (np.maximum.reduceat(step, bounds) < TOLERANCE * 1e-2) & ~grown
        settled |= done
        active &= ~done & ~(last & ~grown)
        if not np.count_nonzero(active):
            break
        everyone = bool(np.logical_and.reduce(active))
        was = x[acting]
    return settled


def _small_steps(step: np.ndarray, limit: float, moved: int) -> bool:
    """Some value moved, by at most ``limit`` (``moved`` of the ``step`` are not 0).
    While no option has stopped and none did, a sweep needs no test per option: one
    whose values did not move at all is at its fixed point, where more sweeps leave it
    (its rows read its classes only), so it may stop later with the same figures;
    every other one moved by more. (Counts are C calls; ``.any()`` is not.)"""
    return np.count_nonzero(step <= limit) > step.size - moved


def _fastest(grid: "_Grid", dur: np.ndarray, first: np.ndarray, size: int):
    """Per state of the rows of ``grid`` (``dur`` each), the row of least expected
    duration among them, by value iteration (positions in its rows), and per option
    whether that settled."""
    live = grid.states
    bounds = live.searchsorted(first)
    owner = first.searchsorted(live, side="right") - 1
    active = np.bincount(owner, minlength=first.size) > 0  # the options with a live state
    if not np.count_nonzero(active):
        return np.zeros(0, dtype=np.int64), np.ones(first.size, dtype=bool)
    acts = active.nonzero()[0]
    everyone = acts.size == first.size
    t = np.zeros(size)
    was = np.zeros(live.size)  # t[live]
    cost = grid.spread(dur, np.inf)
    for sweep in range(TIME_SWEEPS):
        best = grid.least(cost, t)
        step = np.abs(best - was)
        if everyone:
            t[live] = best
            # the tolerance of the option with the longest durations bounds every one's
            # (t is 0 but where it is best)
            if sweep + 1 < TIME_SWEEPS:
                moved = np.count_nonzero(step)
                if not _small_steps(step, DURATION_TOLERANCE * max(1.0, float(np.maximum.reduce(best))), moved):
                    if moved:
                        was = best
                        continue
                    return grid.argleast(cost, t), np.ones(first.size, dtype=bool)
        else:
            moving = active[owner]
            t[live[moving]] = best[moving]
        change = np.maximum.reduceat(step, bounds[acts])
        top = np.maximum.reduceat(t, first)[acts]
        active[acts[change <= DURATION_TOLERANCE * np.maximum(1.0, top)]] = False
        if not np.count_nonzero(active):
            break
        everyone = bool(np.logical_and.reduce(active))
        was = t[live]
    return grid.argleast(cost, t), ~active


def _absorption(chain: "_Rows", live: np.ndarray, goal: np.ndarray, dur: np.ndarray):
    """Probability of ending in the goal and expected time to the end from each live
    class (rows of ``chain``, one per live class in order): by `_series` where the chain
    is acyclic, else by one sparse LU of ``I - Q``; None if that is singular."""
    n = chain.size
    r, c, p = chain.row, chain.col, chain.value
    into_goal = np.bincount(r, weights=p * goal[c], minlength=n)
    inner = live[c]
    rows, cols, values = r[inner], (live.cumsum() - 1)[c[inner]], p[inner]
    b = np.empty((2, n))  # by column: cheaper to build than with column_stack
    b[0], b[1] = into_goal, dur
    x = _series(n, rows, cols, values, b)
    if x is not None:
        return x
    try:
        return splu(_csc(n, rows, cols, -values)).solve(b.T)
    except RuntimeError:
        return None


def _series(n: int, rows: np.ndarray, cols: np.ndarray, values: np.ndarray, b: np.ndarray):
    """``(I - Q)^-1 b`` (``b`` given by column, the result by row) for ``Q`` given by
    its entries, as the series ``sum_k W^k b'`` with each row's self-loop divided out
    (``W = D^-1 Q'``, ``b' = D^-1 b``, ``D`` the probabilities of leaving): on an
    acyclic chain its terms vanish exactly after the longest path's steps, with no
    factorization (most chains here are nearly deterministic and acyclic). None where
    they do not within ``SERIES_TERMS``, or a row only stays or the sum is not finite.

    ``b``'s last column is positive in every row (durations), so that column of term
    k is positive exactly in the rows with a path of k steps: a set that shrinks from
    term to term until it is empty (acyclic) or stays as it is, which it then does for
    ever (the rows with a path into a cycle)."""
    stay = rows == cols
    left = 1.0 - np.bincount(rows[stay], weights=values[stay], minlength=n)
    if np.count_nonzero(left <= 0.0):  # (count_nonzero: a C call, .any() and .min() are not)
        return None
    keep = ~stay
    r, c, k = rows[keep], cols[keep], b.shape[0]
    # the columns one after another in one flat vector: one product serves them all
    shift = np.arange(0, k * n, n)[:, None]
    out, into = (r + shift).ravel(), (c + shift).ravel()
    w = np.concatenate([values[keep] / left[r]] * k)
    term = (b / left).ravel()
    x, paths = term.copy(), n
    for _ in range(min(n, SERIES_TERMS)):
        term = np.bincount(out, weights=w * term[into], minlength=k * n)
        longer = np.count_nonzero(term[(k - 1) * n:])  # rows with a path one step longer
        if not longer:
            return x.reshape(k, n).T if np.count_nonzero(np.isfinite(x)) == x.size else None
        if longer == paths:  # a cycle
            return None
        x += term
        paths = longer
    return None


def _csc(n: int, rows: np.ndarray, cols: np.ndarray, values: np.ndarray) -> sp.csc_matrix:
    """``I + (rows, cols, values)`` as a canonical CSC matrix (by column, then row, each
    entry once), built in numpy: scipy's conversion from triplets costs several times
    as much on these small chains, and gives the same arrays."""
    diagonal = np.arange(n)
    rows, cols = np.concatenate((diagonal, rows)), np.concatenate((diagonal, cols))
    values = np.concatenate((np.ones(n), values))
    order = np.lexsort((rows, cols))
    rows, cols, values = rows[order], cols[order], values[order]
    new = np.ones(rows.size, dtype=bool)
    new[1:] = (rows[1:] != rows[:-1]) | (cols[1:] != cols[:-1])
    if not new.all():  # a self-loop on the diagonal (at most two entries: the sum is exact)
        values, rows, cols = np.add.reduceat(values, np.flatnonzero(new)), rows[new], cols[new]
    index = scipy_index(rows.size)
    return sp.csc_matrix((values, rows.astype(index), np.searchsorted(cols, np.arange(n + 1)).astype(index)),
                         shape=(n, n))


def _improved(p: _Problem, optimal: np.ndarray, live: np.ndarray):
    """Policy iteration on one option's optimal rows (rows of its projection), with the
    figures of its result: for when value iteration does not settle."""
    M, row_state, dur = p.projection.matrix, p.projection.row_state, p.projection.row_duration
    sub_state = row_state[optimal]
    starts = np.flatnonzero(np.diff(np.r_[-1, sub_state]))
    policy_rows = optimal[_improve(M[optimal], sub_state, dur[optimal], starts, live, live.size)]
    chain = _Rows(*_entries(M, policy_rows), policy_rows.size)
    x = _absorption(chain, live, p.goal_l, dur[policy_rows])
    return policy_rows, (np.clip(x[:, 0], 0.0, 1.0), x[:, 1])


class _Rows:
    """Rows of a sparse matrix as (row, column, value) entries, multiplied by vectors in
    plain numpy: on the small models of most options a scipy product costs its call,
    not its arithmetic. Same sums in the same order as scipy's (each row's entries from
    0, left to right)."""

    def __init__(self, row: np.ndarray, col: np.ndarray, value: np.ndarray, size: int):
        self.row, self.col, self.value, self.size = row, col, value, size

    def __matmul__(self, x: np.ndarray) -> np.ndarray:
        return np.bincount(self.row, weights=self.value * x[self.col], minlength=self.size)

    def rows(self, some: np.ndarray) -> "_Rows":
        """Some of these rows (sorted), renumbered from 0."""
        mark = np.zeros(self.size, dtype=bool)
        mark[some] = True
        keep = mark[self.row].nonzero()[0]  # (gathers by position cost less than by mask)
        return _Rows((mark.cumsum() - 1)[self.row[keep]], self.col[keep], self.value[keep], some.size)


class _Grid:
    """Rows sorted by state (`_Rows` over ``size`` classes and the ``state`` of each)
    and, per state, the best of its rows' products with a vector (a sweep).

    The rows are laid out as a (depth, states) grid, the k-th row of every state in
    layer k and the rows a state lacks left empty: a state's best row is then an
    elementwise max or min over the layers (``np.minimum.reduceat`` over hundreds of
    segments of a few rows costs several times as much). The products go straight
    to the grid's slots by ``np.bincount``; beyond ``GRID_ROWS`` rows by scipy's CSR
    loop, which costs less on many entries. Both sum each row's entries from 0, left
    to right, as `_Rows` does: the same floats."""

    def __init__(self, rows: _Rows, state: np.ndarray, size: int):
        self.rows, self.state, self.size = rows, state, size
        self.matrix = self.kept = self.at = None
        new = _new_states(state)
        self.starts = new.nonzero()[0]
        self.states = state[self.starts]
        n, column = self.starts.size, new.cumsum() - 1  # per row, its state's place
        layer = np.arange(state.size) - self.starts[column]  # its place among the state's rows
        self.depth = int(np.maximum.reduce(layer, initial=-1)) + 1
        self.cells = self.depth * n
        self.slot = layer * n + column
        if state.size <= GRID_ROWS:
            self.entry_slot = self.slot[rows.row]
            return
        count = np.bincount(rows.row, minlength=rows.size)
        ptr = np.zeros(self.cells + 1, dtype=np.int64)
        ptr[self.slot + 1] = count
        np.cumsum(ptr, out=ptr)
        # each entry moves by as much as its row: from where the row began to its slot
        move = ptr[self.slot] - (np.cumsum(count) - count)
        where = np.arange(rows.row.size) + move[rows.row]
        index = scipy_index(rows.row.size, size)
        col, value = np.empty(rows.col.size, dtype=index), np.empty_like(rows.value)
        col[where], value[where] = rows.col, rows.value
        ptr = ptr.astype(index)
        self.matrix = sp.csr_matrix((value, col, ptr), shape=(self.cells, size))

    def restricted(self, some: np.ndarray) -> "_Grid":
        """The grid of ``some`` of these rows (sorted), for `least`: one on scipy's
        matrix keeps the others, at the infinite cost `spread` gives them, rather than
        lay out again."""
        if self.matrix is None:
            return _Grid(self.rows.rows(some), self.state[some], self.size)
        out = copy.copy(self)
        out.kept = some
        out.states, out.starts = _segments(self.state[some])
        out.at = self.states.searchsorted(out.states)
        return out

    def _slots(self) -> np.ndarray:
        return self.slot if self.kept is None else self.slot[self.kept]

    def _products(self, x: np.ndarray) -> np.ndarray:
        """Per slot of the grid (by layer), its row's product with ``x`` (0 if empty)."""
        if self.matrix is None:
            return np.bincount(self.entry_slot, weights=self.rows.value * x[self.rows.col],
                               minlength=self.cells)
        return self.matrix @ x

    def spread(self, values: np.ndarray, fill: float) -> np.ndarray:
        """Per-row ``values`` as `least` takes them: on the grid, ``fill`` where a state
        lacks the row (or it is not kept)."""
        out = np.full(self.cells, fill)
        out[self._slots()] = values
        return out

    def most(self, x: np.ndarray) -> np.ndarray:
        """Per state, the greatest product of its rows with ``x`` (>= 0: the grid's
        empty slots give 0, which is no greater); not `restricted`."""
        return np.maximum.reduce(self._products(x).reshape(self.depth, -1), axis=0)

    def least(self, cost: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Per state, the least ``cost`` (`spread` with inf) plus product with ``x``."""
        best = np.minimum.reduce((cost + self._products(x)).reshape(self.depth, -1), axis=0)
        return best if self.at is None else best[self.at]

    def argleast(self, cost: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Per state, its first row (a position among the grid's rows) of least ``cost``
        (`spread` with inf) plus product with ``x``."""
        total = cost + self._products(x)
        if self.kept is None:  # the first least layer: a state's rows come before its empty slots
            return self.starts + total.reshape(self.depth, -1).argmin(axis=0)
        return _argmin_rows(total[self._slots()], self.starts)


def _entries(M: sp.csr_matrix, rows: np.ndarray):
    """The nonzeros of some rows of ``M`` as (position in ``rows``, column, value)."""
    lo, hi = M.indptr[rows], M.indptr[rows + 1]
    counts = hi - lo
    at = spans(lo, counts)
    return np.repeat(np.arange(rows.size), counts), M.indices[at], M.data[at]


def _resets_harmless(proj, acting: np.ndarray) -> bool:
    """The actions left out of a projection reset transient variables among its names
    (a just-unloaded item is forgotten by the next action). Harmless when no class the
    option acts in (``acting``: transient ones) would end it by that reset alone: then
    the reset reaches a state that acts alike, and the left-out actions only cost time."""
    if proj.reset is None:  # no transient variable among the names
        return True
    to, lost = proj.reset
    return not np.count_nonzero(acting & (lost | ~acting[to]))


def _flow(mdp: CompiledMDP, policy: np.ndarray, start: int):
    """Where ``policy`` from ``start`` ends the option (absorbing state -> probability)
    and its expected duration: the start's mass moved along the policy's rows step by
    step, each row's self-loop divided out (a state's expected visits are its inflow
    over its probability of leaving), until none moves, which on an acyclic chain is
    after its longest path's steps. In plain Python over the states met: the chain one
    start reaches is a few states, fewer than a vector op's overhead. None where mass
    still moves after ``SERIES_TERMS`` steps, on a cycle, or a row only stays."""
    rows: dict = {}  # per acting state met: its moves (state, probability), leaving, duration
    absorbed: dict[int, float] = {}
    duration = 0.0
    inflow = {start: 1.0}
    for step in range(SERIES_TERMS):
        if not inflow:
            return absorbed, duration
        if step > len(rows):  # a path of more steps than acting states met: a cycle
            return None
        moved: dict[int, float] = {}
        for s, m in inflow.items():
            a = int(policy[s])
            if a < 0:
                absorbed[s] = absorbed.get(s, 0.0) + m
                continue
            if s not in rows:
                moves, d = _moves(mdp, s, a)
                left = 1.0 - sum(p for t, p in moves if t == s)
                if left <= 0.0:
                    return None
                rows[s] = [(t, p) for t, p in moves if t != s], left, d
            moves, left, d = rows[s]
            visits = m / left
            duration += visits * d
            for t, p in moves:
                moved[t] = moved.get(t, 0.0) + visits * p
        inflow = moved
    return None


def _moves(mdp: CompiledMDP, state: int, action: int) -> tuple[list[tuple[int, float]], float]:
    """The successors ``(state, probability)`` of ``action`` in ``state``, and its
    duration: one row of the chain a policy follows from a start."""
    r = mdp.choice(state, action)
    M = mdp.choice_matrix
    lo, hi = M.indptr[r], M.indptr[r + 1]
    return list(zip(M.indices[lo:hi].tolist(), M.data[lo:hi].tolist())), float(mdp.choice_duration[r])


def _by_visits(mdp: CompiledMDP, policy: np.ndarray, start: int):
    """`_flow` from the expected visits (paper section 4) solved on the chain ``start``
    reaches: for a chain with a cycle."""
    states, chain, durations = _reached(mdp, policy, start)
    absorbing = policy[states] < 0
    visits = _visits(chain, absorbing)
    absorption = chain[~absorbing][:, absorbing].T @ visits[~absorbing]
    return (dict(zip(states[absorbing].tolist(), absorption.tolist())),
            float(visits[~absorbing] @ durations[~absorbing]))


def _reached(mdp: CompiledMDP, policy: np.ndarray, start: int):
    """The states ``policy`` reaches from ``start`` (start first), its chain on them
    (absorbing ones stay put; dense up to ``DENSE_CHAIN`` states) and their durations."""
    order, where, entries, durations = [start], {start: 0}, [], []
    i = 0
    while i < len(order):
        s = order[i]
        a = int(policy[s])
        if a >= 0:
            moves, d = _moves(mdp, s, a)
            durations.append(d)
            for t, p in moves:
                if t not in where:
                    where[t] = len(order)
                    order.append(t)
                entries.append((i, where[t], p))
        else:
            durations.append(0.0)
            entries.append((i, i, 1.0))
        i += 1
    r, c, p = zip(*entries)  # no (row, column) twice: the choice rows are summed
    n = len(order)
    if n <= DENSE_CHAIN:
        chain = np.zeros((n, n))
        chain[r, c] = p
    else:
        chain = sp.csr_matrix((p, (r, c)), shape=(n, n))
    return np.array(order, dtype=np.int64), chain, np.array(durations, dtype=float)


def _visits(chain: np.ndarray, absorbing: np.ndarray) -> np.ndarray:
    """Expected visits of each state from the first one, before absorption (``N^T e_0``)."""
    transient = np.flatnonzero(~absorbing)
    Q = chain[transient][:, transient]
    e0 = np.zeros(transient.size)
    e0[0] = 1.0
    visits = np.zeros(chain.shape[0])
    if isinstance(Q, np.ndarray):
        visits[transient] = np.linalg.solve(np.eye(transient.size) - Q.T, e0)
    else:
        visits[transient] = splu((sp.identity(transient.size, format="csc") - Q.T).tocsc()).solve(e0)
    return visits


def _policy_dtype(n_actions: int):
    return np.int16 if n_actions < 2 ** 15 else np.int32


def _segments(row_state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The states of some rows sorted by state, and where each state's rows begin."""
    starts = _new_states(row_state).nonzero()[0]
    return row_state[starts], starts


def _new_states(row_state: np.ndarray) -> np.ndarray:
    """Per row (sorted by state), whether it is its state's first."""
    new = np.empty(row_state.size, dtype=bool)
    new[:1] = True
    np.not_equal(row_state[1:], row_state[:-1], out=new[1:])
    return new


def _argmax_rows(value: np.ndarray, starts: np.ndarray) -> np.ndarray:
    """Per segment of rows (a state's choices), the first row of greatest value."""
    return _argmin_rows(-value, starts)


def _argmin_rows(cost: np.ndarray, starts: np.ndarray) -> np.ndarray:
    """Per segment of rows (a state's choices), the first row of least cost."""
    best = np.repeat(np.minimum.reduceat(cost, starts), np.diff(starts, append=cost.size))
    index = np.where(cost <= best, np.arange(cost.size), cost.size)
    return np.minimum.reduceat(index, starts)


def _improve(M, row_state, dur, starts, live, k) -> np.ndarray:
    """Policy iteration from a proper policy: exact, for when value iteration is slow."""
    policy_rows = _proper_policy(M, row_state, ~live, k)[live]
    for _ in range(MAX_IMPROVEMENTS):
        cost = dur + M @ _times(M, dur, policy_rows, live, k)
        best_rows = _argmin_rows(cost, starts)
        better = cost[policy_rows] > cost[best_rows] + 1e-9 * np.maximum(1.0, np.abs(cost[best_rows]))
        if not better.any():
            break
        policy_rows = np.where(better, best_rows, policy_rows)
    return policy_rows


def _proper_policy(M: sp.csr_matrix, row_state: np.ndarray, absorbing: np.ndarray, k: int) -> np.ndarray:
    """Per local state a row that ends the option with probability 1: with d(s) the
    fewest steps from s to an absorbing state, each state takes a row that can step to
    a state with smaller d (-1 where there is none)."""
    coo = M.tocoo()
    src = np.concatenate([coo.col, np.full(int(absorbing.sum()), k)])
    dst = np.concatenate([row_state[coo.row], np.flatnonzero(absorbing)])
    g = sp.csr_matrix((np.ones(src.size), (src, dst)), shape=(k + 1, k + 1))
    d = shortest_path(g, method="D", unweighted=True, indices=k)[:k]
    succ = d[M.indices]
    nonempty = np.diff(M.indptr) > 0
    closest = np.full(M.shape[0], np.inf)
    closest[nonempty] = np.minimum.reduceat(succ, M.indptr[:-1][nonempty]) if succ.size else []
    ok = np.flatnonzero(closest < d[row_state])
    choice = np.full(k, -1, dtype=np.int64)
    choice[row_state[ok][::-1]] = ok[::-1]  # the first such row of each state
    choice[absorbing] = -1
    return choice


def _times(M, dur, policy_rows, live, k) -> np.ndarray:
    """Expected time to absorption from every local state under the chosen rows."""
    t = np.zeros(k)
    idx = np.flatnonzero(live)
    chain = M[policy_rows][:, idx]
    A = (sp.identity(idx.size, format="csc") - chain).tocsc()
    t[idx] = splu(A).solve(dur[policy_rows])
    return t
