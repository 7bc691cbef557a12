"""Arm benchmark: IK and trajectory time per motion, and the simulated-to-wall time
ratio of one arm executing the assembly routine (pick, place, home) through the
behaviour engine. Baselines are measured in the same run:

- IK: our damped-least-squares CLIK against scipy's least_squares on the same
  pinocchio residual from the same seed;
- trajectory: ruckig's planning time against the duration of the motion it plans;
- execution: collision checks at the default modest rate against a check on every tick.
"""

from __future__ import annotations

import statistics
import time

import numpy as np
import pinocchio as pin
from scipy.optimize import least_squares

from skillweave.behaviors.library import BehaviorLibrary
from skillweave.behaviors.runner import Runner
from skillweave.clock import SimClock
from skillweave.events import EventBus
from skillweave.robots.arm import ARM_KINDS, build_arm_components, default_configurations
from skillweave.robots.kinematics import Kinematics, pose
from skillweave.robots.trajectory import JointLimits, plan

REPEATS = 30


def timed(fn, repeats=REPEATS):
    """Median wall seconds of one call, and the last result."""
    times, result = [], None
    for _ in range(repeats):
        t = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), result


def scipy_ik(kin: Kinematics, target: pin.SE3, seed):
    def residual(q):
        return pin.log6(kin.fk(q).actInv(target)).vector
    return least_squares(residual, seed, bounds=(kin.lower, kin.upper), xtol=1e-12, ftol=1e-12).x


def bench_kinematics():
    print("IK per configuration (median of %d):" % REPEATS)
    print(f"  {'arm':15} {'config':7} {'CLIK ms':>8} {'iters':>5} {'scipy ms':>9} {'ratio':>6}"
          f" {'CLIK err m':>11} {'scipy err m':>11}")
    for name, kind in ARM_KINDS.items():
        kin = Kinematics.from_urdf(kind.urdf, kind.tip, kind.joints)
        for config, spec in default_configurations(kind, kin, kind.tray, kind.fixture).items():
            target = pose(spec["position"], spec["rpy"])
            ours, solution = timed(lambda: kin.solve(target, kind.home))
            theirs, q = timed(lambda: scipy_ik(kin, target, np.array(kind.home)), repeats=5)
            err = np.linalg.norm(kin.fk(q).translation - target.translation)
            print(f"  {name:15} {config:7} {ours * 1e3:8.3f} {solution.iterations:5d} {theirs * 1e3:9.3f}"
                  f" {theirs / ours:6.1f}"
                  f" {solution.position_error:11.1e} {err:11.1e}")


def bench_trajectories():
    print("Trajectory planning per motion (ruckig, median of %d):" % REPEATS)
    print(f"  {'arm':15} {'motion':12} {'plan us':>8} {'motion s':>9} {'motion/plan':>12}")
    for name, kind in ARM_KINDS.items():
        kin = Kinematics.from_urdf(kind.urdf, kind.tip, kind.joints)
        limits = JointLimits(tuple(kin.velocity_limit), kind.acceleration, kind.jerk).scaled(0.5)
        qs = {"home": np.array(kind.home)}
        for config, spec in default_configurations(kind, kin, kind.tray, kind.fixture).items():
            qs[config] = kin.solve(pose(spec["position"], spec["rpy"]), kind.home).q
        for a, b in (("home", "pick"), ("pick", "place"), ("place", "home")):
            spent, motion = timed(lambda: plan(qs[a], qs[b], limits))
            print(f"  {name:15} {a + '->' + b:12} {spent * 1e6:8.1f} {motion.duration:9.3f}"
                  f" {motion.duration / spent:12.0f}")


def routine(kind: str, dt: float) -> tuple[float, float, float]:
    """Simulated seconds and wall seconds of pick, place, home through assembly_step,
    and the wall seconds of stepping the same world as often with the arm idle."""
    from skillweave.robots.world import World

    clock, events = SimClock(), EventBus()
    world = World(seed=1, events=events)
    resources = build_arm_components(kind, "arm", world, {"station": "A1"})
    library = BehaviorLibrary()
    wall, ticks = 0.0, 0
    for step in ("pick", "place", "home"):
        runner = Runner(library.instantiate("assembly_step", {"step": step}), clock, events,
                        resources, robot="arm", rate=10.0)
        start = time.perf_counter()  # the simulation loop only, not loading the behaviour
        runner.start()
        while not runner.done:
            clock.advance(dt)
            world.step(dt)
            runner.tick()
            ticks += 1
        wall += time.perf_counter() - start
        assert runner.outcome == "done", runner.outcome
    assert resources["gripper"].cell.completed == 1
    start = time.perf_counter()
    for _ in range(ticks):
        world.step(dt)
    idle = time.perf_counter() - start
    return clock.now(), wall, idle


def bench_execution():
    print("Executing the routine (pick, place, home) through the behaviour engine,"
          " best of 5; baseline: the same world stepped as often with the arm idle:")
    print(f"  {'arm':15} {'tick s':>6} {'sim s':>6} {'wall ms':>8} {'sim/wall':>9}"
          f" {'idle-world ms':>14} {'wall/idle':>10}")
    routine("hebi_station", 0.05)  # warm up imports and caches
    for kind in ARM_KINDS:
        for dt in (0.05, 0.01):
            sim, wall, idle = min((routine(kind, dt) for _ in range(5)), key=lambda r: r[1])
            print(f"  {kind:15} {dt:6.2f} {sim:6.2f} {wall * 1e3:8.1f} {sim / wall:9.0f}"
                  f" {idle * 1e3:14.1f} {wall / idle:10.1f}")


def _moving_ticks(kind: str, check_rate: float) -> list[float]:
    from skillweave.robots.world import World

    world = World(seed=1)
    arm = build_arm_components(kind, "arm", world, {"station": "A1", "check_rate": check_rate})["arm"]
    ticks = []
    for target in ("pick", "place", "home"):
        arm.move_to(target)
        while arm.status == "moving":
            t = time.perf_counter()
            arm.step(0.01)
            ticks.append(time.perf_counter() - t)
        assert arm.status == "done"
    return ticks


def bench_tick_parts():
    """Wall time of an arm tick while moving at 100 Hz: collision checks at the
    default 20 Hz against a check on every tick."""
    print("Arm tick while moving (home->pick->place->home at 100 Hz, best of 3 runs):")
    print(f"  {'arm':15} {'20 Hz checks us':>16} {'every-tick checks us':>21} {'ratio':>6}")
    for kind in ARM_KINDS:
        modest = min(statistics.mean(_moving_ticks(kind, 20.0)) for _ in range(3))
        every = min(statistics.mean(_moving_ticks(kind, 100.0)) for _ in range(3))
        print(f"  {kind:15} {modest * 1e6:16.1f} {every * 1e6:21.1f} {every / modest:6.1f}")


if __name__ == "__main__":
    bench_kinematics()
    bench_trajectories()
    bench_tick_parts()
    bench_execution()
