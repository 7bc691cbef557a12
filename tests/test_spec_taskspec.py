"""Task-spec files: the paper's tasks, composition operators, and every error path."""

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skillweave.shell.cli import main
from skillweave.coordinator.automata import Monitor
from skillweave.coordinator.taskspec import load_task, task_from_data, validate_document
from skillweave.userfiles import UserFileError, loads
from spec_lasso import holds
from spec_strategies import lassos

TASKS = Path(__file__).resolve().parents[1] / "scenarios" / "tasks"


@pytest.mark.parametrize("name,n", [("phi1", 3), ("phi2", 2), ("phi3", 3), ("phi4", 6)])
def test_paper_tasks_load(name, n):
    task = load_task(TASKS / f"{name}.yaml")
    aut = task.automaton()
    assert len(aut.components) == n == len(task.patterns) == len(aut.acceptance)
    assert aut.is_deterministic and not aut.is_empty()
    assert task.propositions == frozenset().union(*(p.propositions for p in task.patterns))
    moves = aut.component_edges(aut.initial)
    for i, guard, q in moves:
        assert q[:i] + q[i + 1:] == aut.initial[:i] + aut.initial[i + 1:]
        assert guard and all(list(c) == sorted(c) for c in guard)


def test_phi4_last_pattern_is_assembly():
    task = load_task(TASKS / "phi4.yaml")
    assert [p.name for p in task.patterns][-1] == "assembly"
    assert {"at_A1", "at_A2", "at_A3", "need_s1", "need_s2", "assembled_A1"} <= task.propositions


def test_monitor_on_phi1_catches_recheck_cheating():
    m = Monitor(load_task(TASKS / "phi1.yaml").automaton())
    m.step({"at_A1", "at_A2", "at_A3"})                          # all three seen busy
    assert m.iterations == 1 and not m.violated
    m.step({"A1_unknown", "A2_unknown", "A3_unknown"})          # the team resets knowledge
    m.step({"at_A1", "A1_ready", "A2_unknown", "A3_unknown"})  # A1 ready: delivery owed
    probe = m.copy()
    probe.step({"at_A1", "A2_unknown", "A3_unknown"})          # a re-check says busy
    assert probe.violated and not m.violated
    m.step({"delivered_F_A1", "A1_unknown", "A2_unknown", "A3_unknown"})
    assert not m.violated


def _task(*items):
    return task_from_data({"task": {"name": "t", "patterns": list(items)}})


COMPOSED = [
    {"any": [{"pattern": "visit", "locations": ["a"]}, {"pattern": "global_avoidance", "location": "b"}]},
    {"fallback": [{"pattern": "wait", "location": "a", "condition": "b"}, {"ltl": "G F c"}]},
    {"all": [{"pattern": "patrolling", "locations": ["a"]}, {"pattern": "future_avoidance",
                                                              "condition": "b", "location": "c"}]},
    {"parallel": [{"pattern": "visit", "locations": ["a", "b"]}]},
    {"sequence": ["a", "b & !c", "c"]},
    {"sequence": ["a", "b"], "repeat": True},
    {"condition": {"if": "a", "then": {"pattern": "visit", "locations": ["b"]},
                   "else": {"pattern": "global_avoidance", "location": "b"}}},
    {"condition": {"if": "c", "then": {"ltl": "X b"}}},
    {"event_handler": {"event": "a", "handler": {"pattern": "visit", "locations": ["b"]},
                       "default": {"pattern": "patrolling", "locations": ["c"]}}},
    {"ltl": "a U (b R c)"},
]


@settings(max_examples=400, deadline=None)
@given(st.sampled_from(range(len(COMPOSED))), lassos(prefix=5, cycle=4))
def test_composed_items_agree_with_their_formulas(k, word):
    task = _task(COMPOSED[k])
    assert task.automaton().accepts(*word) == holds(task.formula, *word)


def test_boolean_and_goal_compositions_stay_deterministic():
    for k in (0, 2, 3, 4, 5, 6):
        assert _task(COMPOSED[k]).automaton().is_deterministic


def test_unsatisfiable_task_names_the_patterns():
    with pytest.raises(UserFileError) as info:
        _task({"pattern": "global_avoidance", "location": "at_A1"},
              {"pattern": "check_and_deliver", "station": "A2"},
              {"pattern": "visit", "locations": ["at_A1"]})
    text = str(info.value)
    assert "never be satisfied" in text and "global_avoidance(at_A1)" in text
    assert "visit([at_A1])" in text and "check_and_deliver" not in text


BAD = """\
task:
  nam: x
  patterns:
    - {pattern: check_and_deliver, stattion: A1}
    - {pattern: visitt, locations: [a]}
    - {pattern: visit, locations: a}
    - ltl: "G F (a &"
    - any: []
    - sequence: [a, "F b"]
    - foo: 1
    - {ltl: a, any: [a]}
    - condition: {if: a}
    - event_handler: {event: "F x", handler: {ltl: a}, extra: 1}
    - sequence: [a]
      repeat: maybe
other: 1
"""


