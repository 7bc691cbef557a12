"""A pattern's automaton built once per *shape* and renamed for each instance.

A pattern's automaton is made from its blocks (calls of ``blocks`` functions with
propositional formulas), and how it is made depends on the propositions' names only
through which are equal and how they sort: DNF cubes are sorted by name, and that order
decides each BDD's variable order and so the DNF views. Blocks whose propositions are
replaced by placeholders that sort alike (``p0``, ``p1``, ... in the order of the
names) therefore give, renamed back, the automaton a fresh build gives, edge for edge
and DNF for DNF: a task of a thousand patterns of a few shapes builds a few automata.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import partial

from skillweave.coordinator.buchi import Automaton
from skillweave.coordinator.combinators import intersect
from skillweave.coordinator.ltl import Formula, rename
from skillweave.memo import Memo

__all__ = ["Shapes", "built"]

SHAPES_KEPT = 64  # template automata, each with its BDD manager (~80 KB)


def built(parts: Sequence[partial]) -> Automaton:
    """The automaton of a pattern's blocks: their intersection (a single block as it is)."""
    if len(parts) == 1:
        return parts[0]()
    return intersect([make() for make in parts])


class Shapes:
    """The automata of the shapes met so far, for the patterns of one task (bounded)."""

    def __init__(self, limit: int = SHAPES_KEPT):
        self._memo = Memo(limit)

    def automaton(self, parts: Sequence[partial]) -> Automaton:
        """The automaton of ``parts``: the template of their shape, renamed."""
        found: set = set()
        for part in parts:
            for x in (*part.args, *part.keywords.values()):
                _atoms(x, found)
        atoms = sorted(found)
        width = len(str(len(atoms)))
        to = {a: f"p{k:0{width}d}" for k, a in enumerate(atoms)}
        shape = tuple((part.func, tuple(_code(x, to) for x in part.args),
                       tuple(sorted((k, _code(x, to)) for k, x in part.keywords.items())))
                      for part in parts)
        template = self._memo.get(shape, lambda: built(
            [partial(part.func, *(_renamed(x, to) for x in part.args),
                     **{k: _renamed(x, to) for k, x in part.keywords.items()})
             for part in parts]))
        return template.renamed({p: a for a, p in to.items()}, template.names)

    def __len__(self) -> int:
        """How many shapes' templates are kept."""
        return len(self._memo)


def _atoms(x, out: set) -> None:
    """Add the propositions of a block argument to ``out``."""
    if isinstance(x, Formula):
        if x.op == "ap":
            out.add(x.name)
        for a in x.args:
            _atoms(a, out)
    elif isinstance(x, (list, tuple)):
        for f in x:
            _atoms(f, out)


def _code(x, to: dict):
    """A block argument as plain tuples, its propositions renamed: the shape's key (a
    formula's own hashing and comparing, in Python, cost more than building it)."""
    if isinstance(x, Formula):
        return to[x.name] if x.op == "ap" else (x.op, *(_code(a, to) for a in x.args))
    if isinstance(x, (list, tuple)):
        return (type(x), *(_code(f, to) for f in x))
    return x


def _renamed(x, to: dict):
    """A block argument with its propositions renamed."""
    if isinstance(x, Formula):
        return rename(x, to)
    if isinstance(x, (list, tuple)):
        return type(x)(rename(f, to) for f in x)
    return x
