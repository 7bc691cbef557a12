"""Pattern automata built once per shape and renamed (coordinator/shapes.py) against fresh
builds: edge for edge, DNF for DNF, and on lasso words against the formula."""

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from skillweave.coordinator.composition import compile_item
from skillweave.coordinator.patterns import catalog, instantiate
from skillweave.coordinator.product import Product
from skillweave.coordinator.shapes import Shapes
from skillweave.coordinator.taskspec import task_from_data
from skillweave.userfiles import Problems, loads
from spec_lasso import holds
from spec_strategies import lassos

# Names whose propositions sort in different orders (capitals first, digits, '_'), so that
# instances of one pattern fall into several shapes, and repeat, so that parameters meet.
NAMES = ["A1", "A2", "a1", "W9", "w10", "F", "s1", "Zz", "b_2"]
ATOMS = ["at_A1", "A1_ready", "b", "c", "l1", "l2", "Zed", "at_w10"]
COMPOUND = ["b & !c", "l1 | at_A1", "!l2", "b & c | !b & l1"]


@st.composite
def instances(draw):
    name = draw(st.sampled_from(sorted(catalog())))
    props = st.sampled_from(ATOMS + COMPOUND)
    params = {}
    for p in catalog()[name].params:
        if p.kind == "name":
            params[p.name] = draw(st.sampled_from(NAMES))
        elif p.kind == "prop" and (p.required or draw(st.booleans())):
            params[p.name] = draw(props)
        elif p.kind == "props":
            params[p.name] = draw(st.lists(props, min_size=1, max_size=4))
        elif p.kind == "int":
            params[p.name] = draw(st.integers(1, 3))
        elif p.kind == "bool":
            params[p.name] = draw(st.booleans())
    return name, params


def _view(aut):
    return (aut.initial, [aut.edges(q) for q in aut.states], aut.acceptance, aut.names,
            aut.is_deterministic, aut.live_states(), aut.props,
            [aut.moves_to_accept(q) for q in aut.states])


@settings(max_examples=300, deadline=None)
@given(st.lists(instances(), min_size=1, max_size=4), st.data())
def test_renamed_automata_equal_fresh_ones(specs, data):
    shapes = Shapes()
    for name, params in specs + specs[:1]:  # the first again: certainly from its template
        fresh = instantiate(name, **params).automaton()
        pattern = instantiate(name, **params)
        memo = pattern.automaton(shapes)
        assert _view(memo) == _view(fresh), (name, params)
        word = data.draw(lassos(props=sorted(pattern.propositions), prefix=4, cycle=4))
        assert memo.accepts(*word) == holds(pattern.formula, *word), (name, params, word)
        # its BDDs, made now, are the fresh ones' but for the names: DNF views computed afresh
        space = memo.space
        for q in memo.states:
            for u, t in memo.guard_edges(q):
                cover = tuple(sorted(tuple(sorted(c)) for c in space._isop(u, u, {})[0]))
                assert (cover, t) in memo.edges(q)
        assert len(shapes) <= len(specs)


def test_patterns_of_one_shape_share_one_template():
    shapes = Shapes()
    stations = [f"W{i}" for i in range(40)] + ["W3"]  # the same station twice, too
    for s in stations:
        p = instantiate("check_and_deliver", station=s, target=f"T{len(s) % 3}")
        assert _view(p.automaton(shapes)) == _view(
            instantiate("check_and_deliver", station=s, target=f"T{len(s) % 3}").automaton())
    assert len(shapes) == 1
    instantiate("check_and_deliver", station="w1").automaton(shapes)  # sorts otherwise
    instantiate("check_and_deliver", station="A1", at="A1_ready").automaton(shapes)  # repeats
    assert len(shapes) == 3


def test_a_renaming_must_keep_the_order():
    aut = instantiate("delayed_reaction", trigger="a", reaction="b").automaton()
    with pytest.raises(ValueError):
        aut.renamed({"a": "y", "b": "x"}, aut.names)
    assert aut.renamed({"a": "x", "b": "y"}, aut.names).props == {"x", "y"}


def test_groups_of_one_are_answered_like_joint_groups():
    """A lone component's liveness (asked directly) is what the joint analysis finds."""
    auts = [instantiate("check_and_deliver", station="A1").automaton(),
            instantiate("global_avoidance", location="x").automaton(),
            instantiate("visit", locations=["x"]).automaton()]
    prod = Product(auts)
    assert sorted(map(sorted, prod.clusters())) == [[0], [1, 2]]
    assert prod.empty_clusters() == [[1, 2]]
    lone = Product(auts[:1])
    reach, live = lone._cluster_analysis()[0]
    assert set(live) == {(q,) for q in auts[0].live_states()} and len(reach) == len(auts[0].states)


def test_a_task_gets_the_automata_a_fresh_compilation_gives():
    entries = [{"pattern": "check_and_deliver", "station": s} for s in ("A1", "A2", "A1")] + [
        {"all": [{"pattern": "visit", "locations": ["at_A1"]},
                 {"pattern": "delayed_reaction", "trigger": "A2_ready", "reaction": "at_A2"}]},
        {"condition": {"if": "at_A2", "then": {"pattern": "patrolling", "locations": ["at_A1"]}}},
        {"pattern": "check_supplies", "station": "A2", "supply": "s1"},
        {"pattern": "assembly", "station": "A2"}]
    task = task_from_data({"task": {"name": "t", "patterns": entries}})
    doc = loads(yaml.safe_dump({"task": {"patterns": entries}}), "t.yaml")
    for i, (entry, aut) in enumerate(zip(entries, task.automaton().components)):
        fresh = compile_item(entry, ("task", "patterns", i), Problems(doc)).build()
        assert _view(aut) == _view(fresh), entry
