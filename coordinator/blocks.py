"""Small deterministic Büchi automata for the building blocks of pattern templates.

Each block takes propositional formulas as parameters and returns an explicit
:class:`~skillweave.coordinator.automata.Automaton` with one acceptance set. A pattern's
automaton is the (explicit, trimmed, degeneralized) intersection of its blocks, so it is
built from the pattern's structure, never by the general LTL translator.
"""

from __future__ import annotations

from skillweave.coordinator import guards
from skillweave.coordinator.buchi import Automaton
from skillweave.coordinator.combinators import intersect
from skillweave.coordinator.ltl import TRUE, And, Formula, Not, Or, is_propositional


def _aut(n: int, rows, accepting, names) -> Automaton:
    edges: dict[int, list] = {}
    for src, guard, dst in rows:
        dnf = guards.of_formula(guard)
        if dnf:
            edges.setdefault(src, []).append((dnf, dst))
    return Automaton(n, 0, edges, [accepting], names)


def always(p: Formula) -> Automaton:
    """G p"""
    return _aut(1, [(0, p, 0)], [0], ["ok"])


def eventually(p: Formula) -> Automaton:
    """F p"""
    return _aut(2, [(0, Not(p), 0), (0, p, 1), (1, TRUE, 1)], [1], ["wait", "done"])


def until(p: Formula, q: Formula, weak: bool = False) -> Automaton:
    """p U q (p W q with ``weak``)"""
    rows = [(0, And(p, Not(q)), 0), (0, q, 1), (1, TRUE, 1)]
    return _aut(2, rows, [0, 1] if weak else [1], ["wait", "done"])


def recurrence(p: Formula) -> Automaton:
    """G F p"""
    rows = [(s, Not(p), 0) for s in (0, 1)] + [(s, p, 1) for s in (0, 1)]
    return _aut(2, rows, [1], ["wait", "seen"])


def sequence(ps: list[Formula], repeat: bool = False) -> Automaton:
    """F(p1 & F(p2 & ... F pn)); with ``repeat`` G F(...) (each round restarts at p1).

    State i waits for p_{i+1}; one letter may advance several steps (greedily), which
    is exact because every later obligation is an eventuality."""
    n = len(ps)
    rows = []
    for i in range(n + 1):
        src = i
        start = 0 if (i == n and repeat) else i
        if i == n and not repeat:
            rows.append((n, TRUE, n))
            continue
        rows.append((src, Not(ps[start]), start))
        for j in range(start + 1, n + 1):
            need = And(*ps[start:j])
            rows.append((src, And(need, Not(ps[j])) if j < n else need, j))
    return _aut(n + 1, rows, [n], [f"s{i}" for i in range(n + 1)])


def first_then(a: Formula, b: Formula) -> Automaton:
    """!a U (a & X(!a U b)): the first a is followed by b before any second a."""
    rows = [(0, Not(a), 0), (0, a, 1), (1, b, 2), (1, And(Not(a), Not(b)), 1), (2, TRUE, 2)]
    return _aut(3, rows, [2], ["before", "after", "done"])


def response(p: Formula, q: Formula) -> Automaton:
    """G(p -> F q)"""
    rows = [(0, Or(Not(p), q), 0), (0, And(p, Not(q)), 1), (1, q, 0), (1, Not(q), 1)]
    return _aut(2, rows, [0], ["idle", "owed"])


def next_response(p: Formula, q: Formula) -> Automaton:
    """G(p -> X q)"""
    rows = [(0, Not(p), 0), (0, p, 1), (1, And(q, Not(p)), 0), (1, And(q, p), 1)]
    return _aut(2, rows, [0, 1], ["idle", "next"])


def trigger_until(a: Formula, b: Formula, c: Formula, weak: bool = False) -> Automaton:
    """G(a -> X(b U c)) (b W c with ``weak``). State 2 marks a discharge that at once
    re-triggered, so an obligation chain that keeps being met is accepting."""
    rows = [(0, Not(a), 0), (0, a, 1)]
    for s in (1, 2):
        rows += [(s, And(c, Not(a)), 0), (s, And(c, a), 2), (s, And(Not(c), b), 1)]
    return _aut(3, rows, [0, 1, 2] if weak else [0, 2], ["idle", "owed", "renewed"])


def guarded_weak_until(a: Formula, b: Formula, c: Formula) -> Automaton:
    """G(a -> (b W c)): once a holds, b must hold until c (c may never come)."""
    rows = [(0, Or(Not(a), c), 0), (0, And(a, Not(c), b), 1),
            (1, c, 0), (1, And(Not(c), b), 1)]
    return _aut(2, rows, [0, 1], ["free", "held"])


def always_after(a: Formula, b: Formula) -> Automaton:
    """G(a -> G b)"""
    rows = [(0, Not(a), 0), (0, And(a, b), 1), (1, b, 1)]
    return _aut(2, rows, [0, 1], ["free", "held"])


