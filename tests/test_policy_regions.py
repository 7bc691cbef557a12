"""Open skill MDPs: states met, not enumerated, and each option planned on the region it
reaches -- exact against the compiled MDP where both fit, and a world of 12 stations
that the compiled MDP cannot hold runs."""

import json
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from coord_models import BEHAVIORS, Robot, check_and_deliver, mobile
from test_coord_team import of, run
from skillweave.behaviors.library import BehaviorLibrary
from skillweave.clock import SimClock
from skillweave.coordinator.agent import Agent, Team, TeamContext
from skillweave.coordinator.knowledge import tables
from skillweave.coordinator.transport import LocalBus
from skillweave.events import EventBus
from skillweave.policy.mdp import EXPLICIT_LIMIT, SkillMDP
from skillweave.policy.planner import solve
from skillweave.policy.regions import OpenMDP

MODEL = mobile(("A1", "A2", "A3"), travel=6.0, fail=0.1)
FULL = MODEL.compile()
OPEN = MODEL.compile(explicit=False, open_mdp=OpenMDP.of)
LIBRARY = BehaviorLibrary([BEHAVIORS])
LITERALS = [(p, v) for p in FULL.propositions for v in (True, False)]
SAMPLE = range(0, FULL.n_states, 7)  # start states where random options are compared


def conditions(min_dnfs):
    cube = st.lists(st.sampled_from(LITERALS), min_size=1, max_size=2).map(lambda c: tuple(sorted(set(c))))
    dnf = st.lists(cube, min_size=1, max_size=3).map(tuple)
    return st.lists(dnf, min_size=min_dnfs, max_size=3).map(tuple)


def assert_same_option(full_option, open_option):
    assert (full_option is None) == (open_option is None)
    if full_option is None:
        return
    assert open_option.success_probability == pytest.approx(full_option.success_probability, abs=1e-9)
    assert open_option.expected_duration == pytest.approx(full_option.expected_duration, rel=1e-9)
    want = [(p, FULL.state(s)) for p, s in full_option.outcomes]
    got = [(p, OPEN.state(s)) for p, s in open_option.outcomes]
    assert [s for _, s in sorted(got, key=repr)] == [s for _, s in sorted(want, key=repr)]
    np.testing.assert_allclose(sorted(p for p, _ in got), sorted(p for p, _ in want), atol=1e-9)


def assert_same_figures(full, opened, states=range(FULL.n_states)):
    for s in states:
        o = OPEN.index(FULL.state(s))
        assert opened.success[o] == pytest.approx(full.success[s], abs=1e-9)
        if np.isinf(full.duration[s]):
            assert np.isinf(opened.duration[o])
        else:
            assert opened.duration[o] == pytest.approx(full.duration[s], rel=1e-9)
        assert opened.policy[o] == full.policy[s]
        assert opened.can_start(o) == full.can_start(s)


@settings(max_examples=30, deadline=None)
@given(conditions(1), conditions(0))
def test_an_option_on_the_open_mdp_has_the_figures_of_the_compiled_one(goal, constraint):
    full, opened = solve(FULL, goal, constraint), solve(OPEN, goal, constraint)
    assert_same_figures(full, opened, SAMPLE)
    for s in SAMPLE[::6]:
        assert_same_option(full.at(s), opened.at(OPEN.index(FULL.state(s))))


# (goal, constraint): a Condition is a tuple of DNFs, a DNF a tuple of cubes of literals
CHECK = ((((("A1_unknown", False), ("at_A1", True)),),),
         (((("A1_unknown", True),), (("at_A1", False),)),))
DELIVER_A2 = ((((("delivered_F_A2", True),),),), (((("at_A3", False),),),))


@pytest.mark.parametrize("goal, constraint", [CHECK, DELIVER_A2], ids=["check", "deliver"])
def test_every_start_state_of_a_task_option_has_the_compiled_figures(goal, constraint):
    full, opened = solve(FULL, goal, constraint), solve(OPEN, goal, constraint)
    assert_same_figures(full, opened)
    for s in range(FULL.n_states):
        assert_same_option(full.at(s), opened.at(OPEN.index(FULL.state(s))))


