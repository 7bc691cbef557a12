"""The harmonic-field planner, the time-optimal path profile and the mobile base that follows it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy import ndimage

from skillweave.robots.gridmap import GridMap
from skillweave.robots.navigation import HarmonicPlanner, Trajectory, Unreachable
from robots_sim import Sim


def frame(rows, cols):
    blocked = np.zeros((rows, cols), bool)
    blocked[0, :] = blocked[-1, :] = blocked[:, 0] = blocked[:, -1] = True
    return blocked


def u_trap(rows=24, cols=30):
    """A U-shaped obstacle opening towards the start side: the classic local-minimum trap."""
    b = frame(rows, cols)
    b[5:19, 12] = True          # bottom of the U
    b[5, 12:22] = True          # arms
    b[18, 12:22] = True
    return b


def spiral(n=31):
    b = frame(n, n)
    lo, hi = 2, n - 3
    while hi - lo > 4:
        b[lo, lo:hi + 1] = True
        b[lo:hi + 1, hi] = True
        b[hi, lo:hi + 1] = True
        b[lo + 2:hi + 1, lo] = True
        lo, hi = lo + 2, hi - 2
        b[lo - 1, lo - 1] = False
    return b


def comb(rows=20, cols=34):
    """Dead-end corridors (concave pockets) off one hallway."""
    b = frame(rows, cols)
    for c in range(4, cols - 3, 4):
        b[4:rows - 1, c] = True
    return b


def reference_reachable(blocked, goal):
    """Cells joined to the goal by 4-neighbour moves (independent of the planner)."""
    labels, _ = ndimage.label(~blocked)
    return labels == labels[goal]


def check_every_cell(blocked, goal):
    grid = GridMap(blocked, 0.1)
    planner = HarmonicPlanner(grid)
    reach = reference_reachable(blocked, goal)
    phi = planner.field(goal)
    for cell in zip(*np.nonzero(~blocked)):
        cell = (int(cell[0]), int(cell[1]))
        if not reach[cell]:
            with pytest.raises(Unreachable):
                planner.cell_path(cell, goal)
            continue
        path = planner.cell_path(cell, goal)
        assert path[0] == cell and path[-1] == goal
        for a, b in zip(path, path[1:]):
            dr, dc = b[0] - a[0], b[1] - a[1]
            assert max(abs(dr), abs(dc)) == 1
            assert not blocked[b]
            if dr and dc:  # never cuts an obstacle's corner
                assert not blocked[a[0] + dr, a[1]] and not blocked[a[0], a[1] + dc]
            assert phi[b] > phi[a]
        assert len(path) <= reach.sum()
    return planner


@pytest.mark.parametrize("blocked, goal", [(u_trap(), (12, 16)), (u_trap(), (12, 2)), (spiral(), (15, 15)),
                                           (comb(), (10, 6)), (comb(), (2, 30))])
def test_reaches_goal_from_every_free_cell_of_concave_maps(blocked, goal):
    assert not blocked[goal]
    check_every_cell(blocked, goal)


def test_disconnected_cells_are_unreachable_not_stuck():
    b = frame(12, 12)
    b[:, 6] = True
    check_every_cell(b, (5, 3))


@st.composite
def concave_maps(draw):
    rows, cols = draw(st.integers(10, 22)), draw(st.integers(10, 22))
    b = frame(rows, cols)
    for _ in range(draw(st.integers(1, 5))):
        r, c = draw(st.integers(1, rows - 2)), draw(st.integers(1, cols - 2))
        h, w = draw(st.integers(2, 8)), draw(st.integers(2, 8))
        side = draw(st.sampled_from("nesw"))
        r1, c1 = min(rows - 1, r + h), min(cols - 1, c + w)
        b[r, c:c1] = True       # a U (concave) in one of four orientations
        b[r1 - 1, c:c1] = True
        if side in "ns":
            b[r:r1, c if side == "n" else c1 - 1] = True
        else:
            b[r:r1, c] = b[r:r1, c1 - 1] = True
            b[r if side == "e" else r1 - 1, c:c1] = False
    free = np.argwhere(~b)
    if not len(free):
        b[1, 1] = False
        free = np.argwhere(~b)
    goal = tuple(int(v) for v in free[draw(st.integers(0, len(free) - 1))])
    return b, goal


@settings(max_examples=40, deadline=None)
@given(concave_maps())
def test_random_concave_maps(case):
    check_every_cell(*case)


def test_field_is_discrete_harmonic():
    """Checked against the definition: every free non-goal cell is the mean of its four neighbours."""
    b = u_trap()
    goal = (12, 16)
    phi = HarmonicPlanner(GridMap(b, 0.1)).field(goal)
    padded = np.pad(np.where(b, 0.0, phi), 1)
    mean = (padded[:-2, 1:-1] + padded[2:, 1:-1] + padded[1:-1, :-2] + padded[1:-1, 2:]) / 4
    interior = ~b
    interior[goal] = False
    assert phi[goal] == 1.0
    assert np.all(phi[interior] > 0) and np.all(phi[interior] < 1)
    assert np.allclose(mean[interior], phi[interior], rtol=1e-9, atol=0)


def free_points(nav, n: int, rng) -> list[tuple[float, float]]:
    """``n`` random points of free cells of the navigation's (inflated) grid."""
    grid = nav.planner.grid
    free = np.argwhere(~grid.blocked)
    return [grid.point(r, c) for r, c in free[rng.choice(len(free), n, replace=False)]]


