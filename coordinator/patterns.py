"""The mission pattern catalog: parametrized LTL templates with deterministic automata.

The 22 patterns of Menghi et al. ("Specification patterns for robotic missions", IEEE
TSE 2019) and the paper's "check and deliver", "check supplies" and "assembly" patterns.
Each pattern gives its formula and, built from the same structure, a deterministic
Büchi automaton (see ``blocks.py``): its blocks are kept as calls until the automaton is
needed, so that ``shapes.py`` can build it once per shape. docs/patterns.md lists the
templates and sources.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from functools import partial
from typing import Any, Callable

from skillweave.coordinator import blocks
from skillweave.coordinator.automata import Automaton
from skillweave.coordinator.ltl import (And, Formula, Iff, Implies, LTLSyntaxError, Not,
                                        Or, F, G, U, W, X, is_propositional, parse, prop, props)
from skillweave.coordinator.shapes import Shapes, built
from skillweave.errors import InputError

__all__ = ["Param", "PatternSpec", "Pattern", "PatternError", "catalog", "instantiate"]

REQUIRED = object()
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class Param:
    """One pattern parameter. Kinds: ``name`` (a station, target or supply name used to
    form proposition names), ``prop`` (a propositional formula, usually one proposition),
    ``props`` (a non-empty list of them), ``int`` (a count >= 1), ``bool``."""

    name: str
    kind: str
    default: Any = REQUIRED
    doc: str = ""

    @property
    def required(self) -> bool:
        return self.default is REQUIRED


@dataclass(frozen=True)
class PatternSpec:
    name: str
    params: tuple
    summary: str
    group: str
    build: Callable = field(repr=False, compare=False)


class PatternError(InputError, ValueError):
    """Bad parameters; ``problems`` holds ``(parameter or "", message)`` pairs."""

    def __init__(self, pattern: str, problems: list[tuple[str, str]]):
        self.pattern = pattern
        self.problems = problems
        super().__init__("; ".join(f"{p}: {m}" if p else m for p, m in problems))


class Pattern:
    """A pattern with its parameters bound: ``formula`` and a deterministic ``automaton()``."""

    def __init__(self, name: str, params: dict, formula: Formula, parts: list[partial]):
        self.name = name
        self.params = params
        self.formula = formula
        self._parts = parts
        self._aut: Automaton | None = None

    @property
    def propositions(self) -> frozenset[str]:
        return props(self.formula)

    def automaton(self, shapes: Shapes | None = None) -> Automaton:
        """Built from the blocks on first use; renamed from the template of its shape
        when ``shapes`` is given (the same automaton, see ``shapes.py``)."""
        if self._aut is None:
            self._aut = built(self._parts) if shapes is None else shapes.automaton(self._parts)
            self._parts = []
            label = self.label
            self._aut.names = [f"{label}:{n}" for n in self._aut.names]
        return self._aut

    @property
    def label(self) -> str:
        shown = ["[" + ", ".join(map(str, v)) + "]" if isinstance(v, (list, tuple)) else str(v)
                 for k, v in self.params.items()
                 if not isinstance(v, bool) and v is not None and k not in _OVERRIDES]
        return f"{self.name}({', '.join(shown)})"

    def __repr__(self) -> str:
        return f"Pattern({self.label})"


_REGISTRY: dict[str, PatternSpec] = {}
_OVERRIDES = {"at", "unknown", "ready", "delivered", "need", "need_unknown", "assembled"}


def _pattern(name: str, group: str, *params: Param):
    def wrap(fn):
        _REGISTRY[name] = PatternSpec(name, tuple(params), (fn.__doc__ or "").strip(), group, fn)
        return fn
    return wrap


def catalog() -> dict[str, PatternSpec]:
    """Every pattern by name, with its parameter specs."""
    return dict(_REGISTRY)


def instantiate(name: str, **params) -> Pattern:
    """Bind a pattern's parameters; raises :class:`PatternError` listing every problem."""
    spec = _REGISTRY.get(name)
    if spec is None:
        raise PatternError(name, [("", f"unknown pattern {name!r}; known: {', '.join(sorted(_REGISTRY))}")])
    problems: list[tuple[str, str]] = []
    known = {p.name for p in spec.params}
    for key in params:
        if key not in known:
            problems.append((key, f"unknown parameter of {name} (parameters: {', '.join(sorted(known))})"))
    values: dict[str, Any] = {}
    for p in spec.params:
        if p.name not in params or params[p.name] is None:
            if p.required:
                problems.append((p.name, f"missing required parameter ({p.doc or p.kind})"))
            else:
                values[p.name] = p.default
            continue
        try:
            values[p.name] = _convert(p, params[p.name])
        except ValueError as e:
            problems.append((p.name, str(e)))
    if problems:
        raise PatternError(name, problems)
    formula, parts = spec.build(**values)
    shown = {p.name: params.get(p.name, p.default) for p in spec.params}
    return Pattern(name, shown, formula, parts)


