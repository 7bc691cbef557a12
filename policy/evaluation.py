"""Figures of a fixed policy: the absorbing Markov chain it induces (paper section 4).

With the transient block ``Q`` and the absorbing block ``R`` of ``P``, the fundamental
matrix ``N = (I - Q)^-1`` gives the expected visits; one sparse LU of ``(I - Q)^T``
solved against the initial distribution yields both the expected time to absorption
and the distribution over absorbing states, without ever forming ``N``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import breadth_first_order
from scipy.sparse.linalg import splu

STOCHASTIC_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Evaluation:
    """What a policy is worth from an initial distribution."""

    expected_duration: float
    absorption: np.ndarray  # per state: probability of ending there; 0 on transient states
    expected_visits: np.ndarray  # per state: expected number of visits before absorption

    def success_probability(self, goal_mask) -> float:
        """Probability of being absorbed in a state of ``goal_mask``."""
        goal_mask = np.asarray(goal_mask, dtype=bool)
        if goal_mask.shape != self.absorption.shape:
            raise ValueError(f"goal mask has shape {goal_mask.shape}, expected {self.absorption.shape}")
        return float(self.absorption[goal_mask].sum())


def evaluate(P, durations, initial, absorbing) -> Evaluation:
    """Evaluate the absorbing chain ``P`` (row-stochastic, n x n) from ``initial``.

    ``durations[i]`` is the expected time spent per visit of state i (ignored on absorbing
    states). Raises ``ValueError`` with a clear message for malformed input and for
    transient states from which no absorbing state can be reached.
    """
    P = sp.csr_matrix(P, dtype=float)
    n = P.shape[0]
    if P.shape != (n, n):
        raise ValueError(f"P must be square, got shape {P.shape}")
    durations = _vector(durations, n, "durations", float)
    initial = _vector(initial, n, "initial", float)
    absorbing = _vector(absorbing, n, "absorbing", bool)
    if P.nnz and P.data.min() < -STOCHASTIC_TOLERANCE:
        raise ValueError("P has negative entries")
    sums = np.asarray(P.sum(axis=1)).ravel()
    bad = np.flatnonzero(~absorbing & (np.abs(sums - 1.0) > 1e-6))
    if bad.size:
        raise ValueError(f"rows of P must sum to 1; row {bad[0]} sums to {sums[bad[0]]:.6g}")
    if initial.min(initial=0.0) < -STOCHASTIC_TOLERANCE or abs(initial.sum() - 1.0) > 1e-6:
        raise ValueError("initial must be a probability distribution (non-negative, summing to 1)")
    if np.any(~np.isfinite(durations[~absorbing])) or np.any(durations[~absorbing] < 0):
        raise ValueError("durations of transient states must be finite and non-negative")

    transient = np.flatnonzero(~absorbing)
    stuck = _cannot_absorb(P, absorbing)
    if stuck.size:
        shown = ", ".join(str(i) for i in stuck[:5]) + (" ..." if stuck.size > 5 else "")
        raise ValueError(f"{stuck.size} transient state(s) cannot reach an absorbing state: {shown}")

    absorption = np.where(absorbing, initial, 0.0)
    visits = np.zeros(n)
    expected = 0.0
    if transient.size:
        Q = P[transient][:, transient]
        A = (sp.identity(transient.size, format="csc") - Q.T).tocsc()
        y = splu(A).solve(initial[transient])  # y = N^T initial_T: expected visits
        visits[transient] = y
        expected = float(y @ durations[transient])
        absorption += P[transient].T @ y * absorbing
    return Evaluation(expected, absorption, visits)


def _vector(value, n, name, dtype) -> np.ndarray:
    v = np.asarray(value, dtype=dtype).ravel()
    if v.shape != (n,):
        raise ValueError(f"{name} must have {n} entries, got {v.size}")
    return v


def _cannot_absorb(P: sp.csr_matrix, absorbing: np.ndarray) -> np.ndarray:
    """Transient states with no path to an absorbing state (a BFS backwards from them)."""
    n = P.shape[0]
    if absorbing.all():
        return np.empty(0, dtype=int)
    # backward graph with a virtual source n pointing at every absorbing state
    rows, cols = P.nonzero()
    keep = ~absorbing[rows]  # edges out of absorbing states do not matter
    src = np.concatenate([cols[keep], np.full(int(absorbing.sum()), n)])
    dst = np.concatenate([rows[keep], np.flatnonzero(absorbing)])
    graph = sp.csr_matrix((np.ones(src.size, dtype=np.int8), (src, dst)), shape=(n + 1, n + 1))
    reached = np.zeros(n + 1, dtype=bool)
    reached[breadth_first_order(graph, n, directed=True, return_predecessors=False)] = True
    return np.flatnonzero(~reached[:n] & ~absorbing)
