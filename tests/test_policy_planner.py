"""plan() against brute-force enumeration of every deterministic policy."""

import itertools
from unittest import mock

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from skillweave.policy.mdp import Action, Duration, Effect, SkillMDP, Variable
from skillweave.policy import mdp as mdp_module, planner
from skillweave.policy.planner import plan


def explicit_mdp(n, transitions, labels):
    """An MDP over one variable s in s0..s{n-1}; transitions[(i, j)] = (duration, [(p, k)]).

    labels: {prop: set of states}. Built through SkillMDP so compilation is exercised.
    """
    names = tuple(f"s{i}" for i in range(n))
    actions = []
    for (i, j), (duration, succ) in sorted(transitions.items()):
        effects = tuple(Effect(p, f"o{e}", (("s", f"s{k}"),)) for e, (p, k) in enumerate(succ))
        actions.append(Action(f"a{j}_at_{i}", "skill", "behave", (), f"s == 's{i}'", effects,
                              Duration(value=duration)))
    label_exprs = tuple((prop, "s in [" + ", ".join(f"'s{i}'" for i in sorted(states)) + "]"
                         if states else "false") for prop, states in labels.items())
    return SkillMDP((Variable("s", names, "s0"),), label_exprs, tuple(actions)).compile()


def reference(mdp, start, goal_mask, inside_mask):
    """Lexicographic optimum by enumerating deterministic policies with dense algebra."""
    n = mdp.n_states
    transient = inside_mask & ~goal_mask
    # states that can reach the goal at all (inside the constraint set) -- the rest end the option
    can = goal_mask.copy()
    for _ in range(n):
        for s in np.flatnonzero(transient):
            for a in mdp.enabled(s):
                if any(can[t] for t in mdp.P[a][s].indices):
                    can[s] = True
    live = np.flatnonzero(transient & can)
    choices = [mdp.enabled(s) for s in live]
    best = None
    for pick in itertools.product(*choices):
        P = np.zeros((n, n))
        d = np.zeros(n)
        for s, a in zip(live, pick):
            P[s] = mdp.P[a][s].toarray().ravel()
            d[s] = mdp.durations[a][s]
        L = live
        Q = P[np.ix_(L, L)]
        # probability of reaching the goal: solve on states that can still leave the loop
        try:
            N = np.linalg.inv(np.eye(L.size) - Q)
            proper = True
        except np.linalg.LinAlgError:
            proper = False
        if proper and np.all(np.isfinite(N)) and np.abs(N).max(initial=0) < 1e12:
            prob = (N @ P[np.ix_(L, np.flatnonzero(goal_mask))].sum(axis=1))
            time = N @ d[L]
            lookup = dict(zip(L, range(L.size)))
            pr = prob[lookup[start]] if start in lookup else float(goal_mask[start])
            tm = time[lookup[start]] if start in lookup else 0.0
        else:  # an improper policy: simulate reach probability by power iteration, time infinite
            x = goal_mask.astype(float)
            for _ in range(5000):
                x_new = goal_mask.astype(float)
                x_new[L] = P[L] @ x
                x = x_new
            pr, tm = x[start], np.inf
        key = (round(pr, 9), -tm)
        if best is None or key > best[0]:
            best = (key, pr, tm)
    return best[1], best[2]


@st.composite
def small_mdps(draw):
    n = draw(st.integers(2, 6))
    transitions = {}
    for i in range(n):
        for j in range(draw(st.integers(0, 2 if n > 4 else 3))):
            k = draw(st.integers(1, min(3, n)))
            targets = draw(st.lists(st.integers(0, n - 1), min_size=k, max_size=k, unique=True))
            weights = draw(st.lists(st.integers(1, 9), min_size=k, max_size=k))
            probs = [w / sum(weights) for w in weights]
            duration = draw(st.integers(1, 20))
            transitions[(i, j)] = (float(duration), list(zip(probs, targets)))
    goal = draw(st.sets(st.integers(0, n - 1), min_size=1))
    bad = draw(st.sets(st.integers(0, n - 1), max_size=2))
    return n, transitions, goal, bad


GOAL = ((( ("g", True),),),)
SAFE = ((( ("bad", False),),),)


@settings(max_examples=150, deadline=None)
@given(small_mdps())
def test_optimal_against_brute_force(case):
    check_against_brute_force(case)


@settings(max_examples=60, deadline=None)
@given(small_mdps())
def test_policy_iteration_fallback_against_brute_force(case):
    with mock.patch.object(planner, "TIME_SWEEPS", 0):  # value iteration never settles
        check_against_brute_force(case)


@settings(max_examples=60, deadline=None)
@given(small_mdps())
def test_policy_iteration_on_reach_probabilities_against_brute_force(case):
    with mock.patch.object(planner, "REACH_SWEEPS", 0):  # from where the positive set settles
        check_against_brute_force(case)
    with mock.patch.multiple(planner, REACH_SWEEPS=0, TIME_SWEEPS=0):
        check_against_brute_force(case)


@settings(max_examples=60, deadline=None)
@given(small_mdps(), st.booleans())
def test_sweeps_on_a_grid_and_searches_by_products_give_the_same_floats(case, slow):
    """The paths for large models (`planner._Grid` by scipy's matrix, `reaching` by scipy
    products), forced on small ones, give bitwise the solutions of the numpy paths,
    with value iteration settling or handing over to policy iteration at once."""
    n, transitions, goal, bad = case
    sweeps = {"REACH_SWEEPS": 0, "TIME_SWEEPS": 0} if slow else {}
    solved = []
    for forced in (False, True):
        mdp = explicit_mdp(n, transitions, {"g": goal, "bad": bad})
        large = {"GRID_ROWS": -1 if forced else planner.GRID_ROWS}
        with mock.patch.multiple(planner, **sweeps, **large), \
                mock.patch.object(mdp_module, "NUMPY_EDGES", -1 if forced else mdp_module.NUMPY_EDGES):
            s = planner.solve(mdp, GOAL, SAFE)
            solved.append([(a.dtype, a.tobytes()) for a in (s.class_policy, s.class_success, s.class_duration,
                                                            mdp.acting(GOAL, SAFE))])
    assert solved[0] == solved[1]