def _convert(p: Param, value: Any) -> Any:
    if p.kind == "bool":
        if not isinstance(value, bool):
            raise ValueError(f"expected true or false, got {value!r}")
        return value
    if p.kind == "int":
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f"expected a whole number >= 1, got {value!r}")
        return value
    if p.kind == "name":
        if not isinstance(value, str) or not _NAME.match(value):
            raise ValueError(f"expected a name of letters, digits and '_', got {value!r}")
        return value
    if p.kind == "prop":
        return _prop_formula(value)
    if p.kind == "props":
        if isinstance(value, str) or not isinstance(value, (list, tuple)) or not value:
            raise ValueError(f"expected a non-empty list of propositions, got {value!r}")
        out = []
        for i, v in enumerate(value):
            try:
                out.append(_prop_formula(v))
            except ValueError as e:
                raise ValueError(f"item {i}: {e}") from None
        return out
    raise AssertionError(p.kind)


def _prop_formula(value: Any) -> Formula:
    if not isinstance(value, str):
        raise ValueError(f"expected a proposition, got {value!r}")
    try:
        f = parse(value)
    except LTLSyntaxError as e:
        raise ValueError(f"not a propositional formula: {e}") from None
    if not is_propositional(f):
        raise ValueError(f"expected a propositional formula, got the temporal formula {value!r}")
    return f


def _prop_or(override: Formula | None, default: str) -> Formula:
    return override if override is not None else prop(default)


# ------------------------------------------------------------- the paper's patterns

@_pattern("check_and_deliver", "paper",
          Param("station", "name", doc="assembly station, e.g. A1"),
          Param("target", "name", "F", "final delivery location"),
          Param("literal", "bool", False, "the paper's [] ! form, which forbids repeated operation"),
          Param("at", "prop", None, "default at_<station>"),
          Param("unknown", "prop", None, "default <station>_unknown"),
          Param("ready", "prop", None, "default <station>_ready"),
          Param("delivered", "prop", None, "default delivered_<target>_<station>"))
def _check_and_deliver(station, target, literal, at, unknown, ready, delivered):
    """Repeatedly learn a station's status; a ready product is delivered to the target."""
    at = _prop_or(at, f"at_{station}")
    u = _prop_or(unknown, f"{station}_unknown")
    r = _prop_or(ready, f"{station}_ready")
    d = _prop_or(delivered, f"delivered_{target}_{station}")
    seen_ready = And(at, Not(u), r)
    seen_busy = And(at, Not(u), Not(r))
    live = G(F(And(at, Not(u), Implies(r, F(d)))))
    parts = [partial(blocks.recurrent_response, seen_busy, seen_ready, d)]
    if literal:
        formula = And(live, G(Implies(seen_ready, G(Not(And(at, Not(r), Not(u)))))),
                      G(Implies(seen_busy, G(Not(And(at, r))))))
        parts += [partial(blocks.always_after, seen_ready, Not(seen_busy)),
                  partial(blocks.always_after, seen_busy, Not(And(at, r)))]
    else:
        formula = And(live, G(Implies(seen_ready, W(Not(seen_busy), d))),
                      G(Implies(seen_busy, W(Not(seen_ready), u))))
        parts += [partial(blocks.guarded_weak_until, seen_ready, Not(seen_busy), d),
                  partial(blocks.guarded_weak_until, seen_busy, Not(seen_ready), u)]
    return formula, parts


