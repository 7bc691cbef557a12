"""Scenario files: every shipped scenario is valid; each broken one gets its exact located line."""

import glob
import os

import pytest

from skillweave.shell.cli import main

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CORPUS = sorted(glob.glob(os.path.join(ROOT, "tests", "corpus", "scenarios", "*.yaml")))
SHIPPED = sorted(glob.glob(os.path.join(ROOT, "scenarios", "*.yaml")))


def test_shipped_scenarios_are_valid(capsys):
    assert SHIPPED
    assert main(["validate", *SHIPPED]) == 0
    assert "valid" in capsys.readouterr().out


@pytest.mark.parametrize("path", CORPUS, ids=os.path.basename)
def test_broken_scenario_reports_its_located_line(path, capsys):
    with open(path) as f:
        expected = f.readline().split("# expect: ", 1)[1].strip()
    assert main(["validate", path]) == 1
    out = [line for line in capsys.readouterr().out.splitlines() if line.strip()]
    assert out == [f"{path}:{expected}"]


def test_run_refuses_an_invalid_scenario_without_a_traceback(capsys):
    assert main(["run", CORPUS[0], "--quiet", "--out", os.devnull]) == 1
    out = capsys.readouterr().out
    assert "Traceback" not in out and out.startswith(CORPUS[0])
