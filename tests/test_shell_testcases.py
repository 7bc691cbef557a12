"""``skillweave test``: the test-case format, its located errors, failures at their own line
with the events that contradict them, JUnit output, the pytest plugin, users' own folders.

The shipped cases (tests/recovery/*.test.yaml) run once, through the pytest plugin; the
tests here run small cases of their own and read the shipped files without running them.
"""

import functools
import json
import os
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from skillweave.shell import testcases
from skillweave.behaviors.library import BehaviorLibrary
from skillweave.shell.cli import main
from skillweave.events import EXECUTOR_REPLAN
from skillweave.shell.report import RUNGS
from skillweave.shell.testcases import load_suite
from skillweave.shell.testrun import run_case
from skillweave.userfiles import Problem, loads

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted((ROOT / "tests" / "recovery").glob("*.test.yaml"))
CORPUS = sorted((ROOT / "tests" / "corpus" / "testcases").glob("*.yaml"))


@functools.cache
def shipped():
    """The shipped suites, validated (not run)."""
    return tuple(load_suite(p) for p in SHIPPED)


def cli(capsys, *args):
    code = main(["test", *map(str, args)])
    out = capsys.readouterr()
    assert "Traceback" not in out.out + out.err
    return code, out.out.splitlines()


def write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text))
    return path


# -- validation -------------------------------------------------------------------------

def test_the_corpus_covers_the_mistakes():
    assert len(CORPUS) >= 20


@pytest.mark.parametrize("path", CORPUS, ids=lambda p: p.stem)
def test_corpus_file_reports_exactly_its_expected_lines(path, capsys):
    expected = [line[len("# expect: "):] for line in path.read_text().splitlines()
                if line.startswith("# expect: ")]
    assert expected, f"{path.name} has no '# expect:' header"
    code, lines = cli(capsys, path)
    assert code == 1
    assert lines == [f"{path}:{e}" for e in expected]


def test_every_file_is_validated_before_any_case_runs(tmp_path, capsys):
    good = write(tmp_path, "good.test.yaml", """
        test: good
        cases:
          - {name: patrol, level: behavior, behavior: sample_patrol, expect: {outcome: done}}
        """)
    code, lines = cli(capsys, good, CORPUS[0])
    assert code == 1 and not any(line.startswith(("ok", "FAIL")) for line in lines)


def test_missing_paths_and_empty_folders_are_reported(tmp_path, capsys):
    code, lines = cli(capsys, tmp_path, tmp_path / "nope.test.yaml")
    assert code == 1
    assert lines == [f"{tmp_path}:1:1: (document): no .test.yaml files in this folder",
                     f"{tmp_path / 'nope.test.yaml'}:1:1: (document): no such file or folder"]


def test_skillweave_validate_knows_test_files(capsys):
    files = [p for p in SHIPPED if p.stem in ("navigate_to.test", "manipulation.test")]
    assert main(["validate", *map(str, files)]) == 0
    assert capsys.readouterr().out.strip() == "2 file(s) valid"
    assert main(["validate", str(CORPUS[0])]) == 1


keys = st.sampled_from(["test", "cases", "name", "level", "behavior", "state", "robot", "scenario",
                        "expect", "outcome", "substitute", "events", "go", "option", "goal", "script",
                        "kind", "faults", "duration", "without", "between", "after", "parameters"])
scalars = st.one_of(st.none(), st.booleans(), st.integers(-2, 3), st.sampled_from(
    ["behavior", "policy", "state", "team", "navigate_to", "tiago_base", "arrived", "at_A1", "go",
     "nav.goto", "state.retry", "x", "experiment1.yaml", "&"]))
values = st.recursive(scalars, lambda sub: st.one_of(st.lists(sub, max_size=3),
                                                       st.dictionaries(keys, sub, max_size=4)),
                      max_leaves=20)


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.dictionaries(keys, values, max_size=4), st.lists(st.dictionaries(keys, values, max_size=6),
                                                           max_size=2))
def test_the_validator_reports_problems_and_never_raises(top, cases):
    doc = loads(json.dumps({"test": "fuzz", **top, "cases": cases}), "fuzz.test.yaml")
    problems = testcases.validate_document(doc)
    assert all(isinstance(p, Problem) and p.file == "fuzz.test.yaml" for p in problems)


