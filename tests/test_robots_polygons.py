"""Blocking a map's polygons: the even-odd test equals matplotlib's Path.contains_points."""

import numpy as np
from hypothesis import given, settings, strategies as st
from matplotlib.path import Path

from skillweave.robots.gridmap import GridMap, inside_polygon


@settings(max_examples=60, deadline=None)
@given(st.integers(3, 9), st.integers(0, 2 ** 16))
def test_points_inside_a_simple_polygon_as_matplotlib_finds_them(corners, seed):
    rng = np.random.default_rng(seed)
    angles = np.sort(rng.uniform(0.0, 2 * np.pi, corners))
    radii = rng.uniform(0.2, 3.0, corners)
    vertices = np.column_stack([1.0 + radii * np.cos(angles), -0.5 + radii * np.sin(angles)])
    points = rng.uniform(-3.0, 5.0, (400, 2))
    assert np.array_equal(inside_polygon(vertices, points), Path(vertices).contains_points(points))


def test_a_map_blocks_the_cells_whose_centres_lie_in_a_polygon():
    grid = GridMap(np.zeros((4, 6), dtype=bool), 0.5, (0.0, 0.0))
    blocked = grid.with_polygons([[(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]]).blocked
    want = np.zeros((4, 6), dtype=bool)
    want[:2, :2] = True
    assert np.array_equal(blocked, want)
