"""The lazy product of Büchi automata (a task's automaton: one component per pattern)
and its exact emptiness and liveness, decided per group of components that share
propositions; ``explicit`` builds a product's reachable part when one is needed.

A product state is a tuple of component states and exists once reached: edges are
built on demand and remembered (the product's edge table, at most its reachable
states), and answering a query never changes what the product is.
"""

from __future__ import annotations

import functools
import itertools
import operator
from collections.abc import Callable, Sequence

from skillweave.coordinator.buchi import GUARD, TARGET, BuchiAutomaton, Rows, State
from skillweave.coordinator.graphs import TooLarge, live_states, reachable
from skillweave.coordinator.guards import Space

__all__ = ["Product", "explicit"]


class _Component:
    """A component's edges with its guards copied into the product's space."""

    def __init__(self, aut: BuchiAutomaton, space: Space):
        self.aut = aut
        self.space = space
        self.moves: dict = {}

    def at(self, q) -> list[tuple[object, State]]:
        got = self.moves.get(q)
        if got is None:
            if self.aut.guards_in(self.space):
                got = self.aut.guard_edges(q)
            else:
                got = [(self.space.of_dnf(g), t) for g, t in self.aut.edges(q)]
            self.moves[q] = got
        return got


class _Acceptance:
    """Acceptance set ``j`` of component ``i``, as a set of product states."""

    def __init__(self, i: int, states: frozenset):
        self.i = i
        self.states = states

    def __contains__(self, q) -> bool:
        return q[self.i] in self.states


