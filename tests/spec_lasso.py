"""An LTL evaluator on lasso words, written for the tests only.

It reads the formula tree directly (no negation normal form, no automaton) and
computes every subformula at every position of ``prefix . cycle^omega`` by least and
greatest fixpoints, which is the textbook semantics of LTL on ultimately periodic words.
"""

from __future__ import annotations


def holds(f, prefix, cycle) -> bool:
    word = [frozenset(x) for x in prefix] + [frozenset(x) for x in cycle]
    n, loop = len(word), len(prefix)
    nxt = [i + 1 if i + 1 < n else loop for i in range(n)]
    memo: dict = {}

    def ev(g):
        got = memo.get(g)
        if got is not None:
            return got
        op, a = g.op, g.args
        if op == "ap":
            v = [g.name in w for w in word]
        elif op == "true":
            v = [True] * n
        elif op == "false":
            v = [False] * n
        elif op == "!":
            v = [not x for x in ev(a[0])]
        elif op == "&":
            vs = [ev(x) for x in a]
            v = [all(col) for col in zip(*vs)]
        elif op == "|":
            vs = [ev(x) for x in a]
            v = [any(col) for col in zip(*vs)]
        elif op == "->":
            x, y = ev(a[0]), ev(a[1])
            v = [(not p) or q for p, q in zip(x, y)]
        elif op == "<->":
            x, y = ev(a[0]), ev(a[1])
            v = [p == q for p, q in zip(x, y)]
        elif op == "X":
            x = ev(a[0])
            v = [x[nxt[i]] for i in range(n)]
        elif op == "F":
            v = _fix(n, nxt, lambda i, s, x=ev(a[0]): x[i] or s[nxt[i]], False)
        elif op == "G":
            v = _fix(n, nxt, lambda i, s, x=ev(a[0]): x[i] and s[nxt[i]], True)
        elif op == "U":
            x, y = ev(a[0]), ev(a[1])
            v = _fix(n, nxt, lambda i, s: y[i] or (x[i] and s[nxt[i]]), False)
        elif op == "W":
            x, y = ev(a[0]), ev(a[1])
            v = _fix(n, nxt, lambda i, s: y[i] or (x[i] and s[nxt[i]]), True)
        elif op == "R":
            x, y = ev(a[0]), ev(a[1])
            v = _fix(n, nxt, lambda i, s: y[i] and (x[i] or s[nxt[i]]), True)
        elif op == "M":
            x, y = ev(a[0]), ev(a[1])
            v = _fix(n, nxt, lambda i, s: y[i] and (x[i] or s[nxt[i]]), False)
        else:
            raise AssertionError(op)
        memo[g] = v
        return v

    return ev(f)[0]


def _fix(n, nxt, rule, start):
    """Least (start False) or greatest (start True) fixpoint of a positionwise rule."""
    s = [start] * n
    while True:
        t = [rule(i, s) for i in range(n)]
        if t == s:
            return s
        s = t
