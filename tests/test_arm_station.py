"""Arm, gripper and work cell executing in pybullet: motions take ruckig's time,
collisions stop a motion, grasps depend on the part being there and on faults."""

import numpy as np
import pybullet as p
import pytest
from hypothesis import given, settings, strategies as st

from skillweave.events import EventBus
from skillweave.robots import ARM_KIND_NAMES, KINDS
from skillweave.robots.arm import (ARM_KINDS, ARM_SCHEMA, arm_classes, arm_schema, build_arm_components,
                                   check_arm_settings, station_pose)
from skillweave.robots.world import World


def test_the_kinds_with_an_arm_are_the_arm_kinds():
    assert sorted(ARM_KIND_NAMES) == sorted(ARM_KINDS)
    assert set(ARM_KIND_NAMES) <= set(KINDS)


def new_world():
    return World(seed=7)


def run(world, component, dt=0.01, limit=60.0):
    elapsed = 0.0
    while component.status in ("moving", "closing", "opening") and elapsed < limit:
        world.step(dt)
        elapsed += dt
    return elapsed


@pytest.fixture(params=sorted(ARM_KINDS))
def station(request):
    w = new_world()
    parts = build_arm_components(request.param, "arm1", w, {"station": "A1"})
    return w, parts["arm"], parts["gripper"]


def joints(arm):
    """The arm's joint values as pybullet has them, looked up by joint name."""
    index = {p.getJointInfo(arm.body, j, physicsClientId=arm.client)[1].decode(): j
             for j in range(p.getNumJoints(arm.body, physicsClientId=arm.client))}
    return np.array([p.getJointState(arm.body, index[n], physicsClientId=arm.client)[0]
                     for n in arm.kind.joints])


def box(world, size, position):
    half = [s / 2 for s in size]
    shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=world.physics)
    return p.createMultiBody(0.0, shape, basePosition=list(position), physicsClientId=world.physics)


def test_motion_takes_the_planned_time_and_ends_on_the_configuration(station):
    world, arm, _ = station
    assert arm.status == "idle" and arm.at == "home"
    expected = arm.move_time("home", "pick")
    arm.move_to("pick")
    assert arm.status == "moving"
    elapsed = run(world, arm)
    assert arm.status == "done" and arm.at == "pick" and arm.error is None
    assert expected - 1e-9 <= elapsed < expected + 0.01 + 1e-9
    np.testing.assert_allclose(joints(arm), arm.configurations["pick"], atol=1e-9)
    # the tool is where the pick pose says, in world coordinates
    target = arm.base * arm.kinematics.fk(arm.configurations["pick"])
    np.testing.assert_allclose(arm.tip_pose().translation, target.translation, atol=1e-6)


def test_pick_and_place_completes_an_assembly(station):
    world, arm, gripper = station
    cell = gripper.cell
    assert cell.part_in_tray()
    for command in ("pick", "grasp", "place", "release", "home"):
        component = gripper if command in ("grasp", "release") else arm
        getattr(component, command)() if component is gripper else arm.move_to(command)
        run(world, component)
        assert component.status == "done", (command, component.error)
        if command == "place":  # the part travelled with the tool
            position, _ = p.getBasePositionAndOrientation(cell.part, physicsClientId=world.physics)
            np.testing.assert_allclose(position, arm.tip_pose().translation, atol=1e-3)
    assert cell.completed == 1 and not gripper.holding and cell.part_in_tray()


def test_grasp_needs_a_part_between_the_fingers(station):
    world, arm, gripper = station
    gripper.grasp()
    run(world, gripper)
    assert gripper.status == "failed" and not gripper.holding and "nothing" in gripper.error
    gripper.release()
    assert gripper.status == "failed" and "nothing" in gripper.error


def test_a_part_dropped_off_the_fixture_leaves_the_tray_empty(station):
    world, arm, gripper = station
    arm.move_to("pick"), run(world, arm)
    gripper.grasp(), run(world, gripper)
    arm.move_to("home"), run(world, arm)
    gripper.release(), run(world, gripper)
    assert gripper.status == "done" and gripper.cell.completed == 0
    assert not gripper.cell.part_in_tray()
    arm.move_to("pick"), run(world, arm)
    gripper.grasp(), run(world, gripper)
    assert gripper.status == "failed"