def test_every_problem_is_reported_with_its_place():
    lines = [str(p) for p in validate_document(loads(BAD, "bad.yaml"))]
    expected = [
        "bad.yaml:2:3: task.nam: unknown key",
        "bad.yaml:4:36: task.patterns[0].stattion: unknown parameter",
        "bad.yaml:4:7: task.patterns[0].station: missing required parameter",
        "bad.yaml:5:17: task.patterns[1].pattern: unknown pattern 'visitt'",
        "bad.yaml:6:35: task.patterns[2].locations: expected a non-empty list",
        "bad.yaml:7:12: task.patterns[3].ltl: LTL syntax error at column 9",
        "bad.yaml:8:12: task.patterns[4].any: expected a list",
        "bad.yaml:9:21: task.patterns[5].sequence[1]: a goal must be propositional",
        "bad.yaml:10:7: task.patterns[6]: an item needs one of",
        "bad.yaml:11:7: task.patterns[7]: an item needs only one of",
        "bad.yaml:12:18: task.patterns[8].condition: missing key 'then'",
        "bad.yaml:13:56: task.patterns[9].event_handler.extra: unknown key",
        "bad.yaml:15:15: task.patterns[10].repeat: expected true or false",
        "bad.yaml:16:1: other: unknown top-level key",
    ]
    assert len(lines) == len(expected) + 1  # and the event's temporal goal
    for want in expected:
        assert any(line.startswith(want) for line in lines), (want, lines)
    assert any("event_handler.event: a goal must be propositional" in line for line in lines)


@pytest.mark.parametrize("text,fragment", [
    ("robot: {}\n", "needs the top-level key 'task'"),
    ("task: [1]\n", "expected a mapping"),
    ("task: {patterns: []}\n", "non-empty list of patterns"),
    ("task: {name: 3, patterns: [{ltl: a}]}\n", "task.name: expected text"),
    ("task: {patterns: [{pattern: visit, locations: [a]}], description: [x]}\n", "expected text"),
])
def test_structure_errors(text, fragment):
    problems = validate_document(loads(text, "t.yaml"))
    assert problems and any(fragment in str(p) for p in problems)


def test_cli_spec_prints_formula_and_automaton(capsys, tmp_path):
    assert main(["spec", str(TASKS / "phi2.yaml"), "--ltl"]) == 0
    assert "need_s1" in capsys.readouterr().out
    assert main(["spec", str(TASKS / "phi1.yaml"), "--automaton"]) == 0
    assert "125 reachable states" in capsys.readouterr().out
    assert main(["spec", str(TASKS / "phi1.yaml"), "--automaton", "--dot"]) == 0
    assert capsys.readouterr().out.startswith("digraph")   # the graph alone: graphviz reads it
    bad = tmp_path / "bad.yaml"
    bad.write_text(BAD)
    assert main(["spec", str(bad)]) == 1
    assert "bad.yaml:2:3: task.nam" in capsys.readouterr().out


def test_formulas_too_large_for_the_translator_are_a_problem_not_a_hang():
    # 15 persistence obligations: a nondeterministic product of 2^15 states
    persistent = " & ".join(f"F G p{i}" for i in range(15))
    with pytest.raises(UserFileError) as info:
        _task({"ltl": persistent})
    assert "task.patterns[0]: the general translator gave up" in str(info.value)


def _deliveries(stations) -> str:
    rows = ["task:", "  patterns:"]
    for k, station in enumerate(stations):
        rows += ["    - pattern: check_and_deliver", f"      station: {station}", f"      target: T{k}"]
    return "\n".join(rows) + "\n"


def test_independent_patterns_are_checked_one_group_at_a_time():
    # 40 patterns at distinct stations share no proposition: each group is a few states,
    # so even a bound of 40 joint states and edges per group checks them all, exactly
    doc = loads(_deliveries([f"W{k}" for k in range(40)]), "many.yaml")
    assert validate_document(doc, max_states=40) == []
    unsat = loads(_deliveries(["W0", "W1"]) + "    - {pattern: global_avoidance, location: at_W1}\n"
                  + "    - {pattern: visit, locations: [at_W1]}\n", "unsat.yaml")
    lines = [str(p) for p in validate_document(unsat, max_states=40)]
    assert len(lines) == 1 and "never be satisfied" in lines[0] and "check_and_deliver(W1" in lines[0]
    assert "check_and_deliver(W0" not in lines[0]


def test_a_group_too_large_to_check_is_one_located_line(tmp_path, capsys):
    # three deliveries from one station share its propositions: one group, checked jointly
    text = _deliveries(["W0", "A1", "A1", "A1"])
    assert validate_document(loads(text, "t.yaml")) == []
    lines = [str(p) for p in validate_document(loads(text, "t.yaml"), max_states=40)]
    assert lines == ["t.yaml:6:7: task.patterns[1]: too large to check: 3 patterns share propositions "
                     "and have more than 40 joint states and edges; give them fewer shared "
                     "propositions or split the task"]
    lines = [str(p) for p in validate_document(loads(text, "t.yaml"), max_patterns=3)]
    assert lines == ["t.yaml:12:7: task.patterns[3]: too large to check: the task has 4 patterns, "
                     "at most 3 are checked; split it into several tasks"]
    path = tmp_path / "big.yaml"
    path.write_text(_deliveries([f"W{k}" for k in range(1001)]))
    assert main(["validate", str(path)]) == 1
    out = capsys.readouterr()
    assert "task.patterns[1000]: too large to check: the task has 1001 patterns" in out.out + out.err
    assert "Traceback" not in out.out + out.err
