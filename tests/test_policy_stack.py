"""`planner._Stack`'s arrays, gathered at once from its options' projections laid
end to end (often shared), against the same gathered option by option; and
`planner._resets_harmless` and `planner._Rows.rows` (a stack's rows) against their first forms."""

import math
import types

import numpy as np
import scipy.sparse as sp
from hypothesis import given, settings, strategies as st

from test_policy_mdp import factored_models
from skillweave.policy import planner
from skillweave.policy.mdp import Projection


@st.composite
def projections(draw):
    """A stand-in for `mdp.Projection`: classes, rows sorted by class, a CSR matrix."""
    size = draw(st.integers(1, 5))
    row_state = np.sort(np.array(draw(st.lists(st.integers(0, size - 1), min_size=1, max_size=8)), dtype=np.int64))
    entries = [draw(st.lists(st.integers(0, size - 1), max_size=3, unique=True)) for _ in row_state]
    indptr = np.cumsum([0] + [len(e) for e in entries]).astype(np.int32)
    indices = np.array([c for e in entries for c in sorted(e)], dtype=np.int32)
    data = np.array(draw(st.lists(st.floats(0.01, 1.0), min_size=indices.size, max_size=indices.size)))
    matrix = sp.csr_matrix((data, indices, indptr), shape=(row_state.size, size))
    return types.SimpleNamespace(size=size, matrix=matrix, row_state=row_state,
                                 row_action=np.arange(row_state.size, dtype=np.int64) % 3,
                                 row_duration=np.arange(1.0, row_state.size + 1.0))


@st.composite
def problems(draw):
    """Options over one to three projections, several sharing one, each with some rows."""
    shared = draw(st.lists(projections(), min_size=1, max_size=3))
    out = []
    for _ in range(draw(st.integers(1, 5))):
        q = draw(st.sampled_from(shared))
        rows = np.flatnonzero(draw(st.lists(st.booleans(), min_size=q.row_state.size, max_size=q.row_state.size)))
        goal = np.array(draw(st.lists(st.booleans(), min_size=q.size, max_size=q.size)))
        out.append(planner._Problem((), (), (), q, goal, ~goal, rows if rows.size else np.array([0])))
    return out


def per_option(problems):
    """The stacked arrays gathered option by option."""
    offset = np.cumsum([0] + [p.projection.size for p in problems])
    row_offset = np.cumsum([0] + [p.rows.size for p in problems])
    parts = [planner._entries(p.projection.matrix, p.rows) for p in problems]
    return dict(
        row=np.concatenate([r + o for (r, _, _), o in zip(parts, row_offset)]),
        col=np.concatenate([c + o for (_, c, _), o in zip(parts, offset)]),
        value=np.concatenate([v for _, _, v in parts]),
        state=np.concatenate([p.projection.row_state[p.rows] + o for p, o in zip(problems, offset)]),
        duration=np.concatenate([p.projection.row_duration[p.rows] for p in problems]),
        action=np.concatenate([p.projection.row_action[p.rows] for p in problems]),
        offset=offset, row_offset=row_offset)


@settings(max_examples=200, deadline=None)
@given(problems())
def test_stacked_arrays_equal_those_gathered_option_by_option(problems):
    stack = planner._Stack(types.SimpleNamespace(actions=(0, 1, 2)), problems)
    for name, want in per_option(problems).items():
        got = getattr(stack, name)
        assert (got.dtype, got.tobytes()) == (want.dtype, want.tobytes()), name


def entries_of_by_masks(stack, rows):
    """Some of a stack's rows as first written (the kept entries found by masks)."""
    mark = np.zeros(stack.state.size, dtype=bool)
    mark[rows] = True
    keep = mark[stack.row]
    return (np.cumsum(mark) - 1)[stack.row[keep]], stack.col[keep], stack.value[keep]


@settings(max_examples=200, deadline=None)
@given(problems(), st.data())
def test_some_of_a_stacks_rows_as_first_written(problems, data):
    stack = planner._Stack(types.SimpleNamespace(actions=(0, 1, 2)), problems)
    n = stack.state.size
    rows = np.flatnonzero(data.draw(st.lists(st.booleans(), min_size=n, max_size=n)))
    kept = stack.entries.rows(rows)
    assert kept.size == rows.size
    for got, want in zip((kept.row, kept.col, kept.value), entries_of_by_masks(stack, rows)):
        assert (got.dtype, got.tobytes()) == (want.dtype, want.tobytes())
    assert stack.sizes.tolist() == np.diff(stack.offset).tolist()


def resets_harmless_by_masks(mdp, names, in_goal, inside):
    """`planner._resets_harmless` as first written (the reset states found by masks)."""
    transient = [n for n in names if mdp.variables[n].transient]
    if not transient:
        return True
    proj = mdp.projection(names)
    acting = (inside & ~in_goal)[proj.representative]
    reset = proj.codes.copy()
    for n in transient:
        initial = mdp.variables[n].domain.index(mdp.variables[n].initial)
        reset += (initial - proj.digit(n)) * proj.strides[names.index(n)]
    moved = acting & (reset != proj.codes)
    pos = np.searchsorted(proj.codes, reset[moved])
    found = pos < proj.size
    found[found] &= proj.codes[pos[found]] == reset[moved][found]
    return bool(found.all() and acting[pos[found]].all())


def drawn_names(mdp, data) -> tuple:
    """Some of the MDP's variables, in state-code order (as options project onto them)."""
    names = data.draw(st.lists(st.sampled_from(mdp.variable_names), min_size=1, unique=True))
    return tuple(n for n in mdp.variable_names if n in names)


@settings(max_examples=150, deadline=None)
@given(factored_models(), st.data())
def test_resets_harmless_as_first_written(model, data):
    mdp = model.compile()
    names = drawn_names(mdp, data)
    masks = st.lists(st.booleans(), min_size=mdp.n_states, max_size=mdp.n_states).map(np.array)
    everywhere = st.just(np.ones(mdp.n_states, dtype=bool))  # every class acts: each lost one counts
    in_goal, inside = data.draw(st.one_of(masks, everywhere.map(np.logical_not))), data.draw(st.one_of(masks, everywhere))
    proj = mdp.projection(names)
    assert planner._resets_harmless(proj, (inside & ~in_goal)[proj.representative]) == \
        resets_harmless_by_masks(mdp, names, in_goal, inside)


@settings(max_examples=150, deadline=None)
@given(factored_models(), st.data())
def test_resets_harmless_as_first_written_where_resets_are_lost(model, data):
    """On classes of drawn values (not those reached), whose resets often reach none."""
    mdp = model.compile()
    names = drawn_names(mdp, data)
    sizes = tuple(len(mdp.variables[n].domain) for n in names)
    strides = tuple(math.prod(sizes[j + 1:]) for j in range(len(sizes)))
    codes = np.array(sorted(data.draw(st.sets(st.integers(0, math.prod(sizes) - 1), min_size=1))), dtype=np.int64)
    n = codes.size
    proj = Projection(names, np.arange(n), np.arange(n), codes, strides, sizes, None, None, None, None,
                      mdp._resets(names, codes, strides))
    classes = types.SimpleNamespace(variables=mdp.variables, projection=lambda names: proj)
    masks = st.lists(st.booleans(), min_size=n, max_size=n).map(np.array)
    everywhere = st.just(np.ones(n, dtype=bool))
    in_goal, inside = data.draw(st.one_of(masks, everywhere.map(np.logical_not))), data.draw(st.one_of(masks, everywhere))
    assert planner._resets_harmless(proj, inside & ~in_goal) == \
        resets_harmless_by_masks(classes, names, in_goal, inside)
