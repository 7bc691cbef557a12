"""Büchi automata with symbolic guards: the interface every automaton shares
(:class:`BuchiAutomaton`) and the explicit automaton with its reductions
(bisimulation quotient, subset construction where exact, trimming).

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

import itertools
import operator
from abc import ABC, abstractmethod
from collections import deque
from collections.abc import Hashable, Iterable, Sequence

from skillweave.coordinator import guards
from skillweave.coordinator.graphs import distances_to, live_states, reachable, scc_iter
from skillweave.coordinator.guards import Space

__all__ = ["BuchiAutomaton", "Automaton", "Rows", "State"]

State = Hashable
GUARD, TARGET = operator.itemgetter(0), operator.itemgetter(1)  # of a (guard, target) pair


class BuchiAutomaton(ABC):
    """What every automaton offers: the explicit :class:`Automaton` and the lazy
    :class:`~skillweave.coordinator.product.Product` implement the abstract members,
    and the rest (DNF edges, successors, lasso acceptance, listings) is built on them.

    ``initial`` is the initial state, ``acceptance`` a list of state sets (anything
    with ``in``), ``space`` the :class:`~guards.Space` of the guards, ``states`` every
    reachable state (an explicit automaton's: all of them)."""

    initial: State
    acceptance: list
    space: Space
    states: list

    @property
    @abstractmethod
    def props(self) -> frozenset[str]:
        """The propositions some guard depends on."""

    @property
    @abstractmethod
    def is_deterministic(self) -> bool:
        """True iff no letter leaves a state along two edges."""

    @abstractmethod
    def guard_edges(self, q) -> Sequence[tuple[object, State]]:
        """The edges of ``q``, one per target, guards BDDs of ``space``."""

    def targets(self, q) -> list[State]:
        """The states ``q`` has an edge to, in the order of its edges."""
        return list(map(TARGET, self.guard_edges(q)))

    def guards_in(self, space: Space) -> bool:
        """True iff the guards already are BDDs of ``space`` (need no copying into it)."""
        return self.space is space

    @abstractmethod
    def is_live(self, q) -> bool:
        """True iff some accepting run starts in ``q``."""

    @abstractmethod
    def moves_to_accept(self, q) -> float:
        """A lower bound on the moves from ``q`` until every acceptance set was visited."""

    def moves(self) -> tuple[float, ...]:
        """`moves_to_accept` of every state (states numbered from 0), as value tables read it."""
        return tuple(float(self.moves_to_accept(q)) for q in self.states)

    def edges(self, q) -> list[tuple[tuple, State]]:
        """The edges of ``q`` with DNF guards (the planning interface)."""
        return [(self.space.dnf(g), t) for g, t in self.guard_edges(q)]

    def successors(self, q, true_props) -> list[State]:
        return [t for g, t in self.edges(q) if guards.holds(g, true_props)]

    def alive(self, q) -> tuple:
        """The DNF under which ``q`` has some successor: its guards' disjunction."""
        return guards.dnf_or(*(g for g, _ in self.edges(q)))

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
        return "\n".join(["digraph automaton {", "  rankdir=LR;", *self.dot_body("s"), "}"])

    def dot_body(self, prefix: str) -> list[str]:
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


class Automaton(BuchiAutomaton):
    """An explicit automaton: states are ``0..n-1``, one edge per target.

    ``edges`` maps a state to ``(guard, target)`` pairs, guards either DNF tuples or BDDs
    of ``space`` (then the automaton shares that space); or it is a function giving the
    space and that mapping, called when a guard or the space is first needed (a renamed
    copy's: most are only read through their DNF edges, which it brings along)."""

    def __init__(self, n_states: int, initial: int, edges, acceptance: list,
                 names: Sequence[str] | None = None, space: Space | None = None):
        self.states = list(range(n_states))
        self.initial = initial
        self._space = space
        self._guards: dict | None = None
        self._pending = edges
        if not callable(edges):
            self._load()
        self._dnf_edges: dict[int, list] = {}
        self._alive: dict[int, tuple] = {}
        self._successors: dict[tuple, list] = {}
        self.acceptance = [frozenset(s) for s in acceptance] or [frozenset(self.states)]
        self.names = list(names) if names else [str(q) for q in self.states]
        self._props: frozenset | None = None
        self._det: bool | None = None
        self._live: frozenset | None = None
        self._dist: dict | None = None
        self._moves: tuple | None = None

    def _load(self) -> None:
        edges = self._pending
        if callable(edges):
            self._space, edges = edges()
        S = self._space = self._space or Space()
        self._guards = {q: _merged(S, edges.get(q, ())) for q in self.states}
        self._pending = None

    @property
    def space(self) -> Space:
        if self._guards is None:
            self._load()
        return self._space

    def guard_edges(self, q) -> "Rows":
        if self._guards is None:
            self._load()
        return self._guards[q]

    def guards_in(self, space: Space) -> bool:
        return self._guards is not None and self._space is space

    def targets(self, q) -> list[int]:
        rows = self._dnf_edges.get(q) if self._guards is None else None
        return list(map(TARGET, rows if rows is not None else self.guard_edges(q)))

    def edges(self, q) -> list[tuple[tuple, int]]:
        got = self._dnf_edges.get(q)
        if got is None:
            got = self._dnf_edges[q] = [(self.space.dnf(u), t) for u, t in self.guard_edges(q)]
        return got

    def successors(self, q, true_props) -> list[int]:
        """Remembered per state and the part of the letter this automaton reads (a copy:
        callers may keep it)."""
        key = (q, self.props.intersection(true_props))
        got = self._successors.get(key)
        if got is None:
            got = self._successors[key] = super().successors(q, key[1])
        return list(got)

    def alive(self, q) -> tuple:
        """Remembered per state: every robot's task model asks it of the same automata."""
        got = self._alive.get(q)
        if got is None:
            got = self._alive[q] = super().alive(q)
        return got

    @property
    def props(self) -> frozenset[str]:
        if self._props is None:
            self._props = frozenset().union(*(self.space.props(u) for q in self.states
                                              for u, _ in self.guard_edges(q)))
        return self._props

    def state_name(self, q) -> str:
        return self.names[q]

    @property
    def is_deterministic(self) -> bool:
        if self._det is None:
            self._det = all(_disjoint(self.space, [u for u, _ in self.guard_edges(q)])
                            for q in self.states)
        return self._det

    def live_states(self) -> frozenset:
        """States from which some accepting run exists (reachable or not)."""
        if self._live is None:
            self._live = live_states(self.states, self.guard_edges, self.acceptance)
        return self._live

    def is_live(self, q) -> bool:
        return q in self.live_states()

    def is_empty(self) -> bool:
        return self.initial not in self.live_states()

    def moves_to_accept(self, q) -> float:
        """Fewest state changes from ``q`` to a state of every acceptance set, in order
        of whichever is nearest; 0 when ``q`` is in all of them (a planning heuristic)."""
        dist = self._distances()
        return max((dist[i].get(q, float("inf")) for i in dist), default=0)

    def moves(self) -> tuple[float, ...]:
        """Remembered: every robot's value table reads it of the team's automata."""
        if self._moves is None:
            self._moves = super().moves()
        return self._moves

    def _distances(self) -> dict:
        """Per acceptance set, each state's fewest moves to it (found once)."""
        if self._dist is None:
            self._dist = {i: distances_to(self.states, self.guard_edges, acc)
                          for i, acc in enumerate(self.acceptance)}
        return self._dist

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
                for u, t in self.guard_edges(q):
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
                edges[k] = [(u, number[t]) for u, t in self.guard_edges(q)]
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
        succ = self.targets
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
                and any(t == q and u == self.space.true for u, t in self.guard_edges(q)))

    def trimmed(self) -> "Automaton":
        """The same language without states that cannot reach an accepting cycle."""
        live = self.live_states()
        keep = [q for q in reachable(self.initial, self.targets) if q in live]
        if self.initial not in live:
            keep = [self.initial]
        if len(keep) == len(self.states):
            return self
        number = {q: k for k, q in enumerate(keep)}
        edges = {number[q]: [(u, number[t]) for u, t in self.guard_edges(q) if t in number]
                 for q in keep}
        acc = [[number[q] for q in s if q in number] for s in self.acceptance]
        return Automaton(len(keep), number[self.initial], edges, acc,
                         [self.names[q] for q in keep], self.space)

    def renamed(self, to: dict, names: Sequence[str]) -> "Automaton":
        """This automaton over other propositions: ``to`` maps each variable of its space,
        one to one and keeping their sorted order. The copy's guards are the same BDDs but
        for the names, in a space of its own with the same variable order, so their DNF
        views (sorted) are this one's renamed: copied, not computed, like the liveness,
        distances and determinism found here; its BDDs are made when first needed."""
        old = self.space.bdd
        if [to[v] for v in sorted(to)] != sorted(to.values()) or not old.vars <= to.keys():
            raise ValueError("a renaming must keep the propositions' order")
        order = [to[v] for v in sorted(old.vars, key=old.level_of_var)]
        lit = {(p, v): (to[p], v) for p in to for v in (False, True)}.__getitem__
        dnf_edges = {q: [(tuple(tuple(map(lit, c)) for c in g), t) for g, t in self.edges(q)]
                     for q in self.states}

        def make():
            space = Space()
            for v in order:
                space.var(v)
            return space, {q: [(space.of_cover(g), t) for g, t in es]
                           for q, es in dnf_edges.items()}
        out = Automaton(len(self.states), self.initial, make, self.acceptance, names)
        out._dnf_edges, out._dist = dnf_edges, self._distances()
        out._live, out._det = self.live_states(), self.is_deterministic
        out._props = frozenset(to[p] for p in self.props)
        return out


def _merged(space: Space, edges) -> "Rows":
    """``(guard, target)`` pairs as BDD edges, one per target (sorted), none false.
    Edges that already are such (an explicit product's) pass in C, not per edge, and
    no pair is stored (see :class:`Rows`)."""
    edges = edges if isinstance(edges, Sequence) else list(edges)  # read twice
    targets = list(map(TARGET, edges))
    labels = list(map(GUARD, edges))
    if (len(set(targets)) == len(targets) and tuple not in map(type, labels)
            and space.false not in labels):
        order = sorted(range(len(targets)), key=targets.__getitem__)
        return Rows([list(map(labels.__getitem__, order))],
                    [list(map(targets.__getitem__, order))], len(order))
    by_target: dict[int, object] = {}
    for g, t in zip(labels, targets):
        u = space.of_dnf(g) if isinstance(g, tuple) else g
        by_target[t] = by_target[t] | u if t in by_target else u
    kept = [t for t in sorted(by_target) if by_target[t] != space.false]
    return Rows([[by_target[t] for t in kept]], [kept], len(kept))


def _disjoint(space: Space, labels: list) -> bool:
    seen = space.false
    for u in labels:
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


class Rows(Sequence):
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