@_pattern("check_supplies", "paper",
          Param("station", "name", doc="assembly station, e.g. A1"),
          Param("supply", "name", doc="supply type, e.g. s1"),
          Param("literal", "bool", False, "the paper's [] ! form, which forbids repeated operation"),
          Param("at", "prop", None, "default at_<station>"),
          Param("need", "prop", None, "default need_<supply>"),
          Param("need_unknown", "prop", None, "default need_unknown"),
          Param("delivered", "prop", None, "default delivered_<station>_<supply>"))
def _check_supplies(station, supply, literal, at, need, need_unknown, delivered):
    """Repeatedly learn the worker's need; a needed supply is delivered to the station."""
    at = _prop_or(at, f"at_{station}")
    n = _prop_or(need, f"need_{supply}")
    nu = _prop_or(need_unknown, "need_unknown")
    d = _prop_or(delivered, f"delivered_{station}_{supply}")
    seen_need = And(at, Not(nu), n)
    seen_none = And(at, Not(nu), Not(n))
    live = G(F(And(at, Not(nu), Implies(n, F(d)))))
    parts = [partial(blocks.recurrent_response, seen_none, seen_need, d)]
    if literal:
        formula = And(live, G(Implies(seen_need, G(Not(seen_none)))))
        parts.append(partial(blocks.always_after, seen_need, Not(seen_none)))
    else:
        formula = And(live, G(Implies(seen_need, W(Not(seen_none), d))))
        parts.append(partial(blocks.guarded_weak_until, seen_need, Not(seen_none), d))
    return formula, parts


@_pattern("assembly", "paper",
          Param("station", "name", doc="assembly station, e.g. A1"),
          Param("need_constraint", "bool", True, "the need stays unknown until assembled"),
          Param("assembled", "prop", None, "default assembled_<station>"),
          Param("need_unknown", "prop", None, "default need_unknown"))
def _assembly(station, need_constraint, assembled, need_unknown):
    """Repeatedly complete the assembly routine; the need is unknown before it is done."""
    a = _prop_or(assembled, f"assembled_{station}")
    nu = _prop_or(need_unknown, "need_unknown")
    if not need_constraint:
        return G(F(a)), [partial(blocks.recurrence, a)]
    return (And(G(F(a)), G(Implies(Not(a), nu))),
            [partial(blocks.recurrence, a), partial(blocks.always, Or(a, nu))])


# -------------------------------------------------------------- the catalog (TSE 2019)

_L = Param("locations", "props", doc="location propositions l1..ln")


def chain(ls: list[Formula]) -> Formula:
    """F(l1 & F(l2 & ... F ln)), the sequenced-visit template."""
    out = ls[-1]
    for l in reversed(ls[:-1]):
        out = And(l, F(out))
    return F(out)


def _order(ls):
    return [U(Not(ls[i + 1]), ls[i]) for i in range(len(ls) - 1)], \
        [partial(blocks.until, Not(ls[i + 1]), ls[i]) for i in range(len(ls) - 1)]


@_pattern("visit", "core movement", _L)
def _visit(locations):
    """Visit every location, in any order."""
    return And(*(F(l) for l in locations)), [partial(blocks.eventually, l) for l in locations]


@_pattern("sequenced_visit", "core movement", _L)
def _sequenced_visit(locations):
    """Visit the locations in sequence (others may come in between)."""
    return chain(locations), [partial(blocks.sequence, locations)]


