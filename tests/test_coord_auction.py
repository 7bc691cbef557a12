"""Sequential auctions over planned options: the corner cases of the paper's section 6.2."""


import pytest
from hypothesis import given, strategies as st

from coord_models import check_and_deliver, check_supplies, mobile, station
from skillweave.coordinator import guards
from skillweave.coordinator.auction import Auction, Bid, Context, decode, encode, no_bid, run_auction
from skillweave.coordinator.feasibility import TaskInfeasible, check
from skillweave.coordinator.task_model import FLOW_WEIGHT, TaskModel, partial
from skillweave.coordinator.values import ValueTable
from skillweave.policy.planner import plan


def team(task, mdps, typical=30.0):
    """One TaskModel per robot, each with its own automaton (nothing shared)."""
    models = {}
    for name, mdp in mdps.items():
        aut = task.automaton() if len(models) == 0 else type(task.automaton())(
            task.automaton().components, task.automaton().labels)
        models[name] = TaskModel(name, aut, mdp, ValueTable(aut, typical))
    return models


def start_context(task, models):
    knowledge = {}
    for m in models.values():
        knowledge.update(m.profile.initial)
    return Context(task.automaton().initial,
                   {r: m.private(m.mdp.initial) for r, m in models.items()}, knowledge)


def auction(task, models):
    ctx = start_context(task, models)
    bidders = {r: (lambda c, k, m=m: m.bid(c, k, m.mdp.initial)[0]) for r, m in models.items()}
    return run_auction(bidders, ctx)


# ---------------------------------------------------------------- the pure auction

values = st.one_of(st.none(), st.integers(0, 5).map(float))


@given(st.dictionaries(st.sampled_from("abcdef"), values, min_size=1))
def test_rounds_award_in_value_order_with_name_ties_and_stop_when_nobody_bids(static):
    """Bids that do not depend on the context: the awards are the robots with a value,
    sorted by (value, name), and a round of no bids ends the auction."""
    bidders = {r: (lambda ctx, k, r=r: Bid(r, k, static[r], next_progress=ctx.progress + 1)
                   if static[r] is not None else no_bid(r, k)) for r in static}
    a = run_auction(bidders, Context(0))
    expected = sorted((v, r) for r, v in static.items() if v is not None)
    assert [(b.value, b.robot) for b in sorted(a.awards.values(), key=lambda b: b.round)] == expected
    assert [b.round for b in a.awards.values()] == sorted(b.round for b in a.awards.values())
    assert a.done and a.context.progress == len(expected)


def test_offers_are_idempotent_and_out_of_round_bids_ignored():
    a = Auction(1, ["x", "y"], Context(0))
    assert a.offer(Bid("x", 2, 1.0)) is None          # wrong round
    assert a.offer(Bid("x", 1, 3.0)) is None
    assert a.offer(Bid("x", 1, 0.0)) is None          # repeated: the first one counts
    assert a.offer(Bid("z", 1, 0.0)) is None          # not a member
    winner = a.offer(Bid("y", 1, 2.0, next_progress=5))
    assert winner.robot == "y" and a.round == 2 and a.context.progress == 5
    assert a.bidders == ("x",)


def test_bids_round_trip_through_json_bodies():
    b = Bid("M1", 3, 12.5, "reach at_A1", "t", 4.0, ((0.7, (2, 0)), (0.3, (1, 0))), (2, 0),
            ("at_A1",), {"status_A1": "b"})
    assert Bid.from_body(b.to_body()) == b
    assert decode(encode((frozenset({1, 2}), (3, "a")))) == (frozenset({1, 2}), (3, "a"))


# ---------------------------------------------------------------- partial guards

def brute(dnf, labels):
    return any(all((p in labels) == v for p, v in c) for c in dnf)


props = st.sampled_from(["a", "b", "c", "d"])
cubes = st.lists(st.tuples(props, st.booleans()), max_size=3).map(
    lambda c: tuple(sorted(dict(c).items())))


@given(st.lists(cubes, max_size=4).map(tuple), st.frozensets(props), st.frozensets(props),
       st.frozensets(props))