def test_the_schema_names_the_same_keys_as_the_validator():
    schema = json.loads(testcases.SCHEMA.read_text())
    defs = schema["$defs"]
    assert set(schema["properties"]) == set(testcases.TOP_KEYS)
    for level in testcases.LEVELS:
        case = defs[f"{level}_case"]
        assert set(case["properties"]) == set(testcases.COMMON_KEYS) | set(testcases.LEVEL_KEYS[level]), level
        assert set(case["properties"]["expect"]["properties"]) == set(testcases.EXPECT_KEYS[level]), level
        assert set(case["required"]) == {"name", "level", "expect", *testcases.REQUIRED[level]}
    assert set(defs["step_map"]["properties"]) == set(testcases.STEP_KEYS)


# -- failures are located, with the events that contradict them --------------------------

WRONG = """
    test: wrong
    cases:
      - name: blocked twice cannot arrive
        level: behavior
        behavior: navigate_to
        parameters: {region: A1}
        substitute: {go: blocked, back_off: done, go_again: blocked}
        expect:
          outcome: arrived
          events:
            - {kind: state.recovery, path: go}
            - {kind: state.retry, path: go_again}
          absent: [{kind: state.exited, path: back_off}]
      - name: a patrol that passes
        level: behavior
        behavior: sample_patrol
        expect: {outcome: done, userdata: {count: 2}}
    """


def test_a_wrong_expectation_fails_at_its_own_line_with_the_events(tmp_path, capsys):
    path = write(tmp_path, "wrong.test.yaml", WRONG)
    code, lines = cli(capsys, path)
    assert code == 1
    assert lines[0].startswith(f"FAIL {path}:4: wrong: blocked twice cannot arrive [behavior")
    located = [line.strip() for line in lines if line.startswith(f"  {path}:")]
    assert located == [
        f"{path}:10:16: cases[0].expect.outcome: expected outcome 'arrived', happened 'failed'",
        f"{path}:13:11: cases[0].expect.events[1]: expected event {{kind: state.retry, path: go_again}} "
        "after t=0.1 robot state.recovery /navigate_to/go attempts=0 outcome=blocked recovery=back_off; "
        "it did not happen (the events since, of 11 in all:)",
        f"{path}:14:16: cases[0].expect.absent[0]: expected no event {{kind: state.exited, path: back_off}}; "
        "happened: t=0.2 robot state.exited /navigate_to/back_off outcome=done"]
    trace = lines[lines.index("  " + located[0]) + 1:lines.index("  " + located[1])]
    assert "    t=0.1 robot state.recovery /navigate_to/go attempts=0 outcome=blocked recovery=back_off" \
        in [line[2:] for line in trace]
    assert trace[-1].endswith("behavior.finished /navigate_to behavior=navigate_to outcome=failed")
    assert lines[-2].startswith(f"ok   {path}:15: wrong: a patrol that passes")
    assert lines[-1].startswith("1 passed, 1 failed (2 cases in 1 file(s)")


def test_the_junit_report_is_valid_xml_with_one_testcase_per_case(tmp_path, capsys):
    path = write(tmp_path, "wrong.test.yaml", WRONG)
    report = tmp_path / "out" / "junit.xml"
    report.parent.mkdir()
    code, lines = cli(capsys, path, "--junit", report)
    assert code == 1
    root = ET.parse(report).getroot()
    assert root.tag == "testsuites" and (root.get("tests"), root.get("failures")) == ("2", "1")
    [suite] = root.findall("testsuite")
    assert (suite.get("name"), suite.get("tests"), suite.get("failures"), suite.get("errors")) == \
        ("wrong", "2", "1", "0")
    cases = suite.findall("testcase")
    assert [c.get("name") for c in cases] == ["blocked twice cannot arrive", "a patrol that passes"]
    assert all(c.get("classname") == "wrong" and float(c.get("time")) >= 0 for c in cases)
    [failure] = cases[0].findall("failure")
    assert failure.get("message") == lines[1].strip()
    assert "state.recovery /navigate_to/go" in failure.text
    assert cases[1].find("failure") is None
    assert [p.name for p in report.parent.iterdir()] == ["junit.xml"]  # written atomically


