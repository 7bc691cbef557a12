"""Büchi automata with symbolic guards, lazy products of them, and run-time monitors.

Acceptance is *state-based generalized Büchi*: ``acceptance`` is a list of state sets
and a run is accepting iff it visits every set infinitely often. Every automaton has
at least one set (a safety automaton has one set holding all its states), so a product
keeps exactly one set per conjunct and an *iteration* of a task is a round in which
every set was visited. Missing edges mean rejection: there is no explicit sink.

Guards are BDDs of the automaton's own :class:`~guards.Space` (``guard_edges``, one
edge per target, the guard the disjunction); ``edges`` is their cached DNF view, which
is what planning reads.
"""

from __future__ import annotations

import functools
import itertools
import operator
from collections import deque
from collections.abc import Callable, Hashable, Iterable, Sequence

from skillweave.coordinator import guards
from skillweave.coordinator.guards import Space
from skillweave.errors import RunError

__all__ = ["Automaton", "Product", "Monitor", "TooLarge", "intersect", "union", "complete",
           "starting_with", "explicit", "translate", "scc_iter"]

State = Hashable
_GUARD, _TARGET = operator.itemgetter(0), operator.itemgetter(1)  # of a (guard, target) pair


class TooLarge(RunError):
    """An automaton, or a group of a product (``members``), would exceed its state limit."""

    def __init__(self, message: str, members: Sequence[int] = ()):
        super().__init__(message)
        self.members = list(members)


class _Base:
    """What every automaton offers on top of ``initial``, ``edges`` and ``acceptance``."""

    initial: State
    acceptance: list

    space: Space

    def guard_edges(self, q) -> Sequence[tuple[object, State]]:  # pragma: no cover - abstract
        raise NotImplementedError

    def edges(self, q) -> list[tuple[tuple, State]]:
        """The edges of ``q`` with DNF guards (the planning interface)."""
        return [(self.space.dnf(g), t) for g, t in self.guard_edges(q)]

    def successors(self, q, true_props) -> list[State]:
        return [t for g, t in self.edges(q) if guards.holds(g, true_props)]

    def accepting_marks(self, q) -> frozenset[int]:
        return frozenset(i for i, s in enumerate(self.acceptance) if q in s)

    def accepts(self, prefix: Sequence[Iterable[str]], cycle: Sequence[Iterable[str]]) -> bool:
        """True iff the lasso word ``prefix . cycle^omega`` is accepted."""
        if not cycle:
            raise ValueError("the cycle of a lasso word must not be empty")
        word = [frozenset(x) for x in prefix] + [frozenset(x) for x in cycle]
        loop = len(prefix)
        n = len(word)

        def succ(node):
            q, i = node
            j = i + 1 if i + 1 < n else loop
            return [(t, j) for t in self.successors(q, word[i])]

        need = len(self.acceptance)
        for comp, cyclic in scc_iter([(self.initial, 0)], succ):
            if not cyclic:
                continue
            marks: set[int] = set()
            for q, _ in comp:
                marks |= self.accepting_marks(q)
            if len(marks) == need:
                return True
        return False

    def summary(self) -> str:
        det = "deterministic" if self.is_deterministic else "nondeterministic"
        states = self.states
        n_edges = sum(len(self.guard_edges(q)) for q in states)
        return (f"{type(self).__name__.lower()}: {len(states)} states, {n_edges} edges, "
                f"{len(self.acceptance)} acceptance set(s), {det}")

    def listing(self, indent: str = "  ", limit: int = 200) -> str:
        """One line per edge, ``source -> target: guard`` with the guard a short DNF,
        the first ``limit`` edges; accepting states carry their set numbers."""
        lines = []
        n_edges = 0
        for q in self.states:
            n_edges += len(self.guard_edges(q))
            if len(lines) >= limit:
                continue
            marks = sorted(self.accepting_marks(q))
            name = self.state_name(q) + (" {" + ",".join(map(str, marks)) + "}" if marks else "")
            lines += [f"{indent}{name} -> {self.state_name(t)}: {guards.show(g)}"
                      for g, t in self.edges(q)] or [f"{indent}{name}: no edge"]
        if n_edges > len(lines):
            lines.append(f"{indent}... {n_edges} edges in all")
        return "\n".join(lines)

    def to_dot(self) -> str:
        """Graphviz text of the reachable part; accepting states carry the set numbers."""
        return "\n".join(["digraph automaton {", "  rankdir=LR;", *self._dot_body("s"), "}"])

    def _dot_body(self, prefix: str) -> list[str]:
        states = self.states
        number = {q: f"{prefix}{k}" for k, q in enumerate(states)}
        lines = [f"  {prefix}init [shape=point];"]
        for q in states:
            marks = sorted(self.accepting_marks(q))
            label = self.state_name(q) + (" {" + ",".join(map(str, marks)) + "}" if marks else "")
            shape = "doublecircle" if marks else "circle"
            lines.append(f'  {number[q]} [shape={shape}, label="{label}"];')
        lines.append(f"  {prefix}init -> {number[self.initial]};")
        for q in states:
            for g, t in self.edges(q):
                lines.append(f'  {number[q]} -> {number[t]} [label="{guards.show(g)}"];')
        return lines

    def state_name(self, q) -> str:
        return str(q)


