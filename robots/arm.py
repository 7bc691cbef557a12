"""Static manipulators at a work cell: an arm that moves between named
configurations along ruckig trajectories in the world's pybullet client, checks
its collisions as it goes, and a two-finger gripper that picks the cell's part.

Durations come from the trajectories (``Arm.move_time``), failures from the
simulation (a collision stops the motion, a grasp closes on nothing) or from the
world's fault injector (``grasp_failed``)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import numpy as np
import pinocchio as pin
from skillweave.robots.physics import pb as p, pybullet_data

from skillweave.events import WORLD_PART_ASSEMBLED
from skillweave.robots.kinematics import Kinematics, pose
from skillweave.robots.trajectory import JointLimits, Motion, plan

URDF_DIR = Path(__file__).resolve().parent / "urdf"
PART_SIZE = (0.04, 0.04, 0.05)  # the part the cell assembles (x, y, z), metres
TABLE_HEIGHT = 0.75
TABLE = ((-0.15, 0.75), (-0.4, 0.4))  # x and y extent around the arm base, metres
CELL_SETBACK = 0.9  # arm base distance from the worker, metres


@dataclass(frozen=True)
class ArmKind:
    """What differs between arm models: their URDF, chain, limits and cell layout."""

    urdf: Path
    tip: str
    joints: tuple[str, ...]
    fingers: tuple[str, ...]
    finger_open: float  # finger joint value, metres from the centre line
    tool_links: tuple[str, ...]  # gripper links: may touch the part, not checked among themselves
    acceleration: tuple[float, ...]
    jerk: tuple[float, ...]
    home: tuple[float, ...]
    tray: tuple[float, float]  # part position on the table, arm base frame
    fixture: tuple[float, float]


ARM_KINDS = MappingProxyType({
    # HEBI A-2085-06-like arm; accelerations and jerks are modest values for
    # X-series actuators under load.
    "hebi_station": ArmKind(
        urdf=URDF_DIR / "hebi_a2085.urdf",
        tip="tool_tip",
        joints=("J1_base", "J2_shoulder", "J3_elbow", "J4_wrist1", "J5_wrist2", "J6_wrist3"),
        fingers=("finger_left_joint", "finger_right_joint"),
        finger_open=0.035,
        tool_links=("gripper_link", "finger_left", "finger_right", "tool_tip"),
        acceleration=(4.0, 2.5, 4.0, 8.0, 8.0, 8.0),
        jerk=(40.0, 25.0, 40.0, 80.0, 80.0, 80.0),
        home=(0.0, -0.4, 1.9, 1.6, 0.0, 0.0),
        tray=(0.45, 0.25),
        fixture=(0.45, -0.25),
    ),
    # Franka Panda from pybullet_data; acceleration and jerk limits are Franka's
    # published per-joint maxima.
    "panda_station": ArmKind(
        urdf=Path(pybullet_data.getDataPath()) / "franka_panda" / "panda.urdf",
        tip="panda_grasptarget",
        joints=tuple(f"panda_joint{i}" for i in range(1, 8)),
        fingers=("panda_finger_joint1", "panda_finger_joint2"),
        finger_open=0.04,
        tool_links=("panda_hand", "panda_leftfinger", "panda_rightfinger", "panda_grasptarget"),
        acceleration=(15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0),
        jerk=(7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0),
        home=(0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785),
        tray=(0.5, 0.25),
        fixture=(0.5, -0.25),
    ),
})


def _rot_z(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class Workcell:
    """The arm's table with a tray that feeds parts and a fixture that takes them.

    A part released within ``tolerance`` of the fixture completes one assembly;
    the feeder then lays the next part in the tray. A part released elsewhere
    stays where it fell, and the tray stays empty."""

    def __init__(self, client: int, base: pin.SE3, tray, fixture, tolerance: float = 0.02,
                 emit=None, robot: str = ""):
        self.client = client
        self.emit = emit
        self.robot = robot
        self.base = base
        self.tolerance = tolerance
        self.completed = 0
        half = np.array(PART_SIZE) / 2
        self._part_z = 0.01 + half[2]  # resting on a 1 cm plate
        self.tray = self._in_world(tray, self._part_z)
        self.fixture = self._in_world(fixture, self._part_z)
        self.part_yaw = {"tray": self._yaw_towards(tray), "fixture": self._yaw_towards(fixture)}
        (x0, x1), (y0, y1) = TABLE
        self.table = self._box((x1 - x0, y1 - y0, TABLE_HEIGHT),
                               self._in_world(((x0 + x1) / 2, (y0 + y1) / 2), -TABLE_HEIGHT / 2),
                               self._base_yaw())
        self._box((0.2, 0.15, 0.01), self._in_world(tray, 0.005), self.part_yaw["tray"])
        self._box((0.12, 0.12, 0.01), self._in_world(fixture, 0.005), self.part_yaw["fixture"])
        self.part = self._box(PART_SIZE, self.tray, self.part_yaw["tray"], rgba=(0.9, 0.6, 0.1, 1))
        self.graspable = frozenset({self.part})

    def _yaw_towards(self, xy) -> float:
        return math.atan2(xy[1], xy[0]) + self._base_yaw()

    def _base_yaw(self) -> float:
        r = self.base.rotation
        return math.atan2(r[1, 0], r[0, 0])

    def _in_world(self, xy, z) -> np.ndarray:
        return self.base.act(np.array([xy[0], xy[1], z], dtype=float))

    def _box(self, size, position, yaw=0.0, rgba=(0.5, 0.5, 0.55, 1)) -> int:
        half = [s / 2 for s in size]
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=self.client)
        visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=rgba, physicsClientId=self.client)
        return p.createMultiBody(
            0.0, shape, visual, basePosition=list(position),
            baseOrientation=p.getQuaternionFromEuler((0, 0, yaw)), physicsClientId=self.client,
        )

    def part_in_tray(self) -> bool:
        return self._near(self.tray)

    def _near(self, where) -> bool:
        position, _ = p.getBasePositionAndOrientation(self.part, physicsClientId=self.client)
        return float(np.linalg.norm(np.array(position) - where)) <= self.tolerance

    def drop(self, body: int) -> bool:
        """Settle a released part; True when it completed an assembly."""
        position, orientation = p.getBasePositionAndOrientation(body, physicsClientId=self.client)
        if self._near(self.fixture):
            self.completed += 1
            self._place(body, self.tray, self.part_yaw["tray"])
            if self.emit is not None:
                self.emit(WORLD_PART_ASSEMBLED, robot=self.robot, completed=self.completed)
            return True
        resting = (position[0], position[1], self.base.translation[2] + PART_SIZE[2] / 2)
        yaw = p.getEulerFromQuaternion(orientation)[2]
        self._place(body, resting, yaw)
        return False

    def _place(self, body, position, yaw):
        p.resetBasePositionAndOrientation(
            body, list(position), p.getQuaternionFromEuler((0, 0, yaw)), physicsClientId=self.client
        )


@dataclass(frozen=True)
class ArmSettings:
    """One arm as its robot file and work cell make it: which kind, where its base
    stands, its named configurations (``home`` may be among them), how fast it moves
    and how often it checks for collisions, which bodies it may hold."""

    kind: ArmKind
    base: pin.SE3
    configurations: dict  # name -> joints, or {position, rpy} in the base frame
    speed: float = 0.5  # fraction of the rated joint velocity/acceleration/jerk
    check_rate: float = 20.0  # collision checks per simulated second of motion
    graspable: frozenset = frozenset()  # bodies the gripper may touch and carry
    kinematics: Kinematics | None = None  # the kind's, when already built


class Arm:
    """An arm that moves between named configurations in simulated time.

    ``status`` is ``idle`` before the first command, ``moving`` during one,
    then ``done`` or ``failed`` (``error`` says why: a collision names the links)."""

    DURATIONS = ("move_time",)

    def __init__(self, robot: str, client: int, settings: ArmSettings):
        kind, base, configurations = settings.kind, settings.base, settings.configurations
        self.robot = robot
        self.client = client
        self.kind = kind
        self.base = base
        self.kinematics = settings.kinematics or Kinematics.from_urdf(kind.urdf, kind.tip, kind.joints)
        self.limits = JointLimits(tuple(self.kinematics.velocity_limit), kind.acceleration,
                                  kind.jerk).scaled(settings.speed)
        self.check_period = 1.0 / settings.check_rate
        self.graspable = settings.graspable
        self.held: int | None = None  # body carried by the gripper: never a collision
        quat = pin.Quaternion(base.rotation)
        self.body = p.loadURDF(
            str(kind.urdf), base.translation.tolist(), [quat.x, quat.y, quat.z, quat.w],
            useFixedBase=True, flags=p.URDF_USE_SELF_COLLISION | p.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT,
            physicsClientId=client,
        )
        names = {}
        for j in range(p.getNumJoints(self.body, physicsClientId=client)):
            info = p.getJointInfo(self.body, j, physicsClientId=client)
            names[info[1].decode()] = j
            names["link:" + info[12].decode()] = j
        self._joint_index = [names[n] for n in kind.joints]
        self.finger_index = [names[n] for n in kind.fingers]
        self.tip_index = names["link:" + kind.tip]
        self._tool = frozenset(names["link:" + n] for n in kind.tool_links)
        self._link_name = {i: n[5:] for n, i in names.items() if n.startswith("link:")}
        self._link_name[-1] = "base"
        self.q = np.array(kind.home, dtype=float)
        self._set_joints(self.q)
        self.set_fingers(kind.finger_open)
        # link pairs of the arm touching at home do so by design of the model
        self._allowed = frozenset(c for c in self._contact_pairs() if c[0] == self.body)
        self.configurations = MappingProxyType(self._resolve(configurations))
        for name, q in self.configurations.items():
            self._set_joints(q)
            hits = self.collisions()
            if hits:
                raise ValueError(f"configuration {name!r} is in collision: {hits[0]}")
        self.q = self.configurations["home"].copy()  # a robot file may move home
        self._set_joints(self.q)
        self.status = "idle"
        self.error: str | None = None
        self.at: str | None = "home"
        self.target: str | None = None
        self._motion: Motion | None = None
        self._t = 0.0
        self._next_check = 0.0
        self._last_free = self.q.copy()
        self._durations: dict[tuple[str, str], float] = {}

    # configurations ---------------------------------------------------------------
    def _resolve(self, configurations: dict) -> dict[str, np.ndarray]:
        """Joint values of each configuration; poses are solved by IK seeded at home."""
        home = np.array(self.kind.home, dtype=float)
        out = {"home": home}
        for name, spec in configurations.items():
            if "joints" in spec:
                q = np.array(spec["joints"], dtype=float)
                if q.shape != (self.kinematics.dof,) or not self.kinematics.within_limits(q):
                    raise ValueError(f"configuration {name!r}: joints outside the arm's limits")
            else:
                target = pose(spec["position"], spec.get("rpy", (math.pi, 0.0, 0.0)))
                solution = self.kinematics.solve(target, home)
                if not solution.ok:
                    raise ValueError(
                        f"configuration {name!r}: pose not reachable "
                        f"(closest {solution.position_error:.3f} m, {solution.rotation_error:.3f} rad off)"
                    )
                q = solution.q
            out[name] = q
        return out

    def move_time(self, a: str, b: str) -> float:
        """Seconds of the time-optimal jerk-limited motion from configuration a to b."""
        key = (a, b)
        if key not in self._durations:
            self._durations[key] = plan(self.configurations[a], self.configurations[b], self.limits).duration
        return self._durations[key]

    # commands ---------------------------------------------------------------------
    def move_to(self, name: str) -> None:
        """Start moving to a configuration; a motion in progress is replaced."""
        if name not in self.configurations:
            raise KeyError(f"{self.robot}: no configuration {name!r} (has {', '.join(self.configurations)})")
        self._motion = plan(self.q, self.configurations[name], self.limits)
        self.target, self.at, self.error = name, None, None
        self._t = 0.0
        self._next_check = self.check_period
        self._last_free = self.q.copy()
        self.status = "moving"

    def stop(self) -> None:
        """Halt where the arm is (used when a behaviour is preempted)."""
        if self.status == "moving":
            self._motion = None
            self.status, self.error = "failed", "stopped"

    def step(self, dt: float) -> None:
        """Advance the motion by dt seconds of simulated time.

        Collisions are checked at every multiple of the check period along the
        motion and at its end, however long the tick, so a coarse simulation
        step cannot jump through an obstacle."""
        if self.status != "moving":
            return
        motion = self._motion
        self._t = min(self._t + dt, motion.duration)
        finished = self._t >= motion.duration
        while self._next_check <= self._t or finished:
            at = min(self._next_check, self._t)
            q = motion.position(at)
            self._set_joints(q)
            hits = self.collisions()
            if hits:
                self.q = self._last_free
                self._set_joints(self.q)
                self._motion = None
                self.status, self.error = "failed", "collision: " + hits[0]
                return
            self._last_free = q
            if at >= self._t:
                break
            self._next_check += self.check_period
        self.q = motion.position(self._t)
        self._set_joints(self.q)
        if finished:
            self._motion = None
            self.status, self.at = "done", self.target

    # simulation -------------------------------------------------------------------
    def _set_joints(self, q) -> None:
        p.resetJointStatesMultiDof(self.body, self._joint_index, [[v] for v in np.asarray(q, float).tolist()],
                                   physicsClientId=self.client)

    def set_fingers(self, opening: float) -> None:
        p.resetJointStatesMultiDof(self.body, self.finger_index, [[float(opening)]] * len(self.finger_index),
                                   physicsClientId=self.client)

    def tip_pose(self) -> pin.SE3:
        """The tool frame in world coordinates, as pybullet has it."""
        state = p.getLinkState(self.body, self.tip_index, computeForwardKinematics=True,
                               physicsClientId=self.client)
        x, y, z, w = state[5]
        return pin.SE3(pin.Quaternion(w, x, y, z).matrix(), np.array(state[4]))

    def _contact_pairs(self) -> list[tuple[int, int, int]]:
        """(other body, own link, other link) of every penetrating contact; a pair of
        the arm's own links is given in index order."""
        p.performCollisionDetection(physicsClientId=self.client)
        pairs = []
        for c in p.getContactPoints(bodyA=self.body, physicsClientId=self.client):
            if c[8] < -1e-3:
                other, link, other_link = c[2], c[3], c[4]
                if other == self.body and other_link < link:
                    link, other_link = other_link, link
                pairs.append((other, link, other_link))
        return pairs

    def collisions(self) -> list[str]:
        """The contacts that count as collisions at the arm's current joints, described."""
        hits = []
        for other, link, other_link in self._contact_pairs():
            if (other, link, other_link) in self._allowed or other == self.held:
                continue
            if other == self.body:
                if link in self._tool and other_link in self._tool:
                    continue
                where = f"{self._link_name[link]} with own {self._link_name[other_link]}"
            else:
                if link in self._tool and other in self.graspable:
                    continue
                where = f"{self._link_name[link]} with body {other}"
            hits.append(where)
        return hits


