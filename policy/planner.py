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
   with no path to the goal are found exactly and end the option as dead ends;
2. among the probability-optimal actions, value iteration on expected durations (a
   stochastic shortest path; every action takes time) and its greedy policy, or policy
   iteration from a proper policy when that does not settle;
3. the success probability and expected duration of every state from one
   factorization of the final policy's chain; the outcomes from one start
   (`Solution.at`) from the expected visits (paper section 4) on the chain that start
   reaches in the full MDP.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import shortest_path
from scipy.sparse.linalg import splu

from skillweave.policy.mdp import CompiledMDP

TOLERANCE = 1e-10  # on reach probabilities; actions within it of the best count as optimal
MAX_SWEEPS = 100_000
MAX_IMPROVEMENTS = 1_000
TIME_SWEEPS = 10_000  # value iteration on durations; beyond, policy iteration takes over
DURATION_TOLERANCE = 1e-10  # relative
OUTCOME_FLOOR = 1e-12  # absorbing states reached with less probability are left out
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
                 policy: np.ndarray, success: np.ndarray, duration: np.ndarray):
        self.mdp, self.goal, self.constraint, self.variables = mdp, goal, constraint, tuple(variables)
        self.digest = mdp.digest
        self.projection = mdp.projection(self.variables)
        size = self.projection.size
        if not (policy.shape == success.shape == duration.shape == (size,)):
            raise ValueError(f"a solution over {size} classes needs arrays of that length")
        self.class_policy, self.class_success, self.class_duration = policy, success, duration
        self._options: dict[int, Option | None] = {}  # per start; at most one per state

    @cached_property
    def policy(self) -> np.ndarray:
        return self.class_policy[self.projection.index]

    @cached_property
    def success(self) -> np.ndarray:
        return self.class_success[self.projection.index]

    @cached_property
    def duration(self) -> np.ndarray:
        return self.class_duration[self.projection.index]

    def posed(self, goal, constraint) -> "Solution":
        """This solution for an option with the same key (`option_key`) posed by other
        conditions: the same figures, its options carry the conditions asked for (the
        executor tests them)."""
        if (goal, constraint) == (self.goal, self.constraint):
            return self
        return Solution(self.mdp, goal, constraint, self.variables, self.class_policy,
                        self.class_success, self.class_duration)

    def can_start(self, state: int) -> bool:
        """The option reaches its goal from ``state`` with positive probability."""
        return bool(self.class_success[self.projection.index[state]] > 0.0)

    def at(self, start: int) -> Option | None:
        """The option from ``start``, with its outcomes; ``None`` if it cannot start there."""
        start = int(start)
        if start not in self._options:
            self._options[start] = self._option(start)
        return self._options[start]

    def _option(self, start: int) -> Option | None:
        mdp = self.mdp
        if mdp.mask(self.goal)[start]:
            idle = np.full(mdp.n_states, -1, dtype=_policy_dtype(len(mdp.actions)))
            return Option(idle, 0.0, 1.0, [(1.0, start)], self.goal, self.constraint, start, self.digest)
        if not self.can_start(start):
            return None
        states, chain, durations = _reached(mdp, self.policy, start)
        absorbing = self.policy[states] < 0
        visits = _visits(chain, absorbing)
        absorption = np.zeros(states.size)
        absorption[absorbing] = chain[~absorbing][:, absorbing].T @ visits[~absorbing]
        success = float(absorption[mdp.mask(self.goal)[states]].sum())
        outcomes = [(float(absorption[i]), int(states[i]))
                    for i in np.flatnonzero(absorption > OUTCOME_FLOOR)]
        outcomes.sort(key=lambda x: x[1])
        return Option(self.policy, float(visits[~absorbing] @ durations[~absorbing]), success,
                      outcomes, self.goal, self.constraint, start, self.digest)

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
    key = None
    if cache is not None and not blocked and project:
        key = option_key(mdp, goal, constraint)
        found = cache.lookup(key, mdp)
        if found is not None:
            return found.posed(goal, constraint)
    solution = _solve(mdp, goal, constraint, blocked, project and not blocked)
    if key is not None:
        cache.store(key, solution)
    return solution


def plan(mdp: CompiledMDP, start: int, goal, constraint, cache=None,
         blocked: frozenset = frozenset()) -> Option | None:
    """The best option from ``start``, or ``None`` if the goal cannot be reached
    (the per-start view of `solve`)."""
    return solve(mdp, goal, constraint, cache, blocked).at(start)


