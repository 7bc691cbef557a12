"""Simulation speed of the paper's experiments, and Experiment IV against the old main.

``python benchmarks/simulation.py``: for each scenario, one full run (validation,
set-up, 900 simulated s, report and plot) and, in the same run as the baseline, the
same world stepped for the same time with the team idle, so the ratio shows what the
team's layers cost on top of the world.

``python benchmarks/simulation.py --setup``: the time before the first tick (validation,
building the team, the first step) of Experiment IV and of its team grown to 8 bases,
each in a fresh process (imports included), best of ``SETUP_REPEAT``, by this tree and
by ``SETUP_BASELINE`` in the same run. Goal (issue 10): at most 1.5 s.

``python benchmarks/simulation.py --baseline``: Experiment IV, 900 s, seed 1, run by the
code of ``BASELINE`` (checked out into a temporary folder with ``git archive``) and by
this tree, each in a fresh process, then this tree again on the cache the first run
left (warm). Goals (issue 10): at least 3x fewer plans and 2.5x less wall time than
the baseline; the warm run hits at least 90 % of its plans. CPU s is each process's
CPU time, imports included: on a shared machine it varies less than the wall time.
Both trees are byte-compiled first, as an installed package is: with
PYTHONDONTWRITEBYTECODE set no run would keep its .pyc, and each would compile its
modules from source again (0.2-0.4 s a run that no user's run pays).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from skillweave.shell.scenario import load_scenario  # noqa: E402
from skillweave.shell.simulation import Run, run_scenario  # noqa: E402

DURATION = 900.0
BASELINE = "ff8a39d"  # main before issue 10
SETUP_REPEAT = 3  # fresh processes per scenario; the best counts (the machine is shared)
SETUP_BASELINE = "fa4f078"  # main before this round's set-up work
PACKAGES = ("states", "behaviors", "policy", "coordinator", "robots")

# one run in a fresh process: wall and loop time, and the policy figures of its log
RUN = """
import json, sys, tempfile, time
from skillweave.events import read_jsonl
import importlib, os, skillweave
# a baseline from before the shell moved has it in skillweave/ (the editable install would
# otherwise lend it this tree's skillweave.shell)
SHELL = "skillweave.shell" if os.path.isdir(os.path.join(os.path.dirname(skillweave.__file__), "shell")) else "skillweave"
run_scenario = importlib.import_module(SHELL + ".simulation").run_scenario
scenario, duration, cache = sys.argv[1], float(sys.argv[2]), sys.argv[3] or None
with tempfile.TemporaryDirectory() as out:
    extra = {"cache": cache} if cache else {}
    r = run_scenario(scenario, duration=duration, seed=1, out=out, progress=False, **extra)
    stats = [e.data for e in read_jsonl(r.log_path) if e.kind == "run.policies"]
print(json.dumps({"wall": r.wall, "loop": r.loop, "holds": r.task_holds, "cpu": time.process_time(),
                  "plans": sum(s["misses"] for s in stats), "hits": sum(s["hits"] for s in stats)}))
"""


# the set-up of one scenario in a fresh process
SETUP = """
import sys, time
started = time.perf_counter()
import importlib, os, skillweave
# a baseline from before the shell moved has it in skillweave/ (the editable install would
# otherwise lend it this tree's skillweave.shell)
SHELL = "skillweave.shell" if os.path.isdir(os.path.join(os.path.dirname(skillweave.__file__), "shell")) else "skillweave"
load_scenario = importlib.import_module(SHELL + ".scenario").load_scenario
Run = importlib.import_module(SHELL + ".simulation").Run
run = Run(load_scenario(sys.argv[1]), 1)
run.team.start()
run.step()
print(time.perf_counter() - started)
"""


def grown_scenario(source: str, folder: str) -> str:
    """Experiment IV of the tree in ``source`` with its team grown to 8 bases, in ``folder``."""
    with open(os.path.join(source, "scenarios", "experiment4.yaml")) as f:
        text = f.read()
    team = "team:\n" + "".join(f"  - {{name: M{i + 1}, robot: tiago_base, start: home}}\n"
                               for i in range(8)) + "  - {name: AS, robot: hebi_station}\n"
    head, _, rest = text.partition("team:\n")
    rest = rest[rest.index("task:"):].replace("task: tasks/", f"task: {source}/scenarios/tasks/")
    grown = os.path.join(folder, "experiment4_8bases.yaml")
    with open(grown, "w") as f:
        f.write(head + team + rest)
    return grown


def setup_times() -> None:
    """Each scenario's set-up by this tree and by ``SETUP_BASELINE``, alternating, in fresh
    processes: the best of ``SETUP_REPEAT`` each, and their ratio in the same run."""
    with tempfile.TemporaryDirectory() as tmp:
        trees = {"this tree": ROOT,
                 f"main {SETUP_BASELINE}": checkout(SETUP_BASELINE, os.path.join(tmp, "old"))}
        scenarios = {who: (("experiment4 (2 bases, station)", os.path.join(src, "scenarios", "experiment4.yaml")),
                           ("8 bases and the station", grown_scenario(src, tmp if src == ROOT else src)))
                     for who, src in trees.items()}
        for k, (label, _) in enumerate(scenarios["this tree"]):
            times: dict = {who: [] for who in trees}
            for _ in range(SETUP_REPEAT):
                for who, src in trees.items():
                    done = subprocess.run([sys.executable, "-c", SETUP, scenarios[who][k][1]], check=True,
                                          cwd=src, env={**os.environ, "PYTHONPATH": src},
                                          capture_output=True, text=True)
                    times[who].append(float(done.stdout))
            mine, old = min(times["this tree"]), min(times[f"main {SETUP_BASELINE}"])
            print(f"{label:34} set-up before the first tick: this tree {mine:.2f} s, main "
                  f"{SETUP_BASELINE} {old:.2f} s (best of {SETUP_REPEAT}; {old / mine:.2f}x less) "
                  "(goal <= 1.5)")


def idle_world(path: str, seed: int = 1) -> float:
    """Wall seconds to step the scenario's world alone (robots built, no agent ticks)."""
    run = Run(load_scenario(path), seed)
    started = time.perf_counter()
    for _ in range(int(round(DURATION / run.tick))):
        run.clock.advance(run.tick)
        run.world.step(run.tick)
    elapsed = time.perf_counter() - started
    run.world.close()
    return elapsed


