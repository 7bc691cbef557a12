"""Map files: the YAML header of a ROS map_server grid, the named regions of the factory
floor and its virtual obstacles; reading them into a :class:`FactoryMap` and checking them.

Apart from ``gridmap`` (the grid and its image, in numpy), so that a map is checked, and
a user's file that names no image or a missing one answered, without importing numpy.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import TYPE_CHECKING

from skillweave.userfiles import Problems, UserFileError, load, unknown_key

if TYPE_CHECKING:
    from skillweave.robots.gridmap import GridMap


@dataclass(frozen=True)
class Region:
    """A named region of interest: where a robot stands (``center``, ``size``) and what is there.

    ``scan`` is the (centre, size) of the floor area a robot's scanner watches for
    products; ``worker`` is where the station's worker stands; ``indicators`` are the
    supply-indicator objects (supply -> x, y, z) the worker points at.
    """

    name: str
    center: tuple[float, float]
    size: tuple[float, float]
    scan: tuple[tuple[float, float], tuple[float, float]] | None = None
    worker: tuple[float, float] | None = None
    indicators: tuple[tuple[str, tuple[float, float, float]], ...] = ()

    def contains(self, x: float, y: float) -> bool:
        return (abs(x - self.center[0]) <= self.size[0] / 2
                and abs(y - self.center[1]) <= self.size[1] / 2)


@dataclass(frozen=True)
class FactoryMap:
    """A loaded map file: the grid (virtual obstacles already blocked) and its regions."""

    grid: GridMap
    regions: dict
    virtual_obstacles: tuple
    path: str = ""



MAP_KEYS = {"image", "resolution", "origin", "occupied_thresh", "free_thresh", "negate"}
REGION_KEYS = {"center", "size", "scan", "worker", "indicators"}


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _vector(v, n: int) -> bool:
    return isinstance(v, list) and len(v) == n and all(map(_number, v))


def validate_map_document(doc) -> list:
    """Every problem of a map file (``map:`` header, ``regions:``, ``virtual_obstacles:``)."""
    problems = Problems(doc)
    data = doc.data if isinstance(doc.data, dict) else {}
    for key in data:
        if key not in ("map", "regions", "virtual_obstacles"):
            problems.error((key,), unknown_key(key, ("map", "regions", "virtual_obstacles")), key=True)
    header = data.get("map")
    grey = None
    if not isinstance(header, dict):
        problems.error(("map",), "expected a mapping with image, resolution, origin, "
                                 "occupied_thresh, free_thresh, negate")
        header = {}
    else:
        for key in header:
            if key not in MAP_KEYS:
                problems.error(("map", key), unknown_key(key, sorted(MAP_KEYS)),
                               key=True)
        for key in sorted(MAP_KEYS - set(header)):
            problems.error(("map",), f"missing key '{key}'")
        image = header.get("image")
        if "image" in header:
            if not isinstance(image, str) or not image:
                problems.error(("map", "image"), "expected the file name of a PGM image")
            else:
                grey, mistake = _image(_beside(doc.file, image))
                if mistake:
                    problems.error(("map", "image"), mistake)
        if "resolution" in header and not (_number(header["resolution"]) and header["resolution"] > 0):
            problems.error(("map", "resolution"), "expected a positive number (metres per cell)")
        if "origin" in header and not _vector(header["origin"], 3):
            problems.error(("map", "origin"), "expected [x, y, yaw]")
        for key in ("occupied_thresh", "free_thresh"):
            if key in header and not (_number(header[key]) and 0 <= header[key] <= 1):
                problems.error(("map", key), "expected a number between 0 and 1")
        occ, free = header.get("occupied_thresh"), header.get("free_thresh")
        if _number(occ) and _number(free) and free >= occ:
            problems.error(("map", "free_thresh"), "must be below occupied_thresh")
        if "negate" in header and header["negate"] not in (0, 1):
            problems.error(("map", "negate"), "expected 0 or 1")
    polygons = _check_polygons(data.get("virtual_obstacles", []), problems)
    _check_regions(data.get("regions"), problems)
    if not problems and grey is not None:
        grid = _grid(header, grey).with_polygons(polygons)
        for name, spec in data["regions"].items():  # all of them without a mistake
            if not grid.is_free(*map(float, spec["center"])):
                problems.error(("regions", name, "center"), "lies on a blocked cell or outside the map")
            if spec.get("scan") and not grid.inside(*grid.cell(*map(float, spec["scan"]["center"]))):
                problems.error(("regions", name, "scan", "center"), "lies outside the map")
    return problems.items


def _image(path: str):
    """The grey values of the map's image, or what is wrong with it."""
    try:
        with open(path, "rb"):
            pass
    except OSError as e:
        return None, f"cannot read image: {e.strerror or e}"
    # numpy, which reads the image and the grid, costs a validation's start-up more than
    # the rest of it: only a map whose image is there pays for it
    from skillweave.robots.gridmap import PgmError, read_pgm

    try:
        return read_pgm(path), ""
    except OSError as e:
        return None, f"cannot read image: {e.strerror or e}"
    except PgmError as e:
        return None, str(e)


