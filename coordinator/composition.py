"""Composition of patterns in a task spec: Boolean and PROMISE-style operators.

An item is a mapping with exactly one of these keys (docs/specification.md):

- ``pattern``: a catalog pattern, its parameters beside the key;
- ``ltl``: any LTL formula (translated by the general translator);
- ``all`` / ``parallel``: every item holds (conjunction);
- ``any`` / ``fallback``: at least one item holds (disjunction);
- ``sequence``: goals (propositional formulas) reached one after the other;
  ``repeat: true`` keeps doing the sequence;
- ``condition``: ``{if: c, then: item, else: item}`` decided by the first letter;
- ``event_handler``: ``{event: e, handler: item, default: item}``: the default task
  holds, and whenever ``e`` occurs the handler task holds from that instant.

Items built only from patterns, goals and Boolean operators keep a deterministic
automaton (products and unions of the patterns' automata). ``ltl`` and
``event_handler`` items get one too when their formula is a conjunction of block
shapes (``blocks.recognize``: ``G F p``, ``G(p -> F q)``, ...); anything else goes
through the general translator.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from typing import Any, Callable

from skillweave.coordinator import blocks, guards
from skillweave.coordinator.automata import Automaton, intersect, starting_with, translate, union
from skillweave.coordinator.ltl import (TRUE, And, Formula, Implies, LTLSyntaxError, Not, Or, G,
                                        is_propositional, parse)
from skillweave.coordinator.patterns import PatternError, chain, catalog, instantiate
from skillweave.coordinator.shapes import Shapes
from skillweave.userfiles import Problems, unknown_key

__all__ = ["Compiled", "compile_item", "KINDS"]

KINDS = ("pattern", "ltl", "all", "parallel", "any", "fallback", "sequence", "condition",
         "event_handler")


@dataclass
class Compiled:
    """One compiled item: a label for messages, its formula and how to build its automaton."""

    label: str
    formula: Formula
    build: Callable[[], Automaton]
    pattern: Any = None


def compile_item(entry: Any, path: tuple, problems: Problems,
                 shapes: Shapes | None = None) -> Compiled | None:
    """Compile one item, or report its problems and return None; its patterns'
    automata come from ``shapes`` when given (one per shape, renamed)."""
    if not isinstance(entry, dict):
        problems.error(path, f"expected a mapping with one of: {', '.join(KINDS)}")
        return None
    if "pattern" in entry:  # its parameters sit beside it and may share an operator's name
        return _pattern_item(entry, path, problems, shapes)
    kinds = [k for k in KINDS if k in entry]
    if len(kinds) != 1:
        what = "only one" if kinds else "one"
        problems.error(path, f"an item needs {what} of: {', '.join(KINDS)}")
        return None
    kind = kinds[0]
    allowed = {kind, "repeat"} if kind == "sequence" else {kind}
    bad_keys = [k for k in entry if k not in allowed]
    for k in bad_keys:
        problems.error(path + (k,), f"unknown key beside '{kind}'", key=True)
    result = _COMPILERS[kind](entry, path, problems, shapes)
    return None if bad_keys else result


def _pattern_item(entry: dict, path: tuple, problems: Problems,
                  shapes: Shapes | None) -> Compiled | None:
    name = entry["pattern"]
    if not isinstance(name, str) or name not in catalog():
        known = ", ".join(sorted(catalog()))
        problems.error(path + ("pattern",), f"unknown pattern {name!r} (known: {known})")
        return None
    params = {k: v for k, v in entry.items() if k != "pattern"}
    try:
        pattern = instantiate(name, **params)
    except PatternError as e:
        for param, message in e.problems:
            problems.error(path + ((param,) if param else ()), message,
                           key=message.startswith("unknown parameter"))
        return None
    return Compiled(pattern.label, pattern.formula, partial(pattern.automaton, shapes), pattern)


def _ltl_item(entry, path, problems, shapes):
    text = entry["ltl"]
    try:
        formula = parse(text)
    except LTLSyntaxError as e:
        problems.error(path + ("ltl",), f"LTL syntax error at column {e.column} of the formula: "
                                        f"{e.reason}")
        return None
    return Compiled(str(formula), formula, lambda: blocks.recognize(formula) or translate(formula))


def _sub_items(entry, kind, path, problems, shapes, least=1):
    subs = entry[kind]
    if not isinstance(subs, list) or len(subs) < least:
        problems.error(path + (kind,), f"expected a list of at least {least} item(s)")
        return None
    compiled = [compile_item(s, path + (kind, i), problems, shapes) for i, s in enumerate(subs)]
    return None if any(c is None for c in compiled) else compiled


def _junction(kind):
    conj = kind in ("all", "parallel")

    def compile_(entry, path, problems, shapes):
        items = _sub_items(entry, kind, path, problems, shapes)
        if items is None:
            return None
        word = " and " if conj else " or "
        label = "(" + word.join(c.label for c in items) + ")"
        formula = (And if conj else Or)(*(c.formula for c in items))

        def build():
            parts = [c.build() for c in items]
            if len(parts) == 1:
                return parts[0]
            return intersect(parts) if conj else union([_one_set(p) for p in parts])
        return Compiled(label, formula, build)
    return compile_


def _one_set(aut: Automaton) -> Automaton:
    return aut if len(aut.acceptance) == 1 else intersect([aut])


def _goal(value, path, problems) -> Formula | None:
    if not isinstance(value, str):
        problems.error(path, "expected a goal: a propositional formula such as at_S1")
        return None
    try:
        f = parse(value)
    except LTLSyntaxError as e:
        problems.error(path, f"LTL syntax error at column {e.column} of the goal: {e.reason}")
        return None
    if not is_propositional(f):
        problems.error(path, f"a goal must be propositional (no temporal operator), got {value!r}")
        return None
    return f


def _sequence_item(entry, path, problems, shapes):
    steps = entry["sequence"]
    repeat = entry.get("repeat", False)
    if not isinstance(repeat, bool):
        problems.error(path + ("repeat",), "expected true or false")
        return None
    if not isinstance(steps, list) or not steps:
        problems.error(path + ("sequence",), "expected a non-empty list of goals")
        return None
    goals = [_goal(s, path + ("sequence", i), problems) for i, s in enumerate(steps)]
    if any(g is None for g in goals):
        return None
    formula = G(chain(goals)) if repeat else chain(goals)
    label = ("repeat " if repeat else "") + "sequence(" + ", ".join(map(str, goals)) + ")"
    return Compiled(label, formula, lambda: blocks.sequence(goals, repeat=repeat))


def _mapping(entry, kind, path, problems, required, optional=()):
    """The operator's mapping, after reporting unknown keys; None if it cannot be read."""
    body = entry[kind]
    if not isinstance(body, dict):
        problems.error(path + (kind,), f"expected a mapping with {', '.join(required)}")
        return None
    for k in body:
        if k not in required and k not in optional:
            problems.error(path + (kind, k), unknown_key(k, required + optional),
                           key=True)
    missing = [k for k in required if k not in body]
    for k in missing:
        problems.error(path + (kind,), f"missing key '{k}'")
    return None if missing else body