def propositions(condition) -> frozenset[str]:
    return frozenset(p for dnf in condition for cube in dnf for p, _ in cube)


def _solve(mdp: CompiledMDP, goal, constraint, blocked, project: bool) -> Solution:
    in_goal, inside = mdp.mask(goal), mdp.mask(constraint)
    names, usable = mdp.variable_names, np.ones(len(mdp.actions), dtype=bool)
    if project:
        wanted, needed = mdp.depends(propositions(goal) | propositions(constraint))
        if _resets_harmless(mdp, wanted, in_goal, inside):
            names, usable = wanted, needed
    proj = mdp.projection(names)
    reps, k = proj.representative, proj.size
    goal_l = in_goal[reps]
    trans_l = inside[reps] & ~goal_l
    policy = np.full(k, -1, dtype=_policy_dtype(len(mdp.actions)))
    success, duration = goal_l.astype(float), np.where(goal_l, 0.0, np.inf)
    if not trans_l.any() or not goal_l.any():
        return Solution(mdp, goal, constraint, names, policy, success, duration)

    # the choices of the transient classes (their representatives' rows), but for
    # the actions the option cannot use and the blocked ones; all values are >= 0, so
    # a row left out counts as 0 for the maximum and +inf for the minimum
    M, row_state, row_action, dur = proj.matrix, proj.row_state, proj.row_action, proj.row_duration
    allowed = usable[row_action] & trans_l[row_state]
    if blocked:
        width = len(mdp.actions)
        codes = np.array([s * width + a for s, a in blocked], dtype=np.int64)
        allowed &= ~np.isin(reps[row_state] * width + row_action, codes)
    # every sweep runs on the allowed rows only (an option acts in few of the states)
    rows = np.flatnonzero(allowed)
    sub, sub_state = _Rows(M, rows), row_state[rows]
    acting, starts = _segments(sub_state)

    # 1. maximal reach probability by value iteration from below; it also finds the
    # states with no path to the goal: they stay at 0 once the positive set stops growing
    x = goal_l.astype(float)
    positive = int(np.count_nonzero(x))
    for _ in range(MAX_SWEEPS):
        best = np.maximum.reduceat(sub @ x, starts) if rows.size else np.zeros(0)
        change = np.max(np.abs(best - x[acting]), initial=0.0)
        x[acting] = best
        grown, positive = np.count_nonzero(x) > positive, int(np.count_nonzero(x))
        if change < TOLERANCE * 1e-2 and not grown:
            break
    live = trans_l & (x > 0.0)  # the rest end the option: goal, violation or dead end
    if not live.any():
        return Solution(mdp, goal, constraint, names, policy, success, duration)
    optimal = rows[live[sub_state] & (sub @ x >= x[sub_state] - TOLERANCE)]

    # 2. minimal expected duration among those rows: value iteration, then the exact
    # figures of its greedy policy (proper, as every action takes time); policy
    # iteration on the optimal rows alone if that does not settle
    policy_rows = _fastest_rows(M, dur, row_state, optimal, k)
    figures = None if policy_rows is None else _figures(M, dur, policy_rows, live, goal_l)
    if figures is None:
        sub_state = row_state[optimal]
        sub_starts = np.flatnonzero(np.diff(np.r_[-1, sub_state]))
        chosen = _improve(M[optimal], sub_state, dur[optimal], sub_starts, live, k)
        policy_rows = optimal[chosen]
        figures = _figures(M, dur, policy_rows, live, goal_l)

    # 3. every state's figures from the final policy's chain
    policy[live] = row_action[policy_rows]
    success[live], duration[live] = figures
    return Solution(mdp, goal, constraint, names, policy, success, duration)


def _resets_harmless(mdp: CompiledMDP, names, in_goal, inside) -> bool:
    """The actions left out of a projection reset transient variables among ``names``
    (a just-unloaded item is forgotten by the next action). Harmless when no state the
    option acts in would end it by that reset alone: then the reset reaches a state
    that acts alike, and the left-out actions only cost time."""
    transient = [n for n in names if mdp.variables[n].transient]
    if not transient:
        return True
    proj = mdp.projection(names)
    acting = (inside & ~in_goal)[proj.representative]
    reset = proj.codes.copy()
    for n in transient:
        initial = mdp.variables[n].domain.index(mdp.variables[n].initial)
        reset += (initial - proj.digit(n)) * proj.strides[names.index(n)]
    moved = acting & (reset != proj.codes)
    pos = np.searchsorted(proj.codes, reset[moved])
    found = pos < proj.size
    found[found] &= proj.codes[pos[found]] == reset[moved][found]
    return bool(found.all() and acting[pos[found]].all())


