"""The chain figures without a factorization (`planner._series` for every class,
`planner._flow` from one start) against the solves they stand in for, on random
chains and MDPs, acyclic and with cycles (where those solves still run)."""

from unittest import mock

import numpy as np
from hypothesis import example, given, settings, strategies as st

from test_policy_planner import GOAL, SAFE, explicit_mdp, small_mdps
from skillweave.policy import planner

RTOL = 1e-12


@st.composite
def chains(draw, cyclic: bool):
    """A chain over ``n`` live classes and some absorbing ones after them: per live
    class a row (its moves, maybe a self-loop), goal among the absorbing, durations.
    Acyclic but for self-loops, or with a cycle through two classes."""
    n, m = draw(st.integers(2 if cyclic else 1, 8)), draw(st.integers(1, 3))
    rows, cols, vals = [], [], []
    for i in range(n):
        pool = range(n + m) if cyclic else range(i + 1, n + m)
        targets = draw(st.lists(st.sampled_from(pool), min_size=1, max_size=3, unique=True))
        if not cyclic and draw(st.booleans()):
            targets.append(i)  # a retry
        weights = draw(st.lists(st.integers(1, 9), min_size=len(targets), max_size=len(targets)))
        rows += [i] * len(targets)
        cols += targets
        vals += [w / sum(weights) for w in weights]
    if cyclic:  # i -> j -> i, added to (or put in) their rows
        i, j = sorted(draw(st.lists(st.integers(0, n - 1), min_size=2, max_size=2, unique=True)))
        for a, b in ((i, j), (j, i)):
            entries = [k for k, r in enumerate(rows) if r == a]
            if b not in [cols[k] for k in entries]:
                rows.append(a), cols.append(b), vals.append(draw(st.sampled_from([0.1, 0.5, 1.0])))
                total = sum(vals[k] for k in entries) + vals[-1]
                for k in entries + [len(vals) - 1]:
                    vals[k] /= total
    order = np.lexsort((cols, rows))
    live = np.arange(n + m) < n
    goal = ~live & np.array(draw(st.lists(st.booleans(), min_size=n + m, max_size=n + m)))
    dur = np.array(draw(st.lists(st.integers(1, 20), min_size=n, max_size=n)), dtype=float)
    chain = planner._Rows(np.array(rows)[order], np.array(cols)[order], np.array(vals)[order], n)
    return chain, live, goal, dur


def absorption_and_branch(chain, live, goal, dur):
    """`_absorption`, whether `_series` gave it, and the same by the factorization alone."""
    original, series = planner._series, []

    def spy(*args):
        series.append(original(*args))
        return series[-1]

    with mock.patch.object(planner, "_series", spy):
        got = planner._absorption(chain, live, goal, dur)
    with mock.patch.object(planner, "SERIES_TERMS", 0):
        factorized = planner._absorption(chain, live, goal, dur)
    return got, series[0] is not None, factorized


def assert_equal_figures(got, want):
    assert (got is None) == (want is None)
    if got is not None:
        np.testing.assert_allclose(got, want, rtol=RTOL, atol=1e-15)


@settings(max_examples=150, deadline=None)
@given(chains(cyclic=False))
def test_acyclic_chains_by_the_series_equal_the_factorization(case):
    got, by_series, factorized = absorption_and_branch(*case)
    assert by_series and got is not None
    assert_equal_figures(got, factorized)
    chain, live, goal, dur = case
    Q = np.zeros((chain.size, live.size))
    np.add.at(Q, (chain.row, chain.col), chain.value)
    dense = np.linalg.solve(np.eye(chain.size) - Q[:, live], np.column_stack([Q @ goal, dur]))
    np.testing.assert_allclose(got, dense, rtol=1e-10)


@settings(max_examples=150, deadline=None)
@given(chains(cyclic=True))
def test_chains_with_a_cycle_are_factorized(case):
    """Also where the cycle never ends (singular: None both ways)."""
    got, by_series, factorized = absorption_and_branch(*case)
    assert not by_series
    assert_equal_figures(got, factorized)