def test_partial_evaluation_agrees_with_evaluating_the_whole_team(dnf, others, mine, own):
    """partial(g) evaluated on my labels == g evaluated on (others' true) | (my labels),
    for every label set of mine within my vocabulary (foreign propositions false)."""
    own = own & mine
    reduced = partial(dnf, others, mine)
    assert brute(reduced, own) == brute(dnf, (others | own))


_BASE = mobile(("A1",), travel=3).compile()
_base_props = st.sampled_from(sorted(_BASE.propositions) + ["a", "b"])
_base_cubes = st.lists(st.tuples(_base_props, st.booleans()), max_size=3).map(
    lambda c: tuple(sorted(dict(c).items())))


@given(st.lists(st.tuples(st.lists(_base_cubes, max_size=3).map(tuple),
                          st.one_of(st.just(frozenset()), st.frozensets(_base_props))),
                min_size=1, max_size=6))
def test_a_robot_remembers_each_partial_guard_by_the_others_it_reads(calls):
    """Keyed by the guard and the part of the others' propositions it reads (none when
    the others hold none), the remembered guard is the one partial gives."""
    task = check_and_deliver("A1")
    m = team(task, {"M": _BASE})["M"]
    for dnf, others in calls:
        assert m._partial(dnf, others) == partial(dnf, others, m.vocabulary)
        assert (dnf, others & guards.props(dnf)) in m._partials
    assert len(m._partials) == len({(d, o & guards.props(d)) for d, o in calls})


# ---------------------------------------------------------------- corner cases of 6.2

def test_all_robots_different_each_takes_its_own_skills():
    task = check_and_deliver("A1", "A2")
    models = team(task, {"M1": mobile(("A1",), travel=5).compile(),
                         "M2": mobile(("A2",), travel=7).compile()})
    assert models["M1"].relevant == (0,) and models["M2"].relevant == (1,)
    a = auction(task, models)
    assert set(a.awards) == {"M1", "M2"}
    assert "A1" in a.awards["M1"].option and "A2" in a.awards["M2"].option


def test_homogeneous_team_first_round_goes_to_the_fastest_robot():
    task = check_and_deliver("A1")
    models = team(task, {"slow": mobile(("A1",), travel=9).compile(),
                         "fast": mobile(("A1",), travel=4).compile()})
    a = auction(task, models)
    first = min(a.awards.values(), key=lambda b: b.round)
    assert first.robot == "fast" and first.round == 1
    # its expected duration is the closed form: drive there, check (8 s)
    assert first.expected_duration == pytest.approx(4 + 8)
    # and every option of the slow robot for the same move takes longer
    slow = models["slow"].candidates(start_context(task, models), models["slow"].mdp.initial)
    assert min(c.option.expected_duration for c in slow) == pytest.approx(9 + 8)


def test_later_rounds_prepare_other_sub_tasks_in_parallel():
    task = check_and_deliver("A1", "A2")
    models = team(task, {"M1": mobile(("A1", "A2"), travel=5).compile(),
                         "M2": mobile(("A1", "A2"), travel=6).compile()})
    a = auction(task, models)
    r1 = next(b for b in a.awards.values() if b.round == 1)
    r2 = next(b for b in a.awards.values() if b.round == 2)
    assert r1.robot == "M1" and r2.robot == "M2"
    # round 2 was planned from the progress round 1 is expected to reach
    assert r1.next_progress != task.automaton().initial
    changed = [i for i, (x, y) in enumerate(zip(task.automaton().initial, r1.next_progress)) if x != y]
    assert len(changed) == 1
    moved = [i for i, (x, y) in enumerate(zip(r1.next_progress, r2.next_progress)) if x != y]
    assert moved and moved != changed                  # the other station
    assert r2.knowledge and r1.knowledge and set(r1.knowledge) != set(r2.knowledge)