def test_the_options_of_one_constraint_are_planned_together_as_each_alone():
    """A region is solved for every option met under its constraint at once."""
    constraint = CHECK[1]
    goals = [CHECK[0], (((("at_F", True),),),), (((("at_A2", True),), (("at_A3", True),)),)]
    mdp = MODEL.compile(explicit=False, open_mdp=OpenMDP.of)
    opened = [solve(mdp, g, constraint) for g in goals]
    start = mdp.index(FULL.state(FULL.initial))
    opened[1].at(start)  # plans all three on the start's region
    assert all(start in o._where for o in opened)
    for g, o in zip(goals, opened):
        full = solve(FULL, g, constraint)
        for s in SAMPLE:
            here = mdp.index(FULL.state(s))
            assert o.success[here] == pytest.approx(full.success[s], abs=1e-9)
            assert o.duration[here] == pytest.approx(full.duration[s], rel=1e-9)
            assert o.policy[here] == full.policy[s]
        assert o.at(start).expected_duration == pytest.approx(full.at(FULL.initial).expected_duration)


def test_an_open_option_posed_by_other_conditions_carries_them_with_the_same_figures():
    goal, constraint = CHECK
    opened = solve(OPEN, goal, constraint)
    asked = (goal + (((("at_home", False),), (("at_home", True),)),), constraint)
    twin = opened.posed(*asked)
    start = OPEN.index(FULL.state(FULL.initial))
    option = twin.at(start)
    assert (option.goal, option.constraint) == asked
    assert opened.at(start).goal == goal
    assert option.expected_duration == opened.at(start).expected_duration
    assert opened.posed(goal, constraint) is opened


def test_a_blocked_action_counts_wherever_its_situation_is_the_same():
    goal, constraint = DELIVER_A2
    start = FULL.index({"loc": "home", "carry": "pA2", "status_A1": "u", "status_A2": "l",
                        "status_A3": "b", "delivered": "none"})
    go = FULL.action_index("goto_F")
    # the executor blocks the action in every state alike on what it reads and writes
    blocked = frozenset((int(t), go) for t in FULL.alike(start, FULL.context(go)))
    full = solve(FULL, goal, constraint, blocked=blocked)
    opened = solve(OPEN, goal, constraint, blocked=frozenset({(OPEN.index(FULL.state(start)), go)}))
    assert full.at(start).action(start) != go
    assert_same_figures(full, opened)
    assert_same_option(full.at(start), opened.at(OPEN.index(FULL.state(start))))
    # and the unblocked option is not touched
    assert solve(OPEN, goal, constraint).at(OPEN.index(FULL.state(start))).action(
        OPEN.index(FULL.state(start))) == go


def test_what_the_team_reads_of_the_model_is_the_same():
    assert tables(OPEN, OPEN.shared_variables) == tables(FULL, FULL.shared_variables)
    assert OPEN.producible() == FULL.producible()
    s = FULL.index({"loc": "A1", "carry": "n", "status_A1": "r", "status_A2": "u",
                    "status_A3": "u", "delivered": "none"})
    o = OPEN.index(FULL.state(s))
    assert OPEN.labels(o) == FULL.labels(s)
    assert sorted(OPEN.enabled(o)) == sorted(FULL.enabled(s))
    load = FULL.action_index("load_A1")
    assert OPEN.duration(o, load) == FULL.duration(s, load)
    assert OPEN.state(OPEN.successor(o, load, "loaded")) == FULL.state(FULL.successor(s, load, "loaded"))
    assert OPEN.digest == MODEL.compile(explicit=False, open_mdp=OpenMDP.of).digest
    with pytest.raises(KeyError):
        OPEN.index({**FULL.state(s), "loc": "nowhere"})