def test_injected_grasp_fault_fails_the_grasp_and_a_retry_succeeds():
    events = EventBus()
    seen = []
    events.subscribe(seen.append)
    w = World(seed=7, events=events)
    arm, gripper = build_arm_components("hebi_station", "h1", w, {"base": [5, 5, 1.0]}).values()
    arm.move_to("pick"), run(w, arm)
    w.faults.force("h1", "grasp_failed")
    gripper.grasp(), run(w, gripper)
    assert gripper.status == "failed" and "grasp_failed" in gripper.error and not gripper.holding
    assert [e.data for e in seen if e.kind == "world.fault"] == [{"robot": "h1", "fault": "grasp_failed"}]
    gripper.grasp(), run(w, gripper)
    assert gripper.status == "done" and gripper.holding


@pytest.mark.parametrize("dt", [0.01, 1.0])
def test_an_obstacle_in_the_path_stops_the_motion_with_a_collision(station, dt):
    world, arm, _ = station
    middle = (arm.configurations["home"] + arm.configurations["pick"]) / 2
    tip = arm.base * arm.kinematics.fk(middle)
    box(world, (0.12, 0.12, 0.12), tip.translation)
    arm.move_to("pick")
    elapsed = run(world, arm, dt=dt)  # a coarse tick cannot jump through the obstacle
    assert arm.status == "failed" and arm.error.startswith("collision")
    assert elapsed < arm.move_time("home", "pick")
    assert arm.collisions() == []
    # it stopped at the last configuration found free and can go back home
    np.testing.assert_allclose(joints(arm), arm.q, atol=1e-12)
    arm.move_to("home")
    run(world, arm)
    assert arm.status == "done"


def test_self_colliding_or_unreachable_configurations_are_refused():
    w = new_world()
    folded = {"joints": [0.0, 1.0, 2.6, 2.0, 0.0, 2.0]}
    with pytest.raises(ValueError, match="in collision: .* with own "):
        build_arm_components("hebi_station", "h", w, {"base": [0, 0, 0], "configurations": {"fold": folded}})
    with pytest.raises(ValueError, match="not reachable"):
        build_arm_components("hebi_station", "h", w,
                             {"base": [0, 0, 0], "configurations": {"far": {"position": [2.0, 0, 0]}}})
    with pytest.raises(ValueError, match="configurations.bad.joints: outside the arm's joint limits"):
        build_arm_components("hebi_station", "h", w,
                             {"base": [0, 0, 0], "configurations": {"bad": {"joints": [9, 0, 0, 0, 0, 0]}}})
    with pytest.raises(ValueError, match="no region 'Z9'"):
        build_arm_components("hebi_station", "h", w, {"station": "Z9"})


def test_unknown_configuration_is_a_key_error(station):
    _, arm, _ = station
    with pytest.raises(KeyError, match="no configuration 'nowhere'"):
        arm.move_to("nowhere")


def test_two_arms_in_two_worlds_do_not_interfere():
    a, b = new_world(), new_world()
    arm_a = build_arm_components("hebi_station", "x", a, {"base": [0, 0, 0]})["arm"]
    arm_b = build_arm_components("hebi_station", "x", b, {"base": [0, 0, 0]})["arm"]
    arm_a.move_to("pick")
    run(a, arm_a)
    assert arm_a.at == "pick" and arm_b.at == "home" and arm_b.status == "idle"
    np.testing.assert_allclose(joints(arm_b), ARM_KINDS["hebi_station"].home, atol=1e-12)


def test_schema_and_classes():
    assert set(arm_classes("panda_station")) == {"arm", "gripper"}
    assert arm_classes("hebi_station")["arm"].DURATIONS == ("move_time",)
    assert arm_schema("hebi_station")["speed"] == (float, 0.5)
    with pytest.raises(KeyError):
        arm_schema("tiago_base")


