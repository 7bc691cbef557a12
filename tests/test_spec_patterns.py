"""Every pattern's deterministic automaton against its own formula, and the parameters."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skillweave.coordinator.ltl import props
from skillweave.coordinator.patterns import PatternError, catalog, instantiate
from spec_lasso import holds
from spec_strategies import lassos

CATALOG_22 = {
    "visit", "sequenced_visit", "ordered_visit", "strict_ordered_visit", "fair_visit",
    "patrolling", "sequenced_patrolling", "ordered_patrolling", "strict_ordered_patrolling",
    "fair_patrolling", "past_avoidance", "global_avoidance", "future_avoidance",
    "lower_restricted_avoidance", "exact_restricted_avoidance", "upper_restricted_avoidance",
    "instantaneous_reaction", "delayed_reaction", "prompt_reaction", "bound_reaction",
    "bound_delay", "wait",
}
PAPER = {"check_and_deliver", "check_supplies", "assembly"}
LOCS = ["l1", "l2", "l3"]


def test_catalog_lists_all_patterns_with_parameters():
    cat = catalog()
    assert set(cat) == CATALOG_22 | PAPER
    for spec in cat.values():
        assert spec.summary and spec.params
        assert all(p.kind in ("name", "prop", "props", "int", "bool") for p in spec.params)


@st.composite
def instances(draw):
    name = draw(st.sampled_from(sorted(catalog())))
    params = {}
    for p in catalog()[name].params:
        if p.kind == "name":
            params[p.name] = {"station": "A1", "supply": "s1"}.get(p.name, "F")
        elif p.kind == "prop" and p.required:
            params[p.name] = draw(st.sampled_from(LOCS + ["l1 & !l2"]))
        elif p.kind == "props":
            params[p.name] = draw(st.lists(st.sampled_from(LOCS), min_size=1, max_size=3, unique=True))
        elif p.kind == "int":
            params[p.name] = draw(st.integers(1, 3))
        elif p.kind == "bool":
            params[p.name] = draw(st.booleans())
    return instantiate(name, **params)


@settings(max_examples=1200, deadline=None)
@given(st.data())
def test_pattern_automata_agree_with_their_formulas(data):
    pattern = data.draw(instances())
    aut = pattern.automaton()
    assert aut.is_deterministic and len(aut.acceptance) == 1
    word = data.draw(lassos(props=sorted(pattern.propositions), prefix=5, cycle=4))
    assert aut.accepts(*word) == holds(pattern.formula, *word), (pattern, word)


@pytest.mark.parametrize("name", sorted(CATALOG_22 | PAPER))
def test_every_pattern_is_satisfiable(name):
    params = {}
    for p in catalog()[name].params:
        if p.required:
            params[p.name] = {"name": "A1", "prop": "l1", "props": ["l1", "l2"], "int": 2}[p.kind]
    if name == "check_supplies":
        params["supply"] = "s1"
    assert not instantiate(name, **params).automaton().is_empty()


def test_paper_patterns_use_the_shared_proposition_names():
    cd = instantiate("check_and_deliver", station="A2", target="F")
    assert cd.propositions == {"at_A2", "A2_unknown", "A2_ready", "delivered_F_A2"}
    cs = instantiate("check_supplies", station="A1", supply="s2")
    assert cs.propositions == {"at_A1", "need_unknown", "need_s2", "delivered_A1_s2"}
    asm = instantiate("assembly", station="A1")
    assert asm.propositions == {"assembled_A1", "need_unknown"}
    assert props(instantiate("assembly", station="A1", need_constraint=False).formula) == {"assembled_A1"}
    own = instantiate("check_and_deliver", station="A1", ready="product_ok", at="near_A1")
    assert {"product_ok", "near_A1"} <= own.propositions


# The word of docs/patterns.md: A1 is seen busy, the team resets its knowledge when the
# iteration completes, A1 is seen ready, the product is delivered (reset again), repeat.
REPEATED = ([], [{"at_A1"}, {"A1_unknown"}, {"at_A1", "A1_ready"}, {"delivered_F_A1", "A1_unknown"}])
# Cheating: the product is seen ready, then a re-check reports busy, nothing is delivered.
RECHECK = ([{"at_A1", "A1_ready"}], [{"at_A1"}])
# Cheating through a reset: seen ready, loaded (status unknown again), re-checked busy.
RESET_RECHECK = ([{"at_A1", "A1_ready"}, {"A1_unknown"}], [{"at_A1"}])


def test_weak_until_allows_repetition_the_literal_form_forbids():
    ours = instantiate("check_and_deliver", station="A1")
    literal = instantiate("check_and_deliver", station="A1", literal=True)
    assert ours.automaton().accepts(*REPEATED) and holds(ours.formula, *REPEATED)
    assert not literal.automaton().accepts(*REPEATED) and not holds(literal.formula, *REPEATED)
    for p in (ours, literal):
        for word in (RECHECK, RESET_RECHECK):
            assert not p.automaton().accepts(*word) and not holds(p.formula, *word)


def test_check_supplies_repeats_across_iterations():
    word = ([], [{"at_A1", "need_s1"}, {"delivered_A1_s1", "need_unknown"}, {"at_A1"}, {"need_unknown"}])
    ours = instantiate("check_supplies", station="A1", supply="s1")
    literal = instantiate("check_supplies", station="A1", supply="s1", literal=True)
    assert ours.automaton().accepts(*word) and not literal.automaton().accepts(*word)
    dropped = ([{"at_A1", "need_s1"}, {"need_unknown"}], [{"at_A1"}])  # need reset, then "none"
    assert not ours.automaton().accepts(*dropped) and not holds(ours.formula, *dropped)


@pytest.mark.parametrize("name,params,fragment", [
    ("check_and_deliver", {}, "station: missing required parameter"),
    ("check_and_deliver", {"station": "A 1"}, "expected a name"),
    ("check_and_deliver", {"station": "A1", "colour": "red"}, "colour: unknown parameter"),
    ("check_and_deliver", {"station": "A1", "literal": "yes"}, "expected true or false"),
    ("check_and_deliver", {"station": "A1", "ready": "F r"}, "temporal formula"),
    ("visit", {"locations": []}, "non-empty list"),
    ("visit", {"locations": "l1"}, "non-empty list"),
    ("visit", {"locations": ["l1", "(x"]}, "item 1: not a propositional formula"),
    ("lower_restricted_avoidance", {"location": "l1", "n": 0}, "whole number >= 1"),
    ("lower_restricted_avoidance", {"location": "l1", "n": True}, "whole number >= 1"),
    ("past_avoidance", {"location": 3, "condition": "c"}, "expected a proposition"),
    ("no_such_pattern", {}, "unknown pattern"),
])
def test_parameter_errors(name, params, fragment):
    with pytest.raises(PatternError) as info:
        instantiate(name, **params)
    assert fragment in str(info.value)


def test_counting_patterns_mean_what_they_say():
    at_most_2 = instantiate("upper_restricted_avoidance", location="l1", n=2).automaton()
    at_least_2 = instantiate("lower_restricted_avoidance", location="l1", n=2).automaton()
    exactly_2 = instantiate("exact_restricted_avoidance", location="l1", n=2).automaton()
    for k in range(5):
        word = ([{"l1"}, set()] * k, [set()])
        assert at_most_2.accepts(*word) == (k <= 2)
        assert at_least_2.accepts(*word) == (k >= 2)
        assert exactly_2.accepts(*word) == (k == 2)


def test_pattern_labels_name_their_parameters():
    assert instantiate("check_and_deliver", station="A1").label == "check_and_deliver(A1, F)"
    assert instantiate("visit", locations=["a", "b"]).label == "visit([a, b])"


_SHAPES = ["{p}", "G {p}", "F {p}", "G F {p}", "{p} U {q}", "{p} W {q}", "G ({p} -> F {q})",
           "G ({p} -> X {q})", "G ({p} <-> X {q})", "G ({p} -> G {q})", "G ({p} -> {q} W {r})",
           "G ({p} -> X ({q} U {r}))", "G ({p} -> X ({q} W {r}))", "F ({p} & F ({q} & F {r}))",
           "G F ({p} & F {q})"]
_PROPS = st.sampled_from(["a", "!a", "b", "(a & !c)", "(b | c)", "true"])


@st.composite
def shaped(draw):
    from skillweave.coordinator.ltl import parse

    parts = draw(st.lists(st.sampled_from(_SHAPES), min_size=1, max_size=3))
    text = " & ".join("(" + s.format(p=draw(_PROPS), q=draw(_PROPS), r=draw(_PROPS)) + ")"
                      for s in parts)
    return parse(text)


@settings(max_examples=400, deadline=None)
@given(shaped(), lassos(prefix=4, cycle=4))
def test_recognized_formulas_get_deterministic_automata(f, word):
    from skillweave.coordinator.blocks import recognize

    aut = recognize(f)
    assert aut is not None and aut.is_deterministic, str(f)
    assert aut.accepts(*word) == holds(f, *word), (str(f), word)


def test_other_formulas_are_not_recognized():
    from skillweave.coordinator.blocks import recognize
    from skillweave.coordinator.ltl import parse

    for text in ["F G a", "G (a -> F G b)", "X a", "G F a | G F b", "(a U b) U c"]:
        assert recognize(parse(text)) is None
