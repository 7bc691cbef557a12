"""Planning one option: reach the goal set while staying in the constraint set.

Lexicographic objective (paper section 6.1): first the maximal probability of reaching
a goal state without leaving the constraint set, then, among the policies attaining it,
the minimal expected duration until the option ends. Only the part of the MDP that the
start state can reach inside the constraint set is planned on:

1. graph search: states that cannot reach the goal at all become absorbing dead ends;
2. value iteration for the maximal reach probability, to ``TOLERANCE``;
3. among value-preserving actions, policy iteration for the minimal expected duration
   (a stochastic shortest path), started from a proper policy built backwards from the
   absorbing states;
4. the option's figures come from ``evaluate`` on the chain of the final policy.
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
        keep = np.array([(int(local[s]), int(a)) not in blocked for s, a in zip(row_state, row_action)],
                        dtype=bool)
        rows, row_state, row_action = rows[keep], row_state[keep], row_action[keep]
    M = mdp.choice_matrix[rows]
    M = sp.csr_matrix((M.data, where[M.indices], M.indptr), shape=(rows.size, k))
    dur = mdp.choice_duration[rows]

    # 1. who can reach the goal at all (backwards from the goal over choice edges)
    can = _can_reach(M, row_state, goal_l, k)
    if not can[s0]:
        return None
    live = trans_l & can  # transient states with a positive chance; the rest end the option
    keep = live[row_state]
    M, row_state, row_action, dur = M[keep], row_state[keep], row_action[keep], dur[keep]

    # 2. maximal reach probability by value iteration
    x = goal_l.astype(float)
    starts = np.flatnonzero(np.diff(np.r_[-1, row_state]))  # first row of each live state
    owners = row_state[starts]
    for _ in range(MAX_SWEEPS):
        q = M @ x
        best = np.maximum.reduceat(q, starts)
        change = np.max(np.abs(best - x[owners])) if owners.size else 0.0
        x[owners] = best
        if change < TOLERANCE * 1e-2:
            break
    q = M @ x
    good = q >= x[row_state] - TOLERANCE
    M, row_state, row_action, dur = M[good], row_state[good], row_action[good], dur[good]

    # 3. minimal expected duration among the optimal actions, by policy iteration
    choice = _proper_policy(M, row_state, ~live, k)
    if (choice[live] < 0).any():  # cannot happen with exact values; guard the tolerance
        live &= choice >= 0
        keep = live[row_state]
        M, row_state, row_action, dur = M[keep], row_state[keep], row_action[keep], dur[keep]
        choice = _proper_policy(M, row_state, ~live, k)
    absorbing = ~live
    starts = np.flatnonzero(np.diff(np.r_[-1, row_state]))
    policy_rows = choice[live]
    for _ in range(MAX_IMPROVEMENTS):
        cost = dur + M @ _times(M, dur, policy_rows, live, k)
        best_rows = np.lexsort((cost, row_state))[starts]
        better = cost[policy_rows] > cost[best_rows] + 1e-9 * np.maximum(1.0, np.abs(cost[best_rows]))
        if not better.any():
            break
        policy_rows = np.where(better, best_rows, policy_rows)

    # 4. the option's figures from the chain of the final policy
    P = _chain(M[policy_rows], live, k)
    durations = np.zeros(k)
    durations[live] = dur[policy_rows]
    initial = np.zeros(k)
    initial[s0] = 1.0
    ev = evaluate(P, durations, initial, absorbing)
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


def _can_reach(M: sp.csr_matrix, row_state: np.ndarray, target: np.ndarray, k: int) -> np.ndarray:
    """Local states with a path to ``target`` (backwards search with a virtual source k)."""
    coo = M.tocoo()
    src = np.concatenate([coo.col, np.full(int(target.sum()), k)])
    dst = np.concatenate([row_state[coo.row], np.flatnonzero(target)])
    g = sp.csr_matrix((np.ones(src.size, dtype=np.int8), (src, dst)), shape=(k + 1, k + 1))
    out = np.zeros(k + 1, dtype=bool)
    out[breadth_first_order(g, k, directed=True, return_predecessors=False)] = True
    return out[:k]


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