def test_a_junit_file_that_cannot_be_written_is_reported(tmp_path, capsys):
    path = write(tmp_path, "ok.test.yaml", """
        test: ok
        cases:
          - {name: patrol, level: behavior, behavior: sample_patrol, expect: {outcome: done}}
        """)
    (tmp_path / "plain").write_text("a file, not a folder")
    code, lines = cli(capsys, path, "--junit", tmp_path / "plain" / "junit.xml")
    assert code == 1
    assert lines[-1].startswith(f"{tmp_path / 'plain' / 'junit.xml'}:1:1: (document): cannot write the JUnit report")


def test_an_error_inside_a_state_is_its_failed_outcome_not_a_traceback(tmp_path, capsys):
    path = write(tmp_path, "needs.test.yaml", """
        test: needs
        cases:
          - name: the scan runs where the robot stands
            level: state
            state: perception.region_scan
            parameters: {station: A1}
            expect: {outcome: ready}
        """)
    code, lines = cli(capsys, path)
    assert code == 1
    assert lines[1] == f"  {path}:8:23: cases[0].expect.outcome: expected outcome 'ready', happened 'failed'"
    assert any("state.error" in line and "KeyError: 'base'" in line for line in lines[2:])


def test_runs_are_deterministic_on_simulated_time(tmp_path):
    path = write(tmp_path, "real.test.yaml", """
        test: real
        cases:
          - name: blocked on the real base
            level: behavior
            behavior: navigate_to
            parameters: {region: F}
            kind: tiago_base
            world: {faults: {navigation_blocked: 0.5}}
            seed: 4
            expect: {outcome: arrived}
        """)
    case = load_suite(path).cases[0]
    first, second = run_case(case), run_case(load_suite(path).cases[0])
    assert first.events and [e.to_json() for e in first.events] == [e.to_json() for e in second.events]
    assert first.simulated == second.simulated > 0


# -- users' own folders ------------------------------------------------------------------

def test_a_users_test_beside_the_users_behaviour_folder_runs(tmp_path, capsys):
    write(tmp_path, "mine/behaviors/fetch.yaml", """
        behavior:
          name: fetch
          parameters: {place: {type: str}}
          outcomes: [done, failed]
          initial: go
          states:
            go:
              behavior: navigate_to
              parameters: {region: $place}
              retry: {times: 1, on: [failed]}
              transitions: {arrived: rest, failed: failed}
            rest:
              type: utility.wait
              parameters: {duration: 2.0}
              transitions: {done: done}
        """)
    # the user's own navigate_to replaces the shipped one of the same name
    write(tmp_path, "mine/behaviors/navigate_to.yaml", """
        behavior:
          parameters: {region: {type: str}}
          outcomes: [arrived, failed]
          initial: drive
          states:
            drive: {type: nav.goto, parameters: {region: $region}, transitions: {arrived: arrived, blocked: failed, failed: failed}}
        """)
    path = write(tmp_path, "mine/fetch.test.yaml", """
        test: fetch
        behaviors: behaviors
        cases:
          - name: a failed drive is retried once by the embedding state
            level: behavior
            behavior: fetch
            parameters: {place: A2}
            substitute: {go/drive: [failed, arrived]}
            expect:
              outcome: done
              events:
                - {kind: state.exited, path: go/drive, outcome: failed}
                - {kind: state.retry, path: go, attempt: 1}
                - {kind: state.exited, path: rest, outcome: done}
              within: 3
        """)
    code, lines = cli(capsys, tmp_path / "mine")
    assert code == 0, lines
    assert lines[0].startswith(f"ok   {path}:5: fetch: a failed drive is retried once")


def write_hopper(folder: Path, duration: str) -> None:
    """A user's robot file ``hopper.yaml`` (a base hopping between home, A1 and F) and its
    behaviour ``behaviors/hop.yaml``; ``duration`` is the hops' model duration."""
    write(folder, "behaviors/hop.yaml", """
        behavior:
          parameters: {to: {type: str}}
          outcomes: [there, lost]
          initial: go
          states:
            go: {type: nav.goto, parameters: {region: $to}, transitions: {arrived: there, blocked: lost, failed: lost}}
        """)
    write(folder, "hopper.yaml", """
        robot:
          kind: tiago_base
          variables:
            loc: {domain: [home, A1, F], initial: home, estimate: base.region}
          labels:
            at_{r}: {for: {r: loc}, when: "loc == '{r}'"}
          skills:
            hop:
              behavior: hop
              actions:
                hop_{t}:
                  for: {t: loc}
                  params: {to: "{t}"}
                  precondition: "loc != '{t}'"
                  duration: DURATION
                  effects:
                    - {p: 0.9, outcome: there, set: {loc: "{t}"}}
                    - {p: 0.1, outcome: lost}
        """.replace("DURATION", duration))