@_pattern("ordered_visit", "core movement", _L)
def _ordered_visit(locations):
    """Visit in sequence, and never a successor before its predecessor."""
    fs, bs = _order(locations)
    return And(chain(locations), *fs), [partial(blocks.sequence, locations)] + bs


def _strict_visit_parts(ls):
    fs = [U(Not(ls[i]), And(ls[i], X(U(Not(ls[i]), ls[i + 1])))) for i in range(len(ls) - 1)]
    bs = [partial(blocks.first_then, ls[i], ls[i + 1]) for i in range(len(ls) - 1)]
    return fs, bs


@_pattern("strict_ordered_visit", "core movement", _L)
def _strict_ordered_visit(locations):
    """Ordered visit where no location is visited twice before its successor."""
    fo, bo = _order(locations)
    fs, bs = _strict_visit_parts(locations)
    return And(chain(locations), *fo, *fs), [partial(blocks.sequence, locations)] + bo + bs


def _fair_parts(ls):
    n = len(ls)
    fs = [G(Implies(ls[i], X(W(Not(ls[i]), ls[(i + 1) % n])))) for i in range(n)]
    bs = [partial(blocks.trigger_until, ls[i], Not(ls[i]), ls[(i + 1) % n], weak=True)
          for i in range(n)]
    return fs, bs


@_pattern("fair_visit", "core movement", _L)
def _fair_visit(locations):
    """Visit every location; between two visits of one, its successor is visited."""
    fs, bs = _fair_parts(locations)
    return (And(*(F(l) for l in locations), *fs),
            [partial(blocks.eventually, l) for l in locations] + bs)


@_pattern("patrolling", "core movement", _L)
def _patrolling(locations):
    """Keep visiting every location, in any order."""
    return And(*(G(F(l)) for l in locations)), [partial(blocks.recurrence, l) for l in locations]


@_pattern("sequenced_patrolling", "core movement", _L)
def _sequenced_patrolling(locations):
    """Keep visiting the locations in sequence."""
    return G(chain(locations)), [partial(blocks.sequence, locations, repeat=True)]


def _cyclic_order(ls):
    n = len(ls)
    fs = [G(Implies(ls[(i + 1) % n], X(U(Not(ls[(i + 1) % n]), ls[i])))) for i in range(n)]
    bs = [partial(blocks.trigger_until, ls[(i + 1) % n], Not(ls[(i + 1) % n]), ls[i])
          for i in range(n)]
    return fs, bs


@_pattern("ordered_patrolling", "core movement", _L)
def _ordered_patrolling(locations):
    """Keep visiting in sequence; a successor never comes again before its predecessor."""
    fo, bo = _order(locations)
    fc, bc = _cyclic_order(locations)
    return (And(G(chain(locations)), *fo, *fc),
            [partial(blocks.sequence, locations, repeat=True)] + bo + bc)


@_pattern("strict_ordered_patrolling", "core movement", _L)
def _strict_ordered_patrolling(locations):
    """Ordered patrolling where no location is visited twice before its successor."""
    ls = locations
    fo, bo = _order(ls)
    fc, bc = _cyclic_order(ls)
    fs = [G(Implies(ls[i], X(U(Not(ls[i]), ls[i + 1])))) for i in range(len(ls) - 1)]
    bs = [partial(blocks.trigger_until, ls[i], Not(ls[i]), ls[i + 1]) for i in range(len(ls) - 1)]
    return (And(G(chain(ls)), *fo, *fc, *fs),
            [partial(blocks.sequence, ls, repeat=True)] + bo + bc + bs)


@_pattern("fair_patrolling", "core movement", _L)
def _fair_patrolling(locations):
    """Keep visiting every location; between two visits of one, its successor is visited."""
    fs, bs = _fair_parts(locations)
    return (And(*(G(F(l)) for l in locations), *fs),
            [partial(blocks.recurrence, l) for l in locations] + bs)


