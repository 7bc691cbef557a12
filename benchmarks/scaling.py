"""Cost against the size of the world: Experiment I's check and deliver with more stations.

For 3, 4, 5, 6 and 12 stations, the benchmark writes a user's files into a temporary
folder -- the lab map with stations added (the shipped image, the shipped regions and
new station regions on free floor), a task of one ``check_and_deliver`` pattern per
station, and a scenario of two shipped TIAGo bases -- and runs each scenario for
``DURATION`` simulated seconds by ``skillweave run --quiet --no-cache`` in a fresh
process. It prints the wall time of each run, its ratio to the 3-station run of the
same invocation, the run's CPU time (user + system of the child: the figure to trust
on a shared machine, where wall time is what the other processes leave over), and the
task's verdict. Goal (issue 10): 6 stations at most 2x the wall time of 3, and 12
stations run.

``python benchmarks/scaling.py [SIZES...]`` (default 3 4 5 6 12); ``TIMEOUT`` (s, env)
bounds a run, which then counts as not run.
"""

from __future__ import annotations

import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np
import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MAPS = os.path.join(ROOT, "robots", "maps")
DURATION = 300
SIZES = (3, 4, 5, 6, 12)
TIMEOUT = float(os.environ.get("TIMEOUT", "1800"))
# station centres on the lab's free floor beyond the shipped A1-A3 (x, y in m), away
# from its virtual obstacles; the worker stands 2 m below the centre
EXTRA = ((5.5, 3.0), (11.0, 3.0), (17.0, 3.0), (23.0, 3.0), (6.0, 10.5), (24.5, 8.0),
         (7.0, 14.5), (21.5, 10.0), (8.0, 18.0))


def free(cells: np.ndarray, resolution: float, x0: float, y0: float, x1: float, y1: float) -> bool:
    """Whether the box is free floor of the map image (rows from the top)."""
    rows = cells.shape[0]
    r0, r1 = rows - int(np.ceil(y1 / resolution)), rows - int(y0 / resolution)
    return bool((cells[r0:r1, int(x0 / resolution):int(np.ceil(x1 / resolution))] > 200).all())


def world(folder: str, n: int) -> str:
    """The scenario of ``n`` stations, written as a user writes it; its path."""
    with open(os.path.join(MAPS, "lab.yaml")) as f:
        lab = yaml.safe_load(f)
    shutil.copy(os.path.join(MAPS, lab["map"]["image"]), folder)
    with open(os.path.join(folder, lab["map"]["image"]), "rb") as f:
        _, size, _, data = f.read().split(b"\n", 3)
    width, height = map(int, size.split())
    cells = np.frombuffer(data, np.uint8).reshape(height, width)
    stations = [f"A{i + 1}" for i in range(n)]
    for name, (x, y) in zip(stations[3:], EXTRA):
        if not free(cells, lab["map"]["resolution"], x - 0.8, y - 2.3, x + 0.8, y + 0.7):
            raise ValueError(f"station {name} at ({x}, {y}) is not on free floor")
        lab["regions"][name] = {"center": [x, y], "size": [1.6, 1.4],
                                "scan": {"center": [x, y - 1.0], "size": [1.6, 0.5]},
                                "worker": [x, y - 2.0]}
    with open(os.path.join(folder, "lab_more.yaml"), "w") as f:
        yaml.safe_dump(lab, f, sort_keys=False)
    os.makedirs(os.path.join(folder, "tasks"), exist_ok=True)
    with open(os.path.join(folder, "tasks", "check_deliver.yaml"), "w") as f:
        yaml.safe_dump({"task": {"name": f"check_deliver_{n}", "patterns": [
            {"pattern": "check_and_deliver", "station": s, "target": "F"} for s in stations]}}, f,
            sort_keys=False)
    path = os.path.join(folder, f"stations{n}.yaml")
    with open(path, "w") as f:
        yaml.safe_dump({
            "scenario": f"stations{n}",
            "description": f"two TIAGo bases check and deliver at {n} stations of the lab",
            "world": {"map": "lab_more.yaml",
                      "products": {s: {"interval": [90, 240]} for s in stations},
                      "handover": {"delay": [3, 8]}},
            "team": [{"name": "M1", "robot": "tiago_base", "start": "home"},
                     {"name": "M2", "robot": "tiago_base", "start": "F"}],
            "task": "tasks/check_deliver.yaml",
            "run": {"duration": DURATION, "seed": 1, "tick": 0.1}}, f, sort_keys=False)
    return path


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run(path: str, out: str) -> dict:
    """One run by the command line in a fresh process: wall and CPU time, exit code, verdict."""
    cmd = [sys.executable, "-c", "import sys; from skillweave.shell.cli import main; sys.exit(main())",
           "run", path, "--duration", str(DURATION), "--quiet", "--no-cache", "--out", out]
    t0, cpu0 = time.perf_counter(), _children_cpu()
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT)
    except subprocess.TimeoutExpired:
        return {"wall": None, "cpu": None, "code": None, "verdict": f"timeout after {TIMEOUT:.0f} s"}
    wall, cpu = time.perf_counter() - t0, _children_cpu() - cpu0
    verdict = "no verdict"
    log = os.path.join(out, "mission.jsonl")
    if os.path.exists(log):
        with open(log) as f:
            for line in f:
                event = json.loads(line)
                if event["kind"] == "run.verdict":
                    d = event["data"]
                    verdict = f"holds={d['holds']} accepting visits={d['accepting_visits']}"
    if proc.returncode != 0 and verdict == "no verdict":
        verdict = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or ["failed"]
        verdict = verdict[0]
    return {"wall": wall, "cpu": cpu, "code": proc.returncode, "verdict": verdict}


def main(sizes=SIZES) -> None:
    print(f"{DURATION} simulated s, seed 1, `skillweave run --quiet --no-cache` in a fresh process")
    print(f"{'stations':>8} {'wall s':>8} {'vs 3':>6} {'cpu s':>7} {'vs 3':>6} {'load':>5}  verdict")
    runs: dict[int, dict] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            folder = os.path.join(tmp, f"s{n}")
            os.makedirs(folder)
            r = runs[n] = run(world(folder, n), os.path.join(folder, "out"))
            cells = []
            for key in ("wall", "cpu"):
                base = runs.get(3, {}).get(key)
                cells.append(f"{r[key]:>8.1f}" if r[key] is not None else f"{'-':>8}")
                cells.append(f"{r[key] / base:>5.2f}x" if r[key] and base else f"{'-':>6}")
            print(f"{n:>8} {' '.join(cells)} {os.getloadavg()[0]:>5.1f}  exit {r['code']}, "
                  f"{r['verdict']}", flush=True)
    base = runs.get(3, {})
    for n, goal in ((6, "goal: at most 2x"), (12, "goal: it runs")):
        r = runs.get(n)
        if r is None:
            continue
        if r["wall"] is None or r["code"] != 0:
            print(f"{n} stations: did not run ({r['verdict']})")
        elif base.get("wall"):
            print(f"{n} vs 3 stations: {r['wall'] / base['wall']:.2f}x wall, "
                  f"{r['cpu'] / base['cpu']:.2f}x cpu ({goal})")


if __name__ == "__main__":
    main(tuple(int(a) for a in sys.argv[1:]) or SIZES)
