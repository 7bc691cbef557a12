"""Linear temporal logic: parsing, printing, negation normal form and simplification.

Formulas are immutable, hashable trees; conjunctions and disjunctions are n-ary and
flattened on construction, so ``parse(str(f)) == f`` for every formula. The grammar
lives in ``ltl.lark`` beside this module.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from importlib import resources

import lark

from skillweave.errors import InputError

__all__ = [
    "Formula", "LTLSyntaxError", "parse", "prop", "TRUE", "FALSE", "Not", "And", "Or",
    "Implies", "Iff", "X", "F", "G", "U", "R", "W", "M", "props", "nnf", "simplify",
    "to_spin", "is_propositional", "rename", "RESERVED",
]

RESERVED = frozenset({"true", "false", "X", "F", "G", "U", "R", "V", "W", "M"})

UNARY = ("!", "X", "F", "G")
BINARY_TEMPORAL = ("U", "R", "W", "M")
TEMPORAL = ("X", "F", "G") + BINARY_TEMPORAL

# binding strength: larger binds tighter
_PREC = {"<->": 1, "->": 2, "|": 3, "&": 4, "U": 5, "R": 5, "W": 5, "M": 5}


@dataclass(frozen=True)
class Formula:
    """One node: ``op`` is ``ap``, ``true``, ``false``, a unary or a binary operator."""

    op: str
    args: tuple = ()
    name: str = ""

    def __str__(self) -> str:
        return _show(self, _OURS)

    def __repr__(self) -> str:
        return f"parse({str(self)!r})"


TRUE = Formula("true")
FALSE = Formula("false")


def prop(name: str) -> Formula:
    if name in RESERVED:
        raise ValueError(f"{name!r} is an operator word and cannot name a proposition")
    return Formula("ap", (), name)


def Not(a: Formula) -> Formula:
    return Formula("!", (a,))


def _nary(op: str, items) -> Formula:
    flat: list[Formula] = []
    for f in items:
        flat.extend(f.args if f.op == op else (f,))
    if not flat:
        return TRUE if op == "&" else FALSE
    if len(flat) == 1:
        return flat[0]
    return Formula(op, tuple(flat))


def And(*items: Formula) -> Formula:
    return _nary("&", items)


def Or(*items: Formula) -> Formula:
    return _nary("|", items)


def Implies(a: Formula, b: Formula) -> Formula:
    return Formula("->", (a, b))


def Iff(a: Formula, b: Formula) -> Formula:
    return Formula("<->", (a, b))


def X(a: Formula) -> Formula:
    return Formula("X", (a,))


def F(a: Formula) -> Formula:
    return Formula("F", (a,))


def G(a: Formula) -> Formula:
    return Formula("G", (a,))


def U(a: Formula, b: Formula) -> Formula:
    return Formula("U", (a, b))


def R(a: Formula, b: Formula) -> Formula:
    return Formula("R", (a, b))


def W(a: Formula, b: Formula) -> Formula:
    return Formula("W", (a, b))


def M(a: Formula, b: Formula) -> Formula:
    return Formula("M", (a, b))


_BUILD = {"<->": Iff, "->": Implies, "|": Or, "&": And, "U": U, "R": R, "V": R, "W": W, "M": M}
_TOKEN_OP = {"IFF": "<->", "IMPL": "->", "OR": "|", "AND": "&"}
_UNARY_BUILD = {"!": Not, "~": Not, "X": X, "F": F, "<>": F, "G": G, "[]": G}


# --------------------------------------------------------------------------- parsing

class LTLSyntaxError(InputError, ValueError):
    """A formula that does not parse; ``str`` is one line with the column and what was expected."""

    def __init__(self, message: str, column: int, text: str):
        self.column = column
        self.text = text
        self.reason = message
        super().__init__(f"column {column}: {message}")


@functools.lru_cache(maxsize=1)
def _parser() -> lark.Lark:
    grammar = resources.files("skillweave.coordinator").joinpath("ltl.lark").read_text()
    return lark.Lark(grammar, parser="lalr", maybe_placeholders=False)


class _Build(lark.Transformer):
    def true(self, _):
        return TRUE

    def false(self, _):
        return FALSE

    def prop(self, items):
        token = items[0]
        if str(token) in RESERVED:
            raise _Reserved(token)
        return Formula("ap", (), str(token))

    def unary(self, items):
        op, arg = items
        return _UNARY_BUILD[str(op.children[0])](arg)

    def binary(self, items):
        left, op, right = items
        symbol = str(op.children[0]) if isinstance(op, lark.Tree) else _TOKEN_OP[op.type]
        return _BUILD[symbol](left, right)


class _Reserved(Exception):
    def __init__(self, token):
        self.token = token


_ATOM_TOKENS = {"PROP", "LPAR", "BANG", "TILDE", "X", "F", "G", "TRUE", "FALSE", "__ANON_0", "__ANON_1"}
_OPERATOR_TOKENS = {"IFF", "IMPL", "OR", "AND", "U", "R", "V", "W", "M"}


def _expected(names) -> str:
    names = set(names)
    parts = []
    if names & _ATOM_TOKENS:
        parts.append("a proposition, a constant, '(' or a unary operator")
    if names & _OPERATOR_TOKENS:
        parts.append("a binary operator")
    if "RPAR" in names:
        parts.append("')'")
    if "$END" in names:
        parts.append("end of input")
    return " or ".join(parts) or "something else"


def parse(text: str) -> Formula:
    """Parse our syntax (which includes Spin's); raises :class:`LTLSyntaxError`."""
    if not isinstance(text, str):
        raise LTLSyntaxError(f"a formula must be text, not {type(text).__name__}", 1, str(text))
    if not text.strip():
        raise LTLSyntaxError("the formula is empty", 1, text)
    try:
        return _Build().transform(_parser().parse(text))
    except lark.exceptions.UnexpectedCharacters as e:
        raise LTLSyntaxError(f"unexpected character {text[e.pos_in_stream]!r}; expected "
                             f"{_expected(e.allowed)}", e.column, text) from None
    except lark.exceptions.UnexpectedToken as e:
        if e.token.type == "$END":
            got, column = "end of input", len(text.rstrip()) + 1
        else:
            got, column = repr(str(e.token)), e.column
        expected = e.accepts or e.expected
        raise LTLSyntaxError(f"expected {_expected(expected)}, got {got}", column, text) from None
    except lark.exceptions.VisitError as e:
        if isinstance(e.orig_exc, _Reserved):
            tok = e.orig_exc.token
            raise LTLSyntaxError(f"{str(tok)!r} is an operator word and cannot name a proposition; "
                                 f"expected an operand", tok.column, text) from None
        raise


# -------------------------------------------------------------------------- printing

_OURS = {"!": "!", "&": " & ", "|": " | ", "->": " -> ", "<->": " <-> ",
         "X": "X ", "F": "F ", "G": "G ", "U": " U ", "R": " R ", "W": " W ", "M": " M "}
_SPIN = {"!": "!", "&": " && ", "|": " || ", "->": " -> ", "<->": " <-> ",
         "X": "X ", "F": "<>", "G": "[]", "U": " U ", "R": " V ", "W": " W "}


def _show(f: Formula, syntax: dict) -> str:
    op = f.op
    if op == "ap":
        return f.name
    if op in ("true", "false"):
        return op
    if op in UNARY:
        (a,) = f.args
        inner = _show(a, syntax)
        if a.op in _PREC:
            inner = f"({inner})"
        return syntax[op] + inner
    if op == "M" and "M" not in syntax:  # Spin has no strong release: a M b == b U (a & b)
        a, b = f.args
        return _show(U(b, And(a, b)), syntax)
    prec = _PREC[op]
    parts = []
    last = len(f.args) - 1
    for i, a in enumerate(f.args):
        s = _show(a, syntax)
        ap = _PREC.get(a.op)
        if ap is not None:
            right_assoc = op == "->" or op in BINARY_TEMPORAL
            if ap < prec or (ap == prec and not (right_assoc and i == last)
                             and not (op == "<->" and i == 0 and a.op == "<->")):
                s = f"({s})"
        parts.append(s)
    return syntax[op].join(parts)


def to_spin(f: Formula) -> str:
    """Spin / ltl2ba syntax (``[]``, ``<>``, ``&&``, ``V``) for interchange with other tools."""
    return _show(f, _SPIN)


# ------------------------------------------------------------------------ operations

def props(f: Formula) -> frozenset[str]:
    """The atomic propositions that occur in ``f``."""
    if f.op == "ap":
        return frozenset((f.name,))
    out: frozenset[str] = frozenset()
    for a in f.args:
        out |= props(a)
    return out


def rename(f: Formula, to) -> Formula:
    """``f`` with each proposition ``p`` that ``to`` maps replaced by ``to[p]``."""
    if f.op == "ap":
        return Formula("ap", (), to.get(f.name, f.name))
    if not f.args:
        return f
    return Formula(f.op, tuple(rename(a, to) for a in f.args))


def is_propositional(f: Formula) -> bool:
    return f.op not in TEMPORAL and all(is_propositional(a) for a in f.args)


_DUAL = {"&": "|", "|": "&", "U": "R", "R": "U", "W": "M", "M": "W", "F": "G", "G": "F", "X": "X"}


def nnf(f: Formula, negate: bool = False) -> Formula:
    """Negation normal form: negations only on propositions; ``->`` and ``<->`` expanded."""
    op = f.op
    if op == "ap":
        return Not(f) if negate else f
    if op == "true":
        return FALSE if negate else TRUE
    if op == "false":
        return TRUE if negate else FALSE
    if op == "!":
        return nnf(f.args[0], not negate)
    if op == "->":
        a, b = f.args
        return nnf(Or(Not(a), b), negate)
    if op == "<->":
        a, b = f.args
        if negate:
            return Or(And(nnf(a), nnf(b, True)), And(nnf(a, True), nnf(b)))
        return Or(And(nnf(a), nnf(b)), And(nnf(a, True), nnf(b, True)))
    new_op = _DUAL[op] if negate else op
    args = tuple(nnf(a, negate) for a in f.args)
    if new_op == "&":
        return And(*args)
    if new_op == "|":
        return Or(*args)
    return Formula(new_op, args)


def simplify(f: Formula) -> Formula:
    """Equivalence-preserving rewrites that keep automata small (bottom-up, to a fixpoint)."""
    while True:
        g = _simp(f)
        if g == f:
            return g
        f = g


def _simp(f: Formula) -> Formula:
    """One bottom-up pass: the arguments first, then the rewrites of ``f``'s operator."""
    if not f.args:
        return f
    return _REWRITES[f.op](f.op, tuple(_simp(a) for a in f.args))


def _simp_not(op: str, args: tuple) -> Formula:
    (a,) = args
    if a.op == "true":
        return FALSE
    if a.op == "false":
        return TRUE
    if a.op == "!":
        return a.args[0]
    return Not(a)


def _simp_junction(op: str, args: tuple) -> Formula:
    """``&`` and ``|``: flattened, units and repeats dropped, ``a`` beside ``!a`` the zero."""
    unit, zero = (TRUE, FALSE) if op == "&" else (FALSE, TRUE)
    seen: list[Formula] = []
    for a in _nary(op, args).args if len(args) > 1 else args:
        if a == zero or Not(a) in seen or (a.op == "!" and a.args[0] in seen):
            return zero
        if a != unit and a not in seen:
            seen.append(a)
    if op == "&":
        seen = _merge_temporal(seen, "G", And)
    else:
        seen = _merge_temporal(seen, "F", Or)
    return _nary(op, seen)


def _simp_implies(op: str, args: tuple) -> Formula:
    a, b = args
    if a.op == "true":
        return b
    if a.op == "false" or b.op == "true" or a == b:
        return TRUE
    if b.op == "false":
        return _simp(Not(a))
    return Implies(a, b)


def _simp_iff(op: str, args: tuple) -> Formula:
    a, b = args
    if a == b:
        return TRUE
    for x, y in ((a, b), (b, a)):
        if x.op == "true":
            return y
        if x.op == "false":
            return _simp(Not(y))
    return Iff(a, b)


def _simp_unary(op: str, args: tuple) -> Formula:
    """``X``, ``F``, ``G``: constants pass through, ``F F a == F a``, ``F G F a == G F a``..."""
    (a,) = args
    if a.op in ("true", "false"):
        return a
    if op in ("F", "G") and a.op == op:
        return a
    if op == "F" and a.op == "G" and a.args[0].op == "F":  # F G F a == G F a
        return a
    if op == "G" and a.op == "F" and a.args[0].op == "G":  # G F G a == F G a
        return a
    return Formula(op, (a,))


def _simp_until(op: str, args: tuple) -> Formula:
    a, b = args
    if b.op in ("true", "false") or a.op == "false" or a == b:
        return b
    if a.op == "true":
        return F(b)
    return Formula(op, (a, b))


def _simp_release(op: str, args: tuple) -> Formula:
    a, b = args
    if b.op in ("true", "false") or a.op == "true" or a == b:
        return b
    if a.op == "false":
        return G(b)
    return Formula(op, (a, b))


def _simp_weak_until(op: str, args: tuple) -> Formula:
    a, b = args
    if b.op == "true" or a.op == "true":
        return TRUE
    if a.op == "false" or a == b:
        return b
    if b.op == "false":
        return G(a)
    return Formula(op, (a, b))


def _simp_strong_release(op: str, args: tuple) -> Formula:
    a, b = args
    if b.op == "false" or a.op == "false":
        return FALSE
    if b.op == "true" and a.op != "true":
        return F(a)
    if a.op == "true" or a == b:
        return b
    return Formula(op, (a, b))


_REWRITES = {"!": _simp_not, "&": _simp_junction, "|": _simp_junction, "->": _simp_implies,
             "<->": _simp_iff, "X": _simp_unary, "F": _simp_unary, "G": _simp_unary,
             "U": _simp_until, "R": _simp_release, "W": _simp_weak_until, "M": _simp_strong_release}


def _merge_temporal(items: list[Formula], op: str, join) -> list[Formula]:
    """``G a & G b`` -> ``G (a & b)``; ``F a | F b`` -> ``F (a | b)`` (both distribute)."""
    inner = [a.args[0] for a in items if a.op == op]
    if len(inner) < 2:
        return items
    rest = [a for a in items if a.op != op]
    return rest + [Formula(op, (join(*inner),))]
