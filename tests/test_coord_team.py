"""The team runtime end to end: agents on a bus, executors, test behaviours, simulated clock."""

import numpy as np
import pytest

from coord_models import BEHAVIORS, Robot, check_and_deliver, mobile
from skillweave.behaviors.library import BehaviorLibrary
from skillweave.clock import SimClock
from skillweave.coordinator.agent import Agent, Team, TeamContext
from skillweave.coordinator.automata import Monitor
from skillweave.coordinator.feasibility import TaskInfeasible
from skillweave.coordinator.transport import LocalBus, LossyBus
from skillweave.events import EventBus

LIBRARY = BehaviorLibrary([BEHAVIORS])


def make_team(task, robots, bus=None, clock=None, seed=0):
    """``robots``: name -> skill MDP. Returns (team, clock, events list)."""
    clock = clock or SimClock()
    bus = bus if bus is not None else LocalBus()
    events = EventBus()
    log = []
    events.subscribe(log.append)
    agents = [Agent(name, Robot(mdp), {}, TeamContext(task, bus, clock, events, LIBRARY),
                    rng=np.random.default_rng(seed + i))
              for i, (name, mdp) in enumerate(robots.items())]
    return Team(agents, bus), clock, log


def run(team, clock, seconds, dt=0.1):
    team.start()
    for _ in range(int(seconds / dt)):
        clock.advance(dt)
        team.tick()


def of(log, kind, source=None):
    return [e for e in log if e.kind == kind and (source is None or e.source == source)]


def test_two_robots_check_and_deliver_for_many_iterations_and_the_task_holds():
    task = check_and_deliver("A1", "A2")
    team, clock, log = make_team(task, {"M1": mobile(("A1", "A2"), travel=5.0),
                                        "M2": mobile(("A1", "A2"), travel=6.0)})
    run(team, clock, 600)
    a1, a2 = team.agents
    assert a1.monitor.iterations >= 10
    assert a1.monitor.iterations == a2.monitor.iterations
    assert not a1.monitor.violated and a1.progress == a2.progress
    # every agent saw the same progress, letter by letter
    seen = {name: [(e.data["from"], e.data["to"], tuple(e.data["letter"]))
                   for e in of(log, "progress.changed", name)] for name in ("M1", "M2")}
    assert seen["M1"] == seen["M2"]
    # the recorded letters (every one, task.letter) satisfy the task: an independent
    # monitor follows them, and the changes among them are the progress.changed events
    monitor = Monitor(check_and_deliver("A1", "A2").automaton())
    aut = monitor.aut
    letters = [e.data for e in of(log, "task.letter", "M1")]
    assert letters == [e.data for e in of(log, "task.letter", "M2")]
    changes = []
    for d in letters:
        before = aut.state_name(monitor.state)
        monitor.step(d["letter"])
        assert not monitor.violated
        assert aut.state_name(monitor.state) == d["progress"]
        if d["progress"] != before:
            changes.append((before, d["progress"], tuple(d["letter"])))
    assert changes == seen["M1"]
    assert monitor.iterations == a1.monitor.iterations
    assert [e.data["iteration"] for e in of(log, "iteration.completed", "M1")] == \
        list(range(1, a1.monitor.iterations + 1))
    # products were delivered, and both robots worked
    delivered = [e for e in of(log, "labels.changed") if any(p.startswith("delivered_F") for p in e.data["labels"])]
    assert delivered
    for name in ("M1", "M2"):
        assert any(e.data["status"] == "succeeded" for e in of(log, "option.finished", name))
        assert of(log, "auction.bid", name) and of(log, "auction.award", name)
    # observations were broadcast by whoever made them, and only by that robot
    for e in of(log, "knowledge.observed"):
        assert e.data["variable"].startswith("status_")
    # with the robots paused and the messages delivered, every agent's letter is the
    # union of the robots' true labels
    for _ in range(50):
        clock.advance(0.1)
        for a in team.agents:
            a.endpoint.poll()
            a.endpoint.flush()
    assert all(a.endpoint.idle for a in team.agents)
    truth = frozenset().union(*(a.mdp.labels(a.executor.state) for a in team.agents))
    assert a1.letter == a2.letter == truth


