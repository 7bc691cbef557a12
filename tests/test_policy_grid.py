"""`planner._Grid`'s sweeps (each state's best row, laid out by layer) against the
plain per-segment reductions over `planner._Rows`, bitwise, on random rows: both
product paths (``np.bincount`` to the slots, scipy's matrix beyond ``GRID_ROWS``),
whole and `restricted`."""

from unittest import mock

import numpy as np
from hypothesis import given, settings, strategies as st

from skillweave.policy import planner


@st.composite
def grids(draw):
    """Rows sorted by state (1-4 per state, some states without any), their entries
    (0-3 per row, values >= 0), a vector, per-row costs (some infinite, some tied) and
    a sorted subset of the rows."""
    n_states = draw(st.integers(1, 8))
    state, row, col, value = [], [], [], []
    for s in range(n_states):
        for _ in range(draw(st.integers(0, 4))):
            for c in draw(st.lists(st.integers(0, n_states - 1), max_size=3, unique=True)):
                row.append(len(state)), col.append(c), value.append(draw(st.sampled_from([0.1, 0.25, 0.5, 1 / 3, 1.0])))
            state.append(s)
    if not state:
        state, row, col, value = [0], [0], [0], [1.0]
    m = len(state)
    rows = planner._Rows(np.array(row, dtype=np.int64), np.array(col, dtype=np.int64),
                         np.array(value), m)
    floats = st.sampled_from([0.0, 0.3, 1.0, 1 / 7, 2.5])
    x = np.array(draw(st.lists(floats, min_size=n_states, max_size=n_states)))
    cost = np.array(draw(st.lists(st.sampled_from([0.5, 1.0, 1 / 3, np.inf]), min_size=m, max_size=m)))
    some = np.flatnonzero(draw(st.lists(st.booleans(), min_size=m, max_size=m)))
    return rows, np.array(state, dtype=np.int64), n_states, x, cost, some


def reference(rows, state, x, cost):
    """Per state of ``state`` (sorted): the most product, the least cost plus product,
    and the position of the first row of that least."""
    _, starts = planner._segments(state)
    product = rows @ x
    return (np.maximum.reduceat(product, starts), np.minimum.reduceat(cost + product, starts),
            planner._argmin_rows(cost + product, starts))


@settings(max_examples=200, deadline=None)
@given(grids(), st.booleans())
def test_grid_sweeps_equal_the_segment_reductions(case, laid_out_by_scipy):
    rows, state, size, x, cost, some = case
    with mock.patch.object(planner, "GRID_ROWS", -1 if laid_out_by_scipy else planner.GRID_ROWS):
        grid = planner._Grid(rows, state, size)
        most, least, first = reference(rows, state, x, cost)
        spread = grid.spread(cost, np.inf)
        assert grid.most(x).tobytes() == most.tobytes()
        assert grid.least(spread, x).tobytes() == least.tobytes()
        assert grid.argleast(spread, x).tolist() == first.tolist()
        if some.size:
            part = grid.restricted(some)
            kept = rows.rows(some)
            _, least, first = reference(kept, state[some], x, cost[some])
            spread = part.spread(cost[some], np.inf)
            assert part.states.tolist() == np.unique(state[some]).tolist()
            assert part.least(spread, x).tobytes() == least.tobytes()
            assert part.argleast(spread, x).tolist() == first.tolist()
