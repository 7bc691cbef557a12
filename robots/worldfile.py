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
    regions = None
    name = config.get("map", DEFAULT_MAP)
    if not isinstance(name, str) or not name:
        problems.error(path + ("map",), "expected the name of a shipped map (lab) or a map file path")
    else:
        file = resolve_map(name, os.path.dirname(os.path.abspath(doc.file)) if doc else None)
        try:
            map_doc = load(file)
            map_problems = validate_map_document(map_doc)
        except UserFileError as e:
            map_problems = e.problems
        if map_problems:
            problems.error(path + ("map",), f"map {file} is invalid: {map_problems[0]}")
        else:
            regions = map_doc.data["regions"]

    def interval(p, value):
        if not (isinstance(value, list) and len(value) == 2 and all(_number(v) for v in value)
                and 0 <= value[0] <= value[1]):
            problems.error(p, "expected [min, max] seconds with 0 <= min <= max")

    def region(p, value, what="region", key=False):
        if not isinstance(value, str):
            problems.error(p, f"expected a {what} name", key=key)
        elif regions is not None and value not in regions:
            problems.error(p, f"unknown {what} '{value}' (the map has {', '.join(map(str, regions))})", key=key)

    def mapping(p, value, keys=None):
        """The value if it is a mapping (with only ``keys``, unless None); else an error and {}."""
        if not isinstance(value, dict):
            problems.error(p, "expected a mapping" + (" with keys " + ", ".join(keys) if keys else ""))
            return {}
        for k in value:
            if keys is not None and k not in keys:
                problems.error(p + (k,), unknown_key(k, keys), key=True)
        return value

    if "pace" in config and config["pace"] not in PACES:
        problems.error(path + ("pace",), "expected one of: " + ", ".join(PACES))
    supplies = config.get("supplies", {})
    for supply, pickup in mapping(path + ("supplies",), supplies).items():
        region(path + ("supplies", supply), pickup)
    for station, spec in mapping(path + ("products",), config.get("products", {})).items():
        p = path + ("products", station)
        region(p, station, "station", key=True)
        spec = mapping(p, spec if spec is not None else {}, ("interval", "ready"))
        if "interval" in spec:
            interval(p + ("interval",), spec["interval"])
        if "ready" in spec and not isinstance(spec["ready"], bool):
            problems.error(p + ("ready",), "expected true or false")
        if regions is not None and station in regions and "scan" not in (regions[station] or {}):
            problems.error(p, f"station '{station}' has no scan area in the map")
    for station, spec in mapping(path + ("needs",), config.get("needs", {})).items():
        p = path + ("needs", station)
        region(p, station, "station", key=True)
        spec = mapping(p, spec if spec is not None else {}, ("interval", "supplies", "initial"))
        if "interval" in spec:
            interval(p + ("interval",), spec["interval"])
        known = set(supplies) if isinstance(supplies, dict) else set()
        asked = spec.get("supplies", sorted(known))
        if not (isinstance(asked, list) and asked and all(isinstance(s, str) for s in asked)):
            problems.error(p + ("supplies",), "expected a non-empty list of supply names")
        else:
            for i, s in enumerate(asked):
                if s not in known:
                    problems.error(p + ("supplies", i), f"unknown supply '{s}' (known: {', '.join(sorted(known))})")
        if "initial" in spec and spec["initial"] not in (asked if isinstance(asked, list) else []):
            problems.error(p + ("initial",), "expected one of the station's supplies")
        if regions is not None and station in regions:
            indicated = set((regions[station] or {}).get("indicators", {}))
            if not (isinstance(regions[station], dict) and "worker" in regions[station]):
                problems.error(p, f"station '{station}' has no worker position in the map")
            for s in asked if isinstance(asked, list) else []:
                if isinstance(s, str) and s not in indicated:
                    problems.error(p + ("supplies",), f"station '{station}' has no indicator for '{s}' in the map")
    handover = mapping(path + ("handover",), config.get("handover", {}), ("delay", "absent"))
    if "delay" in handover:
        interval(path + ("handover", "delay"), handover["delay"])
    if "absent" in handover and not (_number(handover["absent"]) and 0 <= handover["absent"] <= 1):
        problems.error(path + ("handover", "absent"), "expected a probability between 0 and 1")
    blockage = mapping(path + ("blockage",), config.get("blockage", {}), ("duration", "radius"))
    if "duration" in blockage:
        interval(path + ("blockage", "duration"), blockage["duration"])
    if "radius" in blockage and not (_number(blockage["radius"]) and blockage["radius"] > 0):
        problems.error(path + ("blockage", "radius"), "expected a positive number of metres")
    faults = mapping(path + ("faults",), config.get("faults", {}), FAULT_KINDS + ("robots",))
    for kind in FAULT_KINDS:
        if kind in faults and not (_number(faults[kind]) and 0 <= faults[kind] <= 1):
            problems.error(path + ("faults", kind), "expected a probability between 0 and 1")
    for robot, rates in mapping(path + ("faults", "robots"), faults.get("robots", {})).items():
        for kind, rate in mapping(path + ("faults", "robots", robot), rates, FAULT_KINDS).items():
            if kind in FAULT_KINDS and not (_number(rate) and 0 <= rate <= 1):
                problems.error(path + ("faults", "robots", robot, kind), "expected a probability between 0 and 1")
    return problems.items


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)