def test_option_figures_match_the_planner_and_outcomes_sum_to_one():
    task = check_and_deliver("A1")
    models = team(task, {"M": mobile(("A1",), travel=3, p_ready=0.25).compile()})
    m = models["M"]
    ctx = start_context(task, models)
    for c in m.candidates(ctx, m.mdp.initial):
        ref = plan(m.mdp, m.mdp.initial, c.option.goal, c.option.constraint)
        assert c.option.expected_duration == pytest.approx(ref.expected_duration)
        assert sum(p for p, _ in c.outcomes) == pytest.approx(1.0)
        # alone, the robot's finish is the team's: the duration plus the expected work
        # left (typical per move), with its mean finish time (its own) weighed in
        v = sum(p * m.values(q) for p, q in c.outcomes)
        assert c.value == pytest.approx((1 + FLOW_WEIGHT) * (c.option.expected_duration + v))
    # checking finds the station busy with 0.75, ready with 0.25
    busy = next(c for c in m.candidates(ctx, m.mdp.initial) if "!A1_ready" in c.name)
    assert sorted(p for p, _ in busy.outcomes) == pytest.approx([0.25, 0.75])


def test_a_failed_option_is_penalized_until_its_component_moves():
    task = check_and_deliver("A1")
    models = team(task, {"M": mobile(("A1",), travel=3).compile()})
    m = models["M"]
    ctx = start_context(task, models)
    best = m.candidates(ctx, m.mdp.initial)[0]
    m.penalize(best)
    again = next(c for c in m.candidates(ctx, m.mdp.initial) if c.name == best.name)
    assert again.value == pytest.approx(best.value + m.penalty)
    m.forgive(ctx.progress, best.next_progress)
    again = next(c for c in m.candidates(ctx, m.mdp.initial) if c.name == best.name)
    assert again.value == pytest.approx(best.value)


def test_values_learn_from_observed_durations():
    task = check_and_deliver("A1")
    aut = task.automaton()
    v = ValueTable(aut, typical=30.0, rate=0.5)
    q0 = aut.initial
    prior = v(q0)
    assert prior == 30.0 * aut.moves_to_accept(q0)
    q1 = aut.component_edges(q0)[0][2]
    v.update(q0, None, 10.0, q1, completed=False)
    assert v(q0) == pytest.approx(prior + 0.5 * (10.0 + v(q1) - prior))
    v.update(q0, None, 10.0, q1, completed=True)   # an iteration ended: nothing left after it
    assert v.learned[(q0, None)] < prior
    v.set_pending([])                                # nothing pending: a fresh table
    assert v(q0) == 0.0



@given(st.sets(st.integers(0, 2)), st.data())
def test_value_tables_read_each_components_moves_for_the_pending_ones_only(pending, data):
    """Two tables of one automaton (two robots of an embedded team) read the moves its
    components remember; each sets its own pending components and learns on its own."""
    aut = check_and_deliver("A1", "A2", "A3").automaton()
    a, b = ValueTable(aut, typical=30.0), ValueTable(aut, typical=30.0)
    a.set_pending(pending)
    q = tuple(data.draw(st.sampled_from(c.states)) for c in aut.components)
    want = sum(30.0 * float(c.moves_to_accept(s)) for i, (c, s) in enumerate(zip(aut.components, q))
               if i in pending)
    assert a.prior(q) == want
    assert b.prior(q) == sum(30.0 * float(c.moves_to_accept(s)) for c, s in zip(aut.components, q))
    for c in aut.components:
        assert c.moves() == tuple(float(c.moves_to_accept(s)) for s in c.states)
    b.update(q, None, 5.0, q, completed=True)
    assert (q, a.pending) not in a.learned and a.prior(q) == want


# ---------------------------------------------------------------- feasibility

def test_infeasible_task_names_pattern_and_proposition():
    task = check_and_deliver("A1", "A3")
    vocab = frozenset(mobile(("A1",)).compile().propositions)
    with pytest.raises(TaskInfeasible) as e:
        check(task.automaton(), vocab)
    text = str(e.value)
    assert "check_and_deliver(A3, F)" in text and "at_A3" in text
    assert "check_and_deliver(A1, F)" not in text
    check(check_and_deliver("A1").automaton(), vocab)   # the feasible part passes


# ---------------------------------------------------------------- knowledge profiles

