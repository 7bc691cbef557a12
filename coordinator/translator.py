"""General LTL to Büchi translation (Gastin and Oddoux, CAV 2001).

The formula in negation normal form becomes a very weak alternating automaton whose
states are its subformulas; its runs become a transition-based generalized Büchi
automaton over sets of those states (one acceptance set per eventuality, ``U`` or
``F``), simplified by removing dominated transitions; each state records the
acceptance marks of the transition that entered it, which gives our state-based
acceptance. Safety and co-safety results are made deterministic by a subset
construction (exact for them), so the team's monitor can follow them. Guards stay
DNFs throughout: the alphabet is never enumerated.
"""

from __future__ import annotations

from collections import deque

from skillweave.coordinator import ltl
from skillweave.coordinator.automata import Automaton, TooLarge
from skillweave.coordinator.ltl import Formula

__all__ = ["translate"]

_EMPTY: frozenset = frozenset()


def translate(formula: Formula | str, max_states: int = 20000, max_moves: int = 10000) -> Automaton:
    """A Büchi automaton accepting exactly the words that satisfy ``formula``.

    Raises :class:`TooLarge` beyond ``max_states`` states or when one state's
    transitions, before simplification, exceed ``max_moves`` (conjoined recurrence
    obligations grow that way; write such tasks as patterns)."""
    f = ltl.parse(formula) if isinstance(formula, str) else formula
    f = ltl.simplify(_core(ltl.nnf(ltl.simplify(f))))
    return _Translation(f, max_states, max_moves).run()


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


def _and_cubes(a: frozenset, b: frozenset) -> frozenset | None:
    out = a | b
    for p, v in b:
        if (p, not v) in a:
            return None
    return out


def _product(xs: list, ys: list) -> list:
    out = []
    for ca, sa in xs:
        for cb, sb in ys:
            c = _and_cubes(ca, cb)
            if c is not None:
                out.append((c, sa | sb))
    return out


class _Translation:
    def __init__(self, formula: Formula, max_states: int, max_moves: int):
        self.formula = formula
        self.max_states = max_states
        self.max_moves = max_moves
        self.delta: dict[Formula, list] = {}
        self.finals: list[Formula] = []

    def product(self, xs: list, ys: list) -> list:
        out = _product(xs, ys)
        if len(out) > self.max_moves:
            raise TooLarge(f"the general translator gave up: more than {self.max_moves} "
                           "transitions from one state")
        return out

    # -- the alternating automaton: delta(psi) is a list of (cube, set of next states)

    def bar(self, f: Formula) -> list:
        """The DNF of ``f`` as sets of alternating-automaton states."""
        if f.op == "&":
            out = [(_EMPTY, _EMPTY)]
            for a in f.args:
                out = self.product(out, self.bar(a))
            return out
        if f.op == "|":
            return [x for a in f.args for x in self.bar(a)]
        if f.op == "false":
            return []
        if f.op == "true":
            return [(_EMPTY, _EMPTY)]
        return [(_EMPTY, frozenset((f,)))]

    def step(self, f: Formula) -> list:
        got = self.delta.get(f)
        if got is not None:
            return got
        op = f.op
        if op == "true":
            got = [(_EMPTY, _EMPTY)]
        elif op == "false":
            got = []
        elif op == "ap":
            got = [(frozenset(((f.name, True),)), _EMPTY)]
        elif op == "!":
            got = [(frozenset(((f.args[0].name, False),)), _EMPTY)]
        elif op == "&":
            got = [(_EMPTY, _EMPTY)]
            for a in f.args:
                got = self.product(got, self.step(a))
        elif op == "|":
            got = [x for a in f.args for x in self.step(a)]
        elif op == "X":
            got = self.bar(f.args[0])
        elif op == "F":
            got = self.step(f.args[0]) + [(_EMPTY, frozenset((f,)))]
            self.finals.append(f)
        elif op == "G":
            got = self.product(self.step(f.args[0]), [(_EMPTY, frozenset((f,)))])
        elif op == "U":
            a, b = f.args
            got = self.step(b) + self.product(self.step(a), [(_EMPTY, frozenset((f,)))])
            self.finals.append(f)
        elif op == "R":
            a, b = f.args
            got = self.product(self.step(a), self.step(b)) + \
                self.product(self.step(b), [(_EMPTY, frozenset((f,)))])
        else:  # pragma: no cover - _core removed every other operator
            raise AssertionError(op)
        got = _prune(got)
        self.delta[f] = got
        return got

    # -- the generalized Büchi automaton over sets of states

    def moves(self, S: frozenset) -> list:
        out = [(_EMPTY, _EMPTY)]
        for s in sorted(S, key=str):
            out = self.product(out, self.step(s))
            if not out:
                break
        return out

    def marks(self, cube: frozenset, target: frozenset) -> frozenset:
        got = []
        for k, t in enumerate(self.finals):
            if t not in target or any(t not in s2 and c2 <= cube and s2 <= target
                                      for c2, s2 in self.step(t)):
                got.append(k)
        return frozenset(got)

    def run(self) -> Automaton:
        init = self.bar(self.formula)
        # explore the alternating automaton first, so that every eventuality is known
        seen: set = set()
        queue = deque(s for _, S in init for s in S)
        while queue:
            s = queue.popleft()
            if s not in seen:
                seen.add(s)
                queue.extend(x for _, S in self.step(s) for x in S)
        start_moves = [m for _, S in init for m in self.moves(S)]
        ids: dict = {("init",): 0}
        order: list = [("init",)]
        edges: dict[int, list] = {}
        work = deque([(("init",), start_moves)])
        while work:
            node, moves = work.popleft()
            out = []
            for cube, S, m in _dominance([(c, S, self.marks(c, S)) for c, S in moves]):
                nxt = (S, m)
                if nxt not in ids:
                    if len(order) >= self.max_states:
                        raise TooLarge(f"the general translator stopped at {self.max_states} states")
                    ids[nxt] = len(order)
                    order.append(nxt)
                    work.append((nxt, self.moves(S)))
                out.append(((tuple(sorted(cube)),), ids[nxt]))
            edges[ids[node]] = out
        acceptance = [[ids[n] for n in order[1:] if k in n[1]] for k in range(len(self.finals))]
        names = ["init"] + ["{" + ", ".join(sorted(str(s) for s in S)) + "}" for S, _ in order[1:]]
        nba = Automaton(len(order), 0, edges, acceptance, names).trimmed().reduced()
        return nba.determinized()


def _prune(moves: list) -> list:
    """Drop (cube, S) when a weaker cube leads to a subset of S (same language)."""
    uniq = list(dict.fromkeys(moves))
    keep = []
    for i, (c, S) in enumerate(uniq):
        if not any(j != i and c2 <= c and S2 <= S and (c2, S2) != (c, S)
                   for j, (c2, S2) in enumerate(uniq)):
            keep.append((c, S))
    return keep


def _dominance(moves: list) -> list:
    """Gastin-Oddoux simplification: a transition is dropped when another one has a
    weaker guard, fewer obligations and at least its acceptance marks."""
    uniq = list(dict.fromkeys(moves))
    keep = []
    for i, (c, S, m) in enumerate(uniq):
        if not any(j != i and c2 <= c and S2 <= S and m2 >= m and (c2, S2, m2) != (c, S, m)
                   for j, (c2, S2, m2) in enumerate(uniq)):
            keep.append((c, S, m))
    return keep
