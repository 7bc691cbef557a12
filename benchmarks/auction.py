"""Time of one full skill selection (all auction rounds) for growing teams.

Check and deliver with one station per robot: robot i serves stations i and i+1
(a ring), so every station has two capable robots and the task has as many
components as the team has robots. Each robot has its own task automaton and its
own task model, as on separate machines; the auction runs in one process.

Reported per team size: the first selection (cold: every option planned; ``plans``
counts the options solved, each once for every start state, in a policy cache the
team shares; best of ``COLD_REPEAT`` fresh teams), the first selection of fresh teams whose cache is
a folder an earlier team filled (cached: the persistent cache of a second run; every
option is read, none solved, so cold - cached is what planning costs and cached is the
floor that faster planning cannot go below) and a re-selection after the progress moved
(warm, best of 7: the realistic case during a run, options come from the robots' memo and
are re-valued). Goal (issue 10): the first selection of 10 robots at most 5x the warm one. An auction of N robots
has N rounds with one bid per unassigned robot, N(N+1)/2 bids in all, so each
robot's share of the work is N bids: the baseline is the time per bid of the
2-robot team in the same run, and ratio 1.0 means each robot's work grows
linearly with the team.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))

from coord_models import check_and_deliver, mobile  # noqa: E402
from skillweave.coordinator.auction import Context, run_auction  # noqa: E402
from skillweave.coordinator.automata import Product  # noqa: E402
from skillweave.coordinator.task_model import TaskModel, ValueTable  # noqa: E402
from skillweave.policy.cache import PolicyCache  # noqa: E402

SIZES = (2, 5, 10, 20, 50)
REPEAT = 7
COLD_REPEAT = 3


def build(n: int, folder: str | None = None):
    stations = [f"A{i + 1}" for i in range(n)]
    task = check_and_deliver(*stations)
    shared = task.automaton()
    models = {}
    cache = PolicyCache(folder)
    for i in range(n):
        mine = tuple(dict.fromkeys((stations[i], stations[(i + 1) % n])))
        mdp = mobile(mine, travel=4.0 + (i % 7)).compile()
        aut = Product(shared.components, shared.labels)
        models[f"R{i + 1:02d}"] = TaskModel(f"R{i + 1:02d}", aut, mdp, ValueTable(aut), cache.view())
    knowledge = {f"status_{s}": "u" for s in stations}
    ctx = Context(shared.initial, {r: m.private(m.mdp.initial) for r, m in models.items()}, knowledge)
    return models, ctx


def select(models, ctx):
    bidders = {r: (lambda c, k, m=m: m.bid(c, k, m.mdp.initial)[0]) for r, m in models.items()}
    return run_auction(bidders, ctx)


def main() -> None:
    print(f"{'robots':>6} {'bids':>5} {'plans':>5} {'cold ms':>8} {'cached ms':>9} {'warm ms':>8} {'us/bid':>7} "
          f"{'ratio':>6} {'per robot ms':>12} {'cold/warm':>10} {'cached/warm':>11}")
    base = None
    for n in SIZES:
        colds = []
        for _ in range(COLD_REPEAT):  # each on a fresh team and cache
            models, ctx = build(n)
            t0 = time.perf_counter()
            first = select(models, ctx)
            colds.append(time.perf_counter() - t0)
        cold = min(colds)
        plans = sum(m.cache.misses for m in models.values())
        with tempfile.TemporaryDirectory() as folder:
            select(*build(n, folder))  # an earlier run fills the folder
            cached = []
            for _ in range(COLD_REPEAT):
                team, start = build(n, folder)
                t0 = time.perf_counter()
                select(team, start)
                cached.append(time.perf_counter() - t0)
        # the progress moves by the first award's expected outcome: a re-auction
        moved = ctx.after(min(first.awards.values(), key=lambda b: b.round))
        select(models, moved)
        warm = []
        for _ in range(REPEAT):
            t0 = time.perf_counter()
            a = select(models, moved)
            warm.append(time.perf_counter() - t0)
        w = min(warm)
        bids = sum(n - k for k in range(len(a.awards) + (0 if len(a.awards) == n else 1)))
        per_bid = w / bids
        base = base or per_bid
        print(f"{n:>6} {bids:>5} {plans:>5} {cold * 1e3:>8.1f} {min(cached) * 1e3:>9.1f} {w * 1e3:>8.2f} "
              f"{per_bid * 1e6:>7.1f} {per_bid / base:>6.2f} {w / n * 1e3:>12.3f} {cold / w:>10.1f} "
              f"{min(cached) / w:>11.1f}")


if __name__ == "__main__":
    main()
