"""The ``world:`` section of a scenario and the shipped maps: reading names, checking
every key, with the map it names checked too.

Apart from ``world`` (the simulated factory: pybullet, the planner, the workers), so
that a scenario is validated without importing the simulator.
"""

from __future__ import annotations

import os

from skillweave.robots import FAULT_KINDS
from skillweave.robots.mapfile import validate_map_document
from skillweave.userfiles import Problems, UserFileError, load, unknown_key

MAPS_DIR = os.path.join(os.path.dirname(__file__), "maps")
DEFAULT_MAP = "lab"


def resolve_map(name: str, base_dir: str | None = None) -> str:
    """A shipped map's file (``lab``) or a path, relative to ``base_dir`` (a scenario's folder)."""
    if os.sep not in name and "/" not in name and not name.endswith((".yaml", ".yml")):
        return os.path.join(MAPS_DIR, name + ".yaml")
    return name if os.path.isabs(name) or base_dir is None else os.path.join(base_dir, name)


WORLD_KEYS = ("map", "pace", "products", "needs", "supplies", "handover", "blockage", "faults")

# ``pace: paper``: the stations' and the worker's rates with which, at this simulation's
# speed (iterations about a third as long as the lab's), checks find a product ready and a
# supply need about as often as in the paper's Experiment IV run (3 of 18 product checks,
# 4 of 6 supply checks; docs/coordination.md). An interval given per station wins.
PACES = {"paper": {"product_interval": (150.0, 330.0), "need_interval": (0.0, 8.0)}}


def world_stations(config: dict, regions: dict) -> list[str]:
    """The stations of a world: its product stations (by default every region of the map
    with a scan area, as ``World`` makes them), then its assembly stations."""
    products = config.get("products")
    names = list(products) if products is not None else [
        name for name, spec in regions.items() if isinstance(spec, dict) and "scan" in spec]
    return names + [name for name in config.get("needs", {}) if name not in names]


def validate_world_config(config, doc, path: tuple = ("world",)) -> list:
    """Every problem of a scenario's ``world:`` section; ``path`` is where it sits in ``doc``."""
    problems = Problems(doc)
    path = tuple(path)
    if config is None:
        config = {}
    if not isinstance(config, dict):
        problems.error(path, "expected a mapping with keys " + ", ".join(WORLD_KEYS))
        return problems.items
    for key in config:
        if key not in WORLD_KEYS:
            problems.error(path + (key,), unknown_key(key, WORLD_KEYS), key=True)
    check = _WorldCheck(problems, path, _map_regions(config, doc, problems, path))
    if "pace" in config and config["pace"] not in PACES:
        problems.error(path + ("pace",), "expected one of: " + ", ".join(PACES))
    supplies = config.get("supplies", {})
    for supply, pickup in check.mapping(path + ("supplies",), supplies).items():
        check.region(path + ("supplies", supply), pickup)
    for station, spec in check.mapping(path + ("products",), config.get("products", {})).items():
        check.product(station, spec)
    known = set(supplies) if isinstance(supplies, dict) else set()
    for station, spec in check.mapping(path + ("needs",), config.get("needs", {})).items():
        check.need(station, spec, known)
    check.handover(config.get("handover", {}))
    check.blockage(config.get("blockage", {}))
    check.faults(config.get("faults", {}))
    return problems.items


def _map_regions(config: dict, doc, problems, path: tuple) -> dict | None:
    """The regions of the section's map; None (and a problem) if the map is not usable."""
    name = config.get("map", DEFAULT_MAP)
    if not isinstance(name, str) or not name:
        problems.error(path + ("map",), "expected the name of a shipped map (lab) or a map file path")
        return None
    file = resolve_map(name, os.path.dirname(os.path.abspath(doc.file)) if doc else None)
    try:
        map_doc = load(file)
        map_problems = validate_map_document(map_doc)
    except UserFileError as e:
        map_problems = e.problems
    if map_problems:
        problems.error(path + ("map",), f"map {file} is invalid: {map_problems[0]}")
        return None
    return map_doc.data["regions"]


