"""The broken-file corpus of robots, task specs and maps: each file reports exactly the
lines its ``# expect:`` header lists, through ``skillweave validate``, and nothing else.
(Behaviours: test_engine_loader.py; scenarios: test_shell_scenarios.py.)"""

import glob
import os

import pytest

from skillweave.shell.cli import main

CORPUS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus")
FILES = sorted(glob.glob(os.path.join(CORPUS, "robots", "*.yaml")) + glob.glob(os.path.join(CORPUS, "tasks", "*.yaml"))
               + glob.glob(os.path.join(CORPUS, "maps", "*.yaml")))


def expected(path):
    with open(path) as f:
        return [line[len("# expect: "):] for line in f.read().splitlines() if line.startswith("# expect: ")]


def test_the_corpus_covers_every_format_with_at_least_80_files():
    broken = [p for p in glob.glob(os.path.join(CORPUS, "**", "*.yaml"), recursive=True) if expected(p)]
    assert len(broken) >= 80
    assert {os.path.basename(os.path.dirname(p)) for p in broken} >= {"behaviors", "robots", "tasks",
                                                                      "scenarios", "maps"}


@pytest.mark.parametrize("path", FILES, ids=lambda p: os.path.relpath(p, CORPUS))
def test_corpus_file_reports_exactly_its_expected_lines(path, capsys):
    lines = expected(path)
    assert lines, f"{path} has no '# expect:' header"
    assert main(["validate", path]) == 1
    assert capsys.readouterr().out.splitlines() == [f"{path}:{line}" for line in lines]