def test_lab_paths_avoid_inflated_obstacles():
    sim = Sim()
    nav = sim.world.navigation(0.3)
    rng = np.random.default_rng(0)
    for goal in sim.world.regions:
        for start in free_points(nav, 40, rng):
            path = nav.path_from(start, goal)
            assert np.allclose(path[-1], sim.world.regions[goal].center)
            for a, b in zip(path, path[1:]):
                assert nav.planner.visible(a, b)
    # the clearance the robot needs: no waypoint closer than its radius to a wall
    dist = ndimage.distance_transform_edt(~sim.world.grid.blocked) * sim.world.grid.resolution
    for a in sim.world.regions:
        for b in sim.world.regions:
            if a != b:
                for x, y in nav.route(a, b):
                    assert dist[sim.world.grid.cell(x, y)] > 0.3


def test_lab_layout_puts_a3_far_from_a1_and_a2():
    base = Sim().add("tiago_base", "t")["base"]
    a12 = base.travel_time("A1", "A2")
    assert base.travel_time("A1", "A3") > 3 * a12
    assert base.travel_time("A2", "A3") > 3 * a12
    assert base.travel_time("A1", "A1") == 0.0


def straight_time(length, v, a):
    return length / v + v / a if length >= v * v / a else 2 * math.sqrt(length / a)


@pytest.mark.parametrize("length", [0.1, 0.5, 1.28, 3.0, 25.0])
def test_straight_profile_matches_closed_form(length):
    t = Trajectory(np.array([[0, 0], [length, 0]]), 0.8, 0.5)
    assert t.duration == pytest.approx(straight_time(length, 0.8, 0.5), rel=1e-9)


def test_right_angle_is_a_stop():
    t = Trajectory(np.array([[0, 0], [4, 0], [4, 4]]), 0.8, 0.5)
    assert t.corner_speeds[1] == pytest.approx(0.0, abs=1e-12)
    assert t.duration == pytest.approx(2 * straight_time(4, 0.8, 0.5))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(-10, 10), st.floats(-10, 10)), min_size=2, max_size=7),
       st.floats(0.2, 1.5), st.floats(0.1, 2.0))
def test_profiles_respect_the_limits(points, vmax, acc):
    t = Trajectory(np.array(points), vmax, acc)
    times = np.linspace(0, t.duration, 400)
    s, v = np.array([t.at(x) for x in times]).T
    assert np.all(v <= vmax + 1e-9)
    assert np.all(np.diff(s) >= -1e-9)
    dt = times[1] - times[0] if len(times) > 1 else 1
    if t.duration > 0:
        assert np.all(np.abs(np.diff(v)) <= acc * dt + 1e-9)
        # the speed is the derivative of the arc length
        assert np.allclose(np.diff(s), 0.5 * (v[1:] + v[:-1]) * dt, atol=acc * dt * dt + 1e-9)
    assert t.at(t.duration) == (pytest.approx(t.length), 0.0)
    assert t.duration >= t.length / vmax - 1e-9