class _WorldCheck:
    """The checks of one ``world:`` section, each reporting into ``problems`` below
    ``path``; ``regions`` are the map's, or None when the map is unusable (then region
    names go unchecked)."""

    def __init__(self, problems, path: tuple, regions: dict | None):
        self.problems, self.path, self.regions = problems, path, regions

    def interval(self, p: tuple, value) -> None:
        if not (isinstance(value, list) and len(value) == 2 and all(_number(v) for v in value)
                and 0 <= value[0] <= value[1]):
            self.problems.error(p, "expected [min, max] seconds with 0 <= min <= max")

    def probability(self, p: tuple, value) -> None:
        if not (_number(value) and 0 <= value <= 1):
            self.problems.error(p, "expected a probability between 0 and 1")

    def region(self, p: tuple, value, what: str = "region", key: bool = False) -> None:
        if not isinstance(value, str):
            self.problems.error(p, f"expected a {what} name", key=key)
        elif self.regions is not None and value not in self.regions:
            known = ", ".join(map(str, self.regions))
            self.problems.error(p, f"unknown {what} '{value}' (the map has {known})", key=key)

    def in_map(self, station) -> bool:
        """Whether the map is usable and has a region ``station``."""
        return self.regions is not None and station in self.regions

    def mapping(self, p: tuple, value, keys=None) -> dict:
        """The value if it is a mapping (with only ``keys``, unless None); else an error and {}."""
        if not isinstance(value, dict):
            self.problems.error(p, "expected a mapping" + (" with keys " + ", ".join(keys) if keys else ""))
            return {}
        for k in value:
            if keys is not None and k not in keys:
                self.problems.error(p + (k,), unknown_key(k, keys), key=True)
        return value

    def product(self, station, spec) -> None:
        p = self.path + ("products", station)
        self.region(p, station, "station", key=True)
        spec = self.mapping(p, spec if spec is not None else {}, ("interval", "ready"))
        if "interval" in spec:
            self.interval(p + ("interval",), spec["interval"])
        if "ready" in spec and not isinstance(spec["ready"], bool):
            self.problems.error(p + ("ready",), "expected true or false")
        if self.in_map(station) and "scan" not in (self.regions[station] or {}):
            self.problems.error(p, f"station '{station}' has no scan area in the map")

    def need(self, station, spec, known: set) -> None:
        """One assembly station's supply need; ``known`` are the section's supplies."""
        p = self.path + ("needs", station)
        self.region(p, station, "station", key=True)
        spec = self.mapping(p, spec if spec is not None else {}, ("interval", "supplies", "initial"))
        if "interval" in spec:
            self.interval(p + ("interval",), spec["interval"])
        asked = spec.get("supplies", sorted(known))
        if not (isinstance(asked, list) and asked and all(isinstance(s, str) for s in asked)):
            self.problems.error(p + ("supplies",), "expected a non-empty list of supply names")
        else:
            for i, s in enumerate(asked):
                if s not in known:
                    self.problems.error(p + ("supplies", i),
                                        f"unknown supply '{s}' (known: {', '.join(sorted(known))})")
        if "initial" in spec and spec["initial"] not in (asked if isinstance(asked, list) else []):
            self.problems.error(p + ("initial",), "expected one of the station's supplies")
        if self.in_map(station):
            self._need_in_map(p, station, asked if isinstance(asked, list) else [])

    def _need_in_map(self, p: tuple, station, asked: list) -> None:
        """What the map must have for a station's need: a worker, an indicator per supply."""
        region = self.regions[station]
        indicated = set((region or {}).get("indicators", {}))
        if not (isinstance(region, dict) and "worker" in region):
            self.problems.error(p, f"station '{station}' has no worker position in the map")
        for s in asked:
            if isinstance(s, str) and s not in indicated:
                self.problems.error(p + ("supplies",), f"station '{station}' has no indicator for '{s}' in the map")

    def handover(self, value) -> None:
        p = self.path + ("handover",)
        handover = self.mapping(p, value, ("delay", "absent"))
        if "delay" in handover:
            self.interval(p + ("delay",), handover["delay"])
        if "absent" in handover:
            self.probability(p + ("absent",), handover["absent"])

    def blockage(self, value) -> None:
        p = self.path + ("blockage",)
        blockage = self.mapping(p, value, ("duration", "radius"))
        if "duration" in blockage:
            self.interval(p + ("duration",), blockage["duration"])
        if "radius" in blockage and not (_number(blockage["radius"]) and blockage["radius"] > 0):
            self.problems.error(p + ("radius",), "expected a positive number of metres")

    def faults(self, value) -> None:
        p = self.path + ("faults",)
        faults = self.mapping(p, value, FAULT_KINDS + ("robots",))
        for kind in FAULT_KINDS:
            if kind in faults:
                self.probability(p + (kind,), faults[kind])
        for robot, rates in self.mapping(p + ("robots",), faults.get("robots", {})).items():
            for kind, rate in self.mapping(p + ("robots", robot), rates, FAULT_KINDS).items():
                if kind in FAULT_KINDS:
                    self.probability(p + ("robots", robot, kind), rate)


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)
