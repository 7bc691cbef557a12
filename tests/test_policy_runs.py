"""The policy cache across runs of ``skillweave run``: where it lives, the flags, warm runs."""

import os
from pathlib import Path

from skillweave.shell.cli import main
from skillweave.events import read_jsonl

SCENARIO = os.path.join(os.path.dirname(__file__), "..", "scenarios", "experiment1.yaml")


def run(out, *flags):
    assert main(["run", SCENARIO, "--duration", "60", "--seed", "3", "--out", str(out), "--quiet",
                 *flags]) == 0
    stats = [e.data for e in read_jsonl(out / "mission.jsonl") if e.kind == "run.policies"]
    return sum(s["hits"] for s in stats), sum(s["misses"] for s in stats)


def test_second_run_is_warm_and_the_report_shows_it(tmp_path):
    folder = tmp_path / "policies"
    hits, misses = run(tmp_path / "a", "--cache", str(folder))
    assert misses > 0 and list(folder.glob("*.policy"))
    warm_hits, warm_misses = run(tmp_path / "b", "--cache", str(folder))
    assert warm_misses == 0 and warm_hits >= misses
    report = (tmp_path / "b" / "report.md").read_text()
    assert "## Policies" in report and "| hits | misses |" in report


def test_default_folder_is_the_users_cache_and_no_cache_keeps_nothing(tmp_path):
    home = Path(os.environ["XDG_CACHE_HOME"])  # a private one per test (conftest)
    run(tmp_path / "a", "--no-cache")
    assert not (home / "skillweave").exists()
    run(tmp_path / "b")
    assert list((home / "skillweave" / "policies").glob("*.policy"))
