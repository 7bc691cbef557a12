"""Feasibility of a task for a team, decided before anything runs.

The paper's auctions only look as far ahead as one allocation, so they never notice
that a task cannot be done (section 8.2). We check it once: every proposition that
no robot of the team can make true is false forever; the task is feasible iff the
automaton restricted that way still has an accepting lasso. When it has none, the
error names the patterns whose conjunction became empty and the propositions they
miss.
"""

from __future__ import annotations

from skillweave.coordinator import guards
from skillweave.coordinator.automata import Automaton, Product
from skillweave.errors import InputError


class TaskInfeasible(InputError, ValueError):
    """The team cannot fulfil the task; ``str`` is one line per offending pattern."""


def restrict(aut: Automaton, producible: frozenset) -> Automaton:
    """``aut`` with every proposition outside ``producible`` fixed to false."""
    edges = {}
    for q in aut.states:
        out = []
        for g, t in aut.edges(q):
            g2 = guards.simplify([tuple(l for l in c if l[0] in producible) for c in g
                                  if all(l[0] in producible or not l[1] for l in c)])
            if g2:
                out.append((g2, t))
        edges[q] = out
    return Automaton(len(aut.states), aut.initial, edges, [set(s) for s in aut.acceptance],
                     [aut.state_name(q) for q in aut.states])


def problems(product: Product, producible: frozenset) -> list[tuple[int, str]]:
    """``(component, message)`` for every pattern the team (making ``producible`` true) cannot do."""
    restricted = Product([restrict(c, producible) for c in product.components], product.labels)
    found = []
    for members in restricted.empty_clusters():
        for i in members:
            missing = sorted(product.components[i].props - producible)
            if missing:
                found.append((i, f"pattern {product.labels[i]} needs "
                              + ", ".join(f"proposition {p}" for p in missing)
                              + ", which no robot of the team can make true"))
        if not any(product.components[i].props - producible for i in members):
            names = ", ".join(product.labels[i] for i in members)
            found.append((min(members), f"the patterns {names} contradict each other"))
    return found


def check(product: Product, producible: frozenset) -> None:
    """Raise `TaskInfeasible` unless the team (making ``producible`` true) can do the task."""
    found = problems(product, producible)
    if found:
        raise TaskInfeasible("\n".join(message for _, message in found))
