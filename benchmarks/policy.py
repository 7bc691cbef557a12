"""Policy layer benchmark: planning + evaluation on skill MDPs of 10^3, 10^4, 10^5 states,
and the memory of 245 cached policies (paper 8.2: 245 policies in about 200 MB).

Baselines, measured in the same run:
* planning: textbook value iteration on the whole MDP for both stages of the
  lexicographic objective (no restriction to the part the start reaches, no policy
  iteration); its figures must agree with ``plan``'s;
* evaluation: the dense fundamental matrix ``inv(I - Q)`` (10^3 states only);
* cache: the paper's 200 MB for 245 policies.

Run: .venv/bin/python benchmarks/policy.py [--quick]
"""

from __future__ import annotations

import math
import statistics
import sys
import tempfile
import time
import tracemalloc

import numpy as np
import scipy.sparse as sp

from skillweave.policy.cache import PolicyCache
from skillweave.policy.evaluation import evaluate
from skillweave.policy.mdp import Action, Duration, Effect, SkillMDP, Variable
from skillweave.policy.planner import plan


class Base:
    """Travel time between regions laid out on a grid, 4 m apart, at 0.5 m/s."""

    def __init__(self, regions):
        self.pos = {r: (4.0 * (i % 5), 4.0 * (i // 5)) for i, r in enumerate(regions)}

    def travel_time(self, origin, goal):
        return 2.0 + math.dist(self.pos[origin], self.pos[goal]) / 0.5


def factory(n_regions: int, n_stations: int):
    """A mobile robot: regions x carried product x known station statuses (u/b/r)."""
    stations = [f"A{i}" for i in range(1, n_stations + 1)]
    regions = stations + ["F"] + [f"R{i}" for i in range(n_regions - n_stations - 1)]
    variables = [Variable("loc", tuple(regions), "F"),
                 Variable("carry", ("n",) + tuple("p" + s for s in stations), "n")]
    variables += [Variable("st_" + s, ("u", "b", "r"), "u", shared=True, reset="iteration") for s in stations]
    actions = [Action("goto_" + t, "navigate", "navigate_to", (("region", t),), f"loc != '{t}'",
                      (Effect(0.97, "arrived", (("loc", t),)), Effect(0.03, "failed")),
                      Duration(function="base.travel_time", args=(("goal", t), ("origin", "loc"))))
               for t in regions]
    for s in stations:
        actions += [
            Action("check_" + s, "check", "check_station", (("station", s),), f"loc == '{s}' and st_{s} == 'u'",
                   (Effect(0.3, "ready", (("st_" + s, "r"),)), Effect(0.68, "busy", (("st_" + s, "b"),)),
                    Effect(0.02, "failed")), Duration(8.0)),
            Action("load_" + s, "load", "load_item", (("item", "p" + s), ("station", s)),
                   f"loc == '{s}' and st_{s} == 'r' and carry == 'n'",
                   (Effect(0.98, "loaded", (("carry", "p" + s), ("st_" + s, "u"))), Effect(0.02, "failed")),
                   Duration(20.0)),
            Action("unload_" + s, "unload", "unload_item", (("item", "p" + s), ("station", "F")),
                   f"loc == 'F' and carry == 'p{s}'",
                   (Effect(0.98, "unloaded", (("carry", "n"),)), Effect(0.02, "failed")), Duration(15.0)),
        ]
    labels = [("at_" + r, f"loc == '{r}'") for r in regions]
    labels += [(s + "_ready", f"st_{s} == 'r'") for s in stations]
    labels += [(s + "_unknown", f"st_{s} == 'u'") for s in stations]
    labels += [("carrying_" + s, f"carry == 'p{s}'") for s in stations]
    return SkillMDP(tuple(variables), tuple(labels), tuple(actions)), Base(regions), stations


def cond(**cube):
    return ((tuple(sorted(cube.items())),),)


def goals(stations):
    """Typical options of the task model: check, carry, and check under a constraint."""
    s, t = stations[0], stations[-1]
    return [
        ("check " + t, cond(**{t + "_unknown": False}), ()),
        ("fetch " + s, cond(**{"carrying_" + s: True}), ()),
        ("check " + s + " keeping " + t + " unknown", cond(**{s + "_unknown": False}),
         cond(**{t + "_unknown": True})),
    ]


def baseline_plan(mdp, start, goal, constraint, tol=1e-10):
    """The textbook route to the same option: value iteration on every state for the
    maximal reach probability, then for the minimal expected duration among the
    probability-optimal actions, then ``evaluate`` on the whole chain of the greedy
    policy. Returns (success probability, expected duration)."""
    n = mdp.n_states
    g, inside = mdp.mask(goal), mdp.mask(constraint)
    live = inside & ~g
    rows = np.repeat(np.arange(n), np.diff(mdp.choice_ptr))
    keep = live[rows]
    M, rs, d = mdp.choice_matrix[keep], rows[keep], mdp.choice_duration[keep]
    starts = np.flatnonzero(np.diff(np.r_[-1, rs]))
    owners = rs[starts]
    x = g.astype(float)
    for _ in range(100_000):
        best = np.maximum.reduceat(M @ x, starts)
        change = np.abs(best - x[owners]).max()
        x[owners] = best
        if change < tol * 1e-2:
            break
    act = live & (x > 0)  # the rest end the option
    good = act[rs] & ((M @ x) >= x[rs] - tol)
    M, rs, d = M[good], rs[good], d[good]
    starts = np.flatnonzero(np.diff(np.r_[-1, rs]))
    owners = rs[starts]
    t = np.zeros(n)
    for _ in range(1_000_000):
        best = np.minimum.reduceat(d + M @ t, starts)
        change = np.abs(best - t[owners]).max()
        t[owners] = best
        if change < 1e-10 * max(1.0, t.max()):
            break
    chosen = np.lexsort((d + M @ t, rs))[starts]
    P = sp.csr_matrix((np.ones(n - owners.size), (np.setdiff1d(np.arange(n), owners),) * 2), shape=(n, n))
    coo = M[chosen].tocoo()
    P = P + sp.csr_matrix((coo.data, (owners[coo.row], coo.col)), shape=(n, n))
    durations = np.zeros(n)
    durations[owners] = d[chosen]
    ev = evaluate(P, durations, np.eye(1, n, start).ravel(), ~act)
    return ev.success_probability(g), ev.expected_duration


def timed(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def bench_planning(sizes, repeat):
    print("planning + evaluation (median of %d; ms)" % repeat)
    print(f"{'states':>8} {'choices':>9} {'compile':>9}  {'option':<34} {'plan':>8} {'baseline':>9} {'ratio':>6}")
    for regions, stations in sizes:
        model, base, names = factory(regions, stations)
        t0 = time.perf_counter()
        mdp = model.compile({"base": base})
        compile_ms = (time.perf_counter() - t0) * 1e3
        mdp.graph  # built once per MDP, as in a running robot
        for label, goal, constraint in goals(names):
            t_plan, option = timed(lambda: plan(mdp, mdp.initial, goal, constraint), repeat)
            t_base, (p, d) = timed(lambda: baseline_plan(mdp, mdp.initial, goal, constraint), 1)
            assert abs(p - option.success_probability) < 1e-7, (p, option.success_probability)
            assert abs(d - option.expected_duration) < 1e-5 * max(1, d), (d, option.expected_duration)
            print(f"{mdp.n_states:>8} {mdp.n_choices:>9} {compile_ms:>9.0f}  {label:<34} "
                  f"{t_plan * 1e3:>8.1f} {t_base * 1e3:>9.1f} {t_base / t_plan:>6.1f}")
            compile_ms = 0


def bench_evaluation():
    print("\nevaluation of one policy chain (ms): sparse LU vs dense fundamental matrix")
    model, base, names = factory(10, 3)
    mdp = model.compile({"base": base})
    goal = cond(**{"carrying_" + names[0]: True})
    option = plan(mdp, mdp.initial, goal, ())
    n = mdp.n_states
    P = sp.lil_matrix((n, n))
    durations = np.zeros(n)
    absorbing = option.policy < 0
    for s in range(n):
        a = option.action(s)
        if a < 0:
            P[s, s] = 1.0
        else:
            P[s] = mdp.P[a][s]
            durations[s] = mdp.duration(s, a)
    P = P.tocsr()
    initial = np.eye(n)[mdp.initial]
    t_lu, ev = timed(lambda: evaluate(P, durations, initial, absorbing), 20)

    def dense():
        T = np.flatnonzero(~absorbing)
        Q = P[T][:, T].toarray()
        N = np.linalg.inv(np.eye(T.size) - Q)
        return initial[T] @ N @ durations[T]
    t_dense, want = timed(dense, 3)
    assert abs(want - ev.expected_duration) < 1e-6 * want
    print(f"{n:>8} states: sparse LU {t_lu * 1e3:.2f}  dense inverse {t_dense * 1e3:.2f}  "
          f"ratio {t_dense / t_lu:.1f}")


def bench_cache(count=245):
    print(f"\n{count} cached policies of the 10^4-state MDP (paper: 245 policies, about 200 MB)")
    model, base, names = factory(8, 5)
    mdp = model.compile({"base": base})
    targets = [cond(**{s + "_unknown": False}) for s in names] + \
              [cond(**{"carrying_" + s: True}) for s in names] + \
              [cond(**{"at_" + r: True}) for r in ("F", "R0", "R1")]
    rng = np.random.default_rng(1)
    starts = rng.choice(mdp.n_states, size=count, replace=False)
    with tempfile.TemporaryDirectory() as folder:
        cache = PolicyCache(folder, capacity=1000, max_bytes=2 ** 30)
        tracemalloc.start()
        before = tracemalloc.get_traced_memory()[0]
        stored = 0
        t0 = time.perf_counter()
        for i, s in enumerate(starts):
            if plan(mdp, int(s), targets[i % len(targets)], (), cache=cache) is not None:
                stored += 1
        elapsed = time.perf_counter() - t0
        traced = tracemalloc.get_traced_memory()[0] - before
        tracemalloc.stop()
        t_hit, _ = timed(lambda: [plan(mdp, int(s), targets[i % len(targets)], (), cache=cache)
                                  for i, s in enumerate(starts)], 1)
        disk = cache.disk_bytes()
        print(f"  {count} starts ({stored} options) from {cache.misses} solves (one per goal, every "
              f"start state) in {elapsed:.1f} s; all again from the cache in {t_hit * 1e3:.0f} ms "
              f"({cache.hits} hits)")
        print(f"  memory: {cache.bytes / 2 ** 20:.2f} MB counted, {traced / 2 ** 20:.2f} MB traced; "
              f"disk {disk / 2 ** 20:.2f} MB; paper 200 MB -> ratio {200 * 2 ** 20 / max(traced, 1):.0f}")


def main(argv):
    quick = "--quick" in argv
    sizes = [(10, 3), (8, 5)] + ([] if quick else [(20, 6)])
    bench_planning(sizes, repeat=3 if quick else 7)
    bench_evaluation()
    bench_cache(40 if quick else 245)


if __name__ == "__main__":
    main(sys.argv[1:])
