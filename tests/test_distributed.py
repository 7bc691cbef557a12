"""The team in processes on Zenoh over loopback: world, robots, `run --processes`.

Every test starts real processes (``python -m skillweave.shell.cli``), bounds its waits and
stops what it started. Durations are short; the scenarios are the shipped experiments.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from skillweave.shell.processes import free_endpoint

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXP1 = os.path.join(ROOT, "scenarios", "experiment1.yaml")
EXP4 = os.path.join(ROOT, "scenarios", "experiment4.yaml")
CLI = [sys.executable, "-m", "skillweave.shell.cli"]
LIMIT = 240  # wall s any one command may take here before the test fails


def cli(*args, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([*CLI, *args], capture_output=True, text=True, timeout=LIMIT, **kw)


def events(folder) -> list[dict]:
    with open(os.path.join(folder, "mission.jsonl")) as f:
        return [json.loads(line) for line in f]


def decisions(log: list[dict]) -> list[tuple]:
    """What the team did and decided, without the cache's statistics (one cache per process)."""
    return [(e["time"], e["kind"], e["source"], json.dumps(e["data"], sort_keys=True))
            for e in log if e["kind"] != "run.policies"]


def verdict(log: list[dict]) -> dict:
    assert log[-1]["kind"] == "run.verdict"
    return log[-1]["data"]


def test_experiment4_in_four_processes_decides_what_the_in_process_run_decides(tmp_path):
    procs = cli("run", EXP4, "--processes", "--duration", "30", "--out", str(tmp_path / "p"), "--quiet",
                "--no-cache")
    assert procs.returncode == 0, procs.stdout + procs.stderr
    assert "Traceback" not in procs.stdout + procs.stderr
    inproc = cli("run", EXP4, "--duration", "30", "--out", str(tmp_path / "i"), "--quiet", "--no-cache")
    assert inproc.returncode == 0
    a, b = events(tmp_path / "p"), events(tmp_path / "i")
    assert verdict(a)["holds"] and verdict(a)["letters"] > 0
    assert decisions(a) == decisions(b)
    for name in ("report.md", "timeline.png"):
        assert os.path.getsize(tmp_path / "p" / name) > 0
    assert {e["source"] for e in a if e["kind"] == "option.started"} == {"M1", "M2", "AS"}


def test_with_a_tenth_of_the_datagrams_lost_and_delays_experiment4_holds(tmp_path):
    out = tmp_path / "lossy"
    r = cli("run", EXP4, "--processes", "--duration", "80", "--out", str(out), "--quiet", "--no-cache",
            "--loss", "0.1", "--delay", "0.2")
    assert r.returncode == 0, r.stdout + r.stderr
    log = events(out)
    assert verdict(log)["holds"]
    assert any(e["kind"] == "iteration.completed" for e in log)


def _sim_time(folder) -> float:
    try:
        with open(os.path.join(folder, "mission.jsonl"), "rb") as f:
            tail = f.read()[-4000:].splitlines()[1:]
    except OSError:
        return 0.0
    times = []
    for line in tail:
        try:
            times.append(json.loads(line)["time"])
        except ValueError:  # a line being written
            pass
    return max(times, default=0.0)


def _wait_for(condition, what: str, limit: float = LIMIT) -> None:
    deadline = time.monotonic() + limit
    while not condition():
        assert time.monotonic() < deadline, f"gave up waiting for {what}"
        time.sleep(0.05)