def scenarios() -> None:
    print(f"{'scenario':20} {'wall s':>7} {'loop s':>7} {'sim/wall':>9} {'idle world s':>13} "
          f"{'team/idle':>10} {'iterations':>10}  holds")
    for name in ("experiment1", "experiment2", "experiment3", "experiment4", "experiment4_faults"):
        path = os.path.join(ROOT, "scenarios", name + ".yaml")
        with tempfile.TemporaryDirectory() as out:
            result = run_scenario(path, duration=DURATION, seed=1, out=out, progress=False)
        idle = idle_world(path)
        print(f"{name:20} {result.wall:7.2f} {result.loop:7.2f} {DURATION / result.wall:9.0f} "
              f"{idle:13.2f} {result.loop / idle:10.1f} {result.iterations:10d}  {result.task_holds}")


def checkout(commit: str, folder: str) -> str:
    """The tree of ``commit`` in ``folder``, importable as ``skillweave`` from there."""
    os.makedirs(folder)
    archive = subprocess.run(["git", "-C", ROOT, "archive", commit], check=True, capture_output=True)
    subprocess.run(["tar", "-x", "-C", folder], input=archive.stdout, check=True)
    for package in PACKAGES:  # the layout that pyproject's package-dir maps
        os.symlink(os.path.join(folder, package), os.path.join(folder, "skillweave", package))
    return folder


def byte_compiled(source: str) -> str:
    """``source`` with every module of the package compiled to its ``__pycache__``."""
    folders = [os.path.join(source, name) for name in ("skillweave", *PACKAGES)]
    subprocess.run([sys.executable, "-m", "compileall", "-q", *folders], check=True, capture_output=True)
    return source


def measure(source: str, cache: str = "") -> dict:
    """One run of Experiment IV by the code in ``source`` (its folder first on the path),
    as that tree defines the scenario."""
    scenario = os.path.join(source, "scenarios", "experiment4.yaml")
    env = {**os.environ, "PYTHONPATH": source}
    done = subprocess.run([sys.executable, "-c", RUN, scenario, str(DURATION), cache], env=env,
                          cwd=source, check=True, capture_output=True, text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def against_baseline() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        old = measure(byte_compiled(checkout(BASELINE, os.path.join(tmp, "old"))))
        cache = os.path.join(tmp, "cache")
        new = measure(byte_compiled(ROOT), cache)
        warm = measure(ROOT, cache)
    print(f"Experiment IV, {DURATION:.0f} s, seed 1       {'wall s':>7} {'loop s':>7} {'CPU s':>7} "
          f"{'plans':>6} {'hits':>6}  holds")
    for label, r in ((f"main {BASELINE}", old), ("this tree, cold cache", new), ("this tree, warm cache", warm)):
        print(f"{label:30} {r['wall']:7.2f} {r['loop']:7.2f} {r['cpu']:7.2f} {r['plans']:6d} "
              f"{r['hits']:6d}  {r['holds']}")
    lookups = warm["plans"] + warm["hits"]
    print(f"plans: {old['plans'] / max(new['plans'], 1):.2f}x fewer (goal >= 3); "
          f"wall: {old['wall'] / new['wall']:.2f}x less (goal >= 2.5; CPU "
          f"{old['cpu'] / new['cpu']:.2f}x less, the process's whole life, imports included); "
          f"warm run hits {100 * warm['hits'] / max(lookups, 1):.1f} % of its plans (goal >= 90)")


if __name__ == "__main__":
    if "--baseline" in sys.argv[1:]:
        against_baseline()
    elif "--setup" in sys.argv[1:]:
        setup_times()
    else:
        scenarios()