def test_a_world_too_large_to_enumerate_compiles_open():
    stations = tuple(f"A{i + 1}" for i in range(12))
    mdp = mobile(stations).compile(open_mdp=OpenMDP.of)
    assert isinstance(mdp, OpenMDP)
    assert np.prod([len(v.domain) for v in mobile(stations).variables]) > EXPLICIT_LIMIT
    assert mdp.state(mdp.initial)["loc"] == "home"
    assert isinstance(mobile(("A1",)).compile(open_mdp=OpenMDP.of), type(FULL))


@dataclass(frozen=True)
class OpenSkills:
    """A skill model that compiles open whatever its size."""

    skill: SkillMDP

    def compile(self, resources=None, initial=None, memo=None, open_mdp=None):
        return self.skill.compile(resources, initial, memo, explicit=False, open_mdp=open_mdp)


def team(task, robots, seed=0):
    """``robots``: name -> what an Agent takes as its robot file. (team, clock, events)."""
    clock, bus, events, log = SimClock(), LocalBus(), EventBus(), []
    events.subscribe(log.append)
    context = TeamContext(task, bus, clock, events, LIBRARY)
    agents = [Agent(name, robot, {}, context, rng=np.random.default_rng(seed + i))
              for i, (name, robot) in enumerate(robots.items())]
    return Team(agents, bus), clock, log


def comparable(log):
    """Per event its time, kind, source, and data without MDP state numbers (each MDP
    numbers its own), numbers apart."""
    out = []
    for e in log:
        data = {k: v for k, v in e.data.items() if k != "state"}
        out.append(((e.time, e.kind, e.source, json.dumps(data, sort_keys=True, default=str)),
                    _numbers(data)))
    return out


def _numbers(data):
    if isinstance(data, dict):
        return [x for k in sorted(data) for x in _numbers(data[k])]
    if isinstance(data, (list, tuple)):
        return [x for v in data for x in _numbers(v)]
    return [float(data)] if isinstance(data, (int, float)) and not isinstance(data, bool) else []


def test_a_team_on_open_mdps_runs_as_on_compiled_ones():
    task = check_and_deliver("A1", "A2")
    models = {"M1": mobile(("A1", "A2"), travel=5.0, fail=0.05),
              "M2": mobile(("A1", "A2"), travel=6.0, fail=0.05)}
    logs = []
    for robot in (Robot, lambda m: Robot(OpenSkills(m))):
        members, clock, log = team(task, {n: robot(m) for n, m in models.items()})
        run(members, clock, 300)
        logs.append(comparable(log))
    assert all(isinstance(a.mdp, OpenMDP) for a in members.agents)
    assert of(log, "iteration.completed") and of(log, "option.finished")
    want, got = logs
    assert len(got) == len(want)
    for (w, w_numbers), (g, g_numbers) in zip(want, got):
        if w != g:  # the same event; its figures agree to rounding
            assert w[:3] == g[:3]
            np.testing.assert_allclose(g_numbers, w_numbers, rtol=1e-9)


def test_a_team_checks_and_delivers_at_twelve_stations():
    stations = tuple(f"A{i + 1}" for i in range(12))
    task = check_and_deliver(*stations)
    members, clock, log = team(task, {"M1": Robot(mobile(stations, travel=4.0)),
                                      "M2": Robot(mobile(stations, travel=5.0, start="F"))})
    run(members, clock, 120)
    a1, a2 = members.agents
    assert isinstance(a1.mdp, OpenMDP) and a1.mdp.n_states < 10 ** 6
    assert not a1.monitor.violated and a1.progress == a2.progress
    checked = {e.data["variable"] for e in of(log, "knowledge.observed")}
    assert len(checked) >= 6
    assert any(p.startswith("delivered_F") for e in of(log, "labels.changed") for p in e.data["labels"])
    # every option awarded starts: none fails for want of a plan from where it began
    assert not [e for e in of(log, "option.failed") if "no option" in json.dumps(e.data)]