@given(st.data())
def test_labels_split_into_private_ones_and_what_the_knowledge_makes_true(data):
    """For every state: labels = private labels | the profile's labels of its shared values,
    which is what lets every agent rebuild the team's letter from reports and knowledge."""
    from skillweave.coordinator.knowledge import derived, profile

    mdp = MDP_2
    prof = profile(mdp)
    i = data.draw(st.integers(0, mdp.n_states - 1))
    state = mdp.state(i)
    shared = {v: state[v] for v in mdp.shared_variables}
    private = mdp.labels(i) - prof.propositions
    assert mdp.labels(i) == private | derived(prof, shared)
    assert not any(p.startswith("at_") for p in prof.propositions)


MDP_2 = mobile(("A1", "A2")).compile()


def test_one_observation_may_move_several_components():
    """Knowing the need moves both check_supplies patterns at once: the station still
    has its option, and its outcomes move both components."""
    task = check_supplies("s1", "s2")
    models = team(task, {"AS": station(p_need=0.6, supplies=("s1", "s2")).compile()})
    m = models["AS"]
    options = m.candidates(start_context(task, models), m.mdp.initial)
    assert options
    q0 = task.automaton().initial
    moved = {tuple(i for i in range(2) if q[i] != q0[i]) for c in options for _, q in c.outcomes}
    assert (0, 1) in moved
    assert sum(p for p, _ in options[0].outcomes) == pytest.approx(1.0)


def test_a_later_round_offers_only_what_the_robot_can_start_from_what_is_known():
    """M1 carries A1's product to F (round 1). Round 2 plans from the progress M1's
    delivery is expected to reach, but M2 starts from what the team knows now: A1's
    product is loaded, so A1 cannot be checked again before the delivery. Planned from
    the expected status (unknown, as in the first design) M2 would win "check A1" and
    fail it at once; now it has nothing to bid, and every award starts."""
    task = check_and_deliver("A1")
    mdps = {"M1": mobile(("A1",), travel=5).compile(), "M2": mobile(("A1",), travel=6).compile()}
    models = team(task, mdps)
    comp = task.automaton().components[0]
    # A1 was seen ready and its product is loaded: still owed, re-checking it is forbidden
    owed = next(s for s in comp.states if comp.state_name(s).endswith("(owed,held,free)"))
    m1 = mdps["M1"].index({"loc": "A1", "carry": "pA1", "status_A1": "l", "delivered": "none"})
    starts = {"M1": m1, "M2": mdps["M2"].initial}
    ctx = Context((owed,), {r: models[r].private(s) for r, s in starts.items()},
                  {"status_A1": "l"})
    offered = {}

    def bidder(c, k, r):
        bid, cand = models[r].bid(c, k, starts[r])
        offered[r] = cand
        return bid

    a = run_auction({r: (lambda c, k, r=r: bidder(c, k, r)) for r in models}, ctx)
    r1 = a.awards["M1"]
    assert r1.round == 1 and "delivered_F_A1" in r1.option
    assert "M2" not in a.awards
    for r in a.awards:   # the awarded policy acts in the robot's real state
        s = models[r].start_state(ctx, starts[r])
        assert offered[r].option.action(s) in mdps[r].enabled(s)


CD = check_and_deliver("A1").automaton().components[0]
CD_PROPS = sorted(CD.props)


@given(st.frozensets(st.sampled_from(CD_PROPS)),
       st.lists(st.frozensets(st.sampled_from(CD_PROPS)), max_size=3),
       st.lists(st.frozensets(st.sampled_from(CD_PROPS)), min_size=1, max_size=3))
def test_restricting_to_the_producible_propositions_keeps_exactly_their_words(producible, prefix, cycle):
    """The restricted automaton accepts a lasso word iff the original accepts the word
    with every proposition the team cannot make true removed (it is false forever)."""
    from skillweave.coordinator.feasibility import restrict

    restricted = restrict(CD, producible)
    cut = lambda word: [letter & producible for letter in word]
    assert restricted.accepts(prefix, cycle) == CD.accepts(cut(prefix), cut(cycle))
