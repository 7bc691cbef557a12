"""Allocation baselines (issue 7): the auction against greedy and the centralized optimum.

One run, Experiment I (two TIAGo bases, phi1 = check-and-deliver at A1-A3), every
allocator in the same model-level simulation (`benchmarks/alloc/team.py`) on the
same seeds, which also fix the stations' products (common random numbers):

- optimum: value iteration on the joint model of both robots, the world's belief and
  the task monitor (`benchmarks/alloc/joint.py`), executed as a policy;
- greedy: each idle robot takes the nearest available sub-task;
- auction: the team runtime's own agents and auctions (`benchmarks/alloc/auctioneer.py`).

Then a larger instance, three bases and four stations (`benchmarks/alloc/lab4.yaml`,
`tiago4.yaml`), too large for the exact optimum: the auction against greedy.

Prints the mean task-iteration time of each (one iteration from the start, both
robots at home), the ratios auction/optimum and auction/greedy with paired-bootstrap
95 % intervals, and then the simulated-to-wall speed of the full Experiment IV run.
Run: ``.venv/bin/python benchmarks/allocation.py [seeds] [--recheck]``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from skillweave.policy.cache import PolicyCache

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.alloc.auctioneer import Auction  # noqa: E402
from benchmarks.alloc.greedy import Greedy  # noqa: E402
from benchmarks.alloc.joint import TOLERANCE, Optimum, build, solve  # noqa: E402
from benchmarks.alloc.team import (ROOT, effort, experiment1, larger, mean_iteration_time,  # noqa: E402
                                   undelivered)

SEEDS = 200
HORIZON = 900.0        # s: a run that has not completed its iteration by then is cut off
BOOTSTRAP = 4000
LONG, LONG_SEEDS = 5, 20   # the multi-iteration runs
LARGER_SEEDS = 100         # the larger instance (3 bases, 4 stations)


def interval(values: np.ndarray) -> str:
    """Mean and 95 % interval; with cut-off runs, a lower bound (they count at the horizon)."""
    cut = int(np.sum(~np.isfinite(values)))
    if cut:
        bound = np.minimum(values, HORIZON).mean()
        return f">= {bound:.1f} s ({cut} of {values.size} runs cut off at {HORIZON:.0f} s)"
    half = 1.96 * values.std(ddof=1) / np.sqrt(values.size)
    return f"{values.mean():.1f} +- {half:.1f} s"


def ratio(a: np.ndarray, b: np.ndarray, rng) -> str:
    """mean(a) / mean(b) over the same seeds, with a paired bootstrap 95 % interval."""
    a, b = np.minimum(a, HORIZON), np.minimum(b, HORIZON)   # cut-off runs count at the horizon
    idx = rng.integers(0, a.size, size=(BOOTSTRAP, a.size))
    boot = a[idx].mean(axis=1) / b[idx].mean(axis=1)
    lo, hi = np.percentile(boot, [2.5, 97.5])
    return f"{a.mean() / b.mean():5.3f}  [{lo:5.3f}, {hi:5.3f}]"


def experiment4_speed() -> None:
    try:
        from skillweave.shell.simulation import run_scenario
    except ImportError:
        print("Experiment IV speed: skillweave.shell.simulation.run_scenario not available")
        return
    with tempfile.TemporaryDirectory() as out:
        started = time.perf_counter()
        try:
            result = run_scenario(str(ROOT / "scenarios" / "experiment4.yaml"), duration=900, seed=1,
                                  out=out, progress=False)
        except Exception as e:  # the shell's run is not ours to fix here: say what happened
            print(f"Experiment IV speed: the run failed: {type(e).__name__}: {e}")
            return
        wall = time.perf_counter() - started
    print(f"Experiment IV, {result.simulated:.0f} simulated s in {wall:.1f} s wall "
          f"(simulation loop {result.wall:.1f} s): {result.simulated / wall:.0f} simulated s per wall s; "
          f"goal 900 s in < 15 s: {'met' if wall < 15 else 'not met'}; "
          f"{result.iterations} iterations, task holds: {result.task_holds}")


def larger_instance(rng, seeds: int = LARGER_SEEDS) -> None:
    """Three bases, four stations: too large for the exact optimum; greedy is the baseline."""
    inst = larger()
    cache = PolicyCache(capacity=100_000)
    t = time.perf_counter()
    runs = {name: mean_iteration_time(inst, make, range(seeds), horizon=HORIZON)
            for name, make in (("greedy", Greedy), ("auction", lambda: Auction(inst, cache)))}
    r = np.minimum(runs["auction"], HORIZON).mean() / runs["greedy"].mean()
    print(f"{inst.name}; robot MDP {inst.mdp.n_states} states; {seeds} seeds, one iteration each: "
          f"greedy {interval(runs['greedy'])}, auction {interval(runs['auction'])} "
          f"({time.perf_counter() - t:.1f} s wall)")
    print(f"auction / greedy  = {ratio(runs['auction'], runs['greedy'], rng)}   goal <= 0.90: "
          f"{'met' if r <= 0.90 else 'not met'}")


def main(seeds: int = SEEDS, recheck: bool = False) -> None:
    started = time.perf_counter()
    inst = experiment1()
    print(f"{inst.name}; robot MDP {inst.mdp.n_states} states; durations in whole {inst.unit:g} s; "
          f"{seeds} seeds, one iteration each from home")

    t = time.perf_counter()
    model = build(inst)
    t_build = time.perf_counter() - t
    t = time.perf_counter()
    V, best, sweeps, change = solve(model)
    t_solve = time.perf_counter() - t
    print(f"joint model: {model.n_states} decision states, {len(model.row_state)} (state, joint action) "
          f"rows, {model.P.nnz} transitions; built in {t_build:.1f} s; value iteration {sweeps} sweeps "
          f"in {t_solve:.1f} s to a change below {TOLERANCE:g} s (last {change:.1e} s); "
          f"optimal expected iteration time {V[0]:.2f} s")

    cache = PolicyCache(capacity=100_000)   # options are pure functions of their inputs
    runs = {}
    for name, make in (("optimum", lambda: Optimum(model, best)),
                       ("greedy", Greedy),
                       ("auction", lambda: Auction(inst, cache))):
        t = time.perf_counter()
        kept: list[tuple] = []
        runs[name] = mean_iteration_time(inst, make, range(seeds), horizon=HORIZON,
                                         inspect=lambda sim: kept.append((undelivered(sim),) + effort(sim)))
        lost, drives, idle = np.array(kept, dtype=float).T
        print(f"  {name:8s} mean iteration time {interval(runs[name])}; per run {drives.mean():.1f} drives, "
              f"{idle.mean():.1f} robot-s idle; products loaded and never delivered {int(lost.sum())}   "
              f"({time.perf_counter() - t:.1f} s wall)")

    rng = np.random.default_rng(0)
    auction, optimum, greedy = runs["auction"], runs["optimum"], runs["greedy"]
    r_opt = np.minimum(auction, HORIZON).mean() / optimum.mean()
    print(f"auction / optimum = {ratio(auction, optimum, rng)}   goal <= 1.10: "
          f"{'met' if r_opt <= 1.10 else 'not met'}")
    print(f"auction / greedy  = {ratio(auction, greedy, rng)}")
    print(f"greedy  / optimum = {ratio(greedy, optimum, rng)}")
    print(f"optimum in the simulation vs its value: {optimum.mean():.2f} s vs {V[0]:.2f} s")

    t = time.perf_counter()
    many = {name: mean_iteration_time(inst, make, range(LONG_SEEDS), LONG, horizon=LONG * HORIZON)
            for name, make in (("greedy", Greedy), ("auction", lambda: Auction(inst, cache)))}
    print(f"{LONG} iterations per run, {LONG_SEEDS} seeds (values learned online, later iterations "
          f"prepared in parallel), per iteration: greedy {interval(many['greedy'])}, auction "
          f"{interval(many['auction'])} ({time.perf_counter() - t:.1f} s wall)")

    # May a robot re-check a station whose product it took, instead of delivering it?
    # If the task accepted that, the optimum allowed it would be faster.
    if recheck:   # all three stations: about 2 M states, 90 s and 3.3 GB more
        del model, best
        exploit = build(inst, recheck_taken=True)
        V_exploit, best_exploit, _, _ = solve(exploit)
        shortcut = mean_iteration_time(inst, lambda: Optimum(exploit, best_exploit), range(seeds))
        print(f"optimum allowed to re-check an emptied station: expected {V_exploit[0]:.2f} s "
              f"(intended {V[0]:.2f} s), simulated {interval(shortcut)}; "
              f"auction / it = {ratio(auction, shortcut, rng)}")
    else:
        two = experiment1(stations=("A1", "A2"))
        intended = solve(build(two))[0][0]
        exploited = solve(build(two, recheck_taken=True))[0][0]
        verdict = "a shortcut the task accepts" if exploited < intended - 1e-6 else "no shortcut"
        print(f"stations A1, A2: optimum {intended:.2f} s; allowed to re-check an emptied station "
              f"{exploited:.2f} s ({verdict}; --recheck: all three stations)")
    larger_instance(rng)
    print(f"allocation part: {time.perf_counter() - started:.1f} s wall")
    experiment4_speed()
    print(f"total: {time.perf_counter() - started:.1f} s wall")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("seeds", nargs="?", type=int, default=SEEDS)
    parser.add_argument("--recheck", action="store_true",
                        help="also the optimum allowed to re-check an emptied station (3 stations)")
    args = parser.parse_args()
    main(args.seeds, args.recheck)