class Gripper:
    """A parallel gripper on an arm's tool: ``grasp()`` closes on the part between
    the fingers, ``release()`` opens and lets the work cell settle the part.

    ``status``: ``idle``, ``closing``/``opening``, then ``done`` or ``failed``."""

    DURATIONS = ("actuation_time",)

    def __init__(self, robot: str, arm: Arm, cell: Workcell, faults=None, time: float = 0.8,
                 reach: float = 0.015):
        self.robot = robot
        self.arm = arm
        self.cell = cell
        self.faults = faults
        self.time = time
        self.reach = reach  # how far the part's centre may be from the tool point
        self.status = "idle"
        self.error: str | None = None
        self.held: int | None = None
        self._grip: pin.SE3 | None = None  # part placement in the tool frame
        self._left = 0.0

    @property
    def holding(self) -> bool:
        return self.held is not None

    def actuation_time(self) -> float:
        """Seconds to close or open the fingers."""
        return self.time

    def grasp(self) -> None:
        if self.holding:
            self.status, self.error = "failed", "already holding a part"
            return
        self.status, self.error, self._left = "closing", None, self.time

    def release(self) -> None:
        if not self.holding:
            self.status, self.error = "failed", "nothing to release"
            return
        self.status, self.error, self._left = "opening", None, self.time

    def step(self, dt: float) -> None:
        if self.holding:
            self._carry()
        if self.status not in ("closing", "opening"):
            return
        self._left -= dt
        fraction = max(self._left, 0.0) / self.time
        closing = self.status == "closing"
        self.arm.set_fingers(self.arm.kind.finger_open * (fraction if closing else 1.0 - fraction))
        if self._left > 0:
            return
        if closing:
            self._close()
        else:
            body, self.held, self._grip = self.held, None, None
            self.arm.held = None
            self.cell.drop(body)
            self.status = "done"

    def _close(self) -> None:
        tip = self.arm.tip_pose()
        part = None
        for body in sorted(self.cell.graspable):
            position, _ = p.getBasePositionAndOrientation(body, physicsClientId=self.arm.client)
            if np.linalg.norm(np.array(position) - tip.translation) <= self.reach:
                part = body
        if part is None:
            self.status, self.error = "failed", "closed on nothing"
        elif self.faults is not None and self.faults.should_fail(self.robot, "grasp_failed"):
            self.status, self.error = "failed", "part slipped (grasp_failed)"
        else:
            position, orientation = p.getBasePositionAndOrientation(part, physicsClientId=self.arm.client)
            x, y, z, w = orientation
            placement = pin.SE3(pin.Quaternion(w, x, y, z).matrix(), np.array(position))
            self._grip = tip.actInv(placement)
            self.held = self.arm.held = part
            self.arm.set_fingers(PART_SIZE[1] / 2)
            self.status = "done"
            return
        self.arm.set_fingers(self.arm.kind.finger_open)  # a failed grasp reopens

    def _carry(self) -> None:
        placement = self.arm.tip_pose() * self._grip
        quat = pin.Quaternion(placement.rotation)
        p.resetBasePositionAndOrientation(
            self.held, placement.translation.tolist(), [quat.x, quat.y, quat.z, quat.w],
            physicsClientId=self.arm.client,
        )