def drive(sim, base, dt=0.1):
    speeds, t0 = [base.speed], sim.world.time
    while base.status == "moving":
        sim.advance(dt)
        speeds.append(base.speed)
    return np.array(speeds), sim.world.time - t0


def test_executed_drive_matches_travel_time_and_limits():
    sim = Sim()
    base = sim.add("tiago_base", "t", start="A1", max_speed=0.7, max_acceleration=0.4)["base"]
    for goal in ("A3", "F", "S2", "A2"):
        origin = base.region
        base.goto(goal)
        speeds, took = drive(sim, base)
        assert base.status == "arrived" and base.region == goal
        assert took == pytest.approx(base.travel_time(origin, goal), abs=0.1 + 1e-9)
        assert speeds.max() <= 0.7 + 1e-9
        assert np.abs(np.diff(speeds)).max() <= 0.4 * 0.1 + 1e-9


def test_base_stops_before_an_obstacle_and_reports_blocked():
    sim = Sim(blockage={"duration": [100, 100]})
    base = sim.add("tiago_base", "t", start="A1")["base"]
    base.goto("A2")
    sim.advance(2.0)
    obstacle = sim.world.block(6.0, 3.0)
    speeds, _ = drive(sim, base)
    assert base.status == "blocked" and base.speed == 0.0
    gap = math.hypot(base.position[0] - obstacle.x, base.position[1] - obstacle.y)
    assert gap >= obstacle.radius + base.radius
    assert np.abs(np.diff(speeds)).max() <= base.max_acceleration * 0.1 + 1e-9
    # backing off retraces the way it came; going on works once the obstacle is gone
    x_blocked = base.position[0]
    base.back_off(1.0)
    drive(sim, base)
    assert base.status == "arrived" and base.position[0] == pytest.approx(x_blocked - 1.0, abs=1e-6)
    sim.advance(100.0)
    base.goto("A2")
    drive(sim, base)
    assert base.region == "A2"
    assert "world.base_stopped" in sim.kinds("world.")


def test_unknown_region_is_a_clear_error():
    base = Sim().add("tiago_base", "t")["base"]
    with pytest.raises(KeyError, match="unknown region 'Z9'"):
        base.goto("Z9")


def test_a_new_goal_while_driving_brakes_first_then_goes_there():
    sim = Sim()
    base = sim.add("tiago_base", "t", start="A1")["base"]
    base.goto("A3")
    sim.advance(6.0)
    assert base.speed > 0.5
    base.goto("A2")           # preempted and sent elsewhere, as the executor does
    speeds, _ = drive(sim, base)
    assert base.status == "arrived" and base.region == "A2"
    assert np.abs(np.diff(speeds)).max() <= base.max_acceleration * 0.1 + 1e-9


def test_remembered_paths_are_the_planners_and_cannot_be_changed():
    sim = Sim()
    nav = sim.world.navigation(0.3)
    starts = free_points(nav, 5, np.random.default_rng(1))
    for _ in range(2):  # the second round is answered from memory
        for start in starts:
            for goal in sim.world.regions:
                path = nav.path_from(start, goal)
                assert np.array_equal(path, nav.planner.path(start, nav.goal(goal)))
                with pytest.raises(ValueError):
                    path[0, 0] = 0.0
    with pytest.raises(KeyError):
        nav.path_from(starts[0], "no such region")


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5)), min_size=1, max_size=6),
       st.lists(st.floats(-1.0, 30.0), min_size=1, max_size=20))
def test_points_are_point_at_each_arc_length(corners, arcs):
    t = Trajectory(np.array(corners), 0.8, 0.5)
    many = t.points(np.array(arcs))
    assert many.shape == (len(arcs), 2)
    for s, p in zip(arcs, many):
        assert tuple(p) == t.point(s)  # exactly: the same arithmetic
