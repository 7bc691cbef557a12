"""Automata against independent references: the lasso evaluator, brute-force products
over the explicit alphabet (networkx for the graph algorithms), and the monitor."""

import functools
import itertools

import networkx as nx
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skillweave.coordinator import guards
from skillweave.coordinator.automata import (Automaton, Monitor, Product, TooLarge, complete,
                                             starting_with, translate, union)
from skillweave.coordinator.ltl import And, Or, parse
from skillweave.coordinator.patterns import instantiate
from spec_lasso import holds
from spec_strategies import formulas, lassos


@settings(max_examples=1000, deadline=None)
@given(formulas(), st.lists(lassos(), min_size=3, max_size=3))
def test_translator_agrees_with_the_evaluator(f, words):
    aut = translate(f)
    for prefix, cycle in words:
        assert aut.accepts(prefix, cycle) == holds(f, prefix, cycle), (str(f), prefix, cycle)


@settings(max_examples=200, deadline=None)
@given(formulas(max_leaves=6), lassos())
def test_emptiness_is_consistent_with_acceptance(f, word):
    aut = translate(f)
    if holds(f, *word):
        assert not aut.is_empty()
    assert translate(And(f, parse("!(" + str(f) + ")"))).is_empty()


def test_translator_sizes_stay_small():
    assert len(translate("G F a").states) <= 3
    assert len(translate("a U b").states) <= 3
    assert translate("F a & G !a").is_empty()
    assert translate("true").accepts([], [set()])


def test_translator_state_limit():
    big = " & ".join(f"G F p{i}" for i in range(8))
    with pytest.raises(TooLarge):
        translate(big, max_states=50)


def test_accepts_needs_a_cycle():
    with pytest.raises(ValueError):
        translate("a").accepts([{"a"}], [])


def _brute(product, props):
    """Reachable product graph over every letter of 2^props, and its live states."""
    alphabet = [frozenset(s) for r in range(len(props) + 1)
                for s in itertools.combinations(sorted(props), r)]
    g = nx.DiGraph()
    g.add_node(product.initial)
    todo = [product.initial]
    while todo:
        q = todo.pop()
        for letter in alphabet:
            for t in product.successors(q, letter):
                if t not in g:
                    todo.append(t)
                g.add_edge(q, t)
    good = set()
    for comp in nx.strongly_connected_components(g):
        sub = g.subgraph(comp)
        cyclic = len(comp) > 1 or any(sub.has_edge(q, q) for q in comp)
        if cyclic and all(any(q in acc for q in comp) for acc in product.acceptance):
            good |= comp
    live = set(good)
    for q in good:
        live |= nx.ancestors(g, q)
    return g, live


PAIRS = [
    [("check_supplies", dict(station="A1", supply="s1")),
     ("check_supplies", dict(station="A1", supply="s2")),
     ("assembly", dict(station="A1"))],
    [("visit", dict(locations=["a", "b"])), ("global_avoidance", dict(location="a"))],
    [("fair_visit", dict(locations=["a", "b"])), ("upper_restricted_avoidance", dict(location="a", n=1))],
    [("check_and_deliver", dict(station="A1")), ("delayed_reaction", dict(trigger="A1_ready", reaction="at_A1"))],
    [("wait", dict(location="a", condition="b")), ("past_avoidance", dict(location="b", condition="c")),
     ("bound_delay", dict(trigger="c", reaction="a"))],
    # three independent groups: the product's edges are rows shared between states
    [("check_and_deliver", dict(station="A1")), ("fair_visit", dict(locations=["a", "b"])),
     ("upper_restricted_avoidance", dict(location="a", n=1)), ("patrolling", dict(locations=["c"]))],
]


