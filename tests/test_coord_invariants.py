"""Options planned with their conditions as they are where the robot can get to from
its start: one plan for conditions that differ only elsewhere, with the same figures."""

import pytest
from hypothesis import given, settings, strategies as st

from coord_models import check_and_deliver, mobile
from skillweave.coordinator.auction import Context
from skillweave.coordinator import guards
from skillweave.coordinator.invariants import Reach, assigned
from skillweave.coordinator.task_model import TaskModel
from skillweave.coordinator.values import ValueTable
from skillweave.policy.cache import PolicyCache
from skillweave.policy.planner import plan
from skillweave.policy.regions import OpenMDP

MDP = mobile(("A1", "A2"), travel=4.0, fail=0.1).compile()
PROPS = sorted(MDP.propositions)

literals = st.tuples(st.sampled_from(PROPS), st.booleans())
cubes = st.lists(literals, min_size=1, max_size=3).map(lambda c: tuple(sorted(dict(c).items())))
dnfs = st.lists(cubes, min_size=1, max_size=3).map(tuple)
conditions = st.lists(dnfs, max_size=3).map(tuple)


BUSY = MDP.index({"loc": "home", "carry": "n", "status_A1": "u", "status_A2": "b",
                  "delivered": "none"})


def test_a_busy_station_is_fixed_for_a_base_and_an_unchecked_one_is_not():
    # nor can the busy station's product be delivered
    assert Reach.of(MDP, BUSY).fixed == {"A2_unknown": False, "A2_ready": False,
                                         "delivered_F_A2": False}
    assert Reach.of(MDP, MDP.initial).fixed == {}
    away = ((("A2_unknown", True),), (("at_A2", False),))        # A2_unknown | !at_A2
    checked = ((("A2_unknown", False), ("at_A2", False)),)       # !A2_unknown & !at_A2
    stay_away = ((("at_A2", False),),)
    busy, anywhere = Reach.of(MDP, BUSY), Reach.of(MDP, MDP.initial)
    assert busy.simplified((away,)) == busy.simplified((checked,)) == (stay_away,)
    assert anywhere.simplified((checked, away)) == tuple(sorted((away, checked)))
    # what holds everywhere is left out, what holds nowhere is false
    assert anywhere.simplified((((("at_A2", False),), (("A2_unknown", False), ("at_A2", True)),
                                 (("A2_unknown", True),)),)) == ()
    ready = ((("A2_ready", True),),)
    assert busy.simplified((ready, stay_away)) == ((), stay_away)


@settings(max_examples=150, deadline=None)
@given(st.integers(0, MDP.n_states - 1), conditions, conditions)
def test_the_simplified_option_has_the_figures_of_the_posed_one(start, goal, constraint):
    _same_figures(MDP, start, goal, constraint)


def _same_figures(mdp, start, goal, constraint):
    """The option planned on the simplified conditions has the posed one's figures."""
    reach = Reach.of(mdp, start)
    posed = plan(mdp, start, goal, constraint)
    planned = plan(mdp, start, reach.simplified(goal), reach.simplified(constraint))
    assert (posed is None) == (planned is None)
    if posed is not None:
        assert planned.success_probability == pytest.approx(posed.success_probability, abs=1e-9)
        assert planned.expected_duration == pytest.approx(posed.expected_duration, rel=1e-9)