class Automaton(_Base):
    """An explicit automaton: states are ``0..n-1``, one edge per target.

    ``edges`` maps a state to ``(guard, target)`` pairs, guards either DNF tuples or BDDs
    of ``space`` (then the automaton shares that space)."""

    def __init__(self, n_states: int, initial: int, edges: dict, acceptance: list,
                 names: Sequence[str] | None = None, space: Space | None = None):
        self.states = list(range(n_states))
        self.initial = initial
        self.space = S = space or Space()
        self._guards = {q: _merged(S, edges.get(q, ())) for q in self.states}
        self._dnf_edges: dict[int, list] = {}
        self.acceptance = [frozenset(s) for s in acceptance] or [frozenset(self.states)]
        self.names = list(names) if names else [str(q) for q in self.states]
        self._props: frozenset | None = None
        self._det: bool | None = None
        self._live: frozenset | None = None
        self._dist: dict | None = None

    def guard_edges(self, q) -> "_Rows":
        return self._guards[q]

    def edges(self, q) -> list[tuple[tuple, int]]:
        got = self._dnf_edges.get(q)
        if got is None:
            got = self._dnf_edges[q] = [(self.space.dnf(u), t) for u, t in self._guards[q]]
        return got

    @property
    def props(self) -> frozenset[str]:
        """The propositions some guard depends on."""
        if self._props is None:
            self._props = frozenset().union(*(self.space.props(u) for es in self._guards.values()
                                              for u, _ in es))
        return self._props

    def state_name(self, q) -> str:
        return self.names[q]

    @property
    def is_deterministic(self) -> bool:
        if self._det is None:
            self._det = all(_disjoint(self.space, [u for u, _ in self._guards[q]])
                            for q in self.states)
        return self._det

    def live_states(self) -> frozenset:
        """States from which some accepting run exists (reachable or not)."""
        if self._live is None:
            self._live = _live(self.states, self.guard_edges, self.acceptance)
        return self._live

    def is_empty(self) -> bool:
        return self.initial not in self.live_states()

    def moves_to_accept(self, q) -> float:
        """Fewest state changes from ``q`` to a state of every acceptance set, in order
        of whichever is nearest; 0 when ``q`` is in all of them (a planning heuristic)."""
        if self._dist is None:
            self._dist = {}
            for i, acc in enumerate(self.acceptance):
                self._dist[i] = _distances_to(self.states, self.guard_edges, acc)
        return max((self._dist[i].get(q, float("inf")) for i in self._dist), default=0)

    def reduced(self) -> "Automaton":
        """The quotient by bisimulation (states with the same acceptance marks that move,
        letter by letter, into equivalent states are merged): same language, fewer states.
        BDDs are canonical, so a guard is its own signature."""
        marks = {}
        block = {q: marks.setdefault(self.accepting_marks(q), len(marks)) for q in self.states}
        n_blocks = len(marks)
        while True:
            ids: dict = {}
            new = {}
            for q in self.states:
                by_block: dict = {}
                for u, t in self._guards[q]:
                    b = block[t]
                    by_block[b] = by_block[b] | u if b in by_block else u
                new[q] = ids.setdefault((block[q], frozenset(by_block.items())), len(ids))
            block = new
            if len(ids) == n_blocks:
                break
            n_blocks = len(ids)
        if n_blocks == len(self.states):
            return self
        number = {}
        for q in self.states:
            number.setdefault(block[q], len(number))
        number = {q: number[block[q]] for q in self.states}
        edges: dict[int, list] = {}
        names: dict[int, str] = {}
        for q in self.states:
            k = number[q]
            if k not in edges:
                names[k] = self.names[q]
                edges[k] = [(u, number[t]) for u, t in self._guards[q]]
        acc = [{number[q] for q in s} for s in self.acceptance]
        return Automaton(len(edges), number[self.initial], edges, acc,
                         [names[k] for k in range(len(edges))], self.space)

    def determinized(self) -> "Automaton":
        """A deterministic equivalent by subset construction, when that is exact: every
        infinite run accepting (safety: a word is accepted iff it has an infinite run),
        or accepting cycles only in universal sinks (a word is accepted iff some run
        reaches one). Otherwise, or if already deterministic, the automaton itself."""
        if self.is_deterministic:
            return self
        succ = lambda q: [t for _, t in self._guards[q]]  # noqa: E731
        safety, terminal = True, True
        for comp, cyclic in scc_iter([self.initial], succ):
            if not cyclic:
                continue
            full = all(all(q in acc for acc in self.acceptance) for q in comp)
            hits = all(any(q in acc for q in comp) for acc in self.acceptance)
            safety &= full
            terminal &= not hits or (len(comp) == 1 and self._universal(comp[0]))
        if not (safety or terminal):
            return self
        sinks = {q for q in self.states if self._universal(q)} if terminal and not safety else set()
        done = ("done",)
        start = done if self.initial in sinks else frozenset((self.initial,))
        ids, order, edges = {start: 0}, [start], {}
        queue = deque([start])
        while queue:
            S = queue.popleft()
            if S == done:
                edges[ids[S]] = [(self.space.true, ids[S])]
                continue
            out = []
            for guard, T in _subset_moves(self, S):
                T = done if T & sinks else T
                if T not in ids:
                    ids[T] = len(order)
                    order.append(T)
                    queue.append(T)
                out.append((guard, ids[T]))
            edges[ids[S]] = out
        accepting = list(range(len(order))) if safety else [ids[done]] if done in ids else []
        names = ["done" if S == done else "{" + ",".join(self.names[q] for q in sorted(S)) + "}"
                 for S in order]
        return Automaton(len(order), 0, edges, [accepting], names, self.space).trimmed().reduced()

    def _universal(self, q) -> bool:
        return (all(q in acc for acc in self.acceptance)
                and any(t == q and u == self.space.true for u, t in self._guards[q]))

    def trimmed(self) -> "Automaton":
        """The same language without states that cannot reach an accepting cycle."""
        live = self.live_states()
        keep = [q for q in _reachable(self.initial, lambda q: [t for _, t in self._guards[q]])
                if q in live]
        if self.initial not in live:
            keep = [self.initial]
        if len(keep) == len(self.states):
            return self
        number = {q: k for k, q in enumerate(keep)}
        edges = {number[q]: [(u, number[t]) for u, t in self._guards[q] if t in number]
                 for q in keep}
        acc = [[number[q] for q in s if q in number] for s in self.acceptance]
        return Automaton(len(keep), number[self.initial], edges, acc,
                         [self.names[q] for q in keep], self.space)