def _condition_item(entry, path, problems, shapes):
    before = len(problems)
    body = _mapping(entry, "condition", path, problems, ("if", "then"), ("else",))
    if body is None:
        return None
    base = path + ("condition",)
    cond = _goal(body["if"], base + ("if",), problems)
    then = compile_item(body["then"], base + ("then",), problems, shapes)
    other = (compile_item(body["else"], base + ("else",), problems, shapes)
             if "else" in body else None)
    if len(problems) > before:
        return None
    formula = And(Implies(cond, then.formula), Implies(Not(cond), other.formula if other else TRUE))
    label = f"if {cond} then {then.label}" + (f" else {other.label}" if other else "")
    dnf = guards.of_formula(cond)

    def build():
        branches = [starting_with(_one_set(then.build()), dnf)]
        otherwise = _one_set(other.build()) if other else blocks.always(TRUE)
        branches.append(starting_with(otherwise, guards.dnf_not(dnf)))
        return union(branches)
    return Compiled(label, formula, build)


def _event_item(entry, path, problems, shapes):
    before = len(problems)
    body = _mapping(entry, "event_handler", path, problems, ("event", "handler"), ("default",))
    if body is None:
        return None
    base = path + ("event_handler",)
    event = _goal(body["event"], base + ("event",), problems)
    handler = compile_item(body["handler"], base + ("handler",), problems, shapes)
    default = (compile_item(body["default"], base + ("default",), problems, shapes)
               if "default" in body else None)
    if len(problems) > before:
        return None
    formula = G(Implies(event, handler.formula))
    if default is not None:
        formula = And(default.formula, formula)
    label = f"on {event} do {handler.label}" + (f" else {default.label}" if default else "")
    return Compiled(label, formula, lambda: blocks.recognize(formula) or translate(formula))


_COMPILERS = {
    "ltl": _ltl_item,
    "all": _junction("all"), "parallel": _junction("parallel"),
    "any": _junction("any"), "fallback": _junction("fallback"),
    "sequence": _sequence_item,
    "condition": _condition_item,
    "event_handler": _event_item,
}
