"""General LTL to Büchi translation: an on-the-fly tableau in the family of Couvreur's
(FM 1999) and Spot's ``ltl2tgba``.

The formula is simplified and put in negation normal form first. A top-level
conjunction (``G`` distributes over it) is split into its conjuncts, each translated
alone, and the automata are combined as a product, as Spot's ``ltl-split`` does: the
conjuncts of a task rarely interact, and a product of small automata is far cheaper
than the tableau of their conjunction.

The tableau's states are sets of obligations (formulas, read as their conjunction);
equal sets after the absorptions ``G a & a = G a`` are one state, which merges states
with equivalent obligations. A state's moves are ``(guard, next obligations, promises)``
with BDD guards; the promises are the eventualities (``U``, ``F``) postponed by the
move, so the result is a transition-based generalized Büchi automaton with one
acceptance set per eventuality, holding the moves that do not postpone it. Moves with
the same target and promises are merged (their guards disjoined), and a move is
dropped when another has a weaker guard, fewer obligations and fewer promises. Our
automata are state-based: a state records the promises of the move that entered it.
Safety and co-safety results are made deterministic by a subset construction (exact
for them), and a conjunct ``G F psi`` with a co-safety ``psi`` gets a deterministic
automaton by restarting that of ``F psi`` after each success, so the team's monitor
can follow conjunctions of such formulas (every paper task).
"""

from __future__ import annotations

from skillweave.coordinator import ltl
from skillweave.coordinator.buchi import Automaton
from skillweave.coordinator.graphs import TooLarge
from skillweave.coordinator.product import Product, explicit
from skillweave.coordinator.guards import Space
from skillweave.coordinator.ltl import Formula

__all__ = ["translate"]

_EMPTY: frozenset = frozenset()


def translate(formula: Formula | str, max_states: int = 20000, max_moves: int = 10000) -> Automaton:
    """A Büchi automaton accepting exactly the words that satisfy ``formula``.

    Raises :class:`TooLarge` beyond ``max_states`` states (of one conjunct's automaton
    or of the product) or when one state has more than ``max_moves`` moves before they
    are merged."""
    f = ltl.parse(formula) if isinstance(formula, str) else formula
    f = ltl.simplify(_core(ltl.nnf(ltl.simplify(f))))
    parts = [_translated(p, max_states, max_moves) for p in _conjuncts(f)]
    return parts[0] if len(parts) == 1 else _product(parts, max_states)


def _translated(f: Formula, max_states: int, max_moves: int) -> Automaton:
    """One conjunct's automaton; ``G F psi`` with a co-safety ``psi`` deterministic."""
    if f.op == "G" and f.args[0].op == "F" and _temporal_ops(f.args[0]) <= {"X", "F", "U"}:
        eventually = _Tableau(f.args[0], max_states, max_moves).run()
        if eventually.is_deterministic:
            return _recurrence(eventually)
    return _Tableau(f, max_states, max_moves).run()


def _temporal_ops(f: Formula) -> set[str]:
    out = {f.op} & {"X", "F", "G", "U", "R"}
    for a in f.args:
        out |= _temporal_ops(a)
    return out


def _recurrence(d: Automaton) -> Automaton:
    """``G F psi`` from the deterministic automaton ``d`` of the co-safety ``F psi``,
    whose accepting states are universal sinks: each time ``d`` reaches one, the
    automaton passes the accepting state ``hit`` and starts ``d`` afresh. Infinitely
    many hits mean infinitely many positions where ``psi`` holds, and conversely
    (a deterministic Büchi automaton, exact)."""
    sinks = set(d.acceptance[0])
    if d.initial in sinks:  # F psi is valid, and so is G F psi
        return Automaton(1, 0, {0: [(d.space.true, 0)]}, [[0]], ["true"], d.space)
    hit = len(d.states)

    def into(q):
        return [(u, hit if t in sinks else t) for u, t in d.guard_edges(q)]

    edges = {q: into(q) for q in d.states if q not in sinks}
    edges[hit] = into(d.initial)
    return Automaton(hit + 1, d.initial, edges, [[hit]], d.names + ["hit"],
                     d.space).trimmed().reduced()


def _core(f: Formula) -> Formula:
    """Rewrite W and M into U and R (both in NNF): a W b = b R (a | b), a M b = b U (a & b)."""
    if not f.args:
        return f
    args = tuple(_core(a) for a in f.args)
    if f.op == "W":
        a, b = args
        return ltl.R(b, ltl.Or(a, b))
    if f.op == "M":
        a, b = args
        return ltl.U(b, ltl.And(a, b))
    if f.op in ("&", "|"):
        return (ltl.And if f.op == "&" else ltl.Or)(*args)
    return Formula(f.op, args, f.name)


def _conjuncts(f: Formula) -> list[Formula]:
    """The top-level conjuncts, with ``G (a & b)`` read as ``G a & G b``."""
    if f.op == "&":
        return [c for a in f.args for c in _conjuncts(a)]
    if f.op == "G" and f.args[0].op == "&":
        return [c for a in f.args[0].args for c in _conjuncts(ltl.G(a))]
    return [f]