def _merged(space: Space, edges) -> "_Rows":
    """``(guard, target)`` pairs as BDD edges, one per target (sorted), none false.
    Edges that already are such (an explicit product's) pass in C, not per edge, and
    no pair is stored (see :class:`_Rows`)."""
    edges = edges if isinstance(edges, Sequence) else list(edges)  # read twice
    targets = list(map(_TARGET, edges))
    guards = list(map(_GUARD, edges))
    if (len(set(targets)) == len(targets) and tuple not in map(type, guards)
            and space.false not in guards):
        order = sorted(range(len(targets)), key=targets.__getitem__)
        return _Rows([list(map(guards.__getitem__, order))],
                     [list(map(targets.__getitem__, order))], len(order))
    by_target: dict[int, object] = {}
    for g, t in zip(guards, targets):
        u = space.of_dnf(g) if isinstance(g, tuple) else g
        by_target[t] = by_target[t] | u if t in by_target else u
    kept = [t for t in sorted(by_target) if by_target[t] != space.false]
    return _Rows([[by_target[t] for t in kept]], [kept], len(kept))


def _disjoint(space: Space, guards: list) -> bool:
    seen = space.false
    for u in guards:
        if (seen & u) != space.false:
            return False
        seen |= u
    return True


def _subset_moves(aut: Automaton, S: frozenset) -> list[tuple[object, frozenset]]:
    """The letters from the subset S grouped by the subset they lead to (symbolically)."""
    space = aut.space
    into: dict = {}
    for q in S:
        for u, t in aut.guard_edges(q):
            into[t] = into[t] | u if t in into else u
    cells = [(space.true, ())]  # the letters split by which targets they reach
    for t, g in into.items():
        cells = [(u, ts) for c, ts in cells
                 for u, ts in ((c & g, ts + (t,)), (c & ~g, ts)) if u != space.false]
    return [(u, frozenset(ts)) for u, ts in cells if ts]


