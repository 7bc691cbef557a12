"""The MDP's integer and table paths (closures, projections, masks, searches, reaches)
against the numpy code they replaced, kept here as the reference: equal to the bit."""

import hashlib
import math

import numpy as np
import scipy.sparse as sp
from hypothesis import given, settings, strategies as st
from scipy.sparse.csgraph import breadth_first_order

from coord_models import mobile
from skillweave.coordinator import guards
from skillweave.coordinator.invariants import Reach, assigned
from skillweave.policy import mdp as mdp_module
from skillweave.policy.mdp import SkillMDP, spans
from skillweave.policy.model import Duration
from test_policy_mdp import factored_models

MOBILE = mobile(("A1", "A2"), travel=4.0, fail=0.1).compile()


@st.composite
def labelled(draw):
    """A compiled random model with up to 70 labels (more than one 64-bit word)."""
    model = draw(factored_models())
    labels = []
    for k in range(draw(st.integers(0, 70))):
        v = draw(st.sampled_from(model.variables))
        value = draw(st.sampled_from(v.domain))
        labels.append((f"p{k}", f"{'not ' if draw(st.booleans()) else ''}{v.name} == '{value}'"))
    return SkillMDP(model.variables, tuple(labels) or model.labels, model.actions).compile()


mdps = st.one_of(st.just(MOBILE), labelled())


def conditions(mdp):
    literals = st.tuples(st.sampled_from(list(mdp.propositions) + ["never_made"]), st.booleans())
    cubes = st.lists(literals, max_size=3).map(tuple)   # p and not p, empty cubes too
    return st.lists(st.lists(cubes, max_size=3).map(tuple), max_size=3).map(tuple)


# -- the references: the code before --------------------------------------------------

def closure_reference(mdp, names):
    while True:
        usable = np.array([bool(w & names) for w in mdp._writes], dtype=bool)
        grown = names.union(*(mdp._reads[a] for a in np.flatnonzero(usable)))
        if grown == names:
            break
        names = grown
    transient = {n for n in names if mdp.variables[n].transient}
    if any(mdp._reads[a] & transient for a in np.flatnonzero(usable)):
        names, usable = frozenset(mdp.variable_names), np.ones(len(mdp.actions), dtype=bool)
    return tuple(n for n in mdp.variable_names if n in names), usable


