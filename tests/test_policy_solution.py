"""One solve per option: values for every start state, and the exact projection onto
the variables an option depends on (against the whole MDP and brute force)."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from coord_models import mobile
from test_policy_planner import GOAL, SAFE, explicit_mdp, reference, small_mdps
from skillweave.policy.mdp import Action, Duration, Effect, SkillMDP, Variable
from skillweave.policy.cache import PolicyCache
from skillweave.policy.planner import option_key, plan, solve, solve_many


@settings(max_examples=80, deadline=None)
@given(small_mdps())
def test_every_start_state_against_brute_force(case):
    n, transitions, goal, bad = case
    mdp = explicit_mdp(n, transitions, {"g": goal, "bad": bad})
    solution = solve(mdp, GOAL, SAFE)
    goal_mask, inside = mdp.mask(GOAL), mdp.mask(SAFE)
    for s in range(mdp.n_states):
        option = solution.at(s)
        if goal_mask[s]:
            assert (solution.success[s], solution.duration[s]) == (1.0, 0.0)
            continue
        want_p, want_t = reference(mdp, s, goal_mask, inside) if inside[s] else (0.0, np.inf)
        if want_p < 1e-12:
            assert option is None and solution.success[s] == 0.0 and not solution.can_start(s)
            continue
        assert solution.success[s] == pytest.approx(want_p, abs=1e-8)
        assert solution.duration[s] == pytest.approx(want_t, rel=1e-7)
        # the per-start view agrees with the arrays, and with plan()
        assert option.success_probability == pytest.approx(solution.success[s], abs=1e-9)
        assert option.expected_duration == pytest.approx(solution.duration[s], rel=1e-9)
        assert plan(mdp, s, GOAL, SAFE).expected_duration == pytest.approx(want_t, rel=1e-7)


TWO = mobile(("A1", "A2"), travel=6.0, fail=0.1).compile()
LITERALS = [(p, v) for p in TWO.propositions for v in (True, False)]


def conditions(min_dnfs):
    cube = st.lists(st.sampled_from(LITERALS), min_size=1, max_size=2).map(lambda c: tuple(sorted(set(c))))
    dnf = st.lists(cube, min_size=1, max_size=2).map(tuple)
    return st.lists(dnf, min_size=min_dnfs, max_size=3).map(tuple)


@settings(max_examples=60, deadline=None)
@given(conditions(1), conditions(0))
def test_projection_is_exact_on_a_factored_model(goal, constraint):
    projected = solve(TWO, goal, constraint)
    whole = solve(TWO, goal, constraint, project=False)
    assert whole.projection.size == TWO.n_states
    np.testing.assert_allclose(projected.success, whole.success, atol=1e-9)
    finite = np.isfinite(whole.duration)
    assert (np.isfinite(projected.duration) == finite).all()
    np.testing.assert_allclose(projected.duration[finite], whole.duration[finite], rtol=1e-8)
    for s in range(0, TWO.n_states, 37):
        a, b = projected.at(s), whole.at(s)
        assert (a is None) == (b is None)
        if a is not None:
            assert a.success_probability == pytest.approx(b.success_probability, abs=1e-9)
            assert a.expected_duration == pytest.approx(b.expected_duration, rel=1e-8)
            assert sum(p for p, _ in a.outcomes) == pytest.approx(1.0)


@settings(max_examples=60, deadline=None)
@given(conditions(1), conditions(0), conditions(0))
def test_options_that_act_in_the_same_states_share_one_solve(goal, constraint, other):
    """The cache key holds the goal and the states an option acts in (the constraint's
    dead ends left out): an option found under another's key has its own figures,
    and its own conditions for the executor."""
    cache = PolicyCache()
    first = solve(TWO, goal, constraint, cache)
    second = solve(TWO, goal, other, cache)
    alone = solve(TWO, goal, other)
    acting = lambda c: TWO.acting(goal, c)  # noqa: E731  (remembered per pair of conditions)
    assert (cache.misses == 1) == bool((acting(constraint) == acting(other)).all())
    assert (second.goal, second.constraint) == (goal, other)
    np.testing.assert_array_equal(alone.success > 0.0, acting(other) | TWO.mask(goal))
    np.testing.assert_allclose(second.success, alone.success, atol=1e-9)
    finite = np.isfinite(alone.duration)
    assert (np.isfinite(second.duration) == finite).all()
    np.testing.assert_allclose(second.duration[finite], alone.duration[finite], rtol=1e-8)
    assert first.success.shape == second.success.shape


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(conditions(1), conditions(0)), min_size=1, max_size=4))
def test_options_solved_together_are_those_solved_alone(options):
    """`solve_many` stacks the options into one system: each gets the figures and the
    policy it gets alone, and a cache sees the lookups and stores of one after another."""
    cache = PolicyCache()
    together = solve_many(TWO, options, cache)
    for (goal, constraint), solution in zip(options, together):
        alone = solve(TWO, goal, constraint)
        assert (solution.goal, solution.constraint) == (goal, constraint)
        if solution.variables == alone.variables:  # else found under an earlier option's key
            np.testing.assert_array_equal(solution.class_policy, alone.class_policy)
        np.testing.assert_allclose(solution.success, alone.success, atol=1e-12)
        finite = np.isfinite(alone.duration)
        assert (np.isfinite(solution.duration) == finite).all()
        np.testing.assert_allclose(solution.duration[finite], alone.duration[finite], rtol=1e-10)
    keys = [option_key(TWO, g, c) for g, c in options]
    assert (cache.misses, cache.hits) == (len(set(keys)), len(keys) - len(set(keys)))


@settings(max_examples=60, deadline=None)
@given(small_mdps(), st.sets(st.integers(0, 5), min_size=1))
def test_options_solved_together_against_brute_force(case, other_goal):
    """Two options of a random MDP (retries, loops, rows that only stay put) solved as one
    system, each against the lexicographic optimum by enumeration."""
    n, transitions, goal, bad = case
    mdp = explicit_mdp(n, transitions, {"g": goal, "h": {s for s in other_goal if s < n}, "bad": bad})
    other = ((( ("h", True),),),)
    inside = mdp.mask(SAFE)
    for want, solution in zip((GOAL, other), solve_many(mdp, [(GOAL, SAFE), (other, SAFE)])):
        goal_mask = mdp.mask(want)
        for s in np.flatnonzero(inside & ~goal_mask):
            want_p, want_t = reference(mdp, s, goal_mask, inside)
            if want_p < 1e-12:
                assert not solution.can_start(s)
                continue
            assert solution.success[s] == pytest.approx(want_p, abs=1e-8)
            assert solution.duration[s] == pytest.approx(want_t, rel=1e-7)


def test_an_option_over_few_variables_is_planned_in_them():
    at_f = ((((("at_F", True),),),))
    solution = solve(TWO, at_f, ())
    assert solution.variables == ("loc",) and solution.projection.size == 4 < TWO.n_states
    check = ((((("A2_unknown", False),),),))
    assert set(solve(TWO, check, ()).variables) <= {"loc", "carry", "status_A1", "status_A2"}


def test_a_reset_that_ends_the_option_keeps_the_whole_model():
    """Only an action the goal does not mention clears the transient flag: projecting
    it away would lose the only way to the goal."""
    flag = Variable("flag", ("none", "up"), "none", transient=True)
    other = Variable("other", ("a", "b"), "a")
    actions = (Action("raise", "s", "b", (), None, (Effect(1.0, "ok", (("flag", "up"),)),), Duration(1.0)),
               Action("toggle", "s", "b", (), "other == 'a'", (Effect(1.0, "ok", (("other", "b"),)),),
                      Duration(2.0)))
    mdp = SkillMDP((flag, other), (("flag_up", "flag == 'up'"),), actions).compile()
    goal = ((( ("flag_up", False),),),)
    option = plan(mdp, mdp.index({"flag": "up", "other": "a"}), goal, ())
    assert option is not None and option.expected_duration == pytest.approx(2.0)
