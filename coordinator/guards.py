"""Symbolic transition guards: DNFs over propositions, never the 2^|AP| alphabet.

A cube is a sorted tuple of ``(proposition, polarity)``; a DNF is a tuple of cubes,
``()`` is false and ``((),)`` is true (docs/interfaces.md). Internally a cube is also
handled as a pair of bit masks over a proposition index, which makes conjunction and
conflict tests one integer operation each.
"""

from __future__ import annotations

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
    """True iff some cube holds when exactly ``true_props`` are true."""
    return any(all((p in true_props) == v for p, v in cube) for cube in dnf)


def disjoint(a: tuple, b: tuple) -> bool:
    return all(cube_and(x, y) is None for x in a for y in b)


def props(dnf: tuple) -> frozenset[str]:
    return frozenset(p for cube in dnf for p, _ in cube)


def simplify(cubes) -> tuple:
    """Drop subsumed cubes and merge pairs that differ in one literal's polarity."""
    work = set(tuple(sorted(c)) for c in cubes)
    if len(work) <= 1:
        return tuple(work)
    changed = True
    while changed:
        changed = False
        for c in list(work):
            lits = set(c)
            for i, (p, v) in enumerate(c):
                partner = tuple(sorted((lits - {(p, v)}) | {(p, not v)}))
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


def canonical(dnf: tuple) -> tuple:
    """The Blake canonical form (all prime implicants): equal functions, equal tuples."""
    cubes = {frozenset(c) for c in dnf}
    cubes = {c for c in cubes if not any(d < c for d in cubes)}
    changed = True
    while changed:
        changed = False
        for x, y in [(x, y) for x in cubes for y in cubes if x != y]:
            clash = [p for p, v in x if (p, not v) in y]
            if len(clash) != 1:
                continue
            p = clash[0]
            merged = {l for l in x | y if l[0] != p}
            if any((q, not v) in merged for q, v in merged):
                continue
            new = frozenset(merged)
            if not any(c <= new for c in cubes):
                cubes = {c for c in cubes if not new <= c} | {new}
                changed = True
                break
    return tuple(sorted(tuple(sorted(c)) for c in cubes))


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
    return " | ".join(" & ".join(("" if v else "!") + p for p, v in c) or "true" for c in dnf)


class MaskIndex:
    """Numbers propositions so that cubes become ``(pos_mask, neg_mask)`` integer pairs."""

    def __init__(self):
        self.index: dict[str, int] = {}
        self.names: list[str] = []

    def bit(self, p: str) -> int:
        i = self.index.get(p)
        if i is None:
            i = self.index[p] = len(self.names)
            self.names.append(p)
        return 1 << i

    def cube(self, cube: tuple) -> tuple[int, int]:
        pos = neg = 0
        for p, v in cube:
            if v:
                pos |= self.bit(p)
            else:
                neg |= self.bit(p)
        return pos, neg

    def unmask(self, pos: int, neg: int) -> tuple:
        lits = []
        i = 0
        while pos or neg:
            if pos & 1:
                lits.append((self.names[i], True))
            elif neg & 1:
                lits.append((self.names[i], False))
            pos >>= 1
            neg >>= 1
            i += 1
        return tuple(sorted(lits))
