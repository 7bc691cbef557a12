"""Each skill behaviour of the mobile bases and the stations, run to each of its outcomes
by the behaviour engine against the simulated components."""

from __future__ import annotations

import pytest

from robots_sim import LIBRARY, Sim


def test_the_skill_behaviours_have_the_agreed_interfaces():
    expected = {
        "navigate_to": (("region",), ("arrived", "failed")),
        "check_station": (("station",), ("ready", "busy", "failed")),
        "load_item": (("item", "station"), ("loaded", "failed")),
        "unload_item": (("item", "station"), ("unloaded", "failed")),
        "check_need": (("station",), ("need_s1", "need_s2", "no_need", "failed")),
    }
    for name, (params, outcomes) in expected.items():
        assert tuple(LIBRARY.parameters(name)) == params
        assert LIBRARY.outcomes(name) == outcomes


def tiago(start="home", **world):
    sim = Sim(**world)
    sim.add("tiago_base", "t", start=start)
    return sim, sim.robots["t"]["base"]


def test_navigate_arrives_in_the_planned_time():
    sim, base = tiago()
    expected = base.travel_time("home", "A3")
    assert sim.run("t", "navigate_to", region="A3") == "arrived"
    assert base.region == "A3"
    assert sim.clock.now() == pytest.approx(expected, abs=0.25)


def test_navigate_recovers_from_a_blocked_path():
    sim, base = tiago(blockage={"duration": [12, 12]})
    sim.world.faults.force("t", "navigation_blocked")
    assert sim.run("t", "navigate_to", region="F") == "arrived"
    assert sim.kinds("state.recovery") and "world.blocked" in sim.kinds("world.")
    assert sim.clock.now() > base.travel_time("home", "F") + 10.0


def test_navigate_fails_when_the_path_stays_blocked():
    sim, base = tiago(blockage={"duration": [1000, 1000]})
    sim.world.faults.force("t", "navigation_blocked")
    assert sim.run("t", "navigate_to", region="F") == "failed"
    assert base.status == "blocked" and base.region != "F"
    exits = [e.data.get("outcome") for e in sim.log if e.kind == "state.exited"]
    assert exits.count("blocked") == 2  # first try and the retry after the recovery waypoint


def test_navigate_to_an_unknown_region_fails():
    sim, _ = tiago()
    assert sim.run("t", "navigate_to", region="Z9") == "failed"


def test_check_station_ready_busy_and_failed():
    sim, _ = tiago(start="A1", products={"A1": {"ready": True}, "A2": {}})
    assert sim.run("t", "check_station", station="A1") == "ready"
    assert sim.run("t", "check_station", station="A2") == "failed"  # not standing there
    sim.run("t", "navigate_to", region="A2")
    assert sim.run("t", "check_station", station="A2") == "busy"
    sim.run("t", "navigate_to", region="A1")
    sim.world.faults.force("t", "missed_detection")
    assert sim.run("t", "check_station", station="A1") == "busy"  # a missed detection looks like busy


def test_check_station_takes_its_scans_time():
    sim, _ = tiago(start="A1", products={"A1": {"ready": True}})
    sim.run("t", "check_station", station="A1")
    assert 4.5 <= sim.clock.now() <= 5.5  # ten scans half a second apart


def test_load_and_unload_a_product():
    sim, base = tiago(start="A1", products={"A1": {"ready": True}})
    assert sim.run("t", "load_item", item="pA1", station="A1") == "loaded"
    assert base.carrying == "pA1" and not sim.world.stations["A1"].ready
    assert sim.run("t", "load_item", item="pA1", station="A1") == "failed"  # already carrying
    assert sim.run("t", "unload_item", item="pA1", station="F") == "failed"  # not at F
    sim.run("t", "navigate_to", region="F")
    assert sim.run("t", "unload_item", item="pA1", station="F") == "unloaded"
    assert base.carrying is None
    delivered = [e.data for e in sim.log if e.kind == "world.delivered"]
    assert delivered == [{"region": "F", "cargo": ["product", "A1"], "robot": "t"}]


def test_load_waits_for_the_product_then_times_out():
    sim, base = tiago(start="A2", products={"A2": {"interval": [20, 20]}})
    assert sim.run("t", "load_item", item="pA2", station="A2") == "loaded"  # the worker waits for it
    assert sim.clock.now() >= 20.0
    sim2, base2 = tiago(start="A2", products={"A2": {"interval": [500, 500]}})
    assert sim2.run("t", "load_item", item="pA2", station="A2") == "failed"
    assert base2.carrying is None and sim2.clock.now() == pytest.approx(60.0, abs=0.2)


def test_absent_worker_makes_loading_fail():
    sim, base = tiago(start="S1", handover={"absent": 1.0})
    assert sim.run("t", "load_item", item="s1", station="S1") == "failed"
    assert base.carrying is None


def test_supplies_delivered_to_the_station_meet_its_need():
    sim, base = tiago(start="S2", needs={"A1": {"initial": "s2", "interval": [1e6, 1e6]}})
    assert sim.run("t", "load_item", item="s2", station="S2") == "loaded"
    assert sim.run("t", "navigate_to", region="A1") == "arrived"
    assert sim.run("t", "unload_item", item="s2", station="A1") == "unloaded"
    assert sim.world.needs["A1"].need is None and "world.need_met" in sim.kinds("world.")


def station(need=None, **camera):
    sim = Sim(needs={"A1": {"interval": [1e6, 1e6], **({"initial": need} if need else {})}})
    sim.add("assembly_station", "a1", station="A1", **camera)
    return sim


@pytest.mark.parametrize("need, outcome", [("s1", "need_s1"), ("s2", "need_s2"), (None, "no_need")])
def test_check_need_outcomes(need, outcome):
    assert station(need).run("a1", "check_need", station="A1") == outcome


def test_check_need_looks_again_then_fails_when_the_worker_is_not_seen():
    sim = station("s1")
    sim.world.faults.force("a1", "missed_detection", times=2)
    assert sim.run("a1", "check_need", station="A1") == "failed"
    assert sim.kinds("state.retry")
    sim.world.faults.force("a1", "missed_detection", times=1)
    assert sim.run("a1", "check_need", station="A1") == "need_s1"  # the second look sees the gesture


def test_check_need_of_another_station_fails():
    assert station("s1").run("a1", "check_need", station="A2") == "failed"