@_pattern("past_avoidance", "avoidance",
          Param("location", "prop", doc="location not to enter"),
          Param("condition", "prop", doc="condition that lifts the ban"))
def _past_avoidance(location, condition):
    """Do not enter the location until the condition holds."""
    return U(Not(location), condition), [partial(blocks.until, Not(location), condition)]


@_pattern("global_avoidance", "avoidance", Param("location", "prop", doc="location never to enter"))
def _global_avoidance(location):
    """Never enter the location."""
    return G(Not(location)), [partial(blocks.always, Not(location))]


@_pattern("future_avoidance", "avoidance",
          Param("condition", "prop", doc="trigger"),
          Param("location", "prop", doc="location to avoid once triggered"))
def _future_avoidance(condition, location):
    """Once the condition held, never enter the location."""
    return (G(Implies(condition, G(Not(location)))),
            [partial(blocks.always_after, condition, Not(location))])


def _times(l: Formula, n: int) -> Formula:
    out = l
    for _ in range(n - 1):
        out = And(l, X(F(out)))
    return F(out)


_N = Param("n", "int", doc="number of visits")


@_pattern("lower_restricted_avoidance", "avoidance", Param("location", "prop"), _N)
def _lower_restricted(location, n):
    """Enter the location at least n times."""
    return _times(location, n), [partial(blocks.at_least, location, n)]


@_pattern("upper_restricted_avoidance", "avoidance", Param("location", "prop"), _N)
def _upper_restricted(location, n):
    """Enter the location at most n times."""
    return Not(_times(location, n + 1)), [partial(blocks.fewer_than, location, n + 1)]


@_pattern("exact_restricted_avoidance", "avoidance", Param("location", "prop"), _N)
def _exact_restricted(location, n):
    """Enter the location exactly n times."""
    out = And(location, X(G(Not(location))))
    for _ in range(n - 1):
        out = And(location, X(U(Not(location), out)))
    return U(Not(location), out), [partial(blocks.exactly, location, n)]


_P1 = Param("trigger", "prop", doc="stimulus p1")
_P2 = Param("reaction", "prop", doc="counteraction p2")


@_pattern("instantaneous_reaction", "trigger", _P1, _P2)
def _instantaneous_reaction(trigger, reaction):
    """Whenever the trigger holds, the reaction holds at the same instant."""
    return G(Implies(trigger, reaction)), [partial(blocks.always, Implies(trigger, reaction))]


@_pattern("delayed_reaction", "trigger", _P1, _P2)
def _delayed_reaction(trigger, reaction):
    """Whenever the trigger holds, the reaction follows eventually."""
    return G(Implies(trigger, F(reaction))), [partial(blocks.response, trigger, reaction)]


@_pattern("prompt_reaction", "trigger", _P1, _P2)
def _prompt_reaction(trigger, reaction):
    """Whenever the trigger holds, the reaction holds at the next instant."""
    return G(Implies(trigger, X(reaction))), [partial(blocks.next_response, trigger, reaction)]


@_pattern("bound_reaction", "trigger", _P1, _P2)
def _bound_reaction(trigger, reaction):
    """The reaction holds exactly when the trigger holds."""
    return G(Iff(trigger, reaction)), [partial(blocks.always, Iff(trigger, reaction))]


@_pattern("bound_delay", "trigger", _P1, _P2)
def _bound_delay(trigger, reaction):
    """The reaction holds exactly one instant after each trigger, and only then."""
    return G(Iff(trigger, X(reaction))), [partial(blocks.next_iff, trigger, reaction)]


@_pattern("wait", "trigger",
          Param("location", "prop", doc="where to wait"),
          Param("condition", "prop", doc="what to wait for"))
def _wait(location, condition):
    """Stay in the location until the condition holds."""
    return U(location, condition), [partial(blocks.until, location, condition)]

