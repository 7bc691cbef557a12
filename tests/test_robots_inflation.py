"""Inflating a grid map: the dilation equals a Euclidean distance transform's reading."""

import numpy as np
from hypothesis import given, settings, strategies as st
from scipy.ndimage import distance_transform_edt

from skillweave.robots.gridmap import GridMap


def reference(blocked, resolution, radius):
    padded = np.pad(~blocked, 1, constant_values=False)
    return distance_transform_edt(padded)[1:-1, 1:-1] * resolution <= radius


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 14), st.integers(1, 14), st.floats(0.0, 0.9), st.sampled_from([0.05, 0.1, 0.25]),
       st.floats(0.0, 1.0), st.integers(0, 2 ** 16))
def test_inflated_matches_the_distance_transform(rows, cols, density, resolution, radius, seed):
    blocked = np.random.default_rng(seed).random((rows, cols)) < density
    grid = GridMap(blocked, resolution, (0.0, 0.0))
    assert np.array_equal(grid.inflated(radius).blocked, reference(blocked, resolution, radius))
