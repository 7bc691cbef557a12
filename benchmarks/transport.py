"""The team across processes on Zenoh against the team in one process (issue 11).

Three figures, each a ratio or a time against a baseline taken in the same run:

1. Experiment IV, 900 simulated s: ``skillweave run --processes`` (world and three robot
   processes on loopback) against ``skillweave run``, whole command, wall s (goal <= 4x).
   Both runs decide the same (the lockstep), which is checked.
2. One auction of 2, 5 and 10 robots (tiago bases on Experiment I's task): the wall time
   of the simulation loop from the team's start to the last award of the first auction
   (the awards of the start, before a simulated second passes without one), with the robots in processes (world in this process) against the same team in
   one process on the in-process bus. Same ticks both ways, so the ratio is the cost per tick
   of the lockstep and the network.
3. SIGKILL of M2 (Experiment I) while it runs an option: wall s until the world drops it
   from the lockstep, and until the first award after ``team.member_lost`` (goal <= 2 s).

Usage: ``python benchmarks/transport.py [--repeat N] [--sizes 2,5,10]`` (best of N).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from skillweave.shell.processes import free_endpoint, zenoh_connection  # noqa: E402
from skillweave.shell.simulation import run_scenario  # noqa: E402
from skillweave.shell.world_process import run_world  # noqa: E402

CLI = [sys.executable, "-m", "skillweave.shell.cli"]
EXP1 = os.path.join(ROOT, "scenarios", "experiment1.yaml")
EXP4 = os.path.join(ROOT, "scenarios", "experiment4.yaml")
STARTS = ("home", "F", "S1", "S2", "A1", "A2", "A3")


def decisions(folder: str) -> list:
    with open(os.path.join(folder, "mission.jsonl")) as f:
        return [(e["time"], e["kind"], e["source"], json.dumps(e["data"], sort_keys=True))
                for e in map(json.loads, f) if e["kind"] != "run.policies"]


def timed(args: list[str]) -> float:
    started = time.perf_counter()
    subprocess.run([*CLI, *args], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - started


def experiment4(tmp: str, repeat: int) -> None:
    procs, inproc = [], []
    for i in range(repeat):
        common = ["--duration", "900", "--quiet", "--no-cache"]
        inproc.append(timed(["run", EXP4, "--out", f"{tmp}/i{i}", *common]))
        procs.append(timed(["run", EXP4, "--processes", "--out", f"{tmp}/p{i}", *common]))
    same = decisions(f"{tmp}/i0") == decisions(f"{tmp}/p0")
    print(f"Experiment IV, 900 s: in-process {min(inproc):.2f} s, 4 processes {min(procs):.2f} s, "
          f"ratio {min(procs) / min(inproc):.2f} (goal <= 4); same decisions: {same}")


def team_scenario(tmp: str, n: int) -> str:
    """Experiment I's factory and task with ``n`` tiago bases."""
    path = os.path.join(tmp, f"team{n}.yaml")
    team = "\n".join(f"  - {{name: R{i + 1:02d}, robot: tiago_base, start: {STARTS[i % len(STARTS)]}}}"
                     for i in range(n))
    with open(path, "w") as f:
        f.write(f"scenario: team{n}\nworld:\n  map: lab\n  handover: {{delay: [3, 8]}}\n"
                f"team:\n{team}\ntask: {os.path.join(ROOT, 'scenarios', 'tasks', 'phi1.yaml')}\n"
                f"run: {{duration: 60, seed: 1, tick: 0.1}}\n")
    return path


def first_allocation(folder: str) -> float:
    """Simulated s of the first auction's last award: the awards of the team's start come
    tick after tick; the first gap of a simulated second ends them."""
    with open(os.path.join(folder, "mission.jsonl")) as f:
        awards = [e["time"] for e in map(json.loads, f) if e["kind"] == "auction.award"]
    if not awards:
        raise SystemExit(f"{folder}: no award")
    last = awards[0]
    for t in awards[1:]:
        if t - last >= 1.0:
            break
        last = t
    return last


