"""Options planned with their conditions as they are where the robot can get to from
its start: one plan for conditions that differ only elsewhere, with the same figures."""

import pytest
from hypothesis import given, settings, strategies as st

from coord_models import check_and_deliver, mobile
from skillweave.coordinator.auction import Context, run_auction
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


def _changes_before(model, q, others, state, keep=False):
    """`TaskModel._changes` as it was, each component given its part of the letter."""
    letter = model.mdp.labels(state) | others
    out = []
    for j in model.relevant:
        c = model.automaton.components[j]
        nxt = c.successors(q[j], letter & c.props)
        t = nxt[0] if nxt else (q[j] if keep else None)
        if t != q[j]:
            out.append((j, t))
    return tuple(out)


def _outcomes_before(model, q, others, start, expected, option):
    """An option's changes, end and most likely changes as `TaskModel._options` computed
    them before it kept what its options share (every outcome state anew)."""
    changes = model._changes if isinstance(model, _Breaking) else \
        lambda *args, **kwargs: _changes_before(model, *args, **kwargs)
    outcomes: dict = {}
    for p, state in option.outcomes:
        change = changes(q, others, model._imagined(state, start, expected))
        outcomes[change] = outcomes.get(change, 0.0) + p
    total = sum(outcomes.values()) or 1.0
    outcomes = sorted(((p / total, c) for c, p in outcomes.items()), key=lambda x: (-x[0], repr(x[1])))
    end = model._imagined(max(option.outcomes, key=lambda x: (x[0], -x[1]))[1], start, expected)
    return tuple(outcomes), end, changes(q, others, end, keep=True)


def _posed_before(model, q, others, start, taken):
    """The options `TaskModel._options` poses (the arguments of `_solution`), as it found
    them before it read each component's acceptance marks once (and every target's)."""
    now, reach, comps = model.mdp.labels(start), Reach.of(model.mdp, start), model.automaton.components
    loops = {}
    for j in model.relevant:
        loop = (model._partial_alive(j, q[j], others) if comps[j].accepting_marks(q[j])
                else model._partial_loop(j, q[j], others))
        if j not in taken and guards.holds(loop, now):
            loops[j] = loop
    constraint = tuple(d for d in loops.values() if d != guards.TRUE_DNF)
    planned_constraint = reach.simplified(constraint)
    alive = {j: model._partial_alive(j, q[j], others) for j in model.relevant if j not in taken}
    if any(d == guards.FALSE_DNF for d in alive.values()):
        return []
    posed = []
    for i in model.relevant:
        s = q[i]
        kept = comps[i].accepting_marks(s)
        for g, t in comps[i].edges(s):
            if t == s or kept - comps[i].accepting_marks(t):
                continue
            goal_i = model._partial(g, others)
            if goal_i == guards.FALSE_DNF or goal_i == guards.TRUE_DNF:
                continue
            goal = (goal_i,) + tuple(d for j, d in alive.items() if j != i and d != guards.TRUE_DNF)
            planned_goal = reach.simplified(goal)
            if planned_goal and guards.FALSE_DNF not in planned_goal:
                posed.append((goal, constraint, planned_goal, planned_constraint))
    return posed


class _Checked(TaskModel):
    """A task model whose options are checked against `_posed_before` and each against
    `_outcomes_before`; ``met`` counts what the checks met: progress with a component in
    acceptance, options, outcome states already seen, imagined ends, equally likely outcomes."""

    def __init__(self, *args, met, **kwargs):
        super().__init__(*args, **kwargs)
        self.met = met

    def _prepare(self, posed) -> None:
        self.posed = list(posed)
        super()._prepare(posed)

    def _options(self, q, others, start, taken, expected=()):
        self.posed = []
        out = super()._options(q, others, start, taken, expected)
        assert self.posed == _posed_before(self, q, others, start, taken)
        comps = self.automaton.components
        self.met["accepting"] += any(comps[j].accepting_marks(q[j]) for j in self.relevant)
        seen = set()
        for planned in out:
            assert (planned.changes, planned.end, planned.most_likely) == _outcomes_before(
                self, q, others, start, expected, planned.option)
            states = {s for _, s in planned.option.outcomes}
            self.met["options"] += 1
            self.met["shared"] += bool(states & seen)
            self.met["imagined"] += planned.end not in states
            self.met["ties"] += len({p for p, _ in planned.changes}) < len(planned.changes)
            seen |= states
        return out


class _Breaking(_Checked):
    """A checked task model for which the letter of every odd MDP state breaks the task
    (staying, where it keeps): outcomes that move and outcomes that break in one option."""

    def _changes(self, q, others, state, keep=False):
        if state % 2:
            self.met["broken"] += 1
            return () if keep else tuple((j, None) for j in self.relevant)
        return super()._changes(q, others, state, keep)


@settings(max_examples=12, deadline=None)
@given(st.integers(3, 9), st.integers(3, 9), st.sampled_from([0.0, 0.1]),
       st.sampled_from([0.25, 0.5]), st.sampled_from([_Checked, _Breaking]))
def test_options_share_their_outcome_states_as_if_each_had_its_own(t1, t2, fail, p_ready, kind):
    """Two bases for two stations, over three selections (each after the first award's
    most likely outcome of the one before): later rounds read outcomes as the earlier
    ones expect, and checked stations are in acceptance."""
    task = check_and_deliver("A1", "A2")
    met = {"accepting": 0, "options": 0, "shared": 0, "imagined": 0, "broken": 0, "ties": 0}
    models = {}
    for name, travel in (("M1", t1), ("M2", t2)):
        aut = task.automaton()
        mdp = mobile(("A1", "A2"), travel=float(travel), fail=fail, p_ready=p_ready).compile()
        models[name] = kind(name, aut, mdp, ValueTable(aut, 30.0), met=met)
    knowledge = {"status_A1": "u", "status_A2": "u"}
    ctx = Context(task.automaton().initial,
                  {r: m.private(m.mdp.initial) for r, m in models.items()}, knowledge)
    bidders = {r: (lambda c, k, m=m: m.bid(c, k, m.mdp.initial)[0]) for r, m in models.items()}
    for _ in range(3):
        awards = run_auction(bidders, ctx).awards.values()
        if not awards:
            break
        ctx = ctx.after(min(awards, key=lambda b: b.round))
    assert met["accepting"] and met["options"] and met["shared"] and met["imagined"]
    assert bool(met["broken"]) == (kind is _Breaking)
    # equally likely outcomes (checking half ready), or ordered by probability alone
    assert met["ties"] if p_ready == 0.5 else met["ties"] < met["options"]
