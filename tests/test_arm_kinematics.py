"""Pinocchio kinematics of both arm kinds, checked against pybullet's own forward
kinematics (an independent implementation) and by IK round trips."""

import math

import numpy as np
import pybullet as p
import pytest
from hypothesis import given, settings, strategies as st

from skillweave.robots.arm import ARM_KINDS, default_configurations
from skillweave.robots.kinematics import Kinematics, pose


@pytest.fixture(scope="module", params=sorted(ARM_KINDS))
def arm(request):
    kind = ARM_KINDS[request.param]
    return kind, Kinematics.from_urdf(kind.urdf, kind.tip, kind.joints)


def _pybullet_tip(kind, q):
    client = p.connect(p.DIRECT)
    try:
        body = p.loadURDF(str(kind.urdf), useFixedBase=True, physicsClientId=client)
        index = {}
        for j in range(p.getNumJoints(body, physicsClientId=client)):
            info = p.getJointInfo(body, j, physicsClientId=client)
            index[info[1].decode()] = j
            index["link:" + info[12].decode()] = j
        for name, value in zip(kind.joints, q):
            p.resetJointState(body, index[name], value, physicsClientId=client)
        state = p.getLinkState(body, index["link:" + kind.tip], computeForwardKinematics=True,
                               physicsClientId=client)
        return np.array(state[4]), np.array(p.getMatrixFromQuaternion(state[5])).reshape(3, 3)
    finally:
        p.disconnect(client)


def test_forward_kinematics_agrees_with_pybullet(arm):
    kind, kin = arm
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(kin.lower, kin.upper)
        position, rotation = _pybullet_tip(kind, q)
        placement = kin.fk(q)
        np.testing.assert_allclose(placement.translation, position, atol=1e-6)
        np.testing.assert_allclose(placement.rotation, rotation, atol=1e-6)


def test_ik_reaches_every_configuration_of_interest(arm):
    kind, kin = arm
    for name, spec in default_configurations(kind, kin, kind.tray, kind.fixture).items():
        target = pose(spec["position"], spec["rpy"])
        solution = kin.solve(target, kind.home)
        assert solution.ok, name
        assert kin.within_limits(solution.q)
        reached = kin.fk(solution.q)
        assert np.linalg.norm(reached.translation - target.translation) < 1e-4
        # the tool points straight down at the part
        np.testing.assert_allclose(reached.rotation[:, 2], [0, 0, -1], atol=1e-3)


def test_home_is_where_the_joints_say(arm):
    kind, kin = arm
    position, _ = _pybullet_tip(kind, kind.home)
    np.testing.assert_allclose(kin.fk(kind.home).translation, position, atol=1e-6)


def test_unreachable_pose_is_reported(arm):
    kind, kin = arm
    far = pose([2.5, 0.0, 0.3], [math.pi, 0, 0])
    solution = kin.solve(far, kind.home, restarts=3)
    assert not solution.ok and solution.position_error > 1.0
    assert not kin.reachable(far, kind.home)


@settings(max_examples=25, deadline=None, derandomize=True)
@given(kind_name=st.sampled_from(sorted(ARM_KINDS)), seed=st.integers(0, 2**31))
def test_ik_round_trip_of_random_reachable_poses(kind_name, seed):
    kind = ARM_KINDS[kind_name]
    kin = Kinematics.from_urdf(kind.urdf, kind.tip, kind.joints)
    q = np.random.default_rng(seed).uniform(kin.lower * 0.9, kin.upper * 0.9)
    target = kin.fk(q)
    solution = kin.solve(target, kind.home)
    assert solution.ok
    reached = kin.fk(solution.q)
    assert np.linalg.norm(reached.translation - target.translation) < 2e-4
    assert np.linalg.norm(reached.rotation - target.rotation) < 5e-3
    assert kin.within_limits(solution.q)


def test_unknown_joint_names_are_refused():
    kind = ARM_KINDS["hebi_station"]
    with pytest.raises(ValueError, match="no joints named nope"):
        Kinematics.from_urdf(kind.urdf, kind.tip, ("J1_base", "nope"))
    with pytest.raises(ValueError, match="no frame"):
        Kinematics.from_urdf(kind.urdf, "no_such_frame", kind.joints)
