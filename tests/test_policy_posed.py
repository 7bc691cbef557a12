"""A solution `posed` by conditions written otherwise: its options are those of the
solution it was posed from, with the conditions asked for, whichever of the two is
asked first at a start (its outcomes are counted in the goal planned for, whose mask
the key memoized)."""

import numpy as np
from hypothesis import given, settings, strategies as st

from test_policy_planner import GOAL, SAFE, explicit_mdp, small_mdps
from skillweave.policy import planner

# the states of GOAL, written otherwise (g, or g and bad)
GOAL_AGAIN = (((("g", True),), (("g", True), ("bad", True))),)


def figures(option):
    if option is None:
        return None
    return (option.policy.tobytes(), option.policy.dtype, repr(option.expected_duration),
            repr(option.success_probability), [(repr(p), s) for p, s in option.outcomes],
            option.start, option.digest, type(option.expected_duration), type(option.success_probability))


@settings(max_examples=120, deadline=None)
@given(small_mdps(), st.booleans())
def test_posed_options_equal_planned(case, posed_first):
    n, transitions, goal, bad = case
    mdp = explicit_mdp(n, transitions, {"g": goal, "bad": bad})
    alone = planner.solve(mdp, GOAL, SAFE)
    planned = planner.solve(mdp, GOAL, SAFE)
    posed = planned.posed(GOAL_AGAIN, SAFE)
    assert np.array_equal(mdp.mask(GOAL), mdp.mask(GOAL_AGAIN))
    for start in range(mdp.n_states):
        first, second = (posed, planned) if posed_first else (planned, posed)
        a, b = first.at(start), second.at(start)
        expected = figures(alone.at(start))
        assert figures(a) == figures(b) == expected
        for solution, option in ((first, a), (second, b)):
            if option is not None:
                assert option.goal is solution.goal and option.constraint is solution.constraint