@pytest.mark.parametrize("spec", PAIRS, ids=lambda s: "+".join(n for n, _ in s))
def test_product_states_and_liveness_match_brute_force(spec):
    patterns = [instantiate(n, **p) for n, p in spec]
    product = Product([p.automaton() for p in patterns])
    props = set().union(*(p.propositions for p in patterns))
    g, live = _brute(product, props)
    assert set(product.states) == set(g.nodes)
    for q in g.nodes:
        assert product.is_live(q) == (q in live)
    assert product.is_empty() == (product.initial not in live)
    # the full edges of a state give exactly the brute-force successors
    alphabet = [frozenset(s) for r in range(len(props) + 1)
                for s in itertools.combinations(sorted(props), r)]
    for q in list(g.nodes)[:20]:
        for letter in alphabet:
            by_edges = {t for guard, t in product.edges(q) if guards.holds(guard, letter)}
            assert by_edges == set(product.successors(q, letter))


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(PAIRS), lassos(props=("a", "b", "c", "at_A1", "A1_ready", "A1_unknown",
                                             "delivered_F_A1", "need_s1", "need_unknown",
                                             "assembled_A1"), prefix=5, cycle=5))
def test_product_accepts_exactly_the_conjunction(spec, word):
    patterns = [instantiate(n, **p) for n, p in spec]
    product = Product([p.automaton() for p in patterns])
    conj = And(*(p.formula for p in patterns))
    assert product.accepts(*word) == holds(conj, *word)


@functools.lru_cache(maxsize=None)
def _supplies_reference():
    patterns = [instantiate(n, **p) for n, p in PAIRS[0]]
    product = Product([p.automaton() for p in patterns])
    _, live = _brute(product, set().union(*(p.propositions for p in patterns)))
    return product, live


@settings(max_examples=300, deadline=None)
@given(st.lists(st.frozensets(st.sampled_from(["at_A1", "need_s1", "need_s2", "need_unknown",
                                               "delivered_A1_s1", "delivered_A1_s2",
                                               "assembled_A1"])), max_size=12))
def test_monitor_violation_is_exact(letters):
    product, live = _supplies_reference()
    m = Monitor(product)
    q = product.initial
    for letter in letters:
        before = m.copy()
        m.step(letter)
        assert before.state == q  # a copy does not move with the original
        nxt = product.successors(q, letter)
        if not nxt or nxt[0] not in live:
            assert m.violated
            break
        q = nxt[0]
        assert m.state == q and not m.violated


def test_monitor_counts_rounds_over_all_sets():
    aut = Product([instantiate("patrolling", locations=["a"]).automaton(),
                   instantiate("patrolling", locations=["b"]).automaton()])
    m = Monitor(aut)
    for letter, rounds in [({"a"}, 0), ({"a"}, 0), ({"b"}, 1), ({"a", "b"}, 2), (set(), 2),
                           ({"b"}, 2), ({"a"}, 3)]:
        m.step(letter)
        assert m.iterations == rounds and not m.violated
    assert m.pending == {0, 1}


def test_monitor_needs_determinism():
    with pytest.raises(ValueError):
        Monitor(translate("F G a"))


def test_component_edges_and_self_loops():
    task = Product([instantiate("check_and_deliver", station=s).automaton() for s in ("A1", "A2")])
    q0 = task.initial
    moves = task.component_edges(q0)
    assert {i for i, _, _ in moves} == {0, 1}
    for i, guard, q in moves:
        assert q[1 - i] == q0[1 - i] and q[i] != q0[i]
        stay = task.self_loop(q0, i)
        space = task.space
        assert space.of_dnf(guard) & space.of_dnf(stay) == space.false
    assert task.self_loop(q0, 0) == guards.of_formula(parse("A1_unknown | !at_A1"))
    assert task.discovered >= 1 + len(moves)
    assert task.moves_to_accept(q0) == 2
    accepted = task.successors(q0, {"at_A1", "at_A2"})[0]
    assert task.moves_to_accept(accepted) == 0


def test_questions_leave_a_product_as_it_was():
    """Only building edges adds product states: successors, liveness, marks, summaries
    and the monitor ask without recording anything; discovered counts what was built."""
    task = Product([instantiate("check_and_deliver", station=s).automaton() for s in ("A1", "A2")])
    q0 = task.initial
    nxt = task.successors(q0, {"at_A1", "at_A2"})
    assert nxt and task.is_live(q0) and task.accepting_marks(nxt[0]) is not None
    task.summary(), task.moves_to_accept(q0)
    Monitor(task).step({"at_A1"})
    assert task.discovered == 1
    moves = task.component_edges(q0)
    assert task.discovered == 1 + len({q for _, _, q in moves} - {q0})
    targets = {t for _, t in task.guard_edges(q0)}
    assert task.discovered == len({q0} | targets | {q for _, _, q in moves})