# ------------------------------------------------------------------------- graphs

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


def _reachable(root, succ, limit: int | None = None) -> list:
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


def _live(states, edges, acceptance) -> frozenset:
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


def _distances_to(states, edges, targets) -> dict:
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


# ------------------------------------------------------------------------ products

class _Component:
    """A component's edges with its guards copied into the product's space."""

    def __init__(self, aut: _Base, space: Space):
        self.aut = aut
        self.space = space
        self.moves: dict = {}

    def at(self, q) -> list[tuple[object, State]]:
        got = self.moves.get(q)
        if got is None:
            if self.aut.space is self.space:
                got = self.aut.guard_edges(q)
            else:
                got = [(self.space.of_dnf(g), t) for g, t in self.aut.edges(q)]
            self.moves[q] = got
        return got


class _Rows(Sequence):
    """A state's edges as rows of guards and rows of targets, all rows ``width`` long
    (an explicit automaton has one row per state; a product's rows are shared with
    other product states, ``Product.guard_edges``). A ``(guard, target)`` pair is made
    only when it is read, so a big automaton holds no Python object per edge for the
    garbage collector to scan again and again (half the time of exploring or building
    one when it did)."""

    __slots__ = ("_guards", "_targets", "_width", "_n")

    def __init__(self, guards: list[list], targets: list[list], width: int):
        self._guards = guards
        self._targets = targets
        self._width = width
        self._n = len(guards) * width

    def __len__(self) -> int:
        return self._n

    def __iter__(self):
        return itertools.chain.from_iterable(map(zip, self._guards, self._targets))

    def __getitem__(self, k: int) -> tuple:
        if not -self._n <= k < self._n:
            raise IndexError(k)
        i, j = divmod(k % self._n, self._width)
        return self._guards[i][j], self._targets[i][j]


class _Acceptance:
    """Acceptance set ``j`` of component ``i``, as a set of product states."""

    def __init__(self, i: int, states: frozenset):
        self.i = i
        self.states = states

    def __contains__(self, q) -> bool:
        return q[self.i] in self.states


class Product(_Base):
    """The conjunction of automata, built on the fly: a state exists once reached.

    States are tuples of component states. Acceptance keeps every set of every
    component (one per conjunct for pattern automata). ``component_edges`` lists
    the moves of one component while the others stay, which is what the task model
    turns into options; ``guard_edges`` gives the full product edges of one state,
    one per target, in the product's own BDD space (one space per task).
    """

    def __init__(self, components: Sequence[_Base], labels: Sequence[str] | None = None):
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
        self._seen: dict = {self.initial: None}
        self._clusters: list | None = None
        self._cluster_live: list | None = None
        self.props = frozenset().union(*(getattr(c, "props", frozenset()) for c in self.components))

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
            lines += ["  " + line for line in c._dot_body(f"c{k}s")]
            lines.append("  }")
        lines.append("}")
        return "\n".join(lines)

    @property
    def discovered(self) -> int:
        """How many product states exist so far."""
        return len(self._seen)

    @property
    def is_deterministic(self) -> bool:
        return all(c.is_deterministic for c in self.components)

    def guard_edges(self, q) -> "_Rows":
        """Every edge of ``q``: the groups' edges combined (groups share no proposition,
        so their guards' conjunctions are never false and need no test).

        The first group's edge ``(g, ts)`` meets the joint edges of the other groups in
        their states ``rest`` as a *row*: its guards ``g & h`` depend only on ``(g, rest)``
        and its targets only on ``(ts, rest)``; both recur across product states, so each
        row is built once and shared, and the edges are :class:`_Rows` of them."""
        got = self._edges.get(q)
        if got is None:
            clusters = self.clusters()
            order = self._target_order()
            head = self._cluster_edges(0, tuple(q[i] for i in clusters[0]))
            if len(clusters) == 1:
                to = list(map(order, map(_TARGET, head)))
                self._seen.update(dict.fromkeys(to))
                got = _Rows([list(map(_GUARD, head))], [to], len(to))
            else:
                rest = tuple(tuple(q[i] for i in members) for members in clusters[1:])
                tail = self._tail(rest)
                guards, targets, seen = self._guard_rows, self._target_rows, self._seen
                rows, tos = [], []
                for g, ts in head:
                    row = guards.get((g, rest))
                    if row is None:
                        row = guards[g, rest] = [g & h for h, _ in tail]
                    to = targets.get((ts, rest))
                    if to is None:
                        to = targets[ts, rest] = [order(ts + t) for _, t in tail]
                        seen.update(dict.fromkeys(to))
                    rows.append(row)
                    tos.append(to)
                got = _Rows(rows, tos, len(tail))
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
        out = [tuple(t) for t in itertools.product(*options)]
        for t in out:
            self._seen.setdefault(t, None)
        return out

    def component_edges(self, q) -> list[tuple[int, tuple, tuple]]:
        """``(i, guard, q')``: component i moves under ``guard``, every other one stays."""
        out = []
        for i, (c, s) in enumerate(zip(self.components, q)):
            for g, t in c.edges(s):
                if t != s:
                    nq = q[:i] + (t,) + q[i + 1:]
                    self._seen.setdefault(nq, None)
                    out.append((i, g, nq))
        return out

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
                for p in _props_of(c):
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
        mine = _props_of(self.components[i])
        others = frozenset().union(*(_props_of(self.components[j]) for j in group if j != i))
        return (-len(mine & others), len(mine - others), i)

    def _cluster_analysis(self, max_states: int | None = None) -> list[tuple[list, frozenset]]:
        """Per cluster: its reachable states (tuples over its members) and the live ones;
        TooLarge (naming the cluster's members) when one has more than ``max_states``
        states and edges."""
        if self._cluster_live is None:
            out = []
            for k, members in enumerate(self.clusters()):
                edges = functools.partial(self._cluster_edges, k)
                start = tuple(self.components[i].initial for i in members)
                try:
                    states = _reachable(start, lambda q: [t for _, t in edges(q)], max_states)
                except TooLarge as e:
                    raise TooLarge(str(e), members) from None
                acceptance = [_Acceptance(j, s) for j, i in enumerate(members)
                              for s in self.components[i].acceptance]
                out.append((states, _live(states, edges, acceptance)))
            self._cluster_live = out
        return self._cluster_live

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