@pytest.mark.parametrize("sweeps", [0, 1, 2, 1000])
def test_a_sure_loop_beats_a_quick_gamble(sweeps):
    """A gamble reaches the goal 80 % of the time; a loop of three steps that retries
    does surely, but value iteration sees that late: s2 counts as able to reach the
    goal (by a long shot) before the gamble's value has come round the loop, so the
    first sweeps favour the gamble. Policy iteration from there ends at the loop."""
    transitions = {(0, 0): (1.0, [(0.8, 3), (0.2, 4)]), (0, 1): (10.0, [(1.0, 1)]),
                   (1, 0): (10.0, [(0.01, 3), (0.99, 2)]),
                   (2, 0): (10.0, [(1.0, 0)]), (2, 1): (1.0, [(0.001, 3), (0.999, 4)])}
    with mock.patch.object(planner, "REACH_SWEEPS", sweeps):
        option = plan(explicit_mdp(5, transitions, {"g": {3}, "bad": set()}), 0, GOAL, SAFE)
    assert option.success_probability == pytest.approx(1.0)
    assert option.expected_duration == pytest.approx(2990.0)


def check_against_brute_force(case):
    n, transitions, goal, bad = case
    mdp = explicit_mdp(n, transitions, {"g": goal, "bad": bad})
    start = mdp.initial
    goal_mask, inside = mdp.mask(GOAL), mdp.mask(SAFE)
    option = plan(mdp, start, GOAL, SAFE)
    if goal_mask[start]:
        assert (option.success_probability, option.expected_duration) == (1.0, 0.0)
        return
    if not inside[start]:
        assert option is None
        return
    want_p, want_t = reference(mdp, start, goal_mask, inside)
    if want_p < 1e-12:
        assert option is None
        return
    assert option is not None
    assert option.success_probability == pytest.approx(want_p, abs=1e-8)
    assert option.expected_duration == pytest.approx(want_t, rel=1e-7)
    assert sum(p for p, _ in option.outcomes) == pytest.approx(1.0)
    for p, s in option.outcomes:
        assert goal_mask[s] or not inside[s] or option.policy[s] == -1


def test_prefers_probability_over_speed():
    # from s0: a fast risky action (2 s, 50 % into the bad state) or a slow sure one (30 s)
    mdp = explicit_mdp(4, {(0, 0): (2.0, [(0.5, 1), (0.5, 2)]), (0, 1): (30.0, [(1.0, 1)])},
                       {"g": {1}, "bad": {2}})
    option = plan(mdp, mdp.initial, GOAL, SAFE)
    assert option.success_probability == pytest.approx(1.0)
    assert option.expected_duration == pytest.approx(30.0)
    assert mdp.actions[option.action(mdp.initial)].name == "a1_at_0"
    # without the constraint both reach the goal surely? no: the risky one ends in s2 (a dead end)
    free = plan(mdp, mdp.initial, GOAL, ())
    assert free.success_probability == pytest.approx(1.0)


def test_prefers_speed_among_equally_sure_policies():
    mdp = explicit_mdp(3, {(0, 0): (10.0, [(1.0, 1)]), (0, 1): (3.0, [(1.0, 2)]),
                           (2, 0): (3.0, [(1.0, 1)])}, {"g": {1}, "bad": set()})
    option = plan(mdp, mdp.initial, GOAL, SAFE)
    assert option.expected_duration == pytest.approx(6.0)
    assert option.outcomes == [(pytest.approx(1.0), mdp.index({"s": "s1"}))]


def test_no_path_is_no_option():
    mdp = explicit_mdp(3, {(0, 0): (1.0, [(1.0, 1)]), (1, 0): (1.0, [(1.0, 0)]),
                           (2, 0): (1.0, [(1.0, 2)])}, {"g": {2}, "bad": set()})
    assert plan(mdp, mdp.initial, GOAL, SAFE) is None
    # a goal on a proposition the robot does not define is unreachable too
    assert plan(mdp, mdp.initial, ((( ("elsewhere", True),),),), ()) is None


def test_start_in_goal_is_an_empty_option_and_start_outside_constraint_none():
    mdp = explicit_mdp(2, {(0, 0): (1.0, [(1.0, 1)])}, {"g": {0}, "bad": {0}})
    option = plan(mdp, mdp.initial, GOAL, SAFE)
    assert option.expected_duration == 0.0 and option.success_probability == 1.0
    assert (option.policy == -1).all()
    assert plan(mdp, mdp.initial, ((( ("g", False),),),), SAFE) is None


def test_blocked_action_gives_the_next_best():
    mdp = explicit_mdp(3, {(0, 0): (10.0, [(1.0, 1)]), (0, 1): (3.0, [(1.0, 2)]),
                           (2, 0): (3.0, [(1.0, 1)])}, {"g": {1}, "bad": set()})
    best = plan(mdp, mdp.initial, GOAL, SAFE)
    a = best.action(mdp.initial)
    other = plan(mdp, mdp.initial, GOAL, SAFE, blocked=frozenset({(mdp.initial, a)}))
    assert other.action(mdp.initial) != a
    assert other.expected_duration == pytest.approx(10.0)