ARM_SCHEMA = MappingProxyType({
    "station": (str, None),       # region the cell stands in (its base pose), if the world has it
    "base": (list, None),         # [x, y, yaw] of the arm base on the floor, overrides station
    "speed": (float, 0.5),        # fraction of the rated joint velocity/acceleration/jerk
    "check_rate": (float, 20.0),  # collision checks per simulated second of motion
    "grasp_time": (float, 0.8),   # seconds to close or open the gripper
    "tray": (list, None),         # [x, y] of the part on the table, arm base frame
    "fixture": (list, None),      # [x, y] where the part is assembled, arm base frame
    "configurations": (dict, {}), # extra/overriding: name -> {joints: [...]} or {position, rpy}
})


def arm_classes(kind: str) -> dict[str, type]:
    """Component classes by role, for validating a robot file without a world."""
    if kind not in ARM_KINDS:
        raise KeyError(kind)
    return {"arm": Arm, "gripper": Gripper}


def arm_schema(kind: str) -> dict:
    if kind not in ARM_KINDS:
        raise KeyError(kind)
    return dict(ARM_SCHEMA)


def default_configurations(kind: ArmKind, kinematics: Kinematics, tray, fixture) -> dict:
    """pick and place as tool poses at the part on the tray and on the fixture,
    pointing down, the fingers turned to the part's faces (home is the kind's joints)."""
    home_tool = kinematics.fk(kind.home).rotation
    home_yaw = math.atan2(home_tool[1, 0], home_tool[0, 0])
    grip_z = 0.01 + PART_SIZE[2] / 2
    out = {}
    for name, (x, y) in (("pick", tray), ("place", fixture)):
        out[name] = {"position": [x, y, grip_z], "rpy": [math.pi, 0.0, home_yaw + math.atan2(y, x)]}
    return out


