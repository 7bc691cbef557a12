"""Symbolic transition guards: BDDs inside automata, DNFs at the planning interface.

Automata, products and the translator keep guards as binary decision diagrams of a
:class:`Space` (one BDD manager each; none is global, so two tasks live side by side).
Planning and the task model read guards as DNFs: a cube is a sorted tuple of
``(proposition, polarity)``, a DNF a tuple of cubes, ``()`` false and ``((),)`` true
(docs/interfaces.md). ``Space.dnf`` gives that view as an irredundant sum of prime
implicants (Minato–Morreale), cached per BDD node, so it is also the short formula
``spec --automaton`` prints. The alphabet 2^|AP| is never enumerated.
"""

from __future__ import annotations

import sys


def _import_dd():
    """dd's CUDD bindings, else its pure-Python package (the wheel ships CUDD), without
    networkx: dd imports it, when installed, only to draw BDDs as graphs, which nothing
    here does, and that import was half a second of every command's start-up. A
    ``None`` in ``sys.modules`` makes it an ImportError, which dd expects; the entry
    goes again at once, so a later import of networkx works."""
    blocked = "networkx" not in sys.modules
    if blocked:
        sys.modules["networkx"] = None
    try:
        try:
            from dd import cudd
            return cudd
        except ImportError:  # pragma: no cover - depends on the installed wheel
            from dd import autoref
            return autoref
    finally:
        if blocked:
            del sys.modules["networkx"]


_dd = _import_dd()

if _dd.__name__ == "dd.cudd":
    def _manager():
        # CUDD sizes its tables from these (they grow on demand): the defaults would
        # cost 12 ms and 6 MB per manager, and every automaton has one. Guards are
        # small, so dynamic reordering buys nothing; it was a third of the time of
        # exploring a full product (sifting tens of thousands of fresh conjunctions)
        bdd = _dd.BDD(memory_estimate=2 ** 20, initial_cache_size=2 ** 8)
        bdd.configure(reordering=False)
        return bdd
else:  # pragma: no cover - depends on the installed wheel
    def _manager():
        return _dd.BDD()

from skillweave.coordinator import ltl

TRUE_DNF: tuple = ((),)
FALSE_DNF: tuple = ()


def cube_and(a: tuple, b: tuple) -> tuple | None:
    """The conjunction of two cubes, or None when they contradict each other."""
    merged = dict(a)
    for p, v in b:
        if merged.get(p, v) != v:
            return None
        merged[p] = v
    return tuple(sorted(merged.items()))


def dnf_and(a: tuple, b: tuple) -> tuple:
    out = []
    for x in a:
        for y in b:
            c = cube_and(x, y)
            if c is not None:
                out.append(c)
    return simplify(out)


def dnf_or(*items: tuple) -> tuple:
    return simplify([c for d in items for c in d])


def dnf_not(a: tuple) -> tuple:
    out: tuple = TRUE_DNF
    for cube in a:
        out = dnf_and(out, tuple(((lit[0], not lit[1]),) for lit in cube))
        if not out:
            break
    return out


def holds(dnf: tuple, true_props) -> bool:
    """True iff some cube holds when exactly ``true_props`` are true (plain loops: the
    task model and the monitors test guards tens of thousands of times a run, and
    ``any``/``all`` over generators cost three times as much)."""
    for cube in dnf:
        for p, v in cube:
            if (p in true_props) != v:
                break
        else:
            return True
    return False


def props(dnf: tuple) -> frozenset[str]:
    return frozenset(p for cube in dnf for p, _ in cube)


def simplify(cubes) -> tuple:
    """Drop subsumed cubes and merge pairs that differ in one literal's polarity."""
    work = set(map(tuple, map(sorted, cubes)))
    if len(work) <= 1:
        return tuple(work)
    if _unmergeable(work):
        return _irredundant(sorted(work))
    changed = True
    while changed:
        changed = False
        for c in list(work):
            for i, (p, v) in enumerate(c):
                # c with p's polarity flipped, still sorted: no other literal of c has p,
                # unless it is (p, not v) itself, and then the flip merges into it
                flipped = (p, not v)
                rest = c[:i] + c[i + 1:]
                partner = rest if flipped in rest else c[:i] + (flipped,) + c[i + 1:]
                if partner in work:
                    work.discard(c)
                    work.discard(partner)
                    work.add(c[:i] + c[i + 1:])
                    changed = True
                    break
            if changed:
                break
    cubes = sorted(work, key=lambda c: (len(c), c))
    kept: list[tuple] = []
    for c in cubes:
        s = set(c)
        if not any(set(k) <= s for k in kept):
            kept.append(c)
    return tuple(sorted(kept))