def test_cell_stands_between_the_worker_and_the_robots_stop():
    w = new_world()
    region = w.regions["A1"]
    x, y, yaw = station_pose(w, "A1")
    assert region.worker[1] < y < region.scan[0][1] - region.scan[1][1] / 2
    arm = build_arm_components("hebi_station", "h", w, {"station": "A1"})["arm"]
    # the part lies on the table, on the worker's side of the arm
    tip = arm.base * arm.kinematics.fk(arm.configurations["pick"])
    assert tip.translation[1] < y and abs(tip.translation[2] - 0.75 - 0.035) < 1e-3


def test_an_assembly_is_reported_to_the_world():
    events = EventBus()
    seen = []
    events.subscribe(seen.append)
    w = World(seed=1, events=events)
    arm, gripper = build_arm_components("panda_station", "p1", w, {"station": "A2"}).values()
    for command in ("pick", "grasp", "place", "release"):
        component = gripper if command in ("grasp", "release") else arm
        getattr(component, command)() if component is gripper else arm.move_to(command)
        run(w, component)
    assert [e.data for e in seen if e.kind == "world.part_assembled"] == [{"robot": "p1", "completed": 1}]


def test_settings_are_checked_all_at_once_without_a_world():
    problems = check_arm_settings("hebi_station", {
        "speed": 1.5, "grasp_time": 0, "tray": [1, "x"], "base": [0, 0],
        "configurations": {
            "short": {"joints": [0, 0]},
            "far": {"position": [3.0, 0.0, 0.2]},
            "odd": {"joints": [0] * 6, "position": [0, 0, 0]},
            "ok": {"position": [0.4, 0.0, 0.3], "rpy": [3.14159, 0, 3.14159]},
        },
    })
    paths = [".".join(map(str, path)) for path, _ in problems]
    assert paths == ["grasp_time", "speed", "base", "tray", "configurations.short.joints",
                     "configurations.far", "configurations.odd"]
    assert check_arm_settings("panda_station", {"station": "A1"}) == []


def test_a_robot_file_may_move_home_and_add_configurations():
    w = new_world()
    home = [0.2, -0.3, 1.8, 1.6, 0.0, 0.0]
    arm = build_arm_components("hebi_station", "h", w, {"base": [0, 0, 0], "configurations": {
        "home": {"joints": home}, "inspect": {"position": [0.35, 0.0, 0.3], "rpy": [3.14159, 0, 3.14159]}}})["arm"]
    np.testing.assert_allclose(joints(arm), home)
    assert arm.at == "home" and set(arm.configurations) == {"home", "pick", "place", "inspect"}
    arm.move_to("inspect")
    run(w, arm)
    assert arm.status == "done"
    np.testing.assert_allclose(arm.tip_pose().translation, [0.35, 0.0, 0.3 + 0.75], atol=2e-4)


def test_two_stations_share_one_world():
    w = new_world()
    cells = [build_arm_components(kind, name, w, {"station": region})
             for kind, name, region in (("hebi_station", "h", "A1"), ("panda_station", "p", "A2"))]
    for command in ("pick", "grasp", "place", "release", "home"):
        for parts in cells:
            arm, gripper = parts["arm"], parts["gripper"]
            getattr(gripper, command)() if command in ("grasp", "release") else arm.move_to(command)
        for parts in cells:
            run(w, parts["gripper"] if command in ("grasp", "release") else parts["arm"])
    assert [parts["gripper"].cell.completed for parts in cells] == [1, 1]
    assert all(parts["arm"].status == "done" for parts in cells)


_values = st.recursive(
    st.none() | st.booleans() | st.integers(-5, 5) | st.floats(allow_nan=True) | st.text(max_size=3),
    lambda inner: st.lists(inner, max_size=7)
    | st.dictionaries(st.text(max_size=8) | st.sampled_from(["joints", "position", "rpy"]), inner, max_size=3),
    max_leaves=12)


@settings(max_examples=150, deadline=None)
@given(st.dictionaries(st.sampled_from(sorted(ARM_SCHEMA)), _values, max_size=5))
def test_any_settings_get_an_answer_not_an_exception(config):
    problems = check_arm_settings("hebi_station", config)
    assert all(isinstance(path, tuple) and isinstance(message, str) for path, message in problems)
