"""The paper's task specs load, and their automata answer the task model's questions."""

from pathlib import Path

import pytest

from skillweave.coordinator.automata import Monitor
from skillweave.coordinator.taskspec import load_task

TASKS = Path(__file__).resolve().parents[1] / "scenarios" / "tasks"


@pytest.mark.parametrize("name,n", [("phi1", 3), ("phi2", 2), ("phi3", 3), ("phi4", 6)])
def test_paper_tasks_load(name, n):
    task = load_task(TASKS / f"{name}.yaml")
    aut = task.automaton()
    assert len(aut.components) == n == len(task.patterns)
    assert aut.is_deterministic and not aut.is_empty()
    moves = aut.component_edges(aut.initial)
    assert moves and all(0 <= i < n for i, _, _ in moves)
    for i, guard, q in moves:
        assert q[:i] + q[i + 1:] == aut.initial[:i] + aut.initial[i + 1:]
        assert guard and all(isinstance(c, tuple) for c in guard)


def test_check_and_deliver_iteration_and_violation():
    task = load_task(TASKS / "phi1.yaml")
    m = Monitor(task.automaton())
    busy = {"at_A1", "at_A2", "at_A3"}
    m.step(busy)
    assert m.iterations == 1 and not m.violated
    m.step({"A1_unknown", "A2_unknown", "A3_unknown"})          # team resets knowledge
    m.step({"at_A1", "A1_ready", "A2_unknown", "A3_unknown"})  # A1 ready: delivery owed
    probe = m.copy()
    probe.step({"at_A1", "A2_unknown", "A3_unknown"})          # re-check says busy: cheating
    assert probe.violated and not m.violated
    m.step({"delivered_F_A1", "A1_unknown", "A2_unknown", "A3_unknown"})
    assert not m.violated