def test_a_users_robot_file_and_behaviours_at_the_policy_level(tmp_path, capsys):
    write_hopper(tmp_path, "10")
    path = write(tmp_path, "hopper.test.yaml", """
        test: hopper
        behaviors: [behaviors]
        cases:
          - name: hops around a hop that is always lost
            level: policy
            robot: hopper.yaml
            option: {goal: at_F}
            script: {hop_F: [lost, lost, lost, there]}
            expect:
              status: succeeded
              events:
                - {kind: executor.retry, action: hop_F, attempt: 2}
                - {kind: executor.alternative, failed: hop_F, action: hop_A1}
                - {kind: executor.action, action: hop_F}
              within: 60
        """)
    code, lines = cli(capsys, path)
    assert code == 0, lines


# -- the shipped cases -------------------------------------------------------------------

def test_the_shipped_cases_cover_all_four_levels():
    cases = [c for s in shipped() for c in s.cases]
    assert len(cases) >= 30
    assert {c.level for c in cases} == set(testcases.LEVELS)


def _expected_events(case) -> list:
    return [p for key in ("events", "any_order") for p in case.expect.get(key, [])]


def test_every_retry_and_recovery_branch_of_the_shipped_behaviours_has_a_case():
    """Static: a shipped case expects the state.retry / state.recovery event of each
    branch; the cases themselves pass in the plugin's run of tests/recovery."""
    cases = [c for s in shipped() for c in s.cases if c.level == "behavior"]
    library = BehaviorLibrary()
    missing = []
    for name in library.names():
        for sname, spec in library.document(name).data["behavior"]["states"].items():
            branches = (["state.retry"] if spec.get("retry", {}).get("times", 0) > 0 else []) + \
                (["state.recovery"] if "recovery" in spec else [])
            for kind in branches:
                if not any(c.data["behavior"] == name and isinstance(p, dict) and p["kind"] == kind
                           and p.get("path") == sname for c in cases for p in _expected_events(c)):
                    missing.append(f"{name}/{sname}: {kind}")
    assert missing == []


def test_every_rung_of_the_ladder_is_expected_by_a_shipped_case():
    kinds = set()
    for c in (c for s in shipped() for c in s.cases):
        kinds |= {e if isinstance(e, str) else e["kind"] for e in _expected_events(c)}
    # every rung, and every kind of it that the shipped models can produce: a policy is
    # solved for every state now, so the executor never meets a state its policy does not
    # cover and executor.replan cannot be provoked on them (policy/executor.py)
    assert set(RUNGS) - {EXECUTOR_REPLAN} <= kinds
    assert {c.data["robot"] for s in shipped() for c in s.cases if c.level == "policy"} == \
        {p.stem for p in (ROOT / "robots").glob("*.yaml")}


def test_the_pytest_plugin_collects_the_same_cases():
    # two of the shipped files (validating the others in a new process costs seconds; the
    # whole folder is collected by the suite's own run, each case once)
    files = [(p, s) for p, s in zip(SHIPPED, shipped()) if p.stem in ("navigate_to.test", "robots.test")]
    out = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-p", "no:cacheprovider",
                          "-p", "no:xdist", *(str(p) for p, _ in files)], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stdout + out.stderr
    ids = [line for line in out.stdout.splitlines() if "::" in line]
    assert ids == [f"{p.relative_to(ROOT)}::{c.name}" for p, s in files for c in s.cases]
    assert len(ids) >= 20


def test_the_pytest_plugin_reports_a_failure_at_its_line(tmp_path):
    path = write(tmp_path, "wrong.test.yaml", WRONG)
    out = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:xdist",
                          "--rootdir", str(tmp_path), str(path)], capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode == 1
    assert f"{path}:10:16: cases[0].expect.outcome: expected outcome 'arrived', happened 'failed'" in out.stdout
    assert "1 failed, 1 passed" in out.stdout