def _numbers(value, n: int) -> bool:
    return (isinstance(value, (list, tuple)) and len(value) == n
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value))


def check_arm_settings(kind: str, config: dict) -> list[tuple[tuple, str]]:
    """Every mistake in an arm's settings as (key path, message), without a world:
    shapes and ranges of the values, and whether each configuration lies within the
    joint limits or, given as a pose, is reachable (IK). Collisions need the world
    and are checked when the arm is built."""
    spec = ARM_KINDS[kind]
    kinematics = Kinematics.from_urdf(spec.urdf, spec.tip, spec.joints)
    problems = []
    for key in ("speed", "check_rate", "grasp_time"):
        value = config.get(key, ARM_SCHEMA[key][1])
        if not isinstance(value, (int, float)) or isinstance(value, bool) or not value > 0:
            problems.append(((key,), "expected a positive number"))
    speed = config.get("speed")
    if isinstance(speed, (int, float)) and speed > 1:
        problems.append((("speed",), "is a fraction of the rated limits, at most 1"))
    if config.get("base") is not None and not _numbers(config["base"], 3):
        problems.append((("base",), "expected [x, y, yaw]"))
    for key in ("tray", "fixture"):
        if config.get(key) is not None and not _numbers(config[key], 2):
            problems.append(((key,), "expected [x, y] in the arm's base frame"))
    configurations = config.get("configurations") or {}
    if not isinstance(configurations, dict):
        return problems + [(("configurations",), "expected a mapping of names to {joints} or {position, rpy}")]
    for name, body in configurations.items():
        path = ("configurations", name)
        if not isinstance(body, dict) or not (set(body) == {"joints"} or set(body) in ({"position"}, {"position", "rpy"})):
            problems.append((path, "expected {joints: [...]} or {position: [x, y, z], rpy: [r, p, y]}"))
        elif "joints" in body:
            if not _numbers(body["joints"], kinematics.dof):
                problems.append((path + ("joints",), f"expected {kinematics.dof} joint values (radians)"))
            elif not kinematics.within_limits(body["joints"]):
                problems.append((path + ("joints",), "outside the arm's joint limits"))
        elif not _numbers(body["position"], 3):
            problems.append((path + ("position",), "expected [x, y, z] in metres, arm base frame"))
        elif "rpy" in body and not _numbers(body["rpy"], 3):
            problems.append((path + ("rpy",), "expected [roll, pitch, yaw] in radians"))
        else:
            target = pose(body["position"], body.get("rpy", (math.pi, 0.0, 0.0)))
            solution = kinematics.solve(target, spec.home)
            if not solution.ok:
                problems.append((path, f"pose not reachable (closest {solution.position_error:.3f} m, "
                                       f"{solution.rotation_error:.3f} rad off)"))
    return problems


