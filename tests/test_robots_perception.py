"""Region scans see a placed product and nothing else; gesture recognition meets its stated accuracy."""

from __future__ import annotations

import functools
import math

import numpy as np
import pybullet as pb
import pytest
from hypothesis import given, settings, strategies as st

from robots_sim import Sim
from skillweave.robots.perception import GestureFilter
from skillweave.robots.world import PRODUCT_SIZE


def scanner_at(station, seed=1, **world):
    sim = Sim(seed=seed, **world)
    robot = sim.add("tiago_base", "t", start=station)
    return sim, robot["scanner"]


def test_scan_detects_a_placed_product():
    sim, scanner = scanner_at("A1", products={"A1": {"ready": True}})
    scanner.start("A1")
    hits = [scanner.scan() for _ in range(10)]
    assert min(hits) >= 5


def test_scan_sees_nothing_in_an_empty_area_even_with_objects_outside_it():
    sim, scanner = scanner_at("A2", products={"A1": {"ready": True}, "A2": {}})
    shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[0.3, 0.3, 0.3], physicsClientId=sim.world.physics)
    (cx, cy), (w, h) = sim.world.regions["A2"].scan
    pb.createMultiBody(0, shape, basePosition=(cx, cy - h / 2 - 0.6, 0.3), physicsClientId=sim.world.physics)
    scanner.start("A2")
    assert [scanner.scan() for _ in range(10)] == [0] * 10


def test_scan_counts_only_what_lies_in_the_area():
    """The count equals the rays whose hit point an independent geometric check puts in the area."""
    sim, scanner = scanner_at("A3", products={"A3": {"ready": True}})
    scanner.dropout = scanner.noise = 0.0
    scanner.start("A3")
    hits = scanner.scan()
    body = sim.world.stations["A3"].body
    (bx, by, _), _ = pb.getBasePositionAndOrientation(body, physicsClientId=sim.world.physics)
    x, y = scanner.base.position
    # rays leave the base at 25 cm height; the box's near face is hit by the rays inside its angular extent
    corners = [(bx + sx * PRODUCT_SIZE[0] / 2, by + sy * PRODUCT_SIZE[1] / 2) for sx in (-1, 1) for sy in (-1, 1)]
    angles = [np.arctan2(cy - y, cx - x) for cx, cy in corners]
    span = max(angles) - min(angles)
    assert hits > 0
    assert abs(hits - span / scanner_fan_step(scanner, sim)) <= 2


def scanner_fan_step(scanner, sim):
    (cx, cy), (w, h) = sim.world.regions[scanner.station].scan
    x, y = scanner.base.position
    corners = [(cx + sx * w / 2, cy + sy * h / 2) for sx in (-1, 1) for sy in (-1, 1)]
    angles = [np.arctan2(py - y, px - x) for px, py in corners]
    return (max(angles) - min(angles) + 0.1) / (scanner.rays - 1)


def test_product_appears_when_ready_and_goes_when_taken():
    sim, scanner = scanner_at("A1", products={"A1": {"interval": [20, 20]}})
    scanner.start("A1")
    assert scanner.scan() == 0
    sim.advance(20.5)
    assert "world.product_ready" in sim.kinds() and scanner.scan() > 0
    assert sim.world.take("A1", "t") == ("product", "A1")
    assert scanner.scan() == 0


def test_missed_detection_blinds_one_observation():
    sim, scanner = scanner_at("A1", products={"A1": {"ready": True}})
    sim.world.faults.force("t", "missed_detection")
    scanner.start("A1")
    assert scanner.scan() == 0
    scanner.start("A1")
    assert scanner.scan() > 0


def test_scan_needs_a_station_with_a_scan_area():
    _, scanner = scanner_at("home")
    with pytest.raises(ValueError, match="no scan area"):
        scanner.start("F")


