"""Occupancy grids as ROS map_server stores them: a YAML header next to a PGM image
(the header, its regions and their checks are ``mapfile``'s).

Row 0 of :class:`GridMap` is the bottom of the map (smallest y), so that
``cells[i, j]`` is the cell at ``origin + (j + 0.5, i + 0.5) * resolution``; the
PGM image itself is stored top row first, as map_server expects.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from skillweave.errors import InputError, RunError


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


class Unreachable(RunError, ValueError):
    """No free path of the grid joins the start and the goal (raised by robots.navigation;
    declared here so the states that catch it, read whenever a behaviour is validated,
    import no planner)."""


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
