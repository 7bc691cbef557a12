"""Graph algorithms over automata given by a successor function: strongly connected
components, reachability with a size limit, liveness (an accepting cycle is reachable)
and distances. They know nothing of guards: ``succ(q)`` lists targets and ``edges(q)``
``(guard, target)`` pairs, so explicit automata and lazy products share them.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Sequence

from skillweave.errors import RunError

__all__ = ["TooLarge", "scc_iter", "reachable", "live_states", "distances_to"]


class TooLarge(RunError):
    """An automaton, or a group of a product (``members``), would exceed its state limit."""

    def __init__(self, message: str, members: Sequence[int] = ()):
        super().__init__(message)
        self.members = list(members)


def scc_iter(roots, succ: Callable):
    """Tarjan's algorithm without recursion over the graph reachable from ``roots``.

    Yields ``(component, cyclic)``; ``cyclic`` is True when the component has an edge
    inside it (a single state needs a self-loop)."""
    index: dict = {}
    low: dict = {}
    on_stack: set = set()
    stack: list = []
    counter = 0
    for root in roots:
        if root in index:
            continue
        work = [(root, iter(succ(root)))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        self_loop: set = set()
        while work:
            v, it = work[-1]
            advanced = False
            for w in it:
                if w == v:
                    self_loop.add(v)
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(succ(w))))
                    advanced = True
                    break
                if w in on_stack and index[w] < low[v]:
                    low[v] = index[w]
            if advanced:
                continue
            work.pop()
            if work:
                u = work[-1][0]
                if low[v] < low[u]:
                    low[u] = low[v]
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    comp.append(w)
                    if w == v:
                        break
                yield comp, len(comp) > 1 or v in self_loop


def reachable(root, succ, limit: int | None = None) -> list:
    """The states reachable from ``root``, breadth first; TooLarge when they and their
    edges number more than ``limit`` (the work of every later pass over them)."""
    seen = {root: None}
    order = [root]
    queue = deque([root])
    work = 1
    while queue:
        q = queue.popleft()
        out = succ(q)
        work += len(out)
        if limit is not None and work > limit:
            raise TooLarge(f"more than {limit} joint states and edges")
        for t in out:
            if t not in seen:
                seen[t] = None
                order.append(t)
                queue.append(t)
    return order


def live_states(states, edges, acceptance) -> frozenset:
    """The states of ``states`` (closed under ``edges``, which gives ``(guard, target)``
    pairs) from which a cycle visiting every set of ``acceptance`` is reachable."""
    succ = lambda q: [t for _, t in edges(q)]  # noqa: E731
    good: set = set()
    need = len(acceptance)
    for comp, cyclic in scc_iter(states, succ):
        if cyclic and sum(1 for s in acceptance if any(q in s for q in comp)) == need:
            good.update(comp)
    pred: dict = {}
    for q in states:
        for t in succ(q):
            pred.setdefault(t, []).append(q)
    queue = deque(good)
    while queue:
        q = queue.popleft()
        for p in pred.get(q, ()):
            if p not in good:
                good.add(p)
                queue.append(p)
    return frozenset(good)


def distances_to(states, edges, targets) -> dict:
    """Fewest moves (self-loops do not count) from each state to one of ``targets``;
    states that cannot reach them are missing."""
    pred: dict = {}
    for q in states:
        for _, t in edges(q):
            if t != q:
                pred.setdefault(t, []).append(q)
    dist = {q: 0 for q in targets}
    queue = deque(targets)
    while queue:
        q = queue.popleft()
        for p in pred.get(q, ()):
            if p not in dist:
                dist[p] = dist[q] + 1
                queue.append(p)
    return dist