def test_gesture_filter_needs_consecutive_frames():
    f = GestureFilter(consecutive=3, min_confidence=0.5)
    for label, conf in [("s1", 0.9), ("s1", 0.9), ("none", 0), ("s1", 0.9), ("s2", 0.9), ("s1", 0.4)]:
        assert f.update(label, conf) is None
    assert [f.update("s2", 0.8) for _ in range(3)] == [None, None, "s2"]
    assert f.update("s1", 0.9) == "s2"  # the first accepted gesture stays


def accuracy(noise, dropout, trials=90, seed=5):
    sim = Sim(seed=seed, needs={"A1": {"interval": [1e9, 1e9]}})
    sim.add("assembly_station", "a1", station="A1", camera_noise=noise, camera_dropout=dropout)
    need = sim.world.needs["A1"]
    rng = np.random.default_rng(seed)
    right = 0
    for _ in range(trials):
        truth = [None, "s1", "s2"][int(rng.integers(3))]
        if need.need:
            need.deliver(need.need)
        if truth:
            need._ask(truth)
        outcome = sim.run("a1", "check_need", station="A1")
        right += outcome == (f"need_{truth}" if truth else "no_need")
    return right / trials


def test_gesture_accuracy_at_the_default_noise():
    """Stated accuracy (docs/robots.md): >= 97 % at 3 cm keypoint noise and 5 % dropped frames."""
    assert accuracy(0.03, 0.05) >= 0.97


def test_gesture_accuracy_at_higher_noise():
    """Stated accuracy: >= 90 % at 5 cm keypoint noise and 10 % dropped frames."""
    assert accuracy(0.05, 0.10) >= 0.90


def test_gesture_confusion_is_rare_and_degrades_to_no_need():
    """Heavy noise loses gestures (no_need) but almost never reports the wrong supply."""
    sim = Sim(seed=9, needs={"A1": {"initial": "s1", "interval": [1e9, 1e9]}})
    sim.add("assembly_station", "a1", station="A1", camera_noise=0.1, camera_dropout=0.2)
    outcomes = [sim.run("a1", "check_need", station="A1") for _ in range(40)]
    assert outcomes.count("need_s2") <= 1
    assert outcomes.count("need_s1") < 40


def test_an_arm_cell_at_the_station_does_not_fool_the_scanner():
    for ready in (False, True):
        sim = Sim(products={"A1": {"ready": ready}})
        sim.add("hebi_station", "h", station="A1")
        scanner = sim.add("tiago_base", "t", start="A1")["scanner"]
        assert sim.run("h", "assembly_step", step="pick") == "done"
        scanner.start("A1")
        hits = [scanner.scan() for _ in range(5)]
        assert (min(hits) >= 5) if ready else (max(hits) == 0)


@functools.lru_cache(maxsize=1)
def empty_station():
    sim, scanner = scanner_at("A2", products={})
    scanner.dropout = 0.0
    return sim, scanner


@settings(max_examples=40, deadline=None)
@given(st.floats(-1, 1), st.floats(-1, 1), st.booleans())
def test_scan_sees_a_box_exactly_when_it_stands_in_the_area(u, v, inside):
    """A box anywhere in the scan area is detected; one anywhere beside it never is."""
    sim, scanner = empty_station()
    (cx, cy), (w, h) = sim.world.regions["A2"].scan
    half = (0.2, 0.15)
    if inside:
        x, y = cx + u * (w / 2 - half[0] - 0.05), cy + v * (h / 2 - half[1] - 0.05)
    else:  # beside the area, left or right, clear of it by 5 cm
        x = cx + math.copysign(w / 2 + half[0] + 0.05 + abs(u) * 0.5, u or 1.0)
        y = cy + v * h / 2
    client = sim.world.physics
    shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[*half, 0.3], physicsClientId=client)
    body = pb.createMultiBody(0, shape, basePosition=(x, y, 0.3), physicsClientId=client)
    try:
        scanner.start("A2")
        hits = scanner.scan()
    finally:
        pb.removeBody(body, physicsClientId=client)
    assert (hits >= 4) if inside else (hits == 0)
