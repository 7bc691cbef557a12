"""Build time and size of the task automaton: compositional product against the translator.

For the paper's tasks phi1..phi4 and a scaling series (check and deliver at k = 1..20
stations) this prints, in one run:

- *compositional*: the time until the task is ready for planning, i.e. the YAML is
  validated, every pattern's deterministic automaton is built, the task's emptiness is
  decided exactly (per group of proposition-sharing patterns) and the initial state's
  per-component moves and self-loops are known (best of 5); and the size of the lazy
  product (its reachable states, counted from the groups without building it);
- *translator*: the general Gastin-Oddoux translation of the same formula, in a child
  process stopped after a time budget (default 20 s, ``--budget``; its own size limits
  are lifted, so the figure is the translation itself); the series stops
  translating after the first time-out, as larger k only grow;
- the ratio translator / compositional, where both finished.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import time

from skillweave.coordinator.automata import translate
from skillweave.coordinator.taskspec import load_task, task_from_data

HERE = os.path.dirname(os.path.abspath(__file__))
TASKS = os.path.join(HERE, "..", "scenarios", "tasks")
REPEAT = 5


def ready_for_planning(make) -> tuple[float, object]:
    """Best-of time from nothing to a task whose initial options can be enumerated."""
    best, task = float("inf"), None
    for _ in range(REPEAT):
        t0 = time.perf_counter()
        task = make()
        aut = task.automaton()
        q = aut.initial
        aut.component_edges(q)
        for i in range(len(aut.components)):
            aut.self_loop(q, i)
        best = min(best, time.perf_counter() - t0)
    return best, task


def _translate_child(formula_text, out):
    t0 = time.perf_counter()
    aut = translate(formula_text, max_moves=10**9)  # only the time budget stops it
    out.put((time.perf_counter() - t0, len(aut.states), sum(len(aut.edges(q)) for q in aut.states)))


def translated(formula, budget: float):
    """(seconds, states, edges) of the general translation, or None after ``budget`` s."""
    out = mp.get_context("fork").Queue()
    child = mp.get_context("fork").Process(target=_translate_child, args=(str(formula), out))
    child.start()
    child.join(budget)
    if child.is_alive():
        child.terminate()
        child.join()
        return None
    return out.get()


def row(name, make, budget, translate_it=True):
    seconds, task = ready_for_planning(make)
    aut = task.automaton()
    counts = [len(c.states) for c in aut.components]
    sizes = (f"{counts[0]} x{len(counts)}" if len(set(counts)) == 1 and len(counts) > 3
             else "+".join(map(str, counts)))
    reach = aut.n_reachable
    result = translated(task.formula, budget) if translate_it else None
    if result is None:
        tr = f"> {budget:.0f} s" if translate_it else "skipped"
        cells = [tr, "-", "-", "-"]
    else:
        ts, n, e = result
        cells = [f"{ts * 1e3:.1f} ms", str(n), str(e), f"{ts / seconds:.0f}"]
    print(f"| {name} | {len(aut.components)} | {seconds * 1e3:.2f} ms | {sizes} | {reach} | "
          + " | ".join(cells) + " |", flush=True)
    return result is not None


def cd_task(k):
    return lambda: task_from_data({"task": {"name": f"cd{k}", "patterns": [
        {"pattern": "check_and_deliver", "station": f"A{i + 1}"} for i in range(k)]}})


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=float, default=20.0, help="translator time budget (s)")
    args = parser.parse_args()
    print("| task | patterns | compositional: ready for planning | component states | "
          "product states (lazy) | translator | translator states | translator edges | "
          "translator / compositional |")
    print("|---|---|---|---|---|---|---|---|---|")
    for k in range(1, 5):
        path = os.path.join(TASKS, f"phi{k}.yaml")
        row(f"phi{k}", lambda path=path: load_task(path), args.budget)
    go_on = True
    for k in range(1, 21):
        go_on = row(f"check_and_deliver x{k}", cd_task(k), args.budget, translate_it=go_on)


if __name__ == "__main__":
    main()