def _check_polygons(value, problems) -> list:
    if not isinstance(value, list):
        problems.error(("virtual_obstacles",), "expected a list of polygons, each a list of [x, y]")
        return []
    polygons = []
    for i, poly in enumerate(value):
        if not (isinstance(poly, list) and len(poly) >= 3 and all(_vector(p, 2) for p in poly)):
            problems.error(("virtual_obstacles", i), "expected a polygon: at least three [x, y] points")
        else:
            polygons.append(poly)
    return polygons


def _check_regions(value, problems) -> None:
    """Every mistake of the regions (checked, not yet built; nothing kept: a map may have
    hundreds of thousands)."""
    if not isinstance(value, dict) or not value:
        problems.error(("regions",), "expected a mapping of region names to {center, size}")
        return
    for name, spec in value.items():
        path = ("regions", name)
        if not isinstance(spec, dict):
            problems.error(path, "expected a mapping with center and size")
            continue
        for key in spec:
            if key not in REGION_KEYS:
                problems.error(path + (key,), unknown_key(key, sorted(REGION_KEYS)),
                               key=True)
        if not _vector(spec.get("center"), 2):
            problems.error(path + ("center",), "expected [x, y]")
        size = spec.get("size")
        if not (_vector(size, 2) and min(size) > 0):
            problems.error(path + ("size",), "expected [width, height], both positive")
        scan = spec.get("scan")
        if scan is not None and not (isinstance(scan, dict) and set(scan) == {"center", "size"}
                                     and _vector(scan["center"], 2) and _vector(scan["size"], 2)
                                     and min(scan["size"]) > 0):
            problems.error(path + ("scan",), "expected {center: [x, y], size: [width, height]}")
        if "worker" in spec and not _vector(spec["worker"], 2):
            problems.error(path + ("worker",), "expected [x, y]")
        indicators = spec.get("indicators", {})
        if not (isinstance(indicators, dict) and all(_vector(p, 3) for p in indicators.values())):
            problems.error(path + ("indicators",), "expected a mapping of supply names to [x, y, z]")


def _region(name: str, spec: dict) -> Region:
    scan = spec.get("scan")
    return Region(
        name=str(name),
        center=tuple(float(v) for v in spec["center"]),
        size=tuple(float(v) for v in spec["size"]),
        scan=(tuple(map(float, scan["center"])), tuple(map(float, scan["size"]))) if scan else None,
        worker=tuple(float(v) for v in spec["worker"]) if "worker" in spec else None,
        indicators=tuple((str(k), tuple(float(v) for v in p)) for k, p in spec.get("indicators", {}).items()),
    )


def _beside(file: str, name: str) -> str:
    return name if os.path.isabs(name) else os.path.join(os.path.dirname(os.path.abspath(file)), name)


def _grid(header: dict, grey) -> GridMap:
    from skillweave.robots.gridmap import GridMap, occupancy  # numpy: see validate_map_document

    blocked = occupancy(grey, float(header["free_thresh"]), bool(header["negate"]))
    return GridMap(blocked, float(header["resolution"]), (float(header["origin"][0]), float(header["origin"][1])))


def load_map(path: str | os.PathLike) -> FactoryMap:
    """Read and validate a map file; every mistake is raised at once as a ``UserFileError``."""
    from skillweave.robots.gridmap import read_pgm  # numpy: see validate_map_document

    doc = load(path)
    problems = validate_map_document(doc)
    if problems:
        raise UserFileError(problems)
    data = doc.data
    polygons = tuple(tuple(tuple(map(float, p)) for p in poly) for poly in data.get("virtual_obstacles", []))
    grid = _grid(data["map"], read_pgm(_beside(doc.file, data["map"]["image"]))).with_polygons(polygons)
    regions = {str(name): _region(name, spec) for name, spec in data["regions"].items()}
    return FactoryMap(grid, regions, polygons, os.fspath(path))
