"""LTL syntax: parsing, printing, error messages, normal forms and simplification."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skillweave.coordinator.ltl import (FALSE, TRUE, And, F, G, LTLSyntaxError, Not, Or, U, X,
                                        is_propositional, nnf, parse, prop, props, simplify,
                                        to_spin)
from spec_lasso import holds
from spec_strategies import formulas, lassos

a, b, c = prop("a"), prop("b"), prop("c")


@pytest.mark.parametrize("text,expected", [
    ("a & b | c", Or(And(a, b), c)),
    ("a | b & c", Or(a, And(b, c))),
    ("a -> b -> c", parse("a -> (b -> c)")),
    ("a <-> b <-> c", parse("(a <-> b) <-> c")),
    ("a -> b <-> c", parse("(a -> b) <-> c")),
    ("a U b U c", U(a, U(b, c))),
    ("a U b & c", And(U(a, b), c)),
    ("!a U b", U(Not(a), b)),
    ("F G a", F(G(a))),
    ("X !a", X(Not(a))),
    ("[]<>a && b || c", Or(And(G(F(a)), b), c)),
    ("~a => b <=> c", parse("(!a -> b) <-> c")),
    ("a V b", parse("a R b")),
    ("true & false", And(TRUE, FALSE)),
    ("Fa", prop("Fa")),
    ("F(a)", F(a)),
    ("at_A1 & A1_ready", And(prop("at_A1"), prop("A1_ready"))),
])
def test_precedence_and_synonyms(text, expected):
    assert parse(text) == expected


@pytest.mark.parametrize("text,column,fragment", [
    ("", 1, "empty"),
    ("a &", 4, "got end of input"),
    ("(a", 3, "')'"),
    ("a & & b", 5, "got '&'"),
    ("a # b", 3, "unexpected character '#'"),
    ("a b", 3, "got 'b'"),
    ("F(a))", 5, "got ')'"),
    ("U", 1, "operator word"),
    ("a U G", 6, "got end of input"),
    ("X", 2, "expected a proposition"),
])
def test_syntax_errors_are_one_line_with_column(text, column, fragment):
    with pytest.raises(LTLSyntaxError) as info:
        parse(text)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"column {column}:")
    assert fragment in message and info.value.column == column


def test_reserved_words_cannot_name_propositions():
    with pytest.raises(ValueError):
        prop("G")
    assert props(parse("Ga & Xb")) == {"Ga", "Xb"}


@settings(max_examples=400, deadline=None)
@given(formulas())
def test_printing_round_trips(f):
    assert parse(str(f)) == f
    assert hash(parse(str(f))) == hash(f)


@settings(max_examples=300, deadline=None)
@given(formulas(), lassos())
def test_spin_syntax_means_the_same(f, word):
    assert holds(parse(to_spin(f)), *word) == holds(f, *word)
    assert "&&" in to_spin(And(a, b)) and "[]" in to_spin(G(a)) and "<>" in to_spin(F(a))


@settings(max_examples=400, deadline=None)
@given(formulas(), lassos())
def test_nnf_and_simplify_preserve_meaning(f, word):
    n = nnf(f)
    assert all(x.op == "ap" for x in _negated(n))
    assert not _has(n, ("->", "<->"))
    assert holds(n, *word) == holds(f, *word)
    assert holds(simplify(f), *word) == holds(f, *word)


def _negated(f):
    if f.op == "!":
        yield f.args[0]
    for x in f.args:
        yield from _negated(x)


def _has(f, ops):
    return f.op in ops or any(_has(x, ops) for x in f.args)


def test_simplifications_shrink():
    assert simplify(parse("G G a & true")) == G(a)
    assert simplify(parse("F F a | false")) == F(a)
    assert simplify(parse("a & !a")) == FALSE
    assert simplify(parse("true U b")) == F(b)
    assert simplify(parse("G a & G b")) == G(And(a, b))
    assert simplify(parse("a W false")) == G(a)
    assert simplify(parse("F G F a")) == G(F(a))


def test_props_and_propositional():
    f = parse("G (at_A1 -> F delivered_F_A1) & !x")
    assert props(f) == {"at_A1", "delivered_F_A1", "x"}
    assert is_propositional(parse("a & (b | !c)")) and not is_propositional(f)


@given(st.text(max_size=12))
def test_arbitrary_text_parses_or_fails_cleanly(text):
    try:
        parse(text)
    except LTLSyntaxError as e:
        assert "\n" not in str(e)
