"""A small, safe expression language for decisions, preconditions and labels.

    expr   := or
    or     := and ("or" and)*
    and    := not ("and" not)*
    not    := "not" not | cmp
    cmp    := value (("==" | "!=" | "<" | "<=" | ">" | ">=") value
                     | ["not"] "in" (list | NAME))?
    value  := NUMBER | STRING | NAME | true | false | none | list | "(" expr ")"
    list   := "[" [value ("," value)*] "]"

Names are looked up in a dict of values. Nothing is evaluated by Python: the text is
parsed by hand into closures, so an expression in a user file can never run code.
"""

from __future__ import annotations

import operator
import re
from typing import Any, Callable, Mapping

from skillweave.errors import InputError

__all__ = ["Expression", "ExpressionError", "compile_expression"]


class ExpressionError(InputError, ValueError):
    """A syntax or evaluation error; ``offset`` is the 0-based position in the text (syntax only)."""

    def __init__(self, message: str, text: str = "", offset: int | None = None):
        where = f" at character {offset + 1}" if offset is not None else ""
        super().__init__(f"{message}{where} in {text!r}" if text else message)
        self.message = message
        self.text = text
        self.offset = offset


_TOKEN = re.compile(r"""
    (?P<ws>\s+)
  | (?P<num>-?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?)
  | (?P<str>"(?:[^"\\]|\\.)*"|'(?:[^'\\]|\\.)*')
  | (?P<name>[A-Za-z_][A-Za-z0-9_]*)
  | (?P<op>==|!=|<=|>=|<|>|\(|\)|\[|\]|,)
""", re.VERBOSE)

_KEYWORDS = {"and", "or", "not", "in", "true", "false", "none", "True", "False", "None"}
_CONSTANTS = {"true": True, "True": True, "false": False, "False": False, "none": None, "None": None}
_COMPARE: dict[str, Callable[[Any, Any], bool]] = {
    "==": operator.eq, "!=": operator.ne, "<": operator.lt,
    "<=": operator.le, ">": operator.gt, ">=": operator.ge,
}

Values = Mapping[str, Any]
Node = Callable[[Values], Any]


class Expression:
    """A compiled expression: ``names`` it reads, ``evaluate(values)`` its value."""

    __slots__ = ("text", "names", "_fn")

    def __init__(self, text: str, names: frozenset[str], fn: Node):
        self.text = text
        self.names = names
        self._fn = fn

    def evaluate(self, values: Values) -> Any:
        try:
            return self._fn(values)
        except KeyError as e:
            raise ExpressionError(f"unknown name {e.args[0]!r} in {self.text!r}") from None
        except TypeError:
            raise ExpressionError(f"values of incompatible types compared in {self.text!r}") from None

    def __call__(self, values: Values) -> Any:
        return self.evaluate(values)

    def __repr__(self) -> str:
        return f"Expression({self.text!r})"


def compile_expression(text: str) -> Expression:
    """Parse ``text``; a syntax error raises :class:`ExpressionError` with its offset."""
    if not isinstance(text, str):
        if isinstance(text, bool):
            value = text
            return Expression(str(text).lower(), frozenset(), lambda v: value)
        raise ExpressionError(f"an expression must be a string, got {type(text).__name__}")
    parser = _Parser(text)
    fn = parser.parse()
    return Expression(text, frozenset(parser.names), fn)


class _Parser:
    def __init__(self, text: str):
        self.text = text
        self.tokens: list[tuple[str, str, int]] = []
        self.names: set[str] = set()
        pos = 0
        while pos < len(text):
            m = _TOKEN.match(text, pos)
            if not m:
                raise ExpressionError(f"unexpected character {text[pos]!r}", text, pos)
            kind = m.lastgroup
            if kind != "ws":
                value = m.group()
                if kind == "name" and value in _KEYWORDS:
                    kind = "kw"
                self.tokens.append((kind, value, pos))
            pos = m.end()
        self.tokens.append(("end", "", len(text)))
        self.i = 0

    # -- helpers
    def peek(self) -> tuple[str, str, int]:
        return self.tokens[self.i]

    def take(self) -> tuple[str, str, int]:
        tok = self.tokens[self.i]
        self.i += 1
        return tok

    def at(self, value: str) -> bool:
        kind, v, _ = self.tokens[self.i]
        return v == value and kind in ("op", "kw")

    def expect(self, value: str) -> None:
        if not self.at(value):
            self.fail(f"expected {value!r}")
        self.i += 1

    def fail(self, message: str):
        kind, value, pos = self.peek()
        found = "end of expression" if kind == "end" else repr(value)
        raise ExpressionError(f"{message}, found {found}", self.text, pos)

    # -- grammar
    def parse(self) -> Node:
        if self.peek()[0] == "end":
            self.fail("expected an expression")
        node = self.disjunction()
        if self.peek()[0] != "end":
            self.fail("expected an operator or the end")
        return node

    def disjunction(self) -> Node:
        parts = [self.conjunction()]
        while self.at("or"):
            self.take()
            parts.append(self.conjunction())
        if len(parts) == 1:
            return parts[0]
        return lambda v: any(p(v) for p in parts)

    def conjunction(self) -> Node:
        parts = [self.negation()]
        while self.at("and"):
            self.take()
            parts.append(self.negation())
        if len(parts) == 1:
            return parts[0]
        return lambda v: all(p(v) for p in parts)

    def negation(self) -> Node:
        if self.at("not"):
            self.take()
            inner = self.negation()
            return lambda v: not inner(v)
        return self.comparison()

    def comparison(self) -> Node:
        left = self.value()
        kind, op, _ = self.peek()
        if kind == "op" and op in _COMPARE:
            self.take()
            right = self.value()
            cmp = _COMPARE[op]
            return lambda v: cmp(left(v), right(v))
        negate = False
        if self.at("not") and self.tokens[self.i + 1][1] == "in":
            self.take()
            negate = True
        if self.at("in"):
            self.take()
            if self.at("["):
                right = self.list_literal()
            elif self.peek()[0] == "name":
                right = self.value()
            else:
                self.fail("expected a list or a name after 'in'")
            if negate:
                return lambda v: left(v) not in right(v)
            return lambda v: left(v) in right(v)
        return left

    def value(self) -> Node:
        kind, text, pos = self.peek()
        if kind == "num":
            self.take()
            number = float(text) if any(c in text for c in ".eE") else int(text)
            return lambda v: number
        if kind == "str":
            self.take()
            s = _unquote(text)
            return lambda v: s
        if kind == "name":
            self.take()
            self.names.add(text)
            return lambda v: v[text]
        if kind == "kw" and text in _CONSTANTS:
            self.take()
            const = _CONSTANTS[text]
            return lambda v: const
        if self.at("("):
            self.take()
            inner = self.disjunction()
            self.expect(")")
            return inner
        if self.at("["):
            return self.list_literal()
        self.fail("expected a value")

    def list_literal(self) -> Node:
        self.expect("[")
        items: list[Node] = []
        if not self.at("]"):
            items.append(self.value())
            while self.at(","):
                self.take()
                items.append(self.value())
        self.expect("]")
        return lambda v: [f(v) for f in items]


def _unquote(token: str) -> str:
    body = token[1:-1]
    return re.sub(r"\\(.)", lambda m: {"n": "\n", "t": "\t"}.get(m.group(1), m.group(1)), body)
