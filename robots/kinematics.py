"""Arm kinematics with pinocchio: forward kinematics of the tool frame and
damped-least-squares (CLIK) inverse kinematics, so that an arm's configurations
of interest can be written as end-effector poses instead of joint values."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin


@dataclass(frozen=True)
class IKSolution:
    """The outcome of one IK solve: the joints found and how far the tool is off."""

    q: np.ndarray
    position_error: float  # metres
    rotation_error: float  # radians
    iterations: int
    ok: bool


def pose(position, rpy=(0.0, 0.0, 0.0)) -> pin.SE3:
    """An SE3 placement from a position and roll-pitch-yaw angles (radians)."""
    rotation = pin.rpy.rpyToMatrix(*(float(a) for a in rpy))
    return pin.SE3(rotation, np.asarray(position, dtype=float))


class Kinematics:
    """The kinematic chain of an arm from its base to one tool frame.

    Joints of the URDF that are not arm joints (gripper fingers) are locked at
    zero; they sit beyond the tool frame's parent or do not move it."""

    def __init__(self, model: pin.Model, tip: str):
        if not model.existFrame(tip):
            raise ValueError(f"the model has no frame {tip!r}")
        self.model = model
        self.data = model.createData()
        self.tip = tip
        self._frame = model.getFrameId(tip)
        self.joint_names = tuple(model.names[1:])
        self.lower = np.array(model.lowerPositionLimit, dtype=float)
        self.upper = np.array(model.upperPositionLimit, dtype=float)
        self.velocity_limit = np.array(model.velocityLimit, dtype=float)

    @classmethod
    def from_urdf(cls, urdf: str | Path, tip: str, joints: tuple[str, ...] | None = None):
        """Build from a URDF file, keeping only ``joints`` (default: all) movable."""
        full = pin.buildModelFromXML(Path(urdf).read_text())
        if joints is None:
            return cls(full, tip)
        unknown = [j for j in joints if not full.existJointName(j)]
        if unknown:
            raise ValueError(f"{urdf}: no joints named {', '.join(unknown)}")
        lock = [full.getJointId(n) for n in full.names[1:] if n not in joints]
        reduced = pin.buildReducedModel(full, lock, pin.neutral(full))
        return cls(reduced, tip)

    @property
    def dof(self) -> int:
        return self.model.nq

    def fk(self, q) -> pin.SE3:
        """The tool frame's placement in the base frame at joints ``q``."""
        q = np.asarray(q, dtype=float)
        pin.framesForwardKinematics(self.model, self.data, q)
        return pin.SE3(self.data.oMf[self._frame])

    def within_limits(self, q, tol: float = 1e-9) -> bool:
        q = np.asarray(q, dtype=float)
        return bool(np.all(q >= self.lower - tol) and np.all(q <= self.upper + tol))

    def ik(
        self,
        target: pin.SE3,
        seed,
        *,
        position_tol: float = 1e-4,
        rotation_tol: float = 1e-3,
        iterations: int = 200,
        damping: float = 1e-3,
        max_step: float = 0.5,
    ) -> IKSolution:
        """Closed-loop IK from ``seed``: damped least squares on the tool-frame twist
        error, projected onto the joint limits. The damping adapts as in
        Levenberg-Marquardt: a step that does not reduce the error is refused and
        the damping raised, an accepted one lowers it."""
        q = np.clip(np.asarray(seed, dtype=float), self.lower, self.upper)
        err, offset = self._error(q, target)
        cost = float(err @ err)
        lam = damping
        it = 0
        for it in range(iterations):
            if np.linalg.norm(err[:3]) < position_tol and np.linalg.norm(err[3:]) < rotation_tol:
                return self._solution(q, err, it, True)
            jac = pin.computeFrameJacobian(self.model, self.data, q, self._frame, pin.LOCAL)
            jac = pin.Jlog6(offset) @ jac
            dq = jac.T @ np.linalg.solve(jac @ jac.T + lam * np.eye(6), err)
            norm = float(np.linalg.norm(dq))
            if norm > max_step:
                dq *= max_step / norm
            trial = np.clip(pin.integrate(self.model, q, dq), self.lower, self.upper)
            trial_err, trial_offset = self._error(trial, target)
            trial_cost = float(trial_err @ trial_err)
            if trial_cost < cost:
                q, err, offset, cost = trial, trial_err, trial_offset, trial_cost
                lam = max(lam / 3.0, 1e-9)
            else:
                lam *= 10.0
                if lam > 1e6:
                    break  # stuck at a limit or in a local minimum: let a restart try
        ok = np.linalg.norm(err[:3]) < position_tol and np.linalg.norm(err[3:]) < rotation_tol
        return self._solution(q, err, it + 1, bool(ok))

    def _error(self, q, target: pin.SE3) -> tuple[np.ndarray, pin.SE3]:
        """The twist from the tool at ``q`` to ``target`` in the tool frame ([v, w]),
        and the placement of the target seen from the tool."""
        offset = self.fk(q).actInv(target)
        return pin.log6(offset).vector, offset

    @staticmethod
    def _solution(q, err, iterations, ok) -> IKSolution:
        return IKSolution(q, float(np.linalg.norm(err[:3])), float(np.linalg.norm(err[3:])), iterations, ok)

    def solve(self, target: pin.SE3, seed, restarts: int = 20, rng_seed: int = 0) -> IKSolution:
        """IK from ``seed``, then from random configurations within the limits
        (seeded, so a configuration always resolves to the same joints)."""
        best = self.ik(target, seed)
        rng = np.random.default_rng(rng_seed)
        for _ in range(restarts):
            if best.ok:
                break
            trial = self.ik(target, rng.uniform(self.lower, self.upper))
            if trial.position_error + trial.rotation_error < best.position_error + best.rotation_error:
                best = trial
        return best

    def reachable(self, target: pin.SE3, seed=None) -> bool:
        """Whether some joints within the limits put the tool at ``target``."""
        seed = pin.neutral(self.model) if seed is None else seed
        return self.solve(target, seed).ok