def _props_of(aut) -> frozenset:
    return getattr(aut, "props", frozenset())


def explicit(prod: Product, max_states: int | None = None) -> tuple[list, dict, dict]:
    """The reachable states of ``prod`` in breadth-first order, their numbers and their
    numbered edges (guards in ``prod.space``); TooLarge beyond ``max_states``."""
    number = {prod.initial: 0}
    states = [prod.initial]
    edges: dict[int, _Rows] = {}
    for q in states:  # grows while it is walked: breadth-first
        out = prod.guard_edges(q)
        targets = list(map(_TARGET, out))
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
        edges[number[q]] = _Rows([list(map(_GUARD, out))], [ks], len(ks))
    return states, number, edges


def intersect(parts: Sequence[_Base], names: Sequence[str] | None = None) -> Automaton:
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


# ------------------------------------------------------------------------- monitor

class Monitor:
    """Follows a deterministic automaton one letter (event) at a time.

    ``violated`` turns true as soon as no accepting continuation exists (a safety
    part broke); ``iterations`` counts rounds in which every acceptance set was
    visited."""

    def __init__(self, aut: _Base):
        if not aut.is_deterministic:
            raise ValueError("a monitor needs a deterministic automaton")
        self.aut = aut
        self.state = aut.initial
        self.iterations = 0
        self.violated = not _is_live(aut, aut.initial)
        self._visited: set[int] = set()
        self._need = len(aut.acceptance)

    def step(self, true_props) -> State:
        if self.violated:
            return self.state
        nxt = self.aut.successors(self.state, frozenset(true_props))
        if not nxt:
            self.violated = True
            return self.state
        self.state = nxt[0]
        if not _is_live(self.aut, self.state):
            self.violated = True
            return self.state
        self._visited |= self.aut.accepting_marks(self.state)
        if len(self._visited) == self._need:
            self.iterations += 1
            self._visited = set()
        return self.state

    @property
    def pending(self) -> frozenset[int]:
        """Acceptance sets not yet visited in the current round."""
        return frozenset(range(self._need)) - self._visited

    def copy(self) -> "Monitor":
        other = Monitor.__new__(Monitor)
        other.__dict__.update(self.__dict__)
        other._visited = set(self._visited)
        return other


def _is_live(aut, q) -> bool:
    if isinstance(aut, Product):
        return aut.is_live(q)
    return q in aut.live_states()


def translate(formula, max_states: int = 20000, max_moves: int = 10000) -> Automaton:
    """Any LTL formula (or its text) to a Büchi automaton; see ``translator.py``."""
    from skillweave.coordinator.translator import translate as _translate

    return _translate(formula, max_states=max_states, max_moves=max_moves)