def test_progress_that_differs_only_in_what_the_robot_cannot_change_costs_no_plan():
    """A2 was found busy: the base's model keeps it busy, so its component idling with
    or without the check held (guards ``A2_unknown | !at_A2`` and ``!A2_unknown &
    !at_A2``) asks the same of every option from here: stay away from A2."""
    task = check_and_deliver("A1", "A2")
    aut = task.automaton()
    cache = PolicyCache()
    model = TaskModel("M", aut, MDP, ValueTable(aut, 30.0), cache=cache)
    start = BUSY
    a1, a2 = aut.components

    def state(component, name):
        return next(s for s in component.states if component.state_name(s).endswith(name))

    options, plans = [], []
    for held in ("(idle,free,free)", "(idle,free,held)"):
        q = (state(a1, "(idle,free,free)"), state(a2, held))
        ctx = Context(q, {"M": model.private(start)}, {"status_A1": "u", "status_A2": "b"})
        options.append({c.name: c for c in model.candidates(ctx, start)})
        plans.append(cache.misses)
    assert plans[0] > 0 and plans[1] == plans[0]
    first, second = options
    assert first.keys() == second.keys()
    for name, c in first.items():
        other = second[name]
        assert other.option.constraint != c.option.constraint   # posed differently ...
        assert other.option.expected_duration == c.option.expected_duration   # ... one plan
        ref = plan(MDP, start, other.option.goal, other.option.constraint)
        assert other.option.expected_duration == pytest.approx(ref.expected_duration)


OPEN = mobile(("A1", "A2"), travel=4.0, fail=0.1).compile(explicit=False, open_mdp=OpenMDP.of)


def test_an_open_mdp_bounds_what_the_robot_can_reach_by_the_values_of_each_variable():
    """It enumerates no states ahead: the values each variable can take from the start
    bound them, and a busy station is fixed there as in the compiled MDP."""
    busy = Reach.of(OPEN, OPEN.index(MDP.state(BUSY)))
    assert busy.fixed == Reach.of(MDP, BUSY).fixed
    away = ((("A2_unknown", True),), (("at_A2", False),))
    checked = ((("A2_unknown", False), ("at_A2", False)),)
    assert busy.simplified((away,)) == busy.simplified((checked,)) == (((("at_A2", False),),),)
    # a DNF true whatever the values (!A2_unknown & at_A2 | A2_unknown | !at_A2) is left out
    anywhere = Reach.of(OPEN, OPEN.initial)
    assert anywhere.simplified((((("A2_unknown", False), ("at_A2", True)), (("A2_unknown", True),),
                                 (("at_A2", False),)),)) == ()


@settings(max_examples=100, deadline=None)
@given(st.integers(0, MDP.n_states - 1), conditions, conditions)
def test_the_simplified_option_on_an_open_mdp_has_the_figures_of_the_posed_one(start, goal, constraint):
    _same_figures(OPEN, OPEN.index(MDP.state(start)), goal, constraint)


def _assigned_before(dnf, values):
    """`invariants.assigned` as it was, setting the values cube by cube in every case."""
    out = []
    for cube in dnf:
        kept = []
        for p, v in cube:
            if p not in values:
                kept.append((p, v))
            elif values[p] != v:
                break
        else:
            if not kept:
                return guards.TRUE_DNF
            out.append(tuple(kept))
    return guards.simplify(out)


def _simplified_before(reach, condition):
    """`Reach.simplified` as it was (each DNF looked up three times)."""
    out = set()
    for dnf in condition:
        if dnf not in reach._dnfs:
            reach._dnfs[dnf] = reach._simplified(dnf)
        out.add(reach._dnfs[dnf])
    out.discard(None)
    return tuple(sorted(out))


any_dnfs = st.lists(st.lists(literals, max_size=3).map(tuple), max_size=4).map(tuple)  # () too


@settings(max_examples=200, deadline=None)
@given(any_dnfs, st.dictionaries(st.sampled_from(PROPS), st.booleans(), max_size=3))
def test_assigning_nothing_simplifies_as_assigning_did(dnf, values):
    assert assigned(dnf, values) == _assigned_before(dnf, values)
    assert assigned(dnf, {}) == _assigned_before(dnf, {})


@settings(max_examples=100, deadline=None)
@given(st.sampled_from([MDP.initial, BUSY]),
       st.lists(st.lists(any_dnfs, max_size=3).map(tuple), min_size=1, max_size=4))
def test_simplified_conditions_are_as_they_were(start, conditions):
    """On one Reach in turn (its DNFs remembered), as on another the old way; false and
    true DNFs too."""
    new, old = Reach.of(MDP, start), Reach.of(MDP, start)
    for condition in conditions:
        assert new.simplified(condition) == _simplified_before(old, condition)

