"""evaluate() against closed forms, dense linear algebra and simulation."""

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings, strategies as st

from skillweave.policy.evaluation import evaluate


def gamblers_ruin(N, p):
    """States 0..N; 0 and N absorb; from i go up with p, down with 1-p; one unit per step."""
    P = np.zeros((N + 1, N + 1))
    P[0, 0] = P[N, N] = 1
    for i in range(1, N):
        P[i, i + 1] = p
        P[i, i - 1] = 1 - p
    absorbing = np.zeros(N + 1, bool)
    absorbing[[0, N]] = True
    return sp.csr_matrix(P), np.ones(N + 1), absorbing


@pytest.mark.parametrize("N,i", [(5, 2), (10, 3), (7, 6)])
def test_fair_gamblers_ruin_closed_form(N, i):
    P, d, absorbing = gamblers_ruin(N, 0.5)
    initial = np.eye(N + 1)[i]
    ev = evaluate(P, d, initial, absorbing)
    assert ev.expected_duration == pytest.approx(i * (N - i))
    assert ev.absorption[N] == pytest.approx(i / N)
    assert ev.absorption[0] == pytest.approx(1 - i / N)
    assert ev.success_probability(np.eye(N + 1, dtype=bool)[N]) == pytest.approx(i / N)
    assert np.all(ev.absorption[1:N] == 0)


@pytest.mark.parametrize("p", [0.3, 0.7])
def test_biased_gamblers_ruin_closed_form(p):
    N, i = 8, 3
    P, d, absorbing = gamblers_ruin(N, p)
    r = (1 - p) / p
    win = (1 - r ** i) / (1 - r ** N)
    duration = i / (1 - 2 * p) - N / (1 - 2 * p) * win
    ev = evaluate(P, d, np.eye(N + 1)[i], absorbing)
    assert ev.absorption[N] == pytest.approx(win)
    assert ev.expected_duration == pytest.approx(duration)


def test_retry_loop_is_geometric():
    # an action that fails with q and is retried: 1/(1-q) attempts of 4 s each
    q = 0.2
    P = sp.csr_matrix(np.array([[q, 1 - q], [0, 1]]))
    ev = evaluate(P, [4.0, 0.0], [1, 0], [False, True])
    assert ev.expected_duration == pytest.approx(4 / (1 - q))
    assert ev.expected_visits[0] == pytest.approx(1 / (1 - q))


def test_initial_mass_on_absorbing_states_is_absorbed_at_once():
    P, d, absorbing = gamblers_ruin(4, 0.5)
    initial = np.array([0.5, 0, 0.5, 0, 0])
    ev = evaluate(P, d, initial, absorbing)
    assert ev.absorption[0] == pytest.approx(0.5 + 0.25)
    assert ev.absorption[4] == pytest.approx(0.25)
    assert ev.expected_duration == pytest.approx(0.5 * 4)


def random_chain(rng, n, n_abs):
    """A random absorbing chain where every transient state can reach absorption."""
    P = rng.random((n, n)) * (rng.random((n, n)) < 0.5)
    absorbing = np.zeros(n, bool)
    absorbing[rng.choice(n, n_abs, replace=False)] = True
    for i in range(n):
        if absorbing[i]:
            P[i] = 0
            P[i, i] = 1
        else:
            P[i, rng.choice(np.flatnonzero(absorbing))] += 0.05 + rng.random()
            P[i] /= P[i].sum()
    return P, absorbing


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1), n=st.integers(2, 12), frac=st.floats(0.1, 0.6))
def test_random_chains_match_dense_fundamental_matrix(seed, n, frac):
    rng = np.random.default_rng(seed)
    n_abs = max(1, int(frac * n))
    P, absorbing = random_chain(rng, n, n_abs)
    durations = rng.random(n) * 10
    initial = rng.random(n)
    initial /= initial.sum()
    ev = evaluate(sp.csr_matrix(P), durations, initial, absorbing)
    T, A = np.flatnonzero(~absorbing), np.flatnonzero(absorbing)
    N = np.linalg.inv(np.eye(T.size) - P[np.ix_(T, T)])
    want_duration = initial[T] @ N @ durations[T]
    want_absorption = initial[T] @ N @ P[np.ix_(T, A)] + initial[A]
    assert ev.expected_duration == pytest.approx(want_duration, rel=1e-8, abs=1e-9)
    np.testing.assert_allclose(ev.absorption[A], want_absorption, rtol=1e-8, atol=1e-10)
    assert ev.absorption.sum() == pytest.approx(1.0)


def test_simulation_agrees():
    rng = np.random.default_rng(7)
    P, absorbing = random_chain(rng, 6, 2)
    durations = rng.random(6) * 5
    start = int(np.flatnonzero(~absorbing)[0])
    ev = evaluate(sp.csr_matrix(P), durations, np.eye(6)[start], absorbing)
    runs = 20000
    ends = np.zeros(6)
    times = np.empty(runs)
    cum = np.cumsum(P, axis=1)
    for r in range(runs):
        s, t = start, 0.0
        while not absorbing[s]:
            t += durations[s]
            s = int(np.searchsorted(cum[s], rng.random() * cum[s, -1], side="right"))
        ends[s] += 1
        times[r] = t
    stderr = times.std() / np.sqrt(runs)
    assert abs(times.mean() - ev.expected_duration) < 4 * stderr
    np.testing.assert_allclose(ends / runs, ev.absorption, atol=4 * np.sqrt(0.25 / runs))


def test_transient_states_without_exit_are_an_error_not_nan():
    P = sp.csr_matrix(np.array([[0, 1, 0, 0], [1, 0, 0, 0], [0, 0, 0.5, 0.5], [0, 0, 0, 1]]))
    with pytest.raises(ValueError, match="cannot reach an absorbing state: 0, 1"):
        evaluate(P, np.ones(4), [0, 0, 1, 0], [False, False, False, True])


@pytest.mark.parametrize("P,d,init,absorbing,message", [
    (np.array([[0.5, 0.4], [0, 1]]), [1, 0], [1, 0], [False, True], "sum to 1"),
    (np.array([[0.5, 0.5], [0, 1]]), [1, 0, 0], [1, 0], [False, True], "durations must have 2"),
    (np.array([[0.5, 0.5], [0, 1]]), [1, 0], [0.5, 0], [False, True], "probability distribution"),
    (np.array([[0.5, 0.5], [0, 1]]), [-1, 0], [1, 0], [False, True], "non-negative"),
    (np.ones((2, 3)) / 3, [1, 0], [1, 0], [False, True], "square"),
])
def test_malformed_input_is_explained(P, d, init, absorbing, message):
    with pytest.raises(ValueError, match=message):
        evaluate(sp.csr_matrix(P), d, init, absorbing)