def test_the_examples_in_docs_testing_md_are_valid():
    text = (ROOT / "docs" / "testing.md").read_text()
    blocks = [b.split("```", 1)[0] for b in text.split("```yaml\n")[1:]]
    files = [b for b in blocks if b.startswith("test:")]
    assert len(files) >= 4
    levels = set()
    for i, block in enumerate(files):
        doc = loads(block, str(ROOT / "docs" / f"example{i}.test.yaml"))
        assert testcases.validate_document(doc) == [], block
        levels |= {c["level"] for c in doc.data["cases"]}
    assert levels == set(testcases.LEVELS)
    assert os.path.isfile(testcases.SCHEMA)


# -- the event matcher against a brute-force reference -----------------------------------

def _event(kind, path, n):
    from skillweave.events import Event

    return Event(float(n), kind, "robot", "/b/" + path if path else "/b", {"attempt": n % 3})


patterns = st.lists(st.one_of(st.sampled_from(["state.retry", "state.*", "x.y"]),
                              st.fixed_dictionaries({"kind": st.sampled_from(["state.retry", "state.exited"])},
                                                    optional={"path": st.sampled_from(["go", "g*", "/b/go"]),
                                                              "attempt": st.integers(0, 2)})),
                    max_size=4)
event_lists = st.lists(st.tuples(st.sampled_from(["state.retry", "state.exited", "x.y"]),
                                 st.sampled_from(["go", "back", ""])), max_size=7)


@settings(max_examples=200, deadline=None)
@given(patterns, event_lists)
def test_ordered_events_hold_iff_some_subsequence_matches(wanted, happened):
    import itertools

    from skillweave.shell.testcases import Case
    from skillweave.shell.testrun import Observed, check, matches

    events = [_event(k, p, n) for n, (k, p) in enumerate(happened)]
    case = Case(None, 0, "x", "behavior", {"expect": {"events": wanted}})
    holds = not check(case, Observed({}, events, 0.0))
    reference = any(all(matches(w, events[i]) for w, i in zip(wanted, idx))
                    for idx in itertools.combinations(range(len(events)), len(wanted)))
    assert holds == reference
    # a pattern's own reading, independently: kind and path globs, data equality
    for w in wanted:
        for e in events:
            if isinstance(w, str):
                want = e.kind == w or (w == "state.*" and e.kind.startswith("state."))
            else:
                rel = e.path[len("/b/"):] if e.path.startswith("/b/") else ""
                path = w.get("path")
                want = (e.kind == w["kind"] and ("attempt" not in w or e.data["attempt"] == w["attempt"])
                        and (path is None or (e.path == path if path.startswith("/")
                                              else rel == path or (path == "g*" and rel.startswith("g")))))
            assert matches(w, e) == want, (w, e)


def test_a_refused_task_fails_the_other_expectations_with_the_reason(tmp_path, capsys):
    path = write(tmp_path, "refused.test.yaml", f"""
        test: refused
        cases:
          - name: the assembly needs the station
            level: team
            scenario: {ROOT / "scenarios" / "experiment4.yaml"}
            duration: 10
            without: [AS]
            expect: {{task_holds: true}}
        """)
    code, lines = cli(capsys, path)
    assert code == 1
    assert lines[1].startswith(f"  {path}:9:26: cases[0].expect.task_holds: expected task_holds True; "
                               "the team refused the task: ")
    assert "assembly(A1)" in lines[1]


def test_a_users_team_with_its_own_robot_file_and_behaviours(tmp_path, capsys):
    write_hopper(tmp_path, '{of: base.travel_time, args: {origin: loc, goal: "{t}"}}')
    write(tmp_path, "tasks/rounds.yaml", """
        task:
          name: rounds
          patterns: [{pattern: patrolling, locations: [at_A1, at_F]}]
        """)
    write(tmp_path, "rounds.yaml", """
        scenario: rounds
        world: {map: lab}
        team: [{name: H1, robot: hopper.yaml, start: home}]
        task: tasks/rounds.yaml
        """)
    path = write(tmp_path, "rounds.test.yaml", """
        test: rounds
        behaviors: behaviors
        cases:
          - name: the hopper patrols A1 and F
            level: team
            scenario: rounds.yaml
            duration: 120
            expect:
              task_holds: true
              iterations: 1
              events:
                - {kind: executor.action, source: H1, action: "hop_*", behavior: hop}
                - {kind: state.exited, source: H1, path: /hop/go, outcome: arrived}
        """)
    code, lines = cli(capsys, path)
    assert code == 0, lines