def _figures(M, dur, policy_rows, live, goal_l):
    """Success probability and expected duration of every live state under the rows
    chosen, from one factorization of ``I - Q``; ``None`` if that is singular (a loop
    that never ends the option)."""
    r, c, p = _entries(M, policy_rows)
    where = np.full(live.size, -1, dtype=np.int64)
    where[live] = np.arange(policy_rows.size)
    into_goal = np.bincount(r, weights=p * goal_l[c], minlength=policy_rows.size)
    inner = where[c] >= 0
    rhs = np.column_stack([into_goal, dur[policy_rows]])
    n = policy_rows.size
    try:
        if n <= DENSE_CHAIN:
            A = np.eye(n)
            np.add.at(A, (r[inner], where[c[inner]]), -p[inner])
            x = np.linalg.solve(A, rhs)
        else:
            A = sp.csc_matrix((np.r_[np.ones(n), -p[inner]],
                               (np.r_[np.arange(n), r[inner]], np.r_[np.arange(n), where[c[inner]]])),
                              shape=(n, n))
            x = splu(A).solve(rhs)
    except (RuntimeError, np.linalg.LinAlgError):
        return None
    success, times = x[:, 0], x[:, 1]
    if not (np.isfinite(times).all() and times.min(initial=0.0) >= 0.0):
        return None
    return np.clip(success, 0.0, 1.0), times


class _Rows:
    """Some rows of a CSR matrix, multiplied by vectors in plain numpy: on the small
    models of most options a scipy product costs its call, not its arithmetic. Same
    sums in the same order as scipy's (each row's entries from 0, left to right)."""

    def __init__(self, M: sp.csr_matrix, rows: np.ndarray):
        self.size = rows.size
        self.row, self.col, self.value = _entries(M, rows)

    def __matmul__(self, x: np.ndarray) -> np.ndarray:
        return np.bincount(self.row, weights=self.value * x[self.col], minlength=self.size)


def _entries(M: sp.csr_matrix, rows: np.ndarray):
    """The nonzeros of some rows of ``M`` as (position in ``rows``, column, value)."""
    lo, hi = M.indptr[rows], M.indptr[rows + 1]
    counts = hi - lo
    at = np.arange(int(counts.sum())) + np.repeat(lo - (np.cumsum(counts) - counts), counts)
    return np.repeat(np.arange(rows.size), counts), M.indices[at], M.data[at]


def _reached(mdp: CompiledMDP, policy: np.ndarray, start: int):
    """The states ``policy`` reaches from ``start`` (start first), its chain on them
    (absorbing ones stay put; dense up to ``DENSE_CHAIN`` states) and their durations."""
    order, where, entries, durations = [start], {start: 0}, [], []
    M = mdp.choice_matrix
    i = 0
    while i < len(order):
        s = order[i]
        a = int(policy[s])
        if a >= 0:
            r = mdp.choice(s, a)
            durations.append(mdp.choice_duration[r])
            lo, hi = M.indptr[r], M.indptr[r + 1]
            for t, p in zip(M.indices[lo:hi].tolist(), M.data[lo:hi].tolist()):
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
    return np.unique(row_state, return_index=True)


def _fastest_rows(M, dur, row_state, rows, k) -> np.ndarray | None:
    """Per state of ``rows`` (sorted by state), the row of least expected duration among
    them, by value iteration; None if it did not settle."""
    sub, sub_dur = _Rows(M, rows), dur[rows]
    live, starts = _segments(row_state[rows])
    t = np.zeros(k)
    for _ in range(TIME_SWEEPS):
        best = np.minimum.reduceat(sub_dur + sub @ t, starts)
        change = np.max(np.abs(best - t[live]), initial=0.0)
        t[live] = best
        if change <= DURATION_TOLERANCE * max(1.0, float(t.max(initial=0.0))):
            return rows[_argmin_rows(sub_dur + sub @ t, starts)]
    return None


def _argmin_rows(cost: np.ndarray, starts: np.ndarray) -> np.ndarray:
    """Per segment of rows (a state's choices), the first row of least cost."""
    best = np.repeat(np.minimum.reduceat(cost, starts), np.diff(np.r_[starts, cost.size]))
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
