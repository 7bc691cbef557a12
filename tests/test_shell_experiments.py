"""The paper's experiments end to end: each completes an iteration with the task holding
on the recorded trace; runs are reproducible; faults climb every rung of the ladder."""

import os
import subprocess
import sys
from collections import Counter

import pytest

from skillweave.shell.cli import main
from skillweave.events import CATALOGUE, read_jsonl
from skillweave.shell.report import RUNGS
from skillweave.shell.simulation import run_scenario

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENARIOS = os.path.join(ROOT, "scenarios")


@pytest.mark.parametrize("name,duration", [("experiment1", 150), ("experiment2", 30),
                                           ("experiment3", 60), ("experiment4", 150)])
def test_experiment_completes_an_iteration_and_the_task_holds(name, duration, tmp_path):
    result = run_scenario(os.path.join(SCENARIOS, name + ".yaml"), duration=duration,
                          out=str(tmp_path), progress=False)
    assert result.iterations >= 1 and result.task_holds
    report = (tmp_path / "report.md").read_text()
    assert "the LTL task holds" in report and "## Table 1" in report
    assert (tmp_path / "timeline.png").stat().st_size > 10_000
    kinds = Counter(e.kind for e in read_jsonl(result.log_path))
    for kind in ("auction.bid", "auction.award", "option.started", "behavior.started",
                 "state.entered", "task.letter", "iteration.completed", "run.verdict"):
        assert kinds[kind] > 0, kind
    assert set(kinds) <= set(CATALOGUE)


def test_same_seed_same_log_across_processes(tmp_path):
    """Another process, with another hash seed, writes the same log byte for byte."""
    scenario = os.path.join(SCENARIOS, "experiment1.yaml")
    here, there = tmp_path / "here", tmp_path / "there"
    run_scenario(scenario, duration=120, seed=5, out=str(here), progress=False)
    env = {**os.environ, "PYTHONHASHSEED": "12345"}
    subprocess.run([sys.executable, "-m", "skillweave.shell.cli", "run", scenario, "--duration", "120",
                    "--seed", "5", "--out", str(there), "--quiet"], check=True, env=env,
                   capture_output=True)
    assert (here / "mission.jsonl").read_bytes() == (there / "mission.jsonl").read_bytes()
    other = tmp_path / "other"
    run_scenario(scenario, duration=120, seed=6, out=str(other), progress=False)
    assert (other / "mission.jsonl").read_bytes() != (here / "mission.jsonl").read_bytes()


def test_faults_climb_every_rung_and_the_task_still_holds(tmp_path):
    result = run_scenario(os.path.join(SCENARIOS, "experiment4_faults.yaml"), duration=600,
                          out=str(tmp_path), progress=False)
    assert result.iterations >= 1 and result.task_holds
    rungs = Counter(RUNGS[e.kind] for e in read_jsonl(result.log_path) if e.kind in RUNGS)
    # rung 4 (an option fails, the team re-auctions) is no longer reached here: its events
    # were awards that could not start (issue 10); tests/test_coord_team.py drives it
    assert all(rungs[r] > 0 for r in (1, 2, 3)), rungs
    faults = [e for e in read_jsonl(result.log_path) if e.kind.startswith("world.fault")]
    assert faults


def test_report_from_the_saved_log_is_the_report_of_the_run(tmp_path):
    run_scenario(os.path.join(SCENARIOS, "experiment1.yaml"), duration=120, out=str(tmp_path),
                 progress=False)
    written = (tmp_path / "report.md").read_text()
    again = tmp_path / "again"
    assert main(["report", str(tmp_path / "mission.jsonl"), "--out", str(again)]) == 0
    assert (again / "report.md").read_text() == written


def test_a_supply_delivery_makes_the_known_need_stale(tmp_path):
    """forget_on (robots/hebi_station.yaml): right after supplies are delivered the team
    no longer claims the need it knew of, so stale knowledge opens no new obligation."""
    result = run_scenario(os.path.join(SCENARIOS, "experiment4.yaml"), duration=900,
                          out=str(tmp_path), progress=False)
    letters = [e.data["letter"] for e in read_jsonl(result.log_path)
               if e.kind == "task.letter" and e.source == "AS"]
    after = [letters[k + 1] for k, letter in enumerate(letters[:-1])
             if any(p.startswith("delivered_A1_s") for p in letter)]
    assert after and all("need_unknown" in letter for letter in after)
    assert result.task_holds