def first_allocation(bus_factory):
    clock = SimClock()
    task = check_and_deliver("A1", "A2")
    team, clock, log = make_team(task, {"M1": mobile(("A1", "A2"), travel=5.0),
                                        "M2": mobile(("A1", "A2"), travel=6.0),
                                        "M3": mobile(("A1", "A2"), travel=7.0)},
                                 bus=bus_factory(clock), clock=clock)
    team.start()
    for _ in range(600):
        clock.advance(0.05)
        team.tick()
        if len(of(log, "option.started")) >= 2:
            break
    awards = sorted((e.data["round"], e.data["winner"], e.data["option"]) for e in of(log, "auction.award"))
    return awards, [a.epoch for a in team.agents]


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_lossy_delaying_bus_gives_the_same_allocation(seed):
    perfect, _ = first_allocation(lambda clock: LocalBus())
    lossy, epochs = first_allocation(lambda clock: LossyBus(clock, loss=0.3, duplicate=0.2,
                                                            delay=(0.0, 0.3), seed=seed))
    assert perfect and lossy == perfect
    assert len(set(epochs)) == 1


def test_an_option_that_fails_is_reauctioned_and_another_robot_finishes_it():
    task = check_and_deliver("A1")
    # M1 is fast on paper, but its navigation always fails
    team, clock, log = make_team(task, {"M1": mobile(("A1",), travel=3.0, fail=0.05, real_fail=1.0),
                                        "M2": mobile(("A1",), travel=8.0)})
    run(team, clock, 200)
    first = min(of(log, "auction.award"), key=lambda e: e.time)
    assert first.data["winner"] == "M1"
    failed = of(log, "option.failed", "M1")
    failed = [e for e in failed if "option" in e.data]
    assert failed
    later = [e for e in of(log, "auction.award", "M2") if e.time >= failed[0].time]
    assert later, "the failed option went to nobody"
    done = [e for e in of(log, "option.finished", "M2") if e.time >= failed[0].time
            and e.data["status"] in ("succeeded", "violated")]
    assert done
    assert team.agents[0].monitor.iterations >= 1     # the team finished the task once


def test_an_infeasible_task_is_rejected_before_anything_runs():
    task = check_and_deliver("A1", "A3")
    team, clock, log = make_team(task, {"M1": mobile(("A1",)), "M2": mobile(("A1",))})
    with pytest.raises(TaskInfeasible) as e:
        team.start()
    assert "check_and_deliver(A3, F)" in str(e.value) and "A3" in str(e.value)
    assert log == []


def test_two_teams_run_side_by_side_in_one_process():
    task = check_and_deliver("A1")
    one = make_team(task, {"M1": mobile(("A1",), travel=4.0)}, seed=1)
    two = make_team(task, {"M1": mobile(("A1",), travel=4.0)}, seed=1)
    for team, clock, _ in (one, two):
        team.start()
    for _ in range(1000):
        for team, clock, _ in (one, two):
            clock.advance(0.1)
            team.tick()
    strip = lambda log: [(e.time, e.kind, e.source, sorted(e.data)) for e in log]
    assert strip(one[2]) == strip(two[2]) and one[0].agents[0].monitor.iterations > 0


def test_settings_mistakes_are_named_by_key():
    from skillweave.coordinator.agent import Settings

    bad = dict(Settings.problems({"retry": 0.2, "retries": 2.5, "bogus": 1, "learning_rate": "x"}))
    assert set(bad) == {"retries", "bogus", "learning_rate"}
    assert "unknown setting" in bad["bogus"] and "whole number" in bad["retries"]
    with pytest.raises(ValueError, match="bogus"):
        Settings.of({"bogus": 1})
    assert Settings.of({"retry": 0.2}).retry == 0.2


