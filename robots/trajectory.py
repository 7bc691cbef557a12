"""Jerk-limited, time-optimal joint motions with ruckig.

A motion is rest to rest between two configurations; every joint reaches its
goal at the same time (ruckig's time synchronisation). Its duration is the one
the skill MDP uses for the arm's move actions, so planning and execution agree."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import ruckig

# rad: a joint move this small is no motion. ruckig itself plans such moves as zero
# time, so the duration the skill MDP is told and the motion executed agree.
STILL = 1e-12


@dataclass(frozen=True)
class JointLimits:
    """Per-joint kinematic limits (rad/s, rad/s^2, rad/s^3)."""

    velocity: tuple[float, ...]
    acceleration: tuple[float, ...]
    jerk: tuple[float, ...]

    def __post_init__(self):
        sizes = {len(self.velocity), len(self.acceleration), len(self.jerk)}
        if len(sizes) != 1:
            raise ValueError("velocity, acceleration and jerk limits need one value per joint")
        for name in ("velocity", "acceleration", "jerk"):
            if any(not v > 0 for v in getattr(self, name)):
                raise ValueError(f"{name} limits must be positive")

    @property
    def dof(self) -> int:
        return len(self.velocity)

    def scaled(self, factor: float) -> "JointLimits":
        """The limits slowed down by ``factor`` in (0, 1]."""
        return JointLimits(
            tuple(v * factor for v in self.velocity),
            tuple(a * factor for a in self.acceleration),
            tuple(j * factor for j in self.jerk),
        )


class Motion:
    """One planned rest-to-rest joint trajectory."""

    def __init__(self, start, goal, trajectory: ruckig.Trajectory | None):
        self.start = np.array(start, dtype=float)
        self.goal = np.array(goal, dtype=float)
        self._trajectory = trajectory
        self.duration = 0.0 if trajectory is None else float(trajectory.duration)

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at time ``t`` (clamped to the motion)."""
        sample = self._sample(t)
        if sample is None:
            zero = np.zeros_like(self.goal)
            return self.goal.copy(), zero, zero.copy()
        pos, vel, acc = sample
        return np.array(pos), np.array(vel), np.array(acc)

    def position(self, t: float) -> np.ndarray:
        """The position of `at` alone (the arm sets it every tick: no velocity arrays)."""
        sample = self._sample(t)
        return self.goal.copy() if sample is None else np.array(sample[0])

    def _sample(self, t: float):
        """ruckig's (position, velocity, acceleration) at ``t`` from the start, or None
        once the motion is over (or there is none: start and goal alike)."""
        if self._trajectory is None or t >= self.duration:
            return None
        return self._trajectory.at_time(max(0.0, float(t)))


def plan(start, goal, limits: JointLimits) -> Motion:
    """The time-optimal jerk-limited motion from ``start`` to ``goal`` at rest."""
    start = np.asarray(start, dtype=float)
    goal = np.asarray(goal, dtype=float)
    if start.shape != (limits.dof,) or goal.shape != (limits.dof,):
        raise ValueError(f"start and goal need {limits.dof} joint values")
    if np.all(np.abs(goal - start) <= STILL):
        return Motion(start, goal, None)
    inp = ruckig.InputParameter(limits.dof)
    inp.current_position = start.tolist()
    inp.current_velocity = [0.0] * limits.dof
    inp.current_acceleration = [0.0] * limits.dof
    inp.target_position = goal.tolist()
    inp.target_velocity = [0.0] * limits.dof
    inp.target_acceleration = [0.0] * limits.dof
    inp.max_velocity = list(limits.velocity)
    inp.max_acceleration = list(limits.acceleration)
    inp.max_jerk = list(limits.jerk)
    trajectory = ruckig.Trajectory(limits.dof)
    result = ruckig.Ruckig(limits.dof).calculate(inp, trajectory)
    if result not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise RuntimeError(f"ruckig could not plan the motion: {result}")
    return Motion(start, goal, trajectory)
