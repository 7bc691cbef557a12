"""Ruckig motions: limits checked by finite differences of the sampled positions,
durations checked against a closed-form time-optimal rest-to-rest reference."""

import math

import numpy as np
import pytest
import ruckig
from hypothesis import given, settings, strategies as st

from skillweave.robots.trajectory import STILL, JointLimits, plan


def _phase(vp, a, j):
    """Time and distance to go from rest to speed vp and back to zero acceleration."""
    t = vp / a + a / j if vp >= a * a / j else 2 * math.sqrt(vp / j)
    return t, vp * t / 2


def min_time(d, v, a, j):
    """Closed-form minimal rest-to-rest duration of one joint over distance d."""
    d = abs(d)
    if d <= STILL:
        return 0.0
    t, s = _phase(v, a, j)
    if 2 * s <= d:
        return 2 * t + (d - 2 * s) / v
    lo, hi = 0.0, v
    for _ in range(200):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if 2 * _phase(mid, a, j)[1] < d else (lo, mid)
    return 2 * _phase(lo, a, j)[0]


limits_strategy = st.integers(1, 7).flatmap(lambda n: st.tuples(
    st.lists(st.floats(0.2, 3.0), min_size=n, max_size=n),
    st.lists(st.floats(0.5, 20.0), min_size=n, max_size=n),
    st.lists(st.floats(5.0, 500.0), min_size=n, max_size=n),
    st.lists(st.floats(-2.5, 2.5), min_size=n, max_size=n),
    st.lists(st.floats(-2.5, 2.5), min_size=n, max_size=n),
))


@settings(max_examples=60, deadline=None)
@given(limits_strategy)
def test_duration_is_the_slowest_joints_time_optimum(case):
    v, a, j, start, goal = case
    motion = plan(start, goal, JointLimits(tuple(v), tuple(a), tuple(j)))
    reference = max(min_time(g - s, *lim) for g, s, lim in zip(goal, start, zip(v, a, j)))
    assert motion.duration == pytest.approx(reference, rel=1e-6, abs=1e-9)


@settings(max_examples=30, deadline=None)
@given(limits_strategy)
def test_sampled_motion_respects_every_limit(case):
    v, a, j, start, goal = case
    motion = plan(start, goal, JointLimits(tuple(v), tuple(a), tuple(j)))
    dt = 2e-3
    times = np.arange(0.0, motion.duration + 4 * dt, dt)  # past the end: at rest on the goal
    q = np.array([motion.position(t) for t in times])
    vel = np.diff(q, axis=0) / dt
    acc = np.diff(q, n=2, axis=0) / dt**2
    jerk = np.diff(q, n=3, axis=0) / dt**3
    tol = 1 + 1e-6
    assert np.all(np.abs(vel) <= np.array(v) * tol + 1e-9)
    assert np.all(np.abs(acc) <= np.array(a) * tol + 1e-6)
    assert np.all(np.abs(jerk) <= np.array(j) * tol + 1e-3)
    np.testing.assert_allclose(q[0], start, atol=1e-12)
    np.testing.assert_allclose(motion.position(motion.duration), goal, atol=1e-9)
    lo, hi = np.minimum(start, goal), np.maximum(start, goal)
    assert np.all(q >= lo - 1e-9) and np.all(q <= hi + 1e-9)  # no overshoot


def test_analytic_velocity_and_acceleration_within_limits():
    limits = JointLimits((1.0, 2.0), (3.0, 1.0), (30.0, 5.0))
    motion = plan([0.0, 0.0], [1.5, -0.7], limits)
    for t in np.linspace(0, motion.duration, 400):
        _, vel, acc = motion.at(t)
        assert np.all(np.abs(vel) <= np.array(limits.velocity) + 1e-9)
        assert np.all(np.abs(acc) <= np.array(limits.acceleration) + 1e-9)


def test_duration_equals_a_direct_ruckig_call():
    limits = JointLimits((1.4, 0.9, 1.4), (4.0, 2.5, 4.0), (40.0, 25.0, 40.0))
    start, goal = [0.0, -0.4, 1.9], [0.5, 0.7, 1.1]
    inp = ruckig.InputParameter(3)
    inp.current_position, inp.target_position = start, goal
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = limits.velocity, limits.acceleration, limits.jerk
    trajectory = ruckig.Trajectory(3)
    ruckig.Ruckig(3).calculate(inp, trajectory)
    assert plan(start, goal, limits).duration == trajectory.duration


def test_zero_motion_and_bad_input():
    limits = JointLimits((1.0,), (1.0,), (1.0,))
    still = plan([0.3], [0.3], limits)
    assert still.duration == 0.0 and still.position(1.0)[0] == 0.3
    with pytest.raises(ValueError, match="joint values"):
        plan([0.0, 1.0], [1.0, 0.0], limits)
    with pytest.raises(ValueError, match="positive"):
        JointLimits((1.0,), (0.0,), (1.0,))
    with pytest.raises(ValueError, match="one value per joint"):
        JointLimits((1.0, 1.0), (1.0,), (1.0,))
    slow = JointLimits((2.0,), (4.0,), (8.0,)).scaled(0.5)
    assert slow == JointLimits((1.0,), (2.0,), (4.0,))