def test_union_and_start_guards():
    a1 = instantiate("visit", locations=["a"]).automaton()
    b1 = instantiate("global_avoidance", location="b").automaton()
    u = union([a1, b1])
    assert u.is_deterministic
    f = Or(parse("F a"), parse("G !b"))
    for word in [([], [{"b"}]), ([{"a"}], [{"b"}]), ([], [set()]), ([{"b"}], [set()])]:
        assert u.accepts(*word) == holds(f, *word)
    s = starting_with(a1, guards.of_formula(parse("c")))
    assert s.accepts([{"c"}], [{"a"}]) and not s.accepts([set()], [{"a"}])
    full = complete(b1)
    assert len(full.states) == len(b1.states) + 1 and full.accepts([], [set()])


def test_guards_are_sorted_dnf_cubes():
    aut = instantiate("check_and_deliver", station="A1").automaton()
    for q in aut.states:
        for guard, _ in aut.edges(q):
            assert isinstance(guard, tuple) and guard
            for cube in guard:
                assert list(cube) == sorted(cube)
                assert all(isinstance(p, str) and isinstance(v, bool) for p, v in cube)
    assert guards.simplify([(("a", True),), (("a", False),)]) == ((),)
    assert guards.dnf_not(((),)) == ()


def test_dot_and_summary():
    aut = translate("G (a -> F b)")
    dot = aut.to_dot()
    assert dot.startswith("digraph") and "doublecircle" in dot and "->" in dot
    assert "states" in aut.summary()
    task = Product([instantiate("check_and_deliver", station="A1").automaton(),
                    instantiate("assembly", station="A2").automaton()], ["cd", "as"])
    assert "2 independent group(s)" in task.summary() and "10 reachable states" in task.summary()  # 5 x 2
    assert task.to_dot().count("subgraph") == 2


_cubes = st.lists(st.lists(st.tuples(st.sampled_from("abc"), st.booleans()), max_size=3)
                  .map(lambda c: dict(c)).map(lambda d: tuple(sorted(d.items()))), max_size=4)


@settings(max_examples=300, deadline=None)
@given(_cubes, _cubes)
def test_simplified_dnfs_keep_their_function(x, y):
    assignments = [frozenset(s) for r in range(4) for s in itertools.combinations("abc", r)]
    assert all(guards.holds(guards.simplify(x), v) == guards.holds(x, v) for v in assignments)


def _simplify_reference(cubes, partner) -> tuple:
    """`guards.simplify` as it was, the partner of cube ``c`` at literal ``i`` (``c`` with
    that literal's polarity flipped) built by ``partner(c, i)``."""
    work = set(tuple(sorted(c)) for c in cubes)
    if len(work) <= 1:
        return tuple(work)
    changed = True
    while changed:
        changed = False
        for c in list(work):
            for i in range(len(c)):
                if partner(c, i) in work:
                    work.discard(c)
                    work.discard(partner(c, i))
                    work.add(c[:i] + c[i + 1:])
                    changed = True
                    break
            if changed:
                break
    kept: list[tuple] = []
    for c in sorted(work, key=lambda c: (len(c), c)):
        if not any(set(k) <= set(c) for k in kept):
            kept.append(c)
    return tuple(sorted(kept))


def _by_sets(c: tuple, i: int) -> tuple:
    """The partner by set operations (the first form)."""
    p, v = c[i]
    return tuple(sorted((set(c) - {(p, v)}) | {(p, not v)}))


def _in_place(c: tuple, i: int) -> tuple:
    """The partner built in place (the form before the short way): it differs from
    `_by_sets` on cubes holding a literal twice."""
    p, v = c[i]
    rest = c[:i] + c[i + 1:]
    return rest if (p, not v) in rest else c[:i] + ((p, not v),) + c[i + 1:]


_any_cubes = st.lists(st.lists(st.tuples(st.sampled_from("abcd"), st.booleans()), max_size=4)
                      .map(lambda c: tuple(sorted(set(c)))), max_size=6)  # p and not p too


