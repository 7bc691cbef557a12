"""The message bus: JSON messages, total-order reliable broadcast and request/reply under loss."""

from hypothesis import given, settings, strategies as st

from skillweave.clock import SimClock
from skillweave.coordinator.transport import Endpoint, LocalBus, LossyBus, Message


def team(bus, clock, n=3):
    names = [f"r{i}" for i in range(n)]
    return [Endpoint(x, names, bus, clock, retry=0.3) for x in names]


def run(endpoints, clock, steps=600, dt=0.05, publish=lambda step, e: None):
    for step in range(steps):
        clock.advance(dt)
        for e in endpoints:
            publish(step, e)
            e.poll()
        for e in endpoints:
            e.flush()


def broadcast_logs(bus_factory, n=3, k=6, seed=0):
    clock = SimClock()
    bus = bus_factory(clock, seed)
    eps = team(bus, clock, n)
    logs = {e.name: [] for e in eps}
    for e in eps:
        e.subscribe("fact", lambda m, name=e.name: logs[name].append((m.sender, m.body)))
    # robots publish at different, overlapping moments
    run(eps, clock, publish=lambda step, e: e.publish("fact", step)
        if step < k * (1 + int(e.name[1:])) and step % (1 + int(e.name[1:])) == 0 else None)
    return logs, eps


@given(st.sampled_from(["data", "beat", "request", "reply"]), st.text(max_size=8),
       st.integers(0, 10**6), st.dictionaries(st.text(max_size=4), st.integers()),
       st.booleans())
def test_messages_are_plain_json(kind, topic, time, body, sync):
    m = Message(kind, "r1", "r1:7", time, topic=topic, body=body, sync=sync, acks={"r2": 3})
    assert Message.from_json(m.to_json()) == m


def test_every_endpoint_delivers_everything_in_one_order():
    logs, eps = broadcast_logs(lambda clock, seed: LocalBus())
    orders = list(logs.values())
    assert all(o == orders[0] for o in orders)
    expected = [(f"r{i}", step) for i in range(3) for step in range(0, 6 * (i + 1), i + 1)]
    assert sorted(orders[0]) == sorted(expected)
    assert all(e.idle for e in eps)


@settings(max_examples=8, deadline=None)
@given(st.integers(0, 10_000))
def test_lossy_reordering_bus_gives_the_same_total_order(seed):
    perfect, _ = broadcast_logs(lambda clock, s: LocalBus())
    lossy, eps = broadcast_logs(lambda clock, s: LossyBus(clock, loss=0.3, duplicate=0.2,
                                                          delay=(0.0, 0.4), seed=seed), seed=seed)
    first = lossy["r0"]
    assert all(log == first for log in lossy.values())       # same order everywhere
    assert sorted(first) == sorted(perfect["r0"])             # nothing lost, nothing twice
    # the total order is (logical time, sender): each sender's own messages stay in order
    for sender in ("r0", "r1", "r2"):
        mine = [b for s, b in first if s == sender]
        assert mine == sorted(mine)
    assert all(e.idle for e in eps)


def test_request_reply_retries_through_loss_and_runs_the_handler_once():
    clock = SimClock()
    bus = LossyBus(clock, loss=0.5, duplicate=0.3, delay=(0.0, 0.2), seed=4)
    a, b = Endpoint("a", ["a", "b"], bus, clock, retry=0.2, retries=30), \
        Endpoint("b", ["a", "b"], bus, clock, retry=0.2, retries=30)
    calls, replies = [], []
    b.serve("square", lambda body, sender: calls.append(sender) or body * body)
    for x in range(5):
        a.request("b", "square", x, replies.append)
    run([a, b], clock, steps=400)
    assert sorted(replies) == [0, 1, 4, 9, 16]
    assert len(calls) == 5


def test_request_to_nobody_times_out_with_none():
    clock = SimClock()
    bus = LocalBus()
    a = Endpoint("a", ["a", "b"], bus, clock, retry=0.1, retries=2)
    got = []
    a.request("b", "anything", 1, got.append)
    run([a], clock, steps=50)
    assert got == [None]


def test_duplicate_join_is_refused():
    bus = LocalBus()
    Endpoint("a", ["a"], bus, SimClock())
    try:
        Endpoint("a", ["a"], bus, SimClock())
    except ValueError as e:
        assert "already joined" in str(e)
    else:
        raise AssertionError("a second robot of the same name joined")


def test_a_handler_that_publishes_is_not_reentered():
    clock = SimClock()
    alone = Endpoint("a", ["a"], LocalBus(), clock)
    depth, seen = [0], []

    def handler(m):
        depth[0] += 1
        seen.append((m.body, depth[0]))
        if m.body < 3:
            alone.publish("t", m.body + 1)
        depth[0] -= 1

    alone.subscribe("t", handler)
    alone.publish("t", 0)
    assert seen == [(0, 1), (1, 1), (2, 1), (3, 1)]
