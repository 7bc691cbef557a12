"""The Zenoh bus on loopback, with a second process: one total order across processes, a
member killed with SIGKILL leaves it, and datagrams without the team key are rejected."""

import json
import signal
import socket
import subprocess
import sys
import time

import pytest

from coord_models import check_and_deliver, mobile
from skillweave.clock import SimClock
from skillweave.coordinator.signing import Rejected, Signer, is_loopback, require_loopback, team_key
from skillweave.coordinator.transport import Endpoint, LocalBus
from skillweave.coordinator.zenoh_bus import ZenohBus
from skillweave.events import TRANSPORT_REJECTED, EventBus
from test_coord_team import first_allocation, make_team, of

KEY = b"a team key of some length"

# the other process: member B publishes 5 facts, prints what it delivered, then idles
PEER = """
import sys, time
from skillweave.clock import SimClock
from skillweave.coordinator.transport import Endpoint
from skillweave.coordinator.zenoh_bus import ZenohBus
bus = ZenohBus("t", connect=[sys.argv[1]], key=sys.argv[2].encode())
clock = SimClock()
e = Endpoint("B", ["A", "B"], bus, clock, retry=0.2)
seen = []
e.subscribe("fact", lambda m: seen.append(f"{m.sender}{m.body}"))
for i in range(100000):
    clock.advance(0.05)
    if i < 5:
        e.publish("fact", i)
    e.poll()
    e.flush()
    if len(seen) == 10 and e.idle:
        print(" ".join(seen), flush=True)
        seen.append("printed")
    bus.wait("B", 0.02)
"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def drive(endpoints, clock, until, seconds=20.0):
    deadline = time.monotonic() + seconds
    while not until() and time.monotonic() < deadline:
        clock.advance(0.05)
        for e in endpoints:
            e.poll()
            e.flush()
        time.sleep(0.01)
    return until()


def test_two_processes_share_one_order_and_a_killed_one_leaves_it():
    where = f"tcp/127.0.0.1:{free_port()}"
    events, rejected = EventBus(), []
    events.subscribe(lambda e: e.kind == TRANSPORT_REJECTED and rejected.append(e))
    with ZenohBus("t", listen=[where], key=KEY, events=events) as bus, \
            ZenohBus("t", connect=[where]) as stranger:
        clock = SimClock()
        a = Endpoint("A", ["A", "B"], bus, clock, retry=0.2)
        seen, changes = [], []
        a.subscribe("fact", lambda m: seen.append(f"{m.sender}{m.body}"))
        a.on_member = lambda change, who: changes.append((change, who))
        peer = subprocess.Popen([sys.executable, "-c", PEER, where, KEY.decode()],
                                stdout=subprocess.PIPE, text=True)
        try:
            for i in range(5):
                a.publish("fact", i)
            assert drive([a], clock, lambda: len(seen) == 10 and a.idle)
            their = peer.stdout.readline().split()
            assert their == seen                           # one order in both processes
            # a process without the key forges a fact of B: dropped and reported
            stranger.join("X")
            stranger.send("B", "A", '{"kind":"data","sender":"B","id":"B:0:6","time":99,'
                                    '"topic":"fact","body":"forged","seq":6}')
            assert drive([a], clock, lambda: bool(rejected))
            assert rejected[0].data["reason"] == "unsigned" and rejected[0].data["sender"] == "B"
            # B dies by SIGKILL: A notices, B leaves the order, and A's facts go on
            peer.send_signal(signal.SIGKILL)
            peer.wait(10)
            killed = time.monotonic()
            assert drive([a], clock, lambda: ("left", "B") in changes)
            noticed = time.monotonic() - killed
            a.publish("fact", "after")
            assert drive([a], clock, lambda: seen[-1] == "Aafter")
            assert "forged" not in " ".join(seen) and a.peers == []
            print(f"SIGKILL to leave: {noticed:.3f} s wall")
        finally:
            if peer.poll() is None:
                peer.kill()
                peer.wait(10)


def test_a_signature_protects_the_bytes_the_addressee_and_against_replay():
    alice, bob = Signer(KEY), Signer(KEY)
    sealed = alice.seal("A", "B", b"hello")
    assert bob.open(sealed, "B") == ("A", b"hello")
    with pytest.raises(Rejected, match="replayed"):
        bob.open(sealed, "B")                              # the same transmission again
    tampered = sealed[:-1] + b"j"
    with pytest.raises(Rejected, match="bad signature"):
        bob.open(tampered, "B")
    with pytest.raises(Rejected, match="bad signature"):
        bob.open(Signer(b"another key of the same size!").seal("A", "B", b"hello"), "B")
    with pytest.raises(Rejected, match="misaddressed"):
        Signer(KEY).open(alice.seal("A", "C", b"for C"), "B")
    with pytest.raises(Rejected, match="unsigned"):
        bob.open(b'{"kind":"data"}', "B")
    # a retransmission is a new transmission; reordered arrivals are fine
    later, earlier = alice.seal("A", "", b"x"), alice.seal("A", "", b"x")
    assert bob.open(earlier, "B") and bob.open(later, "B")
    # an earlier life of the sender is over once a later one spoke
    old = Signer(KEY, wall=lambda: time.time())
    old.incarnation = alice.incarnation - 1
    with pytest.raises(Rejected, match="replayed"):
        bob.open(old.seal("A", "", b"x"), "B")
    # a capture kept for longer than the window is stale
    with pytest.raises(Rejected, match="stale"):
        Signer(KEY, wall=lambda: time.time() + 60).open(alice.seal("A", "", b"x"), "B")


def test_the_team_key_and_loopback_rule(tmp_path):
    path = tmp_path / "key"
    path.write_bytes(KEY + b"\n")
    assert team_key(str(path), {}) == KEY
    assert team_key(None, {"SKILLWEAVE_TEAM_KEY": "from the environment!"}) == b"from the environment!"
    assert team_key(None, {}) is None
    with pytest.raises(ValueError, match="at least 16"):
        team_key(None, {"SKILLWEAVE_TEAM_KEY": "short"})
    with pytest.raises(ValueError, match="cannot read the team key"):
        team_key(str(tmp_path / "missing"), {})
    assert all(map(is_loopback, ["tcp/127.0.0.1:7447", "udp/[::1]:7447", "tcp/localhost:1"]))
    assert not is_loopback("tcp/192.0.2.1:7447")
    assert "loopback only" in require_loopback(None, ["tcp/127.0.0.1:7447"])
    assert require_loopback(KEY, ["tcp/192.0.2.1:7447"]) is None
    with pytest.raises(ValueError, match="no team key"):
        require_loopback(None, ["tcp/192.0.2.1:7447"])


def test_names_that_cannot_be_keys_are_refused():
    with pytest.raises(ValueError, match="team name"):
        ZenohBus("a/b")


def test_a_forged_bid_changes_no_award_and_is_reported():
    perfect, _ = first_allocation(lambda clock: LocalBus())
    where = f"tcp/127.0.0.1:{free_port()}"
    events = EventBus()
    with ZenohBus("t", listen=[where], key=KEY, events=events) as bus, \
            ZenohBus("t", connect=[where], key=b"not the team's key, but as long") as forger:
        clock = SimClock()
        team, clock, log = make_team(check_and_deliver("A1", "A2"),
                                     {"M1": mobile(("A1", "A2"), travel=5.0),
                                      "M2": mobile(("A1", "A2"), travel=6.0),
                                      "M3": mobile(("A1", "A2"), travel=7.0)}, bus=bus, clock=clock)
        events.subscribe(log.append)
        forger.join("X")
        team.start()
        deadline = time.monotonic() + 30
        while len(of(log, "option.started")) < 2 and time.monotonic() < deadline:
            clock.advance(0.05)
            # a process without the key bids for M3 in the first rounds, lower than anyone
            for epoch in range(1, 4):
                for round_ in (1, 2):
                    bid = {"type": "bid", "epoch": epoch, "robot": "M3", "round": round_, "value": -1e9,
                           "option": "forged", "transition": "", "expected_duration": 0.0,
                           "outcomes": [], "next_progress": None, "labels": [], "knowledge": {}}
                    forger.send("M3", "", '{"kind":"data","sender":"M3","id":"M3:0:%d","time":%d,'
                                          '"topic":"team","body":%s,"seq":%d}'
                                % (round_, round_, json.dumps(bid), round_))
            team.tick()
            time.sleep(0.003)
        awards = sorted((e.data["round"], e.data["winner"], e.data["option"])
                        for e in of(log, "auction.award"))
    assert awards == perfect
    rejected = of(log, TRANSPORT_REJECTED)
    assert rejected and {e.data["reason"] for e in rejected} == {"bad signature"}
    assert {e.data["sender"] for e in rejected} == {"M3"}