def _cyclic(chain, absorbing: np.ndarray) -> bool:
    """The (dense) chain among the transient states, self-loops left out, has a cycle."""
    inner = chain[~absorbing][:, ~absorbing] > 0
    np.fill_diagonal(inner, False)
    return bool(np.linalg.matrix_power(inner.astype(np.int64), inner.shape[0]).any())


def by_visits(solution, start: int):
    """`Solution._option`'s figures as solved before `_flow`: outcomes, success, duration."""
    mdp = solution.mdp
    states, chain, durations = planner._reached(mdp, solution.policy, start)
    absorbing = solution.policy[states] < 0
    visits = planner._visits(chain, absorbing)
    absorption = np.zeros(states.size)
    absorption[absorbing] = chain[~absorbing][:, absorbing].T @ visits[~absorbing]
    outcomes = sorted([(float(absorption[i]), int(states[i]))
                       for i in np.flatnonzero(absorption > planner.OUTCOME_FLOOR)], key=lambda x: x[1])
    return (outcomes, float(absorption[mdp.mask(solution.goal)[states]].sum()),
            float(visits[~absorbing] @ durations[~absorbing]), _cyclic(chain, absorbing))


RETRY_LOOP = (3, {(0, 0): (1.0, [(0.5, 1), (0.5, 2)]), (1, 0): (2.0, [(0.5, 0), (0.5, 2)])}, {2}, set())
RETRIES = (3, {(0, 0): (2.0, [(0.3, 0), (0.7, 1)]), (1, 0): (1.0, [(0.2, 1), (0.8, 2)])}, {2}, set())


@settings(max_examples=150, deadline=None)
@given(small_mdps())
@example(RETRY_LOOP)
@example(RETRIES)
def test_options_from_the_flow_equal_the_visits_solve(case):
    n, transitions, goal, bad = case
    mdp = explicit_mdp(n, transitions, {"g": goal, "bad": bad})
    solution = planner.solve(mdp, GOAL, SAFE)
    for s in range(mdp.n_states):
        if mdp.mask(GOAL)[s] or not solution.can_start(s):
            continue
        outcomes, success, duration, cyclic = by_visits(solution, s)
        assert (planner._flow(mdp, solution.policy, s) is None) == cyclic
        option = solution.at(s)
        assert [t for _, t in option.outcomes] == [t for _, t in outcomes]
        np.testing.assert_allclose([p for p, _ in option.outcomes], [p for p, _ in outcomes], rtol=RTOL)
        np.testing.assert_allclose(option.success_probability, success, rtol=RTOL)
        np.testing.assert_allclose(option.expected_duration, duration, rtol=RTOL)
        assert type(option.success_probability) is type(option.expected_duration) is float
        assert all(type(p) is float and type(t) is int for p, t in option.outcomes)


@settings(max_examples=80, deadline=None)
@given(small_mdps())
def test_solutions_equal_those_of_the_factorizations_alone(case):
    """`SERIES_TERMS` 0 forces the factorizations (`splu`, the visits solve) everywhere."""
    n, transitions, goal, bad = case
    solved = []
    for terms in (planner.SERIES_TERMS, 0):
        mdp = explicit_mdp(n, transitions, {"g": goal, "bad": bad})
        with mock.patch.object(planner, "SERIES_TERMS", terms):
            s = planner.solve(mdp, GOAL, SAFE)
            solved.append((s, [s.at(i) for i in range(mdp.n_states)]))
    (a, options_a), (b, options_b) = solved
    assert (a.class_policy == b.class_policy).all()
    np.testing.assert_allclose(a.class_success, b.class_success, rtol=RTOL, atol=1e-15)
    np.testing.assert_allclose(a.class_duration, b.class_duration, rtol=RTOL)
    for x, y in zip(options_a, options_b):
        assert (x is None) == (y is None)
        if x is not None:
            assert [t for _, t in x.outcomes] == [t for _, t in y.outcomes]
            np.testing.assert_allclose([p for p, _ in x.outcomes], [p for p, _ in y.outcomes], rtol=RTOL)
            np.testing.assert_allclose([x.success_probability, x.expected_duration],
                                       [y.success_probability, y.expected_duration], rtol=RTOL)
