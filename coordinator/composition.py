"""Composition of patterns in a task spec: conjunction, disjunction, raw LTL.

An item is a mapping with exactly one of these keys:
``pattern`` (a catalog pattern with its parameters beside it), ``ltl`` (a formula),
``all`` / ``any`` (a list of items: conjunction / disjunction).
"""

from __future__ import annotations

from typing import Any

from skillweave.coordinator.ltl import And, LTLSyntaxError, Or, parse
from skillweave.coordinator.patterns import Pattern, PatternError, catalog, instantiate
from skillweave.userfiles import Problems

__all__ = ["compile_item", "TooLarge", "KINDS"]

KINDS = ("pattern", "ltl", "all", "any")


class TooLarge(Exception):
    """The general translator gave up: the automaton would exceed its state limit."""


def compile_item(entry: Any, path: tuple, problems: Problems):
    """``(label, formula, pattern or None)`` for one item, or None after reporting problems."""
    if not isinstance(entry, dict):
        problems.error(path, f"expected a mapping with one of: {', '.join(KINDS)}")
        return None
    kinds = [k for k in KINDS if k in entry]
    if len(kinds) != 1:
        what = "more than one of" if kinds else "one of"
        problems.error(path, f"an item needs exactly {what}: {', '.join(KINDS)}")
        return None
    kind = kinds[0]
    if kind == "pattern":
        return _pattern_item(entry, path, problems)
    extra = [k for k in entry if k != kind]
    for k in extra:
        problems.error(path + (k,), f"unknown key beside '{kind}'", key=True)
    if kind == "ltl":
        text = entry["ltl"]
        try:
            formula = parse(text)
        except LTLSyntaxError as e:
            problems.error(path + ("ltl",), f"LTL syntax error at column {e.column} of the formula: "
                                            f"{e.reason}")
            return None
        return (str(formula), formula, None) if not extra else None
    subs = entry[kind]
    if not isinstance(subs, list) or not subs:
        problems.error(path + (kind,), "expected a non-empty list of items")
        return None
    compiled = [compile_item(s, path + (kind, i), problems) for i, s in enumerate(subs)]
    if any(c is None for c in compiled) or extra:
        return None
    join, word = (And, " and ") if kind == "all" else (Or, " or ")
    label = "(" + word.join(c[0] for c in compiled) + ")"
    return label, join(*(c[1] for c in compiled)), None


def _pattern_item(entry: dict, path: tuple, problems: Problems):
    name = entry["pattern"]
    if not isinstance(name, str) or name not in catalog():
        known = ", ".join(sorted(catalog()))
        problems.error(path + ("pattern",), f"unknown pattern {name!r} (known: {known})")
        return None
    params = {k: v for k, v in entry.items() if k != "pattern"}
    try:
        pattern: Pattern = instantiate(name, **params)
    except PatternError as e:
        for param, message in e.problems:
            if param in params:
                problems.error(path + (param,), message, key=message.startswith("unknown parameter"))
            else:
                problems.error(path + ((param,) if param else ()), message)
        return None
    return pattern.label, pattern.formula, pattern
