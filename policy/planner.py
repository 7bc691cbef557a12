"""Planning one option: reach the goal set while staying in the constraint set.

Lexicographic objective (paper section 6.1): first the maximal probability of reaching
a goal state without leaving the constraint set, then, among the policies attaining it,
the minimal expected duration until the option ends. Only the part of the MDP that the
start state can reach inside the constraint set is planned on:

1. value iteration from below for the maximal reach probability, to ``TOLERANCE``; it
   runs until the set of states with a positive value stops growing, so the states
   with no path to the goal are found exactly and end the option as dead ends;
2. among the probability-optimal actions, value iteration on expected durations (a
   stochastic shortest path; every action takes time) and its greedy policy, or policy
   iteration from a proper policy when that does not settle;
3. the option's figures come from ``evaluate`` on the chain of the final policy.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import breadth_first_order, shortest_path
from scipy.sparse.linalg import splu

from skillweave.policy.evaluation import evaluate
from skillweave.policy.mdp import CompiledMDP

TOLERANCE = 1e-10  # on reach probabilities; actions within it of the best count as optimal
MAX_SWEEPS = 100_000
MAX_IMPROVEMENTS = 1_000
TIME_SWEEPS = 10_000  # value iteration on durations; beyond, policy iteration takes over
DURATION_TOLERANCE = 1e-10  # relative
OUTCOME_FLOOR = 1e-12  # absorbing states reached with less probability are left out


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


def condition_key(condition) -> str:
    """A canonical text of a Condition, so equal conditions hash alike."""
    return repr(tuple(tuple(tuple(sorted(cube)) for cube in sorted(dnf)) for dnf in condition))


def option_key(mdp: CompiledMDP, start: int, goal, constraint) -> str:
    text = "\n".join((mdp.digest, condition_key(goal), condition_key(constraint), str(int(start))))
    return hashlib.sha256(text.encode()).hexdigest()


def plan(mdp: CompiledMDP, start: int, goal, constraint, cache=None,
         blocked: frozenset = frozenset()) -> Option | None:
    """The best option from ``start``, or ``None`` if the goal cannot be reached.

    ``blocked`` holds (state, action) pairs not to use (actions that just failed there);
    such plans are not cached.
    """
    key = None
    if cache is not None and not blocked:
        key = option_key(mdp, start, goal, constraint)
        found, option = cache.lookup(key)
        if found:
            return option
    option = _plan(mdp, int(start), goal, constraint, blocked)
    if key is not None:
        cache.store(key, option)
    return option


def _plan(mdp: CompiledMDP, start: int, goal, constraint, blocked) -> Option | None:
    n = mdp.n_states
    in_goal = mdp.mask(goal)
    inside = mdp.mask(constraint)
    idle = np.full(n, -1, dtype=_policy_dtype(len(mdp.actions)))
    if in_goal[start]:
        return Option(idle, 0.0, 1.0, [(1.0, start)], goal, constraint, start, mdp.digest)
    if not inside[start] or not in_goal.any():
        return None
    transient = inside & ~in_goal

    # the states the start can reach while inside the constraint set
    graph = mdp.graph
    expand = sp.diags(transient.astype(np.int8), format="csr", dtype=np.int8) @ graph
    local = np.sort(breadth_first_order(expand, start, directed=True, return_predecessors=False))
    k = local.size
    where = np.full(n, -1, dtype=np.int64)
    where[local] = np.arange(k)
    s0 = int(where[start])
    goal_l = in_goal[local]
    trans_l = transient[local]

    # choices of transient local states, minus blocked ones
    lo, hi = mdp.choice_ptr[local], mdp.choice_ptr[local + 1]
    counts = np.where(trans_l, hi - lo, 0)
    first = np.cumsum(counts) - counts
    rows = np.arange(int(counts.sum())) + np.repeat(lo - first, counts)
    row_state = np.repeat(np.arange(k), counts)
    row_action = mdp.choice_action[rows].astype(np.int64)
    if blocked:
        width = len(mdp.actions)
        codes = np.array([s * width + a for s, a in blocked], dtype=np.int64)
        keep = ~np.isin(local[row_state] * width + row_action, codes)
        rows, row_state, row_action = rows[keep], row_state[keep], row_action[keep]
    M = mdp.choice_matrix[rows]
    M = sp.csr_matrix((M.data, where[M.indices], M.indptr), shape=(rows.size, k))
    dur = mdp.choice_duration[rows]

    # 1. maximal reach probability by value iteration from below; it also finds the
    # states with no path to the goal: they stay at 0 once the positive set stops growing
    x = goal_l.astype(float)
    starts = np.flatnonzero(np.diff(np.r_[-1, row_state]))  # first row of each state
    owners = row_state[starts]
    positive = int(np.count_nonzero(x))
    for _ in range(MAX_SWEEPS):
        best = np.maximum.reduceat(M @ x, starts) if owners.size else x[owners]
        change = np.max(np.abs(best - x[owners]), initial=0.0)
        x[owners] = best
        grown, positive = np.count_nonzero(x) > positive, int(np.count_nonzero(x))
        if change < TOLERANCE * 1e-2 and not grown:
            break
    if x[s0] <= 0.0:
        return None
    live = trans_l & (x > 0.0)  # the rest end the option: goal, violation or dead end
    keep = live[row_state] & (M @ x >= x[row_state] - TOLERANCE)  # probability-optimal rows
    M, row_state, row_action, dur = M[keep], row_state[keep], row_action[keep], dur[keep]
    absorbing = ~live
    starts = np.flatnonzero(np.diff(np.r_[-1, row_state]))

    # 2. minimal expected duration among those rows: value iteration, then the exact
    # figures of its greedy policy; policy iteration if that does not settle
    policy_rows = _fastest_rows(M, row_state, dur, starts, k)
    ev = None
    if policy_rows is not None:
        try:
            ev = _evaluate(M, dur, policy_rows, live, s0, k)
        except ValueError:  # the greedy policy is improper: values had not settled
            ev = None
    if ev is None:
        policy_rows = _improve(M, row_state, dur, starts, live, k)
        ev = _evaluate(M, dur, policy_rows, live, s0, k)

    # 3. the option's figures come from evaluate (see _evaluate)
    success = ev.success_probability(goal_l)
    if success <= 0.0:
        return None
    policy = idle.copy()
    policy[local[live]] = row_action[policy_rows]
    outcomes = [(float(ev.absorption[i]), int(local[i]))
                for i in np.flatnonzero(absorbing & (ev.absorption > OUTCOME_FLOOR))]
    return Option(policy, ev.expected_duration, success, outcomes, goal, constraint, start, mdp.digest)


def _policy_dtype(n_actions: int):
    return np.int16 if n_actions < 2 ** 15 else np.int32


def _fastest_rows(M, row_state, dur, starts, k) -> np.ndarray | None:
    """Greedy rows of value iteration on expected durations, None if it did not settle."""
    t = np.zeros(k)
    owners = row_state[starts]
    for _ in range(TIME_SWEEPS):
        cost = dur + M @ t
        best = np.minimum.reduceat(cost, starts) if owners.size else t[owners]
        change = np.max(np.abs(best - t[owners]), initial=0.0)
        t[owners] = best
        if change <= DURATION_TOLERANCE * max(1.0, float(t.max(initial=0.0))):
            return _argmin_rows(dur + M @ t, starts)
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


def _evaluate(M, dur, policy_rows, live, s0, k):
    durations = np.zeros(k)
    durations[live] = dur[policy_rows]
    initial = np.zeros(k)
    initial[s0] = 1.0
    return evaluate(_chain(M[policy_rows], live, k), durations, initial, ~live)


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


def _chain(chain: sp.csr_matrix, live: np.ndarray, k: int) -> sp.csr_matrix:
    """The k x k chain: live states follow their chosen rows, the others stay put."""
    idx = np.flatnonzero(live)
    dead = np.flatnonzero(~live)
    coo = chain.tocoo()
    rows = np.concatenate([idx[coo.row], dead])
    cols = np.concatenate([coo.col, dead])
    data = np.concatenate([coo.data, np.ones(dead.size)])
    return sp.csr_matrix((data, (rows, cols)), shape=(k, k))