def in_processes(path: str, names: list[str], out: str, duration: float):
    """Run ``path`` with the world here and each robot in a process; the world's result."""
    ep = free_endpoint()
    robots = [subprocess.Popen([*CLI, "robot", path, name, "--connect", ep, "--no-cache"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL) for name in names]
    try:
        return run_world(path, zenoh_connection(listen=[ep]), duration=duration, out=out,
                         progress=False, waiting=lambda missing: None)
    finally:
        for r in robots:
            try:
                r.wait(30)
            except subprocess.TimeoutExpired:
                r.kill()
                r.wait()


def auctions(tmp: str, sizes, repeat: int) -> None:
    for n in sizes:
        path = team_scenario(tmp, n)
        probe = run_scenario(path, out=f"{tmp}/probe{n}", progress=False, cache=None)
        until = first_allocation(os.path.dirname(probe.log_path)) + 0.1
        local, remote = [], []
        for i in range(repeat):
            local.append(run_scenario(path, duration=until, out=f"{tmp}/a{n}i{i}", progress=False,
                                      cache=None).loop)
            remote.append(in_processes(path, [f"R{k + 1:02d}" for k in range(n)], f"{tmp}/a{n}p{i}",
                                       until).loop)
        print(f"one auction, {n:2d} robots ({until:.1f} simulated s): in-process bus "
              f"{min(local) * 1000:.0f} ms, Zenoh processes {min(remote) * 1000:.0f} ms, "
              f"ratio {min(remote) / min(local):.2f}")


def kill_to_reaward(tmp: str) -> None:
    out = f"{tmp}/kill"
    log = os.path.join(out, "mission.jsonl")
    ep = free_endpoint()
    robots = {n: subprocess.Popen([*CLI, "robot", EXP1, n, "--connect", ep, "--no-cache"],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
              for n in ("M1", "M2")}
    marks: dict[str, float] = {}

    def watch():
        """Kill M2 once it runs an option after 30 s; note when the log shows what followed."""
        seen, running = 0, False
        while "award" not in marks:
            time.sleep(0.005)
            try:
                with open(log) as f:
                    lines = f.readlines()
            except OSError:
                continue
            for line in lines[seen:]:
                if not line.endswith("\n"):
                    break
                seen += 1
                e = json.loads(line)
                if e["source"] == "M2" and e["kind"] in ("option.started", "option.finished"):
                    running = e["kind"] == "option.started"
                if "kill" not in marks and running and e["time"] >= 30:
                    marks["kill"] = time.perf_counter()
                    robots["M2"].kill()
                elif "kill" in marks:
                    if e["kind"] == "log" and "M2 is gone" in e["data"].get("message", ""):
                        marks.setdefault("dropped", time.perf_counter())
                    elif e["kind"] == "team.member_lost":
                        marks.setdefault("lost", time.perf_counter())
                    elif e["kind"] == "auction.award" and "lost" in marks:
                        marks["award"] = time.perf_counter()
                        marks["option"] = e["data"]["option"]

    watcher = threading.Thread(target=watch, daemon=True)
    watcher.start()
    try:
        run_world(EXP1, zenoh_connection(listen=[ep]), duration=240, out=out, progress=False,
                  waiting=lambda missing: None, realtime=20)
    finally:
        for r in robots.values():
            r.kill()
            r.wait()
    if "award" not in marks:
        print("SIGKILL to re-award: no award after the loss within the run")
        return
    k = marks["kill"]
    print(f"SIGKILL of M2 -> dropped from the lockstep {marks['dropped'] - k:.3f} s, "
          f"team.member_lost {marks['lost'] - k:.3f} s, first award after it "
          f"{marks['award'] - k:.3f} s wall (goal <= 2 s): {marks['option']}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--sizes", default="2,5,10")
    parser.add_argument("--skip", default="", help="comma-separated: exp4, auction, kill")
    args = parser.parse_args()
    skip = set(args.skip.split(","))
    print(f"load: {os.getloadavg()[0]:.1f}")
    with tempfile.TemporaryDirectory() as tmp:
        if "exp4" not in skip:
            experiment4(tmp, args.repeat)
        if "auction" not in skip:
            auctions(tmp, [int(s) for s in args.sizes.split(",")], args.repeat)
        if "kill" not in skip:
            kill_to_reaward(tmp)


if __name__ == "__main__":
    main()