class Product(BuchiAutomaton):
    """The conjunction of automata, built on the fly: a state exists once reached.

    States are tuples of component states. Acceptance keeps every set of every
    component (one per conjunct for pattern automata). ``component_edges`` lists
    the moves of one component while the others stay, which is what the task model
    turns into options; ``guard_edges`` gives the full product edges of one state,
    one per target, in the product's own BDD space (one space per task).
    """

    def __init__(self, components: Sequence[BuchiAutomaton], labels: Sequence[str] | None = None):
        if not components:
            raise ValueError("a product needs at least one automaton")
        self.components = list(components)
        self.labels = list(labels) if labels else [f"c{i}" for i in range(len(components))]
        self.initial = tuple(c.initial for c in self.components)
        self.acceptance = [_Acceptance(i, s) for i, c in enumerate(self.components)
                           for s in c.acceptance]
        self.owner = [i for i, c in enumerate(self.components) for _ in c.acceptance]
        self.space = Space()
        self._comps = [_Component(c, self.space) for c in self.components]
        self._edges: dict = {}
        self._sub_edges: list | None = None
        self._order: Callable | None = None
        self._tails: dict = {}
        self._guard_rows: dict = {}
        self._target_rows: dict = {}
        self._moves: dict = {}  # component_edges, per product state
        self._clusters: list | None = None
        self._cluster_live: list | None = None
        self._props = frozenset().union(*(c.props for c in self.components))

    @property
    def props(self) -> frozenset[str]:
        return self._props

    @property
    def states(self) -> list:
        """Every reachable state: the cartesian product of each cluster's reachable
        states, so no product edge is enumerated (clusters share no proposition)."""
        parts = self._cluster_analysis()
        out = []
        for combo in itertools.product(*(reach for reach, _ in parts)):
            q = [None] * len(self.components)
            for members, sub in zip(self.clusters(), combo):
                for i, s in zip(members, sub):
                    q[i] = s
            out.append(tuple(q))
        return out

    @property
    def n_reachable(self) -> int:
        """How many states are reachable, counted per group without building the product."""
        n = 1
        for reach, _ in self._cluster_analysis():
            n *= len(reach)
        return n

    def summary(self) -> str:
        det = "deterministic" if self.is_deterministic else "nondeterministic"
        sizes = ", ".join(str(len(c.states)) for c in self.components)
        return (f"product of {len(self.components)} {det} components ({sizes} states), "
                f"{self.n_reachable} reachable states, {len(self.acceptance)} acceptance sets, "
                f"{len(self.clusters())} independent group(s); built lazily, "
                f"{self.discovered} state(s) discovered so far")

    def listing(self, indent: str = "  ") -> str:
        """Every component's edges under its label: the product is never listed in full."""
        return "\n".join(f"{label}:\n" + c.listing(indent * 2)
                         for c, label in zip(self.components, self.labels))

    def to_dot(self) -> str:
        """One subgraph per component: the product itself is never drawn in full."""
        lines = ["digraph task {", "  rankdir=LR;"]
        for k, (c, label) in enumerate(zip(self.components, self.labels)):
            lines += [f"  subgraph cluster_{k} {{", f'    label="{label}";']
            lines += ["  " + line for line in c.dot_body(f"c{k}s")]
            lines.append("  }")
        lines.append("}")
        return "\n".join(lines)

    @property
    def discovered(self) -> int:
        """How many product states the product has built so far: the initial state and
        the sources and targets of the edges it built and remembers."""
        known = {self.initial}
        for q, rows in self._edges.items():
            known.add(q)
            known.update(map(TARGET, rows))
        for q, moves in self._moves.items():
            known.add(q)
            known.update(t for _, _, t in moves)
        return len(known)

    @property
    def is_deterministic(self) -> bool:
        return all(c.is_deterministic for c in self.components)

    def guard_edges(self, q) -> "Rows":
        """Every edge of ``q``: the groups' edges combined (groups share no proposition,
        so their guards' conjunctions are never false and need no test).

        The first group's edge ``(g, ts)`` meets the joint edges of the other groups in
        their states ``rest`` as a *row*: its guards ``g & h`` depend only on ``(g, rest)``
        and its targets only on ``(ts, rest)``; both recur across product states, so each
        row is built once and shared, and the edges are :class:`Rows` of them."""
        got = self._edges.get(q)
        if got is None:
            clusters = self.clusters()
            order = self._target_order()
            head = self._cluster_edges(0, tuple(q[i] for i in clusters[0]))
            if len(clusters) == 1:
                to = list(map(order, map(TARGET, head)))
                got = Rows([list(map(GUARD, head))], [to], len(to))
            else:
                rest = tuple(tuple(q[i] for i in members) for members in clusters[1:])
                tail = self._tail(rest)
                guards, targets = self._guard_rows, self._target_rows
                rows, tos = [], []
                for g, ts in head:
                    row = guards.get((g, rest))
                    if row is None:
                        row = guards[g, rest] = [g & h for h, _ in tail]
                    to = targets.get((ts, rest))
                    if to is None:
                        to = targets[ts, rest] = [order(ts + t) for _, t in tail]
                    rows.append(row)
                    tos.append(to)
                got = Rows(rows, tos, len(tail))
            self._edges[q] = got
        return got

    def _target_order(self) -> Callable:
        """Groups' targets concatenated in group order -> the product's state tuple."""
        if self._order is None:
            flat = [i for members in self.clusters() for i in members]
            pos = [flat.index(i) for i in range(len(flat))]
            self._order = (operator.itemgetter(*pos) if len(pos) > 1
                           else operator.itemgetter(slice(None)))
        return self._order

    def _tail(self, rest: tuple) -> list[tuple[object, tuple]]:
        """The joint edges of every group but the first, in their states ``rest`` (cached)."""
        got = self._tails.get(rest)
        if got is None:
            got = self._cluster_edges(1, rest[0])
            for k, sub in enumerate(rest[1:], 2):
                got = [(g & h, ts + t) for g, ts in got for h, t in self._cluster_edges(k, sub)]
            self._tails[rest] = got
        return got

    def _cluster_edges(self, k: int, sub: tuple) -> list[tuple[object, tuple]]:
        """The joint edges of group k's members in their states ``sub`` (cached)."""
        if self._sub_edges is None:
            self._sub_edges = [{} for _ in self.clusters()]
        got = self._sub_edges[k].get(sub)
        if got is None:
            false = self.space.false
            got = [(self.space.true, ())]
            for i, s in zip(self.clusters()[k], sub):
                got = [(u, ts + (t,)) for g, ts in got for h, t in self._comps[i].at(s)
                       if (u := g & h) != false]
                if not got:
                    break
            self._sub_edges[k][sub] = got
        return got

    def successors(self, q, true_props) -> list[tuple]:
        options = [c.successors(s, true_props) for c, s in zip(self.components, q)]
        return [tuple(t) for t in itertools.product(*options)]

    def component_edges(self, q) -> list[tuple[int, tuple, tuple]]:
        """``(i, guard, q')``: component i moves under ``guard``, every other one stays
        (remembered, like ``guard_edges``)."""
        got = self._moves.get(q)
        if got is None:
            got = self._moves[q] = [(i, g, q[:i] + (t,) + q[i + 1:])
                                    for i, (c, s) in enumerate(zip(self.components, q))
                                    for g, t in c.edges(s) if t != s]
        return got

    def self_loop(self, q, i: int) -> tuple:
        """The guard under which component ``i`` stays in its state of ``q`` (``()`` if none)."""
        s = q[i]
        return next((g for g, t in self.components[i].edges(s) if t == s), ())

    def moves_to_accept(self, q) -> float:
        """Lower bound on component moves until every component visited its acceptance
        sets, counting components already in them as done (auction value heuristic)."""
        return sum(c.moves_to_accept(s) for c, s in zip(self.components, q))

    def accepting_marks(self, q) -> frozenset[int]:
        return frozenset(k for k, a in enumerate(self.acceptance) if q in a)

    def state_name(self, q) -> str:
        return "(" + ",".join(c.state_name(s) for c, s in zip(self.components, q)) + ")"

    # -- emptiness and liveness, exact, one cluster of proposition-sharing components at a time

    def clusters(self) -> list[list[int]]:
        """Components grouped by shared propositions: independent groups' languages
        combine freely, so emptiness and liveness are decided per group."""
        if self._clusters is None:
            parent = list(range(len(self.components)))

            def find(i):
                while parent[i] != i:
                    parent[i] = parent[parent[i]]
                    i = parent[i]
                return i

            owner: dict[str, int] = {}
            for i, c in enumerate(self.components):
                for p in c.props:
                    if p in owner:
                        parent[find(i)] = find(owner[p])
                    else:
                        owner[p] = i
            groups: dict[int, list[int]] = {}
            for i in range(len(self.components)):
                groups.setdefault(find(i), []).append(i)
            self._clusters = [sorted(g, key=lambda i: self._search_rank(i, g)) for g in groups.values()]
        return self._clusters

    def _search_rank(self, i: int, group: list[int]) -> tuple:
        """Exploration order inside a group: the most connected components first and
        those with many propositions of their own last, so partial guards stay small."""
        mine = self.components[i].props
        others = frozenset().union(*(self.components[j].props for j in group if j != i))
        return (-len(mine & others), len(mine - others), i)

    def _cluster_analysis(self, max_states: int | None = None) -> list[tuple[list, frozenset]]:
        """Per cluster: its reachable states (tuples over its members) and the live ones;
        TooLarge (naming the cluster's members) when one has more than ``max_states``
        states and edges."""
        if self._cluster_live is None:
            self._cluster_live = [self._group_analysis(k, members, max_states)
                                  for k, members in enumerate(self.clusters())]
        return self._cluster_live

    def _group_analysis(self, k: int, members: list[int], max_states: int | None) -> tuple:
        """Cluster k's reachable states and live ones. A cluster of one component is
        that component (a long task's usual case): asked directly, and no guard is
        made (a renamed pattern automaton has none until one is needed)."""
        if len(members) == 1:
            c = self.components[members[0]]
            succ = lambda q: [(t,) for t in c.targets(q[0])]  # noqa: E731
            live = lambda states: frozenset(q for q in states if c.is_live(q[0]))  # noqa: E731
        else:
            edges = functools.partial(self._cluster_edges, k)
            succ = lambda q: [t for _, t in edges(q)]  # noqa: E731
            acceptance = [_Acceptance(j, s) for j, i in enumerate(members)
                          for s in self.components[i].acceptance]
            live = lambda states: live_states(states, edges, acceptance)  # noqa: E731
        start = tuple(self.components[i].initial for i in members)
        try:
            states = reachable(start, succ, max_states)
        except TooLarge as e:
            raise TooLarge(str(e), members) from None
        return states, live(states)

    def is_live(self, q) -> bool:
        """True iff some accepting run starts in ``q`` (exact; ``q`` must be reachable)."""
        return all(tuple(q[i] for i in members) in live
                   for members, (_, live) in zip(self.clusters(), self._cluster_analysis()))

    def is_empty(self) -> bool:
        return not self.is_live(self.initial)

    def empty_clusters(self, max_states: int | None = None) -> list[list[int]]:
        """The groups of components whose conjunction has no accepting run (TooLarge
        when a group has more than ``max_states`` reachable states and edges)."""
        return [members for members, (_, live) in zip(self.clusters(), self._cluster_analysis(max_states))
                if tuple(self.components[i].initial for i in members) not in live]


def explicit(prod: Product, max_states: int | None = None) -> tuple[list, dict, dict]:
    """The reachable states of ``prod`` in breadth-first order, their numbers and their
    numbered edges (guards in ``prod.space``); TooLarge beyond ``max_states``."""
    number = {prod.initial: 0}
    states = [prod.initial]
    edges: dict[int, Rows] = {}
    for q in states:  # grows while it is walked: breadth-first
        out = prod.guard_edges(q)
        targets = list(map(TARGET, out))
        ks = list(map(number.get, targets))  # in C; Python only where a state is new
        if None in ks:
            for j, t in enumerate(targets):
                if ks[j] is None:
                    k = number.get(t)
                    if k is None:
                        if max_states is not None and len(states) >= max_states:
                            raise TooLarge(f"the product has more than {max_states} states")
                        k = number[t] = len(states)
                        states.append(t)
                    ks[j] = k
        edges[number[q]] = Rows([list(map(GUARD, out))], [ks], len(ks))
    return states, number, edges
