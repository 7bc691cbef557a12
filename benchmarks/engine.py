"""Ticks per second of the behaviour engine against py_trees on an equivalent tree.

The machine: a state machine (14 leaves and a concurrency) holding a concurrency of
3 state machines of 12 leaves each: 50 leaf states, 3 levels. Each leaf runs for
``LEAF_TICKS`` ticks, then succeeds. py_trees gets the same shape: a memory Sequence
holding a SuccessOnAll Parallel of memory Sequences, with leaves that count the same.
Both are run to completion repeatedly; the ratio is ours over theirs (>1 = faster).
Our figure includes the runner's clock check and one event subscriber; py_trees emits
no events.

    .venv/bin/python benchmarks/engine.py [--quick]
"""

from __future__ import annotations

import argparse
import time

import py_trees
from py_trees.common import ParallelPolicy, Status

from skillweave.behaviors.containers import Concurrency, StateMachine
from skillweave.behaviors.runner import Runner
from skillweave.clock import SimClock
from skillweave.events import EventBus
from skillweave.states.base import State

OUTER, BRANCHES, INNER = 14, 3, 12
LEAF_TICKS = 20


class Count(State):
    outcomes = ("done",)

    def __init__(self, ticks: int):
        self.ticks = ticks
        self.left = 0

    def on_enter(self, userdata):
        self.left = self.ticks

    def execute(self, userdata):
        self.left -= 1
        return "done" if self.left <= 0 else None


class PtCount(py_trees.behaviour.Behaviour):
    def __init__(self, name, ticks):
        super().__init__(name)
        self.ticks = ticks
        self.left = 0

    def initialise(self):
        self.left = self.ticks

    def update(self):
        self.left -= 1
        return Status.SUCCESS if self.left <= 0 else Status.RUNNING


def chain(machine: StateMachine, names: list[str], last: str) -> None:
    for i, name in enumerate(names):
        machine.add(name, Count(LEAF_TICKS), {"done": names[i + 1] if i + 1 < len(names) else last})


def ours() -> StateMachine:
    root = StateMachine(["done"], initial="o0")
    half = OUTER // 2
    chain(root, [f"o{i}" for i in range(half)], "par")
    par = Concurrency(["done"], [("done", "all", {f"b{b}": "done" for b in range(BRANCHES)})], scoped=False)
    for b in range(BRANCHES):
        branch = StateMachine(["done"], initial=f"i{b}_0", scoped=False)
        chain(branch, [f"i{b}_{i}" for i in range(INNER)], "done")
        par.add(f"b{b}", branch)
    root.add("par", par, {"done": f"o{half}"})
    chain(root, [f"o{i}" for i in range(half, OUTER)], "done")
    root.name = "bench"
    return root


def theirs() -> py_trees.behaviour.Behaviour:
    half = OUTER // 2
    par = py_trees.composites.Parallel("par", policy=ParallelPolicy.SuccessOnAll(), children=[
        py_trees.composites.Sequence(f"b{b}", memory=True,
                                     children=[PtCount(f"i{b}_{i}", LEAF_TICKS) for i in range(INNER)])
        for b in range(BRANCHES)])
    return py_trees.composites.Sequence("bench", memory=True, children=[
        *[PtCount(f"o{i}", LEAF_TICKS) for i in range(half)], par,
        *[PtCount(f"o{i}", LEAF_TICKS) for i in range(half, OUTER)]])


def run_ours(total_ticks: int, record_events: bool) -> tuple[float, int, int]:
    clock, bus = SimClock(), EventBus()
    events: list = []
    if record_events:
        bus.subscribe(events.append)
    runner = Runner(ours(), clock, bus, {}, robot="bench", rate=10.0)
    ticks = runs = 0
    t0 = time.perf_counter()
    while ticks < total_ticks:
        runner.start()
        runs += 1
        while not runner.done:
            runner.tick()
            clock.advance(0.1)
            ticks += 1
    return time.perf_counter() - t0, ticks, runs


def run_theirs(total_ticks: int) -> tuple[float, int, int]:
    root = theirs()
    root.setup_with_descendants()
    ticks = runs = 0
    t0 = time.perf_counter()
    while ticks < total_ticks:
        runs += 1
        while True:
            root.tick_once()
            ticks += 1
            if root.status != Status.RUNNING:
                break
    return time.perf_counter() - t0, ticks, runs


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer ticks (a smoke run)")
    args = parser.parse_args()
    total = 5_000 if args.quick else 60_000
    run_ours(1000, False), run_theirs(1000)  # warm up
    best, per_run = {}, {}
    for name, fn in (("skillweave", lambda: run_ours(total, True)),
                     ("skillweave, no subscriber", lambda: run_ours(total, False)),
                     ("py_trees", lambda: run_theirs(total))):
        trials = [fn() for _ in range(3)]
        seconds, ticks, runs = min(trials)
        best[name] = ticks / seconds
        per_run[name] = seconds / runs
        print(f"{name:28s} {ticks / seconds:12,.0f} ticks/s  ({ticks} ticks, {runs} runs, best of 3)")
    ratio = best["skillweave"] / best["py_trees"]
    print(f"ratio skillweave / py_trees: {ratio:.2f} in ticks/s (goal: >= 1), "
          f"{per_run['py_trees'] / per_run['skillweave']:.2f} in whole runs/s "
          "(py_trees' sequences tick the next child in the same tick, so its runs take fewer ticks)")
    per_tick = 1e6 / best["skillweave"]
    print(f"one tick of the 50-state machine: {per_tick:.1f} us; 4 robots x 9000 ticks: "
          f"{4 * 9000 * per_tick / 1e6:.2f} s")


if __name__ == "__main__":
    main()