def _product(parts: list[Automaton], max_states: int) -> Automaton:
    """The explicit product of the conjuncts' automata, generalized Büchi: one
    acceptance set per set of a part that does not hold all the part's states."""
    prod = Product(parts)
    try:
        states, number, edges = explicit(prod, max_states)
    except TooLarge as e:
        raise TooLarge(f"the general translator gave up: {e}") from None
    acceptance = [[number[q] for q in states if q[i] in acc]
                  for i, a in enumerate(parts) for acc in a.acceptance
                  if len(acc) < len(a.states)]
    names = [prod.state_name(q) for q in states]
    return Automaton(len(states), 0, edges, acceptance, names, prod.space).trimmed()


class _Tableau:
    def __init__(self, formula: Formula, max_states: int, max_moves: int):
        self.formula = formula
        self.max_states = max_states
        self.max_moves = max_moves
        self.space = Space()
        self.expansions: dict[Formula, list] = {}
        self.eventualities: dict[Formula, int] = {}

    # -- one formula's moves: (guard, next obligations, promises)

    def product(self, xs: list, ys: list) -> list:
        false = self.space.false
        out = [(u, n1 | n2, p1 | p2) for g, n1, p1 in xs for h, n2, p2 in ys
               if (u := g & h) != false]
        if len(out) > self.max_moves:
            raise TooLarge(f"the general translator gave up: more than {self.max_moves} "
                           "moves from one state")
        return out

    def expand(self, f: Formula) -> list:
        got = self.expansions.get(f)
        if got is not None:
            return got
        S = self.space
        op = f.op
        stay = [(S.true, frozenset((f,)), _EMPTY)]
        if op == "true":
            got = [(S.true, _EMPTY, _EMPTY)]
        elif op == "false":
            got = []
        elif op == "ap":
            got = [(S.var(f.name), _EMPTY, _EMPTY)]
        elif op == "!":
            got = [(~S.var(f.args[0].name), _EMPTY, _EMPTY)]
        elif op == "&":
            got = [(S.true, _EMPTY, _EMPTY)]
            for a in f.args:
                got = self.product(got, self.expand(a))
        elif op == "|":
            got = [x for a in f.args for x in self.expand(a)]
        elif op == "X":
            got = [(S.true, frozenset(_conjuncts(f.args[0])), _EMPTY)]
        elif op in ("F", "U"):
            self.eventualities.setdefault(f, len(self.eventualities))
            a, b = (None, f.args[0]) if op == "F" else f.args
            later = [(S.true, frozenset((f,)), frozenset((f,)))]
            got = self.expand(b) + (later if a is None else self.product(self.expand(a), later))
        elif op == "G":
            got = self.product(self.expand(f.args[0]), stay)
        elif op == "R":
            a, b = f.args
            got = self.product(self.expand(b), self.expand(a) + stay)
        else:  # pragma: no cover - _core removed every other operator
            raise AssertionError(op)
        got = self.expansions[f] = _pruned(S, got)
        return got

    def moves(self, state: frozenset) -> list:
        got = [(self.space.true, _EMPTY, _EMPTY)]
        for f in sorted(state, key=str):
            got = self.product(got, self.expand(f))
            if not got:
                break
        return _pruned(self.space, [(u, _absorbed(n), p) for u, n, p in got])

    # -- the automaton

    def run(self) -> Automaton:
        start = ("init",)
        ids: dict = {start: 0}
        order: list = [start]
        edges: dict[int, list] = {}
        for node in order:  # grows while it is walked
            S = _absorbed(frozenset(_conjuncts(self.formula))) if node == start else node[0]
            out = []
            for u, nxt, promises in self.moves(S):
                target = (nxt, promises)
                k = ids.get(target)
                if k is None:
                    if len(order) >= self.max_states:
                        raise TooLarge(f"the general translator gave up: more than "
                                       f"{self.max_states} states")
                    k = ids[target] = len(order)
                    order.append(target)
                out.append((u, k))
            edges[ids[node]] = out
        acceptance = [[k for k, node in enumerate(order) if k and e not in node[1]]
                      for e in self.eventualities]
        names = ["init"] + ["{" + ", ".join(sorted(str(s) for s in S)) + "}" for S, _ in order[1:]]
        aut = Automaton(len(order), 0, edges, acceptance, names, self.space)
        return aut.trimmed().reduced().determinized()


def _absorbed(obligations: frozenset) -> frozenset:
    """Drop the obligations implied by others: ``true``, and ``a`` beside ``G a`` (so
    ``G F a`` absorbs ``F a``)."""
    if not any(f.op in ("G", "true") for f in obligations):
        return obligations
    return frozenset(f for f in obligations if f.op != "true" and ltl.G(f) not in obligations)


def _pruned(space: Space, moves: list) -> list:
    """Moves with the same obligations and promises merged; dominated moves dropped."""
    merged: dict = {}
    for u, n, p in moves:
        key = (n, p)
        merged[key] = merged[key] | u if key in merged else u
    items = [(u, n, p) for (n, p), u in merged.items()]
    if len(items) > 64:  # the quadratic test pays off on the small sets of a tableau
        return items
    false = space.false
    keep = []
    for i, (u, n, p) in enumerate(items):
        if not any(j != i and n2 <= n and p2 <= p and (u & ~u2) == false
                   for j, (u2, n2, p2) in enumerate(items)):
            keep.append((u, n, p))
    return keep