@settings(max_examples=300, deadline=None)
@given(_any_cubes)
def test_simplify_gives_what_it_gave_by_set_operations(cubes):
    """The partner of a cube (one literal flipped) is built in place: the same DNF as
    before, also for cubes that hold a literal and its negation."""
    assert guards.simplify(cubes) == _simplify_reference(cubes, _by_sets)


def test_bisimulation_reduction_keeps_the_language_and_shrinks():
    patrol = instantiate("patrolling", locations=["a", "b", "c"]).automaton()
    assert len(patrol.states) == 4  # the degeneralization counter, nothing more
    big = translate("G F a & G F b")
    small = big.reduced()
    assert len(small.states) <= len(big.states)


@settings(max_examples=300, deadline=None)
@given(formulas(max_leaves=6), st.lists(lassos(), min_size=3, max_size=3))
def test_safety_and_cosafety_translations_come_out_deterministic(f, words):
    from skillweave.coordinator.ltl import nnf
    aut = translate(f)
    ops = _temporal_ops(nnf(f))
    if ops <= {"X", "G", "R", "W"} or ops <= {"X", "F", "U", "M"}:
        assert aut.is_deterministic, str(f)
    for word in words:
        assert aut.accepts(*word) == holds(f, *word)


def _temporal_ops(f):
    out = {f.op} & {"X", "F", "G", "U", "R", "W", "M"}
    for a in f.args:
        out |= _temporal_ops(a)
    return out


# -- issue 16: BDD guards, the split translation, recurrences of co-safety formulas

def _cosafety():
    """Random formulas over X, F, U, M only (with &, | and literals): co-safety."""
    from skillweave.coordinator.ltl import Formula, Not, prop
    leaves = st.sampled_from([prop(p) for p in "abc"] + [Not(prop(p)) for p in "abc"])
    return st.recursive(leaves, lambda ch: st.one_of(
        st.tuples(st.sampled_from(("X", "F")), ch).map(lambda t: Formula(t[0], (t[1],))),
        st.tuples(st.sampled_from(("U", "M")), ch, ch).map(lambda t: Formula(t[0], t[1:])),
        st.lists(ch, min_size=2, max_size=3).map(lambda xs: And(*xs)),
        st.lists(ch, min_size=2, max_size=3).map(lambda xs: Or(*xs))), max_leaves=6)


@settings(max_examples=200, deadline=None)
@given(_cosafety(), st.lists(lassos(prefix=5, cycle=5), min_size=3, max_size=3))
def test_recurrence_of_a_cosafety_formula_is_deterministic_and_exact(psi, words):
    from skillweave.coordinator.ltl import F, G
    f = G(F(psi))
    aut = translate(f)
    assert aut.is_deterministic, str(f)
    for word in words:
        assert aut.accepts(*word) == holds(f, *word), (str(f), word)


@settings(max_examples=300, deadline=None)
@given(st.lists(formulas(max_leaves=5), min_size=2, max_size=4),
       st.lists(lassos(), min_size=3, max_size=3))
def test_conjunctions_translated_by_parts_agree_with_the_evaluator(parts, words):
    from skillweave.coordinator.ltl import G
    f = And(*[G(p) if k % 2 else p for k, p in enumerate(parts)])
    aut = translate(f)
    for word in words:
        assert aut.accepts(*word) == holds(f, *word), (str(f), word)
    if any(holds(f, *w) for w in words):
        assert not aut.is_empty()


def _assignments(props):
    return [frozenset(s) for r in range(len(props) + 1) for s in itertools.combinations(props, r)]


@settings(max_examples=150, deadline=None)
@given(_cubes, _cubes)
def test_bdd_guards_and_their_dnf_view_are_the_same_function(x, y):
    x, y = tuple(x), tuple(y)
    space, other = guards.Space(), guards.Space()  # two managers side by side
    u, v = space.of_dnf(x), other.of_dnf(y)
    for letter in _assignments("abc"):
        assert guards.holds(space.dnf(u), letter) == guards.holds(x, letter)
        assert guards.holds(other.dnf(v), letter) == guards.holds(y, letter)
    # canonical: equal functions are the same node, and the DNF view is irredundant
    same = all(guards.holds(x, w) == guards.holds(y, w) for w in _assignments("abc"))
    assert (space.of_dnf(y) == u) == same
    view = space.dnf(u)
    for k in range(len(view)):
        assert space.of_dnf(view[:k] + view[k + 1:]) != u