def project_reference(mdp, names):
    codes = np.zeros(mdp.n_states, dtype=np.int64)
    sizes = tuple(len(mdp.variables[name].domain) for name in names)
    for name, size in zip(names, sizes):
        j = mdp.variable_names.index(name)
        codes = codes * size + (mdp._codes // int(mdp._strides[j])) % size
    classes, first, index = np.unique(codes, return_index=True, return_inverse=True)
    index, first = index.astype(np.int64).ravel(), first.astype(np.int64)
    lo, hi = mdp.choice_ptr[first], mdp.choice_ptr[first + 1]
    counts = hi - lo
    rows = spans(lo, counts)
    M = mdp.choice_matrix
    size = np.diff(M.indptr)[rows]
    at = spans(M.indptr[rows], size)
    matrix = sp.csr_matrix((M.data[at], index[M.indices[at]], np.concatenate(([0], np.cumsum(size)))),
                           shape=(rows.size, first.size))
    matrix.sum_duplicates()
    if rows.size == mdp.n_choices and first.size == mdp.n_states:
        matrix = M
    return (index, first, classes, matrix, np.repeat(np.arange(first.size), counts),
            mdp.choice_action[rows].astype(np.int64), mdp.choice_duration[rows])


def label_bits(mdp):
    out = []
    for low in range(0, max(1, len(mdp.propositions)), 64):
        part = mdp.label_matrix[:, low:low + 64]
        weights = np.left_shift(np.uint64(1), np.arange(part.shape[1], dtype=np.uint64))
        out.append(np.bitwise_or.reduce(np.where(part, weights, np.uint64(0)), axis=1)
                   if part.shape[1] else np.zeros(mdp.n_states, dtype=np.uint64))
    return out


def cube_hits_reference(mdp, cubes, states=None):
    index, care, want = {p: j for j, p in enumerate(mdp.propositions)}, [], []
    for cube in cubes:
        c = w = 0
        for prop, polarity in cube:
            j = index.get(prop)
            if j is None:
                if polarity:
                    c, w = 0, 1
                    break
                continue
            bit = 1 << j
            if c & bit and bool(w & bit) != polarity:
                c, w = 0, 1
                break
            c |= bit
            w |= polarity << j
        care.append(c)
        want.append(w)
    hits = None
    for k, bits in enumerate(label_bits(mdp)):
        if states is not None:
            bits = bits[states]
        low, word = 64 * k, (1 << 64) - 1
        got = (np.array([(c >> low) & word for c in care], dtype=np.uint64)[:, None] & bits) \
            == np.array([(w >> low) & word for w in want], dtype=np.uint64)[:, None]
        hits = got if hits is None else hits & got
    return hits


def mask_reference(mdp, condition):
    if not all(condition):
        return np.zeros(mdp.n_states, dtype=bool)
    if not condition:
        return np.ones(mdp.n_states, dtype=bool)
    hits = cube_hits_reference(mdp, [c for dnf in condition for c in dnf])
    out, lo = None, 0
    for dnf in condition:
        held = hits[lo] if len(dnf) == 1 else hits[lo:lo + len(dnf)].any(axis=0)
        out, lo = (held if out is None else out & held), lo + len(dnf)
    return out


def reaching_reference(mdp, target, through):
    source, sink = mdp._edges
    left = through & ~target
    found = np.zeros(mdp.n_states, dtype=bool)
    step = target
    while True:
        before = np.zeros(mdp.n_states, dtype=bool)
        before[source[step[sink]]] = True
        step = before & left
        if not step.any():
            return found
        left &= ~step
        found |= step


def reach_reference(mdp, state):
    order = breadth_first_order(mdp.graph, int(state), directed=True, return_predecessors=False)
    states = np.zeros(mdp.n_states, dtype=bool)
    states[order] = True
    labels = np.asarray(mdp.label_matrix[order], dtype=bool)
    true, false = labels.all(axis=0), ~labels.any(axis=0)
    return states, {p: bool(true[j]) for j, p in enumerate(mdp.propositions) if true[j] or false[j]}


def simplified_reference(mdp, states, fixed, condition):
    out = set()
    for dnf in condition:
        dnf = assigned(dnf, fixed)
        if dnf == guards.TRUE_DNF:
            continue
        if dnf:
            hits = cube_hits_reference(mdp, dnf, states)
            kept = hits.any(axis=1)
            dnf = tuple(c for c, k in zip(dnf, kept.tolist()) if k)
            if hits[kept].any(axis=0).all():
                continue
        out.add(dnf)
    return tuple(sorted(out))


def same(a, b):
    assert a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b)


# -- the properties --------------------------------------------------------------------

@settings(max_examples=100, deadline=None)
@given(mdps, st.data())
def test_closures_are_the_reference(mdp, data):
    names = frozenset(data.draw(st.lists(st.sampled_from(mdp.variable_names))))
    got, usable = mdp._closure(names)
    want, want_usable = closure_reference(mdp, names)
    assert got == want
    same(usable, want_usable)
    assert not usable.flags.writeable


@settings(max_examples=100, deadline=None)
@given(mdps, st.data())
def test_projections_are_the_reference(mdp, data):
    names = data.draw(st.one_of(st.just(mdp.variable_names), st.lists(
        st.sampled_from(mdp.variable_names), unique=True).map(tuple)))  # every one: a shortcut
    got = mdp._project(names)
    index, first, classes, matrix, row_state, row_action, row_duration = project_reference(mdp, names)
    for a, b in ((got.index, index), (got.representative, first), (got.codes, classes),
                 (got.row_state, row_state), (got.row_action, row_action),
                 (got.row_duration, row_duration), (got.matrix.indptr, matrix.indptr),
                 (got.matrix.indices, matrix.indices), (got.matrix.data, matrix.data)):
        same(a, b)
    assert got.matrix.shape == matrix.shape


