"""`CompiledMDP.choice` (a list's index over a state's actions) against its first form
(a searchsorted over them) on random MDPs: the same row for every enabled (state,
action), the same KeyError for every other."""

import numpy as np
from hypothesis import given, settings

from test_policy_planner import explicit_mdp, small_mdps


def choice_by_search(mdp, i, action):
    lo, hi = int(mdp.choice_ptr[i]), int(mdp.choice_ptr[i + 1])
    pos = lo + int(np.searchsorted(mdp.choice_action[lo:hi], action))
    if pos >= hi or mdp.choice_action[pos] != action:
        raise KeyError(f"action {mdp.actions[action].name!r} is not enabled in state {i}")
    return pos


def outcome(f, *args):
    try:
        return f(*args)
    except KeyError as e:
        return ("KeyError", str(e))


@settings(max_examples=150, deadline=None)
@given(small_mdps())
def test_choice_equals_search(case):
    n, transitions, goal, bad = case
    mdp = explicit_mdp(n, transitions, {"g": goal, "bad": bad})
    enabled = 0
    for i in range(mdp.n_states):
        for a in range(len(mdp.actions)):
            for action in (a, np.int64(a), np.int32(a)):
                found = outcome(mdp.choice, i, action)
                assert found == outcome(choice_by_search, mdp, i, action)
                assert type(found) in (int, tuple)
            enabled += isinstance(found, int)
    assert enabled == mdp.n_choices
