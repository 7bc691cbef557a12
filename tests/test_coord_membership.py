"""Membership: a member that dies leaves the total order (delivery goes on, in one order
everywhere), and a restarted member rejoins with the team's state."""

import numpy as np
from hypothesis import given, settings, strategies as st

from coord_models import Robot, check_and_deliver, mobile
from skillweave.clock import SimClock
from skillweave.coordinator.agent import Agent, TeamContext
from skillweave.coordinator.transport import Endpoint, LocalBus, LossyBus
from skillweave.events import EventBus, TEAM_MEMBER_JOINED, TEAM_MEMBER_LOST
from test_coord_team import LIBRARY, make_team, of, run

NAMES = ["r0", "r1", "r2"]


class Member:
    """One endpoint and what it delivered, in order (membership changes included)."""

    def __init__(self, name, bus, clock, joining=False):
        self.endpoint = e = Endpoint(name, NAMES, bus, clock, retry=0.3, joining=joining)
        self.log = []
        e.subscribe("fact", lambda m: self.log.append((m.sender, m.body)))
        e.on_member = lambda change, who: self.log.append((change, who))
        e.state_for = lambda: len(self.log)
        e.on_welcome = lambda state: self.log.append(("welcome", state))


def step(members, clock, steps, publish=None, dt=0.05):
    for _ in range(steps):
        clock.advance(dt)
        tick = round(clock.now() / dt)
        for m in members:
            if publish is not None and not m.endpoint.joining:
                publish(tick, m)
            m.endpoint.poll()
        for m in members:
            m.endpoint.flush()


def counting(period, until):
    """Each member publishes the team's running count every ``period`` ticks, at its own
    phase, until tick ``until``."""
    count = [0]

    def publish(tick, m):
        if tick % period == int(m.endpoint.name[1]) and tick < until:
            count[0] += 1
            m.endpoint.publish("fact", count[0])
    return publish


def crash(bus, members, victim):
    bus.leave(victim.endpoint.name)
    members.remove(victim)


@settings(max_examples=12, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 40), st.booleans())
def test_a_member_that_dies_leaves_the_total_order_and_delivery_goes_on(seed, crash_at, lossy):
    clock = SimClock()
    bus = LossyBus(clock, loss=0.3, duplicate=0.2, delay=(0.0, 0.3), seed=seed) if lossy else LocalBus()
    members = [Member(n, bus, clock) for n in NAMES]
    dead = members[1]
    mine = [0]

    def publish(i, m):
        if i % 3 == int(m.endpoint.name[1]) and i < 120:
            m.endpoint.publish("fact", [i, mine[0]])
            mine[0] += 1

    step(members, clock, crash_at, publish)
    crash(bus, members, dead)
    step(members, clock, 400, publish)
    a, b = members
    assert a.log == b.log                                   # one order, membership change included
    assert a.log.count(("left", "r1")) == 1
    # every message of the survivors arrived, also those sent after the crash
    for m in members:
        name = m.endpoint.name
        assert [x for s, x in a.log if s == name] == sorted(x for s, x in a.log if s == name)
        assert len([1 for s, _ in a.log if s == name]) == sum(
            1 for i in range(1, 120) if i % 3 == int(name[1]))
    # of the dead member's messages, a prefix of what it sent was delivered, before it left
    gone = a.log.index(("left", "r1"))
    assert all(s != "r1" for s, _ in a.log[gone:])
    assert a.endpoint.peers == ["r2"] and b.endpoint.peers == ["r0"]
    assert a.endpoint.idle and b.endpoint.idle


@settings(max_examples=8, deadline=None)
@given(st.integers(0, 10_000), st.booleans())
def test_a_restarted_member_rejoins_with_the_state_at_its_admission(seed, lossy):
    clock = SimClock()
    bus = LossyBus(clock, loss=0.2, duplicate=0.1, delay=(0.0, 0.2), seed=seed) if lossy else LocalBus()
    members = [Member(n, bus, clock) for n in NAMES]
    publish = counting(4, 300)
    step(members, clock, 30, publish)
    crash(bus, members, members[1])
    step(members, clock, 40, publish)
    back = Member("r1", bus, clock, joining=True)
    members.insert(1, back)
    step(members, clock, 500, publish)
    a, r, b = members
    assert a.log == b.log
    joined = a.log.index(("joined", "r1"))
    welcome = r.log[0]
    assert welcome[0] == "welcome"
    # the state it got is the team's at the admission; from there on it delivers the same
    assert welcome[1] in (joined, joined + 1)  # the leader counted up to (or with) the change
    assert r.log[1:] == a.log[joined + 1:]
    # and what it sends after rejoining reaches everyone in the same order
    assert any(s == "r1" for s, _ in a.log[joined + 1:])
    assert all(m.endpoint.idle for m in members)


