"""Combinators of explicit automata: intersection (degeneralized), union, completion
and a first-letter restriction, from which the pattern catalogue composes tasks.
"""

from __future__ import annotations

import functools
import operator
from collections import deque
from collections.abc import Sequence

from skillweave.coordinator.buchi import Automaton, BuchiAutomaton
from skillweave.coordinator.product import Product, explicit

__all__ = ["intersect", "union", "complete", "starting_with"]


def intersect(parts: Sequence[BuchiAutomaton], names: Sequence[str] | None = None) -> Automaton:
    """The explicit, trimmed product of small automata, degeneralized to one set.

    Pattern templates are conjunctions of small building blocks; this turns them into
    one deterministic Büchi automaton (when the blocks are deterministic)."""
    prod = Product(parts)
    states, number, edges = explicit(prod)
    sets = [a for a in prod.acceptance
            if not all(q in a for q in states)]
    names = [prod.state_name(q) for q in states]
    if len(sets) <= 1:
        acc = [[number[q] for q in states if not sets or q in sets[0]]]
        return Automaton(len(states), 0, edges, acc, names, prod.space).trimmed().reduced()
    return _degeneralize(states, number, prod, sets, names).trimmed().reduced()


def _degeneralize(states, number, prod, sets, names) -> Automaton:
    """Counter construction: (q, j) waits for set j; visiting them all in turn accepts."""
    k = len(sets)

    def advance(q, j):
        j = 0 if j == k else j
        while j < k and q in sets[j]:
            j += 1
        return j

    start = (prod.initial, advance(prod.initial, 0))
    ids = {start: 0}
    order = [start]
    edges: dict[int, list] = {}
    queue = deque([start])
    while queue:
        q, j = queue.popleft()
        out = []
        for g, t in prod.guard_edges(q):
            node = (t, advance(t, j))
            if node not in ids:
                ids[node] = len(order)
                order.append(node)
                queue.append(node)
            out.append((g, ids[node]))
        edges[ids[(q, j)]] = out
    acc = [ids[n] for n in order if n[1] == k]
    return Automaton(len(order), 0, edges, [acc],
                     [f"{names[number[q]]}/{j}" for q, j in order], prod.space)


def complete(aut: Automaton) -> Automaton:
    """The same language with a rejecting sink taking every letter that had no edge."""
    n = len(aut.states)
    space = aut.space
    edges = {q: list(aut.guard_edges(q)) for q in aut.states}
    needs_sink = False
    for q in aut.states:
        rest = ~functools.reduce(operator.or_, (u for u, _ in edges[q]), space.false)
        if rest != space.false:
            edges[q].append((rest, n))
            needs_sink = True
    if not needs_sink:
        return aut
    edges[n] = [(space.true, n)]
    return Automaton(n + 1, aut.initial, edges, [set(s) for s in aut.acceptance],
                     [aut.state_name(q) for q in aut.states] + ["sink"], space)


def union(parts: Sequence[Automaton]) -> Automaton:
    """The disjunction of Büchi automata with one acceptance set each, as their product:
    a run is accepting when some component's set is visited infinitely often (exact,
    because every component is completed first and so always has a run). Deterministic
    parts give a deterministic result."""
    for a in parts:
        if len(a.acceptance) != 1:
            raise ValueError("union needs automata with one acceptance set each")
    prod = Product([complete(a) for a in parts])
    states, number, edges = explicit(prod)
    accepting = [number[q] for q in states if prod.accepting_marks(q)]
    return Automaton(len(states), 0, edges, [accepting],
                     [prod.state_name(q) for q in states], prod.space).trimmed().reduced()


def starting_with(aut: Automaton, guard: tuple) -> Automaton:
    """The words of ``aut`` whose first letter satisfies ``guard`` (a fresh initial state)."""
    n = len(aut.states)
    space = aut.space
    first = space.of_dnf(guard)
    edges = {q: list(aut.guard_edges(q)) for q in aut.states}
    edges[n] = [(u & first, t) for u, t in aut.guard_edges(aut.initial)]
    return Automaton(n + 1, n, edges, [set(s) for s in aut.acceptance],
                     [aut.state_name(q) for q in aut.states] + ["start"], space).trimmed()