def _start(args) -> subprocess.Popen:
    return subprocess.Popen([*CLI, *args], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def test_a_killed_robot_leaves_the_team_and_comes_back_when_restarted(tmp_path):
    """SIGKILL M2 while the team works: the world drops it, M1 takes over its work and the
    trace holds; M2 started again rejoins, is welcomed by the team and gets work. Then
    Ctrl-C ends the run (its length depends on how fast M2's new process starts).

    M2 is started again once M1 completed an iteration alone: in Experiment I that takes
    M1 one to two and a half simulated minutes, and how many simulated seconds a new
    process takes to join depends on the machine's load, so no fixed wait can tell."""
    out, ep = tmp_path / "k", free_endpoint()
    children = []

    def alone_through_an_iteration():
        log = events(out)
        lost = [e["time"] for e in log if e["kind"] == "team.member_lost"]
        return lost and any(e["kind"] == "iteration.completed" and e["time"] > lost[0] for e in log)

    def back_at_work():
        log = events(out)
        joined = [e["time"] for e in log if e["kind"] == "team.member_joined"]
        return joined and any(e["kind"] == "option.started" and e["source"] == "M2"
                              and e["time"] >= joined[0] for e in log)
    try:
        world = _start(["world", EXP1, "--listen", ep, "--out", str(out), "--duration", "5000",
                        "--quiet", "--realtime", "50"])
        children.append(world)
        robots = {n: _start(["robot", EXP1, n, "--connect", ep, "--no-cache"]) for n in ("M1", "M2")}
        children += robots.values()
        _wait_for(lambda: _sim_time(out) >= 60, "the run to reach 60 s")
        robots["M2"].kill()
        robots["M2"].wait()
        _wait_for(lambda: any(e["kind"] == "team.member_lost" for e in events(out)), "M2 to be lost", 30)
        _wait_for(alone_through_an_iteration, "M1 to complete an iteration alone")
        again = _start(["robot", EXP1, "M2", "--connect", ep, "--no-cache"])
        children.append(again)
        _wait_for(back_at_work, "M2 to rejoin and start an option")
        world.send_signal(signal.SIGINT)
        assert world.wait(LIMIT) == 130
        assert robots["M1"].wait(30) == 0 and again.wait(30) == 0
    finally:
        for child in children:
            if child.poll() is None:
                child.kill()
                child.wait()
    log = events(out)
    assert verdict(log)["holds"]
    lost = next(e for e in log if e["kind"] == "team.member_lost")
    joined = next(e for e in log if e["kind"] == "team.member_joined")
    assert lost["data"]["member"] == "M2" and joined["data"]["member"] == "M2"
    assert any(e["kind"] == "log" and "M2 is gone" in e["data"]["message"] for e in log)
    # M1 went on: it finished options after M2 was lost, and the team completed iterations
    after_loss = [e for e in log if e["time"] > lost["time"] and e["time"] < joined["time"]]
    assert any(e["kind"] == "option.finished" and e["source"] == "M1"
               and e["data"]["status"] == "succeeded" for e in after_loss)
    assert any(e["kind"] == "iteration.completed" for e in after_loss)
    # M2 is back: it starts options again
    assert any(e["kind"] == "option.started" and e["source"] == "M2" and e["time"] >= joined["time"]
               for e in log)


def test_ctrl_c_of_run_processes_ends_the_run_and_every_child(tmp_path):
    out = tmp_path / "c"
    launcher = subprocess.Popen([*CLI, "run", EXP1, "--processes", "--out", str(out), "--quiet",
                                 "--no-cache", "--duration", "3000", "--realtime", "20"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _wait_for(lambda: _sim_time(out) >= 2, "the run to start")
        launcher.send_signal(signal.SIGINT)
        stdout, stderr = launcher.communicate(timeout=60)
    finally:
        if launcher.poll() is None:
            launcher.kill()
            launcher.wait()
    assert launcher.returncode == 130, stdout + stderr
    assert "interrupted at" in stdout and "Traceback" not in stdout + stderr
    log = events(out)
    assert any(e["kind"] == "run.interrupted" for e in log) and log[-1]["kind"] == "run.verdict"
    gone = subprocess.run(["pgrep", "-f", f"--out {out}"], capture_output=True, text=True)
    assert gone.stdout == ""


@pytest.mark.parametrize("args, line", [
    (["robot", EXP1, "M9"], "team: no robot named 'M9' (the team: M1, M2)"),
    (["robot", EXP1, "M1", "--connect", "tcp/127.0.0.1"], "--connect: expected PROTOCOL/HOST:PORT"),
    (["world", EXP1, "--listen", "tcp/10.1.2.3:7447"], "not a loopback endpoint, and there is no team key"),
    (["run", EXP1, "--processes", "--duration", "-3"], "--duration: must be a finite number"),
    (["run", EXP1, "--processes", "--monitor", "8765"], "--processes: --monitor and --watch"),
    (["robot", EXP1, "M1", "--loss", "1.5"], "--loss: expected a probability"),
    (["world", EXP1, "--team-key", "/nonexistent/key"], "cannot read the team key"),
    (["run", EXP1, "--loss", "0.1"], "--listen, --team-key, --loss and --delay go with --processes"),
])
def test_bad_input_is_one_line_and_exit_1(tmp_path, args, line):
    r = cli(*args, cwd=tmp_path, env={**os.environ, "SKILLWEAVE_TEAM_KEY": ""})
    assert r.returncode == 1, r.stdout + r.stderr
    text = r.stdout + r.stderr
    assert line in text and "Traceback" not in text
    assert not os.path.exists(tmp_path / "out" / "mission.jsonl")