def _unmergeable(work: set) -> bool:
    """No two cubes of ``work`` are on the same propositions and none holds one twice:
    then no cube has a partner to merge with (one literal flipped: the same
    propositions), as is the case for most guards (a robot's options simplify a
    hundred of them per selection and merge few). Plain loops: faster on a few cubes."""
    seen = set()
    for c in work:
        props = frozenset(dict(c))
        if len(props) < len(c) or props in seen:
            return False
        seen.add(props)
    return True


def _irredundant(cubes: list) -> tuple:
    """`simplify` of sorted cubes that cannot merge (`_unmergeable`): those no other
    cube subsumes (what its greedy pass keeps: subsumption is transitive, so a subsumed
    cube also has a subsumer that is kept)."""
    if len(set(map(len, cubes))) == 1:        # of one length: none subsumes another
        return tuple(cubes)
    sets = list(map(frozenset, cubes))
    kept = []
    for c, s in zip(cubes, sets):
        for t in sets:
            if t < s:
                break
        else:
            kept.append(c)
    return tuple(kept)


def of_formula(f: ltl.Formula) -> tuple:
    """The DNF of a propositional formula; raises ValueError on a temporal operator."""
    if not ltl.is_propositional(f):
        raise ValueError(f"a guard must be propositional, not {f}")
    return _dnf(ltl.nnf(f))


def _dnf(f: ltl.Formula) -> tuple:
    op = f.op
    if op == "true":
        return TRUE_DNF
    if op == "false":
        return FALSE_DNF
    if op == "ap":
        return (((f.name, True),),)
    if op == "!":
        return (((f.args[0].name, False),),)
    if op == "|":
        return dnf_or(*(_dnf(a) for a in f.args))
    out = TRUE_DNF
    for a in f.args:
        out = dnf_and(out, _dnf(a))
    return out


def show(dnf: tuple) -> str:
    if dnf == TRUE_DNF:
        return "true"
    if not dnf:
        return "false"
    # lists, not generators: join makes one of them anyway (every option's name is one)
    return " | ".join([" & ".join([p if v else "!" + p for p, v in c]) or "true" for c in dnf])


class Space:
    """A BDD manager and its propositions: the guards of one task, product or translation."""

    def __init__(self):
        self.bdd = _manager()
        self.true = self.bdd.true
        self.false = self.bdd.false
        self._vars: dict = {}
        self._of_dnf: dict = {}
        self._dnf: dict = {}

    def var(self, p: str):
        got = self._vars.get(p)
        if got is None:
            if p not in self.bdd.vars:
                self.bdd.declare(p)
            got = self._vars[p] = self.bdd.var(p)
        return got

    def of_dnf(self, dnf: tuple):
        got = self._of_dnf.get(dnf)
        if got is None:
            got = self.false
            for cube in dnf:
                c = self.true
                for p, v in cube:
                    c &= self.var(p) if v else ~self.var(p)
                got |= c
            self._of_dnf[dnf] = got
        return got

    def of_formula(self, f: ltl.Formula):
        return self.of_dnf(of_formula(f))

    def dnf(self, u) -> tuple:
        """The DNF view of ``u``: an irredundant cover by prime implicants, sorted."""
        got = self._dnf.get(u)
        if got is None:
            cubes = self._isop(u, u, {})[0]
            got = self._dnf[u] = tuple(sorted(tuple(sorted(c)) for c in cubes))
        return got

    def of_cover(self, cover: tuple):
        """The BDD of ``cover``, a sorted irredundant cover that ``dnf`` is known to give
        it in this space's variable order (a renamed automaton's guards), kept as its
        DNF view so that it is not computed again."""
        u = self.of_dnf(cover)
        self._dnf[u] = cover
        return u

    def show(self, u) -> str:
        return show(self.dnf(u))

    def props(self, u) -> frozenset[str]:
        return frozenset(self.bdd.support(u))

    def _isop(self, lower, upper, memo) -> tuple[list, object]:
        """Minato–Morreale: a cover c with lower <= c <= upper and its BDD."""
        if lower == self.false:
            return [], self.false
        if upper == self.true:
            return [()], self.true
        key = (lower, upper)
        got = memo.get(key)
        if got is not None:
            return got
        x = min((f for f in (lower, upper) if f.var is not None), key=lambda f: f.level).var
        let, v = self.bdd.let, self.bdd.var(x)
        l0, l1 = let({x: False}, lower), let({x: True}, lower)
        u0, u1 = let({x: False}, upper), let({x: True}, upper)
        c0, r0 = self._isop(l0 & ~u1, u0, memo)
        c1, r1 = self._isop(l1 & ~u0, u1, memo)
        cs, rs = self._isop((l0 & ~r0) | (l1 & ~r1), u0 & u1, memo)
        cover = ([c + ((x, False),) for c in c0] + [c + ((x, True),) for c in c1] + cs)
        got = memo[key] = (cover, (~v & r0) | (v & r1) | rs)
        return got