def recurrent_response(x: Formula, y: Formula, z: Formula) -> Automaton:
    """G F(x | (y & F z)): infinitely often x, or y answered by a later z."""
    rows = []
    for s in (0, 2):
        rows += [(s, Or(x, And(y, z)), 2), (s, And(Not(x), y, Not(z)), 1),
                 (s, And(Not(x), Not(y)), 0)]
    rows += [(1, Or(x, z), 2), (1, And(Not(x), Not(z)), 1)]
    return _aut(3, rows, [2], ["idle", "owed", "met"])


def next_iff(p: Formula, q: Formula) -> Automaton:
    """G(p <-> X q)"""
    rows = [(0, p, 1), (0, Not(p), 2)]
    for s, need in ((1, q), (2, Not(q))):
        rows += [(s, And(need, p), 1), (s, And(need, Not(p)), 2)]
    return _aut(3, rows, [0, 1, 2], ["start", "want", "forbid"])


def at_least(p: Formula, n: int) -> Automaton:
    """F(p & X F(p & ... X F p)) with n occurrences: p holds at n distinct instants."""
    rows = []
    for i in range(n):
        rows += [(i, Not(p), i), (i, p, i + 1)]
    rows.append((n, TRUE, n))
    return _aut(n + 1, rows, [n], [f"seen{i}" for i in range(n + 1)])


def fewer_than(p: Formula, n: int) -> Automaton:
    """!F(p & X F(p & ... X F p)) with n occurrences: p holds at fewer than n instants."""
    rows = []
    for i in range(n):
        rows.append((i, Not(p), i))
        if i + 1 < n:
            rows.append((i, p, i + 1))
    return _aut(n, rows, list(range(n)), [f"seen{i}" for i in range(n)])


def exactly(p: Formula, n: int) -> Automaton:
    """!p U (p & X(!p U (p & ... X G !p))) with n occurrences: p holds at exactly n instants."""
    rows = []
    for i in range(n):
        rows += [(i, Not(p), i), (i, p, i + 1)]
    rows.append((n, Not(p), n))
    return _aut(n + 1, rows, [n], [f"seen{i}" for i in range(n + 1)])


def initially(p: Formula) -> Automaton:
    """p (at the first instant)"""
    return _aut(2, [(0, p, 1), (1, TRUE, 1)], [1], ["start", "ok"])


def recognize(f: Formula) -> Automaton | None:
    """A deterministic automaton for formulas built, by conjunction, from the block
    shapes above (``G p``, ``F p``, ``G F p``, ``p U q``, ``p W q``, ``G(p -> F q)``,
    ``G(p -> X q)``, ``G(p <-> X q)``, ``G(p -> G q)``, ``G(p -> (q W r))``,
    ``G(p -> X(q U r))``, sequences ``F(p1 & F(p2 & ...))`` and their ``G F``), with
    propositional p, q, r; None for anything else."""
    parts = f.args if f.op == "&" else (f,)
    blocks_ = [_shape(p) for p in parts]
    if any(b is None for b in blocks_):
        return None
    return blocks_[0] if len(blocks_) == 1 else intersect(blocks_)


def _prop(f: Formula) -> bool:
    return is_propositional(f)


def _chain_of(f: Formula) -> list | None:
    """[p1, ..., pn] when f is F(p1 & F(p2 & ... F pn)), else None."""
    if f.op != "F":
        return None
    inner = f.args[0]
    if _prop(inner):
        return [inner]
    if inner.op == "&":
        heads = [x for x in inner.args if _prop(x)]
        tails = [x for x in inner.args if not _prop(x)]
        rest = _chain_of(tails[0]) if len(tails) == 1 and heads else None
        return [And(*heads)] + rest if rest else None
    return None


def _shape(f: Formula) -> Automaton | None:
    op, a = f.op, f.args
    if _prop(f):
        return initially(f)
    if op in ("U", "W") and _prop(a[0]) and _prop(a[1]):
        return until(a[0], a[1], weak=op == "W")
    if op == "F":
        chain = _chain_of(f)
        if chain:
            return eventually(chain[0]) if len(chain) == 1 else sequence(chain)
        return None
    if op != "G":
        return None
    g = a[0]
    if _prop(g):
        return always(g)
    if g.op == "F":
        chain = _chain_of(g)
        if chain:
            return recurrence(chain[0]) if len(chain) == 1 else sequence(chain, repeat=True)
        return None
    if g.op == "<->" and _prop(g.args[0]) and g.args[1].op == "X" and _prop(g.args[1].args[0]):
        return next_iff(g.args[0], g.args[1].args[0])
    if g.op != "->" or not _prop(g.args[0]):
        return None
    p, body = g.args
    b = body.args
    if body.op == "F" and _prop(b[0]):
        return response(p, b[0])
    if body.op == "G" and _prop(b[0]):
        return always_after(p, b[0])
    if body.op == "W" and _prop(b[0]) and _prop(b[1]):
        return guarded_weak_until(p, b[0], b[1])
    if body.op == "X" and _prop(b[0]):
        return next_response(p, b[0])
    if body.op == "X" and b[0].op in ("U", "W") and all(_prop(x) for x in b[0].args):
        return trigger_until(p, b[0].args[0], b[0].args[1], weak=b[0].op == "W")
    return None
