"""The manipulation states on their own: every outcome, timeouts, preemption."""

import pytest

from robots_sim import drive
from skillweave.behaviors.runner import Runner
from skillweave.clock import SimClock
from skillweave.events import EventBus
from skillweave.robots.arm import build_arm_components
from skillweave.robots.world import World
from skillweave.states.base import ParameterError, registry

DT = 0.05


class Rig:
    def __init__(self):
        self.clock, self.events, self.log = SimClock(), EventBus(), []
        self.events.subscribe(self.log.append)
        self.world = World(seed=5, events=self.events)
        self.resources = build_arm_components("hebi_station", "h", self.world, {"station": "A1"})

    def runner(self, type_name, **params):
        state = registry[type_name](**params)
        runner = Runner(state, self.clock, self.events, self.resources, robot="h", rate=10.0)
        runner.start()
        return runner

    def run(self, type_name, limit=60.0, **params):
        runner = self.runner(type_name, **params)
        return self.finish(runner, limit)

    def finish(self, runner, limit=60.0):
        return drive(runner, self.clock, self.world, limit, DT)


@pytest.fixture
def rig():
    return Rig()


def test_outcomes_of_each_state(rig):
    assert registry["arm.move_to"].outcomes == ("done", "collision", "failed")
    assert rig.run("arm.grasp") == "failed"              # nothing between the fingers at home
    assert rig.run("arm.release") == "failed"            # nothing held
    assert rig.run("arm.move_to", configuration="pick") == "done"
    assert rig.run("arm.grasp") == "grasped"
    assert rig.run("arm.move_to", configuration="place") == "done"
    assert rig.run("arm.release") == "released"
    assert rig.run("arm.move_to", configuration="nowhere") == "failed"
    assert rig.resources["gripper"].cell.completed == 1


def test_a_motion_longer_than_the_timeout_fails_and_the_arm_stops(rig):
    arm = rig.resources["arm"]
    assert rig.run("arm.move_to", configuration="pick", timeout=0.5) == "failed"
    assert arm.status == "failed" and arm.error == "stopped" and arm.at is None
    messages = [e.data["message"] for e in rig.log if e.kind == "log"]
    assert "arm timed out after 0.5 s" in messages


def test_preempting_a_motion_stops_the_arm(rig):
    arm = rig.resources["arm"]
    runner = rig.runner("arm.move_to", configuration="pick")
    for _ in range(10):
        rig.clock.advance(DT), rig.world.step(DT), runner.tick()
    assert arm.status == "moving"
    runner.preempt()
    assert rig.finish(runner) == "preempted"
    q = arm.q.copy()
    rig.world.step(1.0)
    assert arm.status == "failed" and (arm.q == q).all()
    assert rig.run("arm.move_to", configuration="home") == "done"


def test_bad_parameters_are_refused():
    with pytest.raises(ParameterError, match="configuration"):
        registry["arm.move_to"](configuration="")
    with pytest.raises(ParameterError, match="timeout"):
        registry["arm.grasp"](timeout=0)