def test_a_lost_robot_s_work_goes_to_the_other_and_a_restarted_one_gets_work_again():
    task = check_and_deliver("A1", "A2")
    robots = {"M1": mobile(("A1", "A2"), travel=5.0), "M2": mobile(("A1", "A2"), travel=6.0)}
    clock = SimClock()
    bus = LocalBus()
    team, clock, log = make_team(task, robots, bus=bus, clock=clock)
    run(team, clock, 150)
    m1, m2 = team.agents
    before = m1.monitor.iterations
    assert of(log, "auction.award", "M2")
    # M2's process dies: it is gone from the bus and ticks no more
    team.agents.remove(m2)
    bus.leave("M2")
    lost_at = clock.now()
    for _ in range(3000):
        clock.advance(0.1)
        team.tick()
    lost = of(log, TEAM_MEMBER_LOST, "M1")
    assert [e.data["member"] for e in lost] == ["M2"]
    assert m1.team == ("M1",)
    assert m1.monitor.iterations >= before + 3 and not m1.monitor.violated
    assert any(e.time > lost_at for e in of(log, "auction.award", "M1"))
    # M2 comes back (a fresh process): it takes the team's state and bids again
    events = EventBus()
    events.subscribe(log.append)
    again = Agent("M2", Robot(robots["M2"]), {}, TeamContext(task, bus, clock, events, LIBRARY),
                  rng=np.random.default_rng(7))
    again.join(["M1", "M2"], rejoin=True)
    again.start()
    team.agents.append(again)
    back_at = clock.now()
    for _ in range(3000):
        clock.advance(0.1)
        team.tick()
    assert [e.data["member"] for e in of(log, TEAM_MEMBER_JOINED, "M1")] == ["M2"]
    assert of(log, TEAM_MEMBER_JOINED, "M2")
    assert again.team == m1.team == ("M1", "M2")
    assert any(e.time > back_at for e in of(log, "auction.award", "M2"))
    assert any(e.time > back_at and e.data["status"] == "succeeded"
               for e in of(log, "option.finished", "M2"))
    assert again.progress == m1.progress and again.monitor.iterations == m1.monitor.iterations
    assert not m1.monitor.violated
    # both replicate the same letters since M2 came back
    letters = {n: [e.data["letter"] for e in of(log, "task.letter", n) if e.time > back_at + 5]
               for n in ("M1", "M2")}
    assert letters["M1"] and letters["M1"] == letters["M2"]


class Flaky(LocalBus):
    """A bus whose liveliness misses one member for a while, though it keeps running."""

    def __init__(self):
        super().__init__()
        self.hidden = set()

    def alive(self):
        return super().alive() - self.hidden


def test_a_member_cut_out_by_mistake_rejoins_and_the_order_stays_one():
    clock = SimClock()
    bus = Flaky()
    members = [Member(n, bus, clock) for n in NAMES]
    publish = counting(3, 200)
    step(members, clock, 20, publish)
    bus.hidden.add("r1")
    step(members, clock, 10, publish)
    bus.hidden.clear()
    step(members, clock, 400, publish)
    a, r, b = members
    assert a.log == b.log and ("left", "r1") in a.log and ("joined", "r1") in a.log
    # r1 saw itself cut out, asked in again and took the state at its admission
    assert ("left", "r1") in r.log
    welcome = next(i for i, x in enumerate(r.log) if x[0] == "welcome")
    joined = a.log.index(("joined", "r1"))
    assert r.log[welcome + 1:] == a.log[joined + 1:]
    assert all(m.endpoint.idle for m in members)