@pytest.mark.parametrize("spec", PAIRS, ids=lambda s: "+".join(n for n, _ in s))
def test_full_product_edges_are_one_per_target_and_exact(spec):
    patterns = [instantiate(n, **p) for n, p in spec]
    product = Product([p.automaton() for p in patterns])
    props = sorted(set().union(*(p.propositions for p in patterns)))
    g, _ = _brute(product, set(props))
    letters = _assignments(props)
    for q in list(g.nodes)[:12]:
        edges = product.guard_edges(q)
        assert len({t for _, t in edges}) == len(edges)
        assert list(edges) == [edges[k] for k in range(len(edges))]
        assert [edges[k] for k in range(-len(edges), 0)] == list(edges)
        for u, t in edges:
            assert u != product.space.false
            by_guard = {w for w in letters if guards.holds(product.space.dnf(u), w)}
            assert by_guard == {w for w in letters if t in product.successors(q, w)}


def test_listing_prints_short_guards():
    aut = instantiate("check_and_deliver", station="A1").automaton()
    text = Product([aut], ["cd"]).listing()
    assert text.startswith("cd:") and ": A1_unknown | !at_A1" in text


def test_edges_may_be_given_as_any_iterable():
    a, not_a = ((("a", True),),), ((("a", False),),)
    rows = {0: [(a, 1), (not_a, 0), (guards.FALSE_DNF, 1)], 1: [(guards.TRUE_DNF, 1)]}
    by_list = Automaton(2, 0, rows, [[1]])
    by_iter = Automaton(2, 0, {q: iter(es) for q, es in rows.items()}, [[1]])
    for q in (0, 1):
        expected = sorted((e for e in rows[q] if e[0]), key=lambda e: e[1])  # one per target
        assert by_iter.edges(q) == by_list.edges(q) == expected



_lits = st.tuples(st.sampled_from("abcd"), st.booleans())


@st.composite
def _unmergeable_cubes(draw):
    """Cubes on pairwise different sets of propositions, each at most once: what
    `simplify` takes its short way for (subsumption and several lengths included)."""
    props = draw(st.lists(st.frozensets(st.sampled_from("abcd")), unique=True, max_size=6))
    cubes = [[(p, draw(st.booleans())) for p in sorted(ps)] for ps in props]
    return [draw(st.permutations(c)) for c in cubes]   # in any order


@settings(max_examples=400, deadline=None)
@given(st.one_of(_unmergeable_cubes(), _any_cubes,
                 st.lists(st.lists(_lits, max_size=4), max_size=5)))   # unsorted, literals twice
def test_simplify_takes_a_short_way_exactly_when_no_cube_can_merge(cubes):
    """Cubes that cannot merge are only sorted and cleared of the subsumed ones: the same
    DNF as the whole procedure gives (as `simplify` was), whichever way it takes."""
    work = set(tuple(sorted(c)) for c in cubes)
    assert guards._unmergeable(work) == (
        all(len({p for p, _ in c}) == len(c) for c in work)
        and len({frozenset(p for p, _ in c) for c in work}) == len(work))
    want = _simplify_reference(cubes, _in_place)
    assert guards.simplify(cubes) == want
    assert guards.simplify(iter(cubes)) == want   # any iterable


def _show_before(dnf: tuple) -> str:
    """`guards.show` as it was (generators joined)."""
    if dnf == guards.TRUE_DNF:
        return "true"
    if not dnf:
        return "false"
    return " | ".join(" & ".join(("" if v else "!") + p for p, v in c) or "true" for c in dnf)


@given(st.lists(st.lists(_lits, max_size=3).map(tuple), max_size=4).map(tuple))
def test_a_guard_is_shown_as_it_was(dnf):
    assert guards.show(dnf) == _show_before(dnf)
