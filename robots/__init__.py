"""Components: the simulated factory and the robots' capabilities (``skillweave.robots``).

A robot kind is a set of components by role. ``build_components`` makes them in a
world; ``component_classes`` and ``component_schema`` describe them without one, so a
robot file can be checked before anything is simulated. ``ROLES`` says what a robot file
may name of each component without importing its class (and with it the simulator).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType

SCHEMAS = MappingProxyType({
    "tiago_base": MappingProxyType({
        "start": (str, "home"),               # region the base starts in
        "max_speed": (float, 0.8),            # m/s
        "max_acceleration": (float, 0.5),     # m/s^2
        "radius": (float, 0.3),               # footprint radius, m (the map is inflated by it)
        "scan_rays": (int, 48),               # rays per sweep of the laser scanner
        "scan_dropout": (float, 0.05),        # probability that a ray returns nothing
        "scan_noise": (float, 0.02),          # range noise, m
    }),
    "assembly_station": MappingProxyType({
        "station": (str, "A1"),               # the region of the station (its worker, indicators)
        "camera_noise": (float, 0.03),        # keypoint noise, m
        "camera_dropout": (float, 0.05),      # probability that a frame misses the worker
    }),
})
ARM_KIND_NAMES = ("hebi_station", "panda_station")  # the kinds with an arm (robots.arm.ARM_KINDS)
KINDS = ("tiago_base", "assembly_station") + ARM_KIND_NAMES
FAULT_KINDS = ("navigation_blocked", "grasp_failed", "missed_detection")  # robots.faults injects them


@dataclass(frozen=True)
class Role:
    """A component as a robot file sees it: its class's name, the attributes a variable's
    ``estimate`` reads, and its duration functions with their arguments (a test holds these
    to the classes of ``component_classes``)."""

    cls: str
    readings: tuple[str, ...] = ()
    durations: MappingProxyType = field(default_factory=lambda: MappingProxyType({}))


_STATION_ROLES = {"station": Role("Station"), "camera": Role("GestureCamera")}
_ARM_ROLES = {"arm": Role("Arm", (), MappingProxyType({"move_time": ("a", "b")})),
              "gripper": Role("Gripper", ("holding",), MappingProxyType({"actuation_time": ()}))}
ROLES = MappingProxyType({
    "tiago_base": MappingProxyType({
        "base": Role("MobileBase", ("region",), MappingProxyType({"travel_time": ("origin", "goal")})),
        "scanner": Role("RegionScanner"),
    }),
    "assembly_station": MappingProxyType(_STATION_ROLES),
} | {kind: MappingProxyType(_STATION_ROLES | _ARM_ROLES) for kind in ARM_KIND_NAMES})


class Station:
    """An assembly station as an agent: always at its region, with the worker who works there."""

    DURATIONS = ()

    def __init__(self, world, name: str, region: str):
        if region not in world.regions:
            raise ValueError(f"unknown station region '{region}'")
        self.world, self.name, self.region = world, name, region
        self.worker = world.workers[region]


def _check(kind: str) -> None:
    if kind not in KINDS:
        raise KeyError(f"unknown robot kind '{kind}' (known: {', '.join(KINDS)})")


def component_classes(kind: str) -> dict[str, type]:
    """The component class of each role of a robot kind."""
    # The classes load the simulator (navigation with scipy, pybullet, pinocchio): they
    # are imported when asked for, so checking a robot file's settings loads none of it.
    from skillweave.robots.base import MobileBase
    from skillweave.robots.perception import GestureCamera, RegionScanner

    _check(kind)
    if kind == "tiago_base":
        return {"base": MobileBase, "scanner": RegionScanner}
    classes = {"station": Station, "camera": GestureCamera}
    if kind in ARM_KIND_NAMES:
        from skillweave.robots.arm import arm_classes

        classes |= arm_classes(kind)
    return classes


def component_schema(kind: str) -> dict[str, tuple[type, object]]:
    """The configuration keys of a robot kind: ``{key: (type, default)}``."""
    _check(kind)
    if kind == "tiago_base":
        return dict(SCHEMAS["tiago_base"])
    schema = {}
    if kind in ARM_KIND_NAMES:
        from skillweave.robots.arm import arm_schema  # (see component_classes)

        schema |= arm_schema(kind)
    return schema | dict(SCHEMAS["assembly_station"])


POSITIVE = ("max_speed", "max_acceleration", "radius")
FRACTIONS = ("scan_dropout", "camera_dropout")
NOISES = ("scan_noise", "camera_noise")


def check_settings(kind: str, config: dict) -> list[tuple[tuple, str]]:
    """Every mistake in a robot's component settings as (key path, message), without a world:
    unknown keys, types, ranges (and, for arm kinds, the arm's own checks)."""
    schema = component_schema(kind)
    problems = []
    for key, value in config.items():
        if key not in schema:
            problems.append(((key,), f"unknown setting (known: {', '.join(sorted(schema))})"))
            continue
        expected = schema[key][0]
        if not _fits(value, expected):
            problems.append(((key,), f"expected {expected.__name__}"))
        elif key in POSITIVE and not value > 0:
            problems.append(((key,), "expected a positive number"))
        elif key in FRACTIONS and not 0 <= value < 1:
            problems.append(((key,), "expected a probability, at least 0 and below 1"))
        elif key in NOISES and value < 0:
            problems.append(((key,), "expected a standard deviation >= 0 (metres)"))
        elif key == "scan_rays" and value < 2:
            problems.append(((key,), "expected at least 2 rays"))
    if kind in ARM_KIND_NAMES:
        from skillweave.robots.arm import check_arm_settings  # (see component_classes)

        arm_keys = {k: v for k, v in config.items() if k not in SCHEMAS["assembly_station"] or k == "station"}
        problems += check_arm_settings(kind, arm_keys)
    return problems


def _fits(value, expected: type) -> bool:
    if isinstance(value, bool):
        return expected is bool
    if expected is float:
        return isinstance(value, (int, float))
    return isinstance(value, expected) or (value is None and expected in (list, dict))


def build_components(kind: str, name: str, world, config: dict | None = None) -> dict:
    """The components of robot ``name`` in ``world``, by role.

    Settings that ``check_settings`` rejects raise one ValueError naming them all."""
    schema = component_schema(kind)
    config = dict(config or {})
    problems = check_settings(kind, config)
    if problems:
        raise ValueError(f"invalid component settings for {kind}: "
                         + "; ".join(f"{'.'.join(map(str, path))}: {message}" for path, message in problems))
    settings = {key: config.get(key, default) for key, (_, default) in schema.items()}
    if kind == "tiago_base":
        from skillweave.robots.base import MobileBase  # (see component_classes)
        from skillweave.robots.perception import RegionScanner

        base = MobileBase(world, name, settings["start"], settings["max_speed"],
                          settings["max_acceleration"], settings["radius"])
        scanner = RegionScanner(world, base, settings["scan_rays"], settings["scan_dropout"],
                                settings["scan_noise"])
        return {"base": base, "scanner": scanner}
    from skillweave.robots.perception import GestureCamera

    station = settings["station"]
    components = {
        "station": Station(world, name, station),
        "camera": GestureCamera(world, station, settings["camera_noise"], settings["camera_dropout"], robot=name),
    }
    if kind in ARM_KIND_NAMES:
        from skillweave.robots.arm import build_arm_components

        arm_settings = {key: value for key, value in settings.items() if key not in SCHEMAS["assembly_station"]}
        components |= build_arm_components(kind, name, world, arm_settings | {"station": station})
    return components