def test_heterogeneous_team_station_observes_needs_and_the_mobile_robot_supplies():
    """All robots different: the station checks the need (knowledge the mobile robot
    does not model), the mobile robot delivers; each takes only its own skills."""
    from coord_models import check_supplies, station, supplier

    task = check_supplies()
    team, clock, log = make_team(task, {"AS": station(p_need=0.5), "M1": supplier()}, seed=3)
    run(team, clock, 400)
    station_agent, mobile_agent = team.agents
    assert station_agent.monitor.iterations == mobile_agent.monitor.iterations >= 10
    station_awards = [e.data["option"] for e in of(log, "auction.award", "AS")]
    mobile_awards = [e.data["option"] for e in of(log, "auction.award", "M1")]
    assert station_awards and all("need" in o and "delivered" not in o for o in station_awards)
    assert mobile_awards and all("delivered" in o and "need" not in o for o in mobile_awards)
    needs = [e for e in of(log, "knowledge.observed", "AS") if e.data["value"] == "s1"]
    deliveries = [e for e in of(log, "labels.changed", "M1") if "delivered_A1_s1" in e.data["labels"]]
    assert needs and deliveries and len(deliveries) <= len(needs)
    # "just delivered" is one event: it is in the letter of the delivery and no other
    letters = [e.data["letter"] for e in of(log, "progress.changed", "M1")]
    assert sum("delivered_A1_s1" in l for l in letters) <= len(deliveries)
    monitor = Monitor(check_supplies().automaton())
    for l in letters:
        monitor.step(l)
        assert not monitor.violated
    assert monitor.iterations == mobile_agent.monitor.iterations


def test_a_long_run_on_a_lossy_bus_keeps_every_agent_on_the_same_progress():
    clock = SimClock()
    bus = LossyBus(clock, loss=0.2, duplicate=0.1, delay=(0.0, 0.3), seed=11)
    task = check_and_deliver("A1", "A2")
    team, clock, log = make_team(task, {"M1": mobile(("A1", "A2"), travel=5.0),
                                        "M2": mobile(("A1", "A2"), travel=6.0)},
                                 bus=bus, clock=clock)
    run(team, clock, 400)
    a1, a2 = team.agents
    assert bus.lost > 0
    assert a1.monitor.iterations >= 5 and not a1.monitor.violated
    n = min(len(of(log, "task.letter", "M1")), len(of(log, "task.letter", "M2")))
    assert n > 20
    assert [e.data for e in of(log, "task.letter", "M1")][:n] == \
        [e.data for e in of(log, "task.letter", "M2")][:n]


def test_a_robot_inside_a_drive_bids_from_where_the_drive_ends():
    """M2 drives 20 s to A2, a drive it cannot interrupt. When M1's check of A1 moves
    the progress at 13 s, M2 bids from A2 (7 s away), not from the home it left: its
    check of A2 is the rest of the drive plus the check, and nothing it is awarded has
    to start anywhere else."""
    task = check_and_deliver("A1", "A2")
    team, clock, log = make_team(task, {"M1": mobile(("A1", "A2"), travel=5.0, p_ready=0.0),
                                        "M2": mobile(("A1", "A2"), travel=20.0, p_ready=0.0,
                                                     interruptible=False)})
    m2 = team.agents[1]
    team.start()
    seen = None
    while clock.now() < 30.0:
        clock.advance(0.1)
        team.tick()
        if seen is None and m2.executor.action == "goto_A2" and clock.now() > 10.0:
            seen = clock.now(), m2.committed(), m2.mdp.state(m2.executor.state)["loc"]
    t, (state, busy), now_at = seen
    began = next(e.time for e in of(log, "executor.action", "M2") if e.data["action"] == "goto_A2")
    assert now_at == "home" and m2.mdp.state(state)["loc"] == "A2"
    assert busy == pytest.approx(20.0 - (t - began), abs=1e-6)
    later = [e for e in of(log, "auction.bid", "M2") if 13.0 < e.time < 20.0]
    assert later, "a new auction while M2 drives"
    for e in later:
        assert "A2" in e.data["option"]
        # from A2: the 8 s check and what is left of the drive, never the 20 s drive again
        assert e.data["expected_duration"] == pytest.approx(8.0 + 20.0 - (e.time - began), abs=1e-6)
    assert not [e for e in of(log, "option.failed") if "option" in e.data]
