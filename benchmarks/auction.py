"""Time of one full skill selection (all auction rounds) for growing teams.

Check and deliver with one station per robot: robot i serves stations i and i+1
(a ring), so every station has two capable robots and the task has as many
components as the team has robots. Each robot has its own task automaton and its
own task model, as on separate machines; the auction runs in one process.

Reported per team size: the first selection (cold: every option planned), a
re-selection after the progress moved (warm: the realistic case during a run, most
options come from the robots' memo) and the per-robot time; the baseline is the
per-robot time of the 2-robot team measured in the same run, so ratio 1.0 means
linear growth.
"""

from __future__ import annotations

import os
import statistics
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))

from coord_models import check_and_deliver, mobile  # noqa: E402
from skillweave.coordinator.auction import Context, run_auction  # noqa: E402
from skillweave.coordinator.automata import Product  # noqa: E402
from skillweave.coordinator.task_model import TaskModel, ValueTable  # noqa: E402

SIZES = (2, 5, 10, 20, 50)


def build(n: int):
    stations = [f"A{i + 1}" for i in range(n)]
    task = check_and_deliver(*stations)
    shared = task.automaton()
    models = {}
    for i in range(n):
        mine = tuple(dict.fromkeys((stations[i], stations[(i + 1) % n])))
        mdp = mobile(mine, travel=4.0 + (i % 7)).compile()
        aut = Product(shared.components, shared.labels)
        models[f"R{i + 1:02d}"] = TaskModel(f"R{i + 1:02d}", aut, mdp, ValueTable(aut))
    knowledge = {f"status_{s}": "u" for s in stations}
    ctx = Context(shared.initial, {r: m.private(m.mdp.initial) for r, m in models.items()}, knowledge)
    return models, ctx


def select(models, ctx):
    bidders = {r: (lambda c, k, m=m: m.bid(c, k, m.mdp.initial)[0]) for r, m in models.items()}
    return run_auction(bidders, ctx)


def main() -> None:
    print(f"{'robots':>6} {'cold ms':>9} {'warm ms':>9} {'warm/robot':>11} {'ratio':>6} {'awards':>6}")
    base = None
    for n in SIZES:
        models, ctx = build(n)
        t0 = time.perf_counter()
        first = select(models, ctx)
        cold = time.perf_counter() - t0
        # the progress moves by the first award's expected outcome: a re-auction
        moved = ctx.after(min(first.awards.values(), key=lambda b: b.round))
        select(models, moved)
        warm = []
        for _ in range(5):
            t0 = time.perf_counter()
            a = select(models, moved)
            warm.append(time.perf_counter() - t0)
        w = statistics.median(warm)
        per = w / n
        base = base or per
        print(f"{n:>6} {cold * 1e3:>9.1f} {w * 1e3:>9.2f} {per * 1e3:>11.3f} {per / base:>6.2f} "
              f"{len(a.awards):>6}")


if __name__ == "__main__":
    main()