def reset_reference(mdp, names, codes, strides):
    """Per code (sorted), the position of the code of its values with the transient
    variables among ``names`` at their initial values, None where there is none."""
    transient = [j for j, n in enumerate(names) if mdp.variables[n].transient]
    if not transient:
        return None
    sizes = [len(mdp.variables[n].domain) for n in names]
    where = {int(c): k for k, c in enumerate(codes)}
    out = []
    for c in codes.tolist():
        digits = [c // stride % size for stride, size in zip(strides, sizes)]
        for j in transient:
            digits[j] = mdp.variables[names[j]].domain.index(mdp.variables[names[j]].initial)
        out.append(where.get(sum(d * stride for d, stride in zip(digits, strides))))
    return out


def same_resets(got, want):
    if want is None:
        assert got is None
        return
    to, lost = got
    assert lost.tolist() == [c is None for c in want]
    assert [int(c) for c, gone in zip(to, lost) if not gone] == [c for c in want if c is not None]
    assert to.dtype == np.int64 and to.min() >= 0 and to.max() < to.size


@settings(max_examples=150, deadline=None)
@given(st.one_of(st.just(MOBILE), labelled()), st.data())
def test_resets_are_the_reference(mdp, data):
    """A projection's (where a reset reaches a class but for dead ends), and those of
    any sorted codes over its variables (where many reach none: lost)."""
    names = data.draw(st.one_of(st.just(mdp.variable_names), st.lists(
        st.sampled_from(mdp.variable_names), unique=True).map(tuple)))
    got = mdp._project(names)
    same_resets(got.reset, reset_reference(mdp, names, got.codes, got.strides))
    codes = np.array(sorted(data.draw(st.sets(st.integers(0, max(math.prod(got.sizes) - 1, 0)), min_size=1))),
                     dtype=np.int64)
    same_resets(mdp._resets(names, codes, got.strides), reset_reference(mdp, names, codes, got.strides))


@settings(max_examples=200, deadline=None)
@given(st.lists(st.integers(0, 3000), min_size=1, max_size=300), st.integers(0, 2000))
def test_classes_by_table_or_by_sort_are_np_unique(codes, spare):
    """The table for bounds it allows, the sort beyond (bound grown by ``spare``)."""
    codes = np.array(codes, dtype=np.int64)
    bound = int(codes.max()) + 1 + spare
    classes, first, index = np.unique(codes, return_index=True, return_inverse=True)
    for got, want in zip(mdp_module._classes(codes, bound),
                         (classes, first.astype(np.int64), index.astype(np.int64).ravel())):
        same(got, want)


@settings(max_examples=150, deadline=None)
@given(mdps, st.data())
def test_masks_are_the_reference(mdp, data):
    condition = data.draw(conditions(mdp))
    got = mdp._condition_mask(condition)
    same(got, mask_reference(mdp, condition))
    assert not got.flags.writeable


@settings(max_examples=100, deadline=None)
@given(mdps, st.data(), st.booleans())
def test_searches_are_the_reference(mdp, data, small):
    """By levels on small models, by the adjacency product on larger ones (forced)."""
    states = st.lists(st.booleans(), min_size=mdp.n_states, max_size=mdp.n_states).map(np.array)
    target, through = data.draw(states), data.draw(states)
    mdp = mdp.starting_at(int(mdp._codes[mdp.initial]))  # a copy, to force the path on
    mdp.__dict__["_small"] = small
    want = reaching_reference(mdp, target, through.copy())
    same(mdp.reaching(target, through), want)



@settings(max_examples=100, deadline=None)
@given(mdps, st.data(), st.booleans())
def test_reachable_states_are_those_breadth_first_on_the_graph(mdp, data, small):
    """By levels over the choices' edges on small models, breadth first on `graph` on
    larger ones (forced either way): the same states."""
    start = data.draw(st.integers(0, mdp.n_states - 1))
    mdp = mdp.starting_at(int(mdp._codes[mdp.initial]))  # a copy, to force the path on
    mdp.__dict__["_small"] = small
    want = breadth_first_order(mdp.graph, start, directed=True, return_predecessors=False)
    assert sorted(mdp.reachable(start).tolist()) == sorted(want.tolist())
    source, sink = mdp._edges  # the graph's edges, each at least once
    assert set(zip(source.tolist(), sink.tolist())) == set(zip(*(a.tolist() for a in mdp.graph.nonzero())))

@settings(max_examples=60, deadline=None)
@given(mdps, st.data(), st.booleans())
def test_acting_sets_searched_together_are_those_searched_alone(mdp, data, small):
    """`acting_many` searches the pairs it does not know yet on copies of the graph side
    by side (small models; forced either way): each set is the one `reaching` finds,
    pairs met twice or known already included."""
    mdp = mdp.starting_at(int(mdp._codes[mdp.initial]))  # a copy: fresh memos
    mdp.__dict__["_small"] = small
    pairs = data.draw(st.lists(st.tuples(conditions(mdp), conditions(mdp)), min_size=1, max_size=5))
    known = data.draw(st.sampled_from(pairs))
    mdp.acting(*known)
    got = mdp.acting_many(pairs + [known])
    for (goal, constraint), found in zip(pairs + [known], got):
        want = reaching_reference(mdp, mdp.mask(goal).copy(), mdp.mask(constraint).copy())
        same(found, want)


@settings(max_examples=100, deadline=None)
@given(mdps, st.data())
def test_reaches_and_simplified_conditions_are_the_reference(mdp, data):
    start = data.draw(st.integers(0, mdp.n_states - 1))
    reach = Reach.of(mdp, start)
    states, fixed = reach_reference(mdp, start)
    assert reach.fixed == fixed
    assert reach.states == mdp.state_bits(np.flatnonzero(states))
    same(mdp.as_mask(reach.states), states)
    condition = data.draw(conditions(mdp))
    assert reach.simplified(condition) == simplified_reference(mdp, states, fixed, condition)


def digest_reference(mdp):
    h = hashlib.sha256()
    for v in mdp.variables.values():
        h.update(repr((v.name, v.domain, v.initial, v.shared, v.transient)).encode())
    for a in mdp.actions:
        h.update(repr((a.name, a.skill, a.behavior, a.params)).encode())
    h.update(repr(mdp.propositions).encode())
    for arr in (mdp._codes, mdp.choice_ptr, mdp.choice_action, mdp.choice_duration,
                mdp.choice_matrix.indptr, mdp.choice_matrix.indices, mdp.choice_matrix.data,
                np.packbits(mdp.label_matrix)):
        h.update(np.ascontiguousarray(arr).tobytes())
    return h.hexdigest()


@settings(max_examples=50, deadline=None)
@given(mdps)
def test_digests_are_the_reference(mdp):
    assert mdp.digest == digest_reference(mdp)


def test_a_durations_arguments_are_its_terms():
    inner = Duration(function="base.travel", args=(("to", "loc"),))
    d = Duration(function="arm.reach", args=(("at", "carry"),),
                 plus=(inner, Duration(value=2.0, plus=(Duration(function="f.g", args=(("x", "y"),)),))))
    assert mdp_module._arguments(d) == tuple(x for t in d.terms() for x in t.args)
    assert MOBILE._reads == tuple(
        (MOBILE._expression_reads[a.precondition] if a.precondition else frozenset())
        | {v for t in a.duration.terms() for _, v in t.args if v in MOBILE.variables} for a in MOBILE.actions)
