"""Task automata: ready for planning, the full reachable product, and the translator.

For the paper's tasks phi1..phi4 and a scaling series (check and deliver at k = 1..20
stations) this prints, in one run:

- *ready for planning*: the YAML validated, every pattern's deterministic automaton
  built, the task's emptiness decided exactly (per group of proposition-sharing
  patterns) and the initial state's per-component moves and self-loops known (best of
  5), and the lazy product's reachable states (counted from the groups);
- *full product*: every reachable state of the task's product and every edge (one per
  source and target, its guard the BDD disjunction), explored breadth-first over
  ``Product.guard_edges`` (up to k = ``--full`` in the series);
- *translator*: the general translator on the task's literal formula (monolithic), in
  a child process stopped after ``--budget`` seconds (its own size limits lifted);
  the series stops translating after ``--full`` or the first time-out;
- the ratios full product / ready for planning and translator / ready for planning
  (same run), and the issue's Spot figures where it gives them (the anchors: Spot
  is not installed here, so they are quoted from issue 16, not measured).
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import time

from skillweave.coordinator.automata import translate
from skillweave.coordinator.ltl import parse
from skillweave.coordinator.taskspec import load_task, task_from_data

HERE = os.path.dirname(os.path.abspath(__file__))
TASKS = os.path.join(HERE, "..", "scenarios", "tasks")
REPEAT = 5
# issue 16's measurements of Spot 2.12 (not ours): by parts the product, monolithic ltl2tgba
ANCHORS = {"phi4": ("0.13 s by parts (576 st., 102 487 edges)", "> 300 s"),
           "phi1": ("", "0.19 s (64 st.)"),
           "check_and_deliver x4": ("", "4.7 s (256 st.)")}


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


def full_product(task) -> tuple[float, float, int, int]:
    """(seconds, CPU seconds, states, edges) of exploring a fresh product of ``task``
    completely (the CPU time shows what a loaded machine adds to the wall time)."""
    aut = task.automaton()
    t0, c0 = time.perf_counter(), time.process_time()
    seen = {aut.initial}
    todo = [aut.initial]
    n_edges = 0
    while todo:
        edges = aut.guard_edges(todo.pop())
        n_edges += len(edges)
        for _, t in edges:
            if t not in seen:
                seen.add(t)
                todo.append(t)
    return time.perf_counter() - t0, time.process_time() - c0, len(seen), n_edges


def _translate_child(formula_text, out):
    t0 = time.perf_counter()
    aut = translate(formula_text, max_states=10**9, max_moves=10**9)  # only the budget stops it
    seconds = time.perf_counter() - t0
    out.put((seconds, len(aut.states), sum(len(aut.guard_edges(q)) for q in aut.states),
             aut.is_deterministic))


def translated(formula, budget: float):
    """(seconds, states, edges, deterministic) of the translation, or None after ``budget`` s."""
    out = mp.get_context("fork").Queue()
    child = mp.get_context("fork").Process(target=_translate_child, args=(str(formula), out))
    child.start()
    child.join(budget)
    if child.is_alive():
        child.terminate()
        child.join()
        return None
    return out.get()


def _time(seconds: float) -> str:
    return f"{seconds * 1e3:.1f} ms" if seconds < 1 else f"{seconds:.2f} s"


def row(name, make, budget, full=True, translate_it=True):
    seconds, task = ready_for_planning(make)
    aut = task.automaton()
    counts = [len(c.states) for c in aut.components]
    sizes = (f"{counts[0]} x{len(counts)}" if len(set(counts)) == 1 and len(counts) > 3
             else "+".join(map(str, counts)))
    cells = [str(len(aut.components)), _time(seconds), sizes, str(aut.n_reachable)]
    if full:
        fs, cpu, n, e = full_product(task)
        cells += [f"{_time(fs)} ({_time(cpu)} CPU)", str(n), str(e), f"{fs / seconds:.1f}"]
    else:
        cells += ["(not run)", "", "", ""]
    result = translated(task.formula, budget) if translate_it else None
    if result is None:
        cells += [f"> {budget:.0f} s" if translate_it else "(not run)", "", "", ""]
    else:
        ts, n, e, det = result
        cells += [_time(ts), f"{n}{'' if det else ' (nondet.)'}", str(e), f"{ts / seconds:.1f}"]
    by_parts, mono = ANCHORS.get(name, ("", ""))
    print(f"| {name} | " + " | ".join(cells) + f" | {by_parts} | {mono} |", flush=True)
    return result is not None


def cd_task(k):
    return lambda: task_from_data({"task": {"name": f"cd{k}", "patterns": [
        {"pattern": "check_and_deliver", "station": f"A{i + 1}"} for i in range(k)]}})


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=float, default=300.0, help="translator time budget (s)")
    parser.add_argument("--full", type=int, default=4,
                        help="series: full product and translator up to this many stations")
    args = parser.parse_args()
    parse("a")  # the LTL parser is built once, before the translator's children fork
    print("| task | patterns | ready for planning | component states | product states | "
          "full product | full states | full edges | full / ready | translator | "
          "translator states | translator edges | translator / ready | "
          "Spot, by parts (issue) | Spot ltl2tgba, monolithic (issue) |")
    print("|" + "---|" * 15)
    for k in range(1, 5):
        path = os.path.join(TASKS, f"phi{k}.yaml")
        row(f"phi{k}", lambda path=path: load_task(path), args.budget)
    go_on = True
    for k in range(1, 21):
        small = k <= args.full
        go_on = row(f"check_and_deliver x{k}", cd_task(k), args.budget, full=small,
                    translate_it=go_on and small) and go_on


if __name__ == "__main__":
    main()