def station_pose(world, station: str) -> tuple[float, float, float]:
    """Where a station's arm base stands on the floor: between the region's worker
    and the region's centre (where mobile robots stop), facing the worker, so the
    table keeps out of the robots' way and of the product scan area."""
    if station not in world.regions:
        raise ValueError(f"no region {station!r} in the map for the arm's work cell")
    region = world.regions[station]
    if region.worker is None:
        return (*region.center, 0.0)
    worker = np.array(region.worker, dtype=float)
    away = np.array(region.center, dtype=float) - worker
    away /= np.linalg.norm(away)
    x, y = worker + CELL_SETBACK * away
    return (float(x), float(y), math.atan2(-away[1], -away[0]))


def _base_pose(world, config) -> pin.SE3:
    if config.get("base") is not None:
        x, y, yaw = (float(v) for v in config["base"])
    elif config.get("station") is not None:
        x, y, yaw = station_pose(world, config["station"])
    else:
        raise ValueError("an arm needs 'station' (a region of the map) or 'base' ([x, y, yaw])")
    return pin.SE3(_rot_z(yaw), np.array([x, y, TABLE_HEIGHT]))


def build_arm_components(kind: str, name: str, world, config: dict) -> dict:
    """The ``arm`` and ``gripper`` of a station robot, with its work cell placed
    in the world's physics and both registered to be stepped by the world.
    Settings that ``check_arm_settings`` rejects raise one ValueError naming them all."""
    spec = ARM_KINDS[kind]
    problems = check_arm_settings(kind, config)
    if problems:
        raise ValueError("; ".join(f"{'.'.join(map(str, path))}: {message}" for path, message in problems))
    settings = {key: config.get(key, default) for key, (_, default) in ARM_SCHEMA.items()}
    tray = tuple(settings["tray"] or spec.tray)
    fixture = tuple(settings["fixture"] or spec.fixture)
    base = _base_pose(world, settings)
    cell = Workcell(world.physics, base, tray, fixture, emit=world.emit, robot=name)
    kinematics = Kinematics.from_urdf(spec.urdf, spec.tip, spec.joints)
    configurations = default_configurations(spec, kinematics, tray, fixture)
    configurations.update(settings["configurations"])
    arm = Arm(name, world.physics, ArmSettings(spec, base, configurations, speed=settings["speed"],
                                               check_rate=settings["check_rate"],
                                               graspable=cell.graspable, kinematics=kinematics))
    gripper = Gripper(name, arm, cell, world.faults, time=settings["grasp_time"])
    world.add_body(arm)
    world.add_body(gripper)
    return {"arm": arm, "gripper": gripper}
