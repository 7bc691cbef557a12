"""Occupancy grids as ROS map_server stores them: a YAML header next to a PGM image.

Row 0 of :class:`GridMap` is the bottom of the map (smallest y), so that
``cells[i, j]`` is the cell at ``origin + (j + 0.5, i + 0.5) * resolution``; the
PGM image itself is stored top row first, as map_server expects.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from skillweave.errors import InputError
from skillweave.userfiles import Problems, UserFileError, load, unknown_key


@dataclass(frozen=True)
class GridMap:
    """A boolean grid of blocked cells with its placement in the world (metres)."""

    blocked: np.ndarray          # (rows, cols) bool, row 0 at the bottom
    resolution: float = 0.1
    origin: tuple[float, float] = (0.0, 0.0)

    @property
    def shape(self) -> tuple[int, int]:
        return self.blocked.shape

    @property
    def size(self) -> tuple[float, float]:
        """Width and height in metres."""
        rows, cols = self.blocked.shape
        return cols * self.resolution, rows * self.resolution

    def cell(self, x: float, y: float) -> tuple[int, int]:
        """The (row, col) of the cell that holds the point; may lie outside the grid."""
        return (int(np.floor((y - self.origin[1]) / self.resolution)),
                int(np.floor((x - self.origin[0]) / self.resolution)))

    def point(self, row: int, col: int) -> tuple[float, float]:
        """The centre of a cell in world coordinates."""
        return (self.origin[0] + (col + 0.5) * self.resolution,
                self.origin[1] + (row + 0.5) * self.resolution)

    def inside(self, row: int, col: int) -> bool:
        rows, cols = self.blocked.shape
        return 0 <= row < rows and 0 <= col < cols

    def is_free(self, x: float, y: float) -> bool:
        r, c = self.cell(x, y)
        return self.inside(r, c) and not self.blocked[r, c]

    def with_polygons(self, polygons) -> "GridMap":
        """A copy with every cell whose centre lies in one of the polygons blocked."""
        blocked = self.blocked.copy()
        if polygons:
            rows, cols = blocked.shape
            xs = self.origin[0] + (np.arange(cols) + 0.5) * self.resolution
            ys = self.origin[1] + (np.arange(rows) + 0.5) * self.resolution
            centres = np.column_stack([np.tile(xs, rows), np.repeat(ys, cols)])
            for poly in polygons:
                blocked |= inside_polygon(np.asarray(poly, dtype=float), centres).reshape(rows, cols)
        return GridMap(blocked, self.resolution, self.origin)

    def inflated(self, radius: float) -> "GridMap":
        """A copy with every cell closer than ``radius`` to a blocked cell (or the edge) blocked.

        A dilation by the disk of cell offsets within ``radius`` (scipy.ndimage's distance
        transform gives the same and costs more to import than this costs to run)."""
        reach = int(radius // self.resolution) + 1
        rows, cols = self.blocked.shape
        padded = np.pad(self.blocked, reach + 1, constant_values=True)
        out = np.zeros_like(self.blocked)
        for dy in range(-reach, reach + 1):
            for dx in range(-reach, reach + 1):
                if np.sqrt(dy * dy + dx * dx) * self.resolution <= radius:
                    top, left = reach + 1 + dy, reach + 1 + dx
                    out |= padded[top:top + rows, left:left + cols]
        return GridMap(out, self.resolution, self.origin)


class PgmError(InputError, ValueError):
    """The image is not a PGM that map_server could read."""


def read_pgm(path: str | os.PathLike) -> np.ndarray:
    """The grey values (0..maxval scaled to 0..255) of a binary (P5) or ASCII (P2) PGM, top row first."""
    with open(path, "rb") as f:
        data = f.read()
    tokens: list[bytes] = []
    pos = 0
    while len(tokens) < 4:
        while pos < len(data) and data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b"#":
            while pos < len(data) and data[pos:pos + 1] not in (b"\n", b"\r"):
                pos += 1
            continue
        start = pos
        while pos < len(data) and not data[pos:pos + 1].isspace():
            pos += 1
        if start == pos:
            raise PgmError("truncated PGM header")
        tokens.append(data[start:pos])
    magic = tokens[0]
    if magic not in (b"P5", b"P2"):
        raise PgmError(f"not a PGM image (magic {magic!r}, expected P5 or P2)")
    try:
        width, height, maxval = (int(t) for t in tokens[1:])
    except ValueError:
        raise PgmError("PGM header has a non-numeric size") from None
    if width <= 0 or height <= 0 or not 0 < maxval < 65536:
        raise PgmError(f"PGM header has an invalid size {width}x{height} or maxval {maxval}")
    if magic == b"P5":
        pos += 1  # the single whitespace after maxval
        dtype = np.uint8 if maxval < 256 else np.dtype(">u2")
        count = width * height
        pixels = np.frombuffer(data, dtype=dtype, count=min(count, (len(data) - pos) // np.dtype(dtype).itemsize),
                               offset=pos)
    else:
        pixels = np.array(data[pos:].split(), dtype=np.int64)
    if pixels.size != width * height:
        raise PgmError(f"PGM has {pixels.size} pixels, header says {width}x{height}")
    return (pixels.astype(np.float64).reshape(height, width) * (255.0 / maxval))


def write_pgm(path: str | os.PathLike, grey: np.ndarray) -> None:
    """Write 8-bit grey values (top row first) as a binary PGM."""
    grey = np.asarray(grey, dtype=np.uint8)
    height, width = grey.shape
    with open(path, "wb") as f:
        f.write(f"P5\n{width} {height}\n255\n".encode())
        f.write(grey.tobytes())


def occupancy(grey: np.ndarray, free_thresh: float, negate: bool) -> np.ndarray:
    """map_server's reading of a cell's occupancy probability; only free cells are passable.

    Occupied cells and unknown ones (between ``free_thresh`` and ``occupied_thresh``)
    are both blocked for a robot, so only the free threshold decides. Row 0 is the bottom.
    """
    p = grey / 255.0 if negate else (255.0 - grey) / 255.0
    free = p < free_thresh
    return np.flipud(~free)


# --- map files -------------------------------------------------------------------------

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
                try:
                    grey = read_pgm(_beside(doc.file, image))
                except OSError as e:
                    problems.error(("map", "image"), f"cannot read image: {e.strerror or e}")
                except PgmError as e:
                    problems.error(("map", "image"), str(e))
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
    regions = _check_regions(data.get("regions"), problems)
    if not problems and grey is not None:
        grid = _grid(header, grey).with_polygons(polygons)
        for name, spec in regions.items():
            if not grid.is_free(*map(float, spec["center"])):
                problems.error(("regions", name, "center"), "lies on a blocked cell or outside the map")
            if spec.get("scan") and not grid.inside(*grid.cell(*map(float, spec["scan"]["center"]))):
                problems.error(("regions", name, "scan", "center"), "lies outside the map")
    return problems.items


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


def _check_regions(value, problems) -> dict:
    """The specs of the regions without a mistake, by name (checked, not yet built)."""
    if not isinstance(value, dict) or not value:
        problems.error(("regions",), "expected a mapping of region names to {center, size}")
        return {}
    regions = {}
    for name, spec in value.items():
        path = ("regions", name)
        if not isinstance(spec, dict):
            problems.error(path, "expected a mapping with center and size")
            continue
        before = len(problems)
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
        if len(problems) == before:
            regions[name] = spec
    return regions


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


def _grid(header: dict, grey: np.ndarray) -> GridMap:
    blocked = occupancy(grey, float(header["free_thresh"]), bool(header["negate"]))
    return GridMap(blocked, float(header["resolution"]), (float(header["origin"][0]), float(header["origin"][1])))


def load_map(path: str | os.PathLike) -> FactoryMap:
    """Read and validate a map file; every mistake is raised at once as a ``UserFileError``."""
    doc = load(path)
    problems = validate_map_document(doc)
    if problems:
        raise UserFileError(problems)
    data = doc.data
    polygons = tuple(tuple(tuple(map(float, p)) for p in poly) for poly in data.get("virtual_obstacles", []))
    grid = _grid(data["map"], read_pgm(_beside(doc.file, data["map"]["image"]))).with_polygons(polygons)
    regions = {str(name): _region(name, spec) for name, spec in data["regions"].items()}
    return FactoryMap(grid, regions, polygons, os.fspath(path))


def inside_polygon(vertices: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Which ``points`` (n x 2) lie inside the polygon ``vertices`` (m x 2), by the
    even-odd rule: a ray to +x crosses its edges an odd number of times (matplotlib's
    ``Path.contains_points`` gives the same and costs more to import than this to run)."""
    x, y = points[:, 0], points[:, 1]
    inside = np.zeros(points.shape[0], dtype=bool)
    for (x1, y1), (x2, y2) in zip(vertices, np.roll(vertices, -1, axis=0)):
        spans = (y1 > y) != (y2 > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            crossing = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
        inside ^= spans & (x < crossing)
    return inside
