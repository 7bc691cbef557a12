"""The assembly_step behaviour (pick, place, home) run by the engine against a
simulated station: each of its outcomes, the grasp retry, and the routine's time."""

import pybullet as p
import pytest

from robots_sim import drive
from skillweave.behaviors.library import BehaviorLibrary
from skillweave.behaviors.runner import Runner
from skillweave.clock import SimClock
from skillweave.events import EventBus
from skillweave.robots.arm import build_arm_components
from skillweave.robots.world import World

DT = 0.05


class Station:
    """One arm robot in a world, stepped by a simulation loop like the shell's."""

    def __init__(self, kind="hebi_station", **config):
        self.clock = SimClock()
        self.events = EventBus()
        self.log = []
        self.events.subscribe(self.log.append)
        self.world = World(seed=3, events=self.events)
        self.resources = build_arm_components(kind, "hebi", self.world, {"station": "A1", **config})
        self.library = BehaviorLibrary()

    def run(self, step: str, limit: float = 120.0) -> str:
        root = self.library.instantiate("assembly_step", {"step": step})
        runner = Runner(root, self.clock, self.events, self.resources, robot="hebi", rate=10.0)
        runner.start()
        return drive(runner, self.clock, self.world, limit, DT)

    def messages(self):
        return [e.data.get("message") for e in self.log if e.kind == "log"]


@pytest.fixture
def station():
    return Station()


def test_the_routine_runs_to_done_and_assembles_a_part(station):
    arm, gripper = station.resources["arm"], station.resources["gripper"]
    start = station.clock.now()
    for step in ("pick", "place", "home"):
        assert station.run(step) == "done", station.messages()
    assert gripper.cell.completed == 1 and arm.at == "home" and not gripper.holding
    # time taken: the three motions plus closing and opening, and a few engine ticks
    # (0.1 s each) per step for its transitions
    planned = (arm.move_time("home", "pick") + arm.move_time("pick", "place")
               + arm.move_time("place", "home") + 2 * gripper.actuation_time())
    assert planned <= station.clock.now() - start <= planned + 3 * 4 * 0.1
    # and a second round works the same way: the feeder laid a new part
    for step in ("pick", "place", "home"):
        assert station.run(step) == "done"
    assert gripper.cell.completed == 2


def test_one_grasp_fault_is_retried(station):
    station.world.faults.force("hebi", "grasp_failed", times=1)
    assert station.run("pick") == "done"
    assert station.resources["gripper"].holding
    assert any(e.kind == "state.retry" for e in station.log)


def test_two_grasp_faults_fail_the_pick(station):
    station.world.faults.force("hebi", "grasp_failed", times=2)
    assert station.run("pick") == "failed"
    assert not station.resources["gripper"].holding
    assert any("grasp_failed" in (m or "") for m in station.messages())
    # the executor's recovery: back home, then a new pick succeeds
    assert station.run("home") == "done"
    assert station.run("pick") == "done"


def test_place_without_a_part_fails(station):
    assert station.run("place") == "failed"
    assert any("nothing to release" in (m or "") for m in station.messages())


def test_a_collision_backs_off_home_and_fails_the_step():
    s = Station()
    arm = s.resources["arm"]
    middle = (arm.configurations["home"] + arm.configurations["pick"]) / 2
    tip = (arm.base * arm.kinematics.fk(middle)).translation
    shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.06] * 3, physicsClientId=s.world.physics)
    p.createMultiBody(0, shape, basePosition=list(tip), physicsClientId=s.world.physics)
    assert s.run("pick") == "failed"
    assert any((m or "").startswith("arm: collision") for m in s.messages())
    # the recovery branch backed the arm off home before the step failed
    assert any(e.kind == "state.recovery" for e in s.log)
    assert arm.at == "home" and arm.status == "done"


def test_an_unknown_step_fails_with_a_message(station):
    assert station.run("dance") == "failed"
    assert any("no configuration 'dance'" in (m or "") for m in station.messages())


def test_panda_station_runs_the_same_behaviour():
    s = Station("panda_station")
    assert [s.run(step) for step in ("pick", "place", "home")] == ["done"] * 3
    assert s.resources["gripper"].cell.completed == 1
