"""YAML behaviours: the broken-file corpus through ``skillweave validate``, building, the library."""

import contextlib
import io
import json
import textwrap
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from engine_helpers import make_runner, run_to_end
from skillweave.behaviors import loader
from skillweave.behaviors.library import PACKAGE_DIR, BehaviorLibrary, load_behavior, validate_document
from skillweave.shell.cli import main
from skillweave.userfiles import Problem, UserFileError, loads

CORPUS = Path(__file__).parent / "corpus" / "behaviors"
CORPUS_FILES = sorted(CORPUS.glob("*.yaml"))


def validate_cli(*args):
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()) as err:
        code = main(["validate", *args])
    return code, out.getvalue().splitlines(), err.getvalue()


def test_the_corpus_is_large_enough():
    assert len(CORPUS_FILES) >= 30


@pytest.mark.parametrize("path", CORPUS_FILES, ids=lambda p: p.stem)
def test_corpus_file_reports_exactly_its_expected_lines(path):
    expected = [line[len("# expect: "):] for line in path.read_text().splitlines()
                if line.startswith("# expect: ")]
    assert expected, f"{path.name} has no '# expect:' header"
    code, lines, err = validate_cli("--behaviors", str(CORPUS), str(path))
    assert code == 1
    assert "Traceback" not in err
    assert lines == [f"{path}:{e}" for e in expected]


def test_all_files_at_once_report_every_error_of_every_file():
    code, lines, _ = validate_cli("--behaviors", str(CORPUS), *map(str, CORPUS_FILES))
    expected = sum(sum(1 for line in p.read_text().splitlines() if line.startswith("# expect: "))
                   for p in CORPUS_FILES)
    assert code == 1 and len(lines) == expected


@pytest.mark.parametrize("path", sorted(PACKAGE_DIR.glob("*.yaml")), ids=lambda p: p.stem)
def test_shipped_behaviours_are_valid(path):
    code, lines, _ = validate_cli(str(path))
    assert (code, lines) == (0, ["1 file(s) valid"])


# -- building and running ---------------------------------------------------------------

def write(folder: Path, name: str, text: str) -> Path:
    path = folder / f"{name}.yaml"
    path.write_text(textwrap.dedent(text))
    return path


def test_sample_patrol_runs_with_parameter_overrides():
    lib = BehaviorLibrary()
    assert lib.parameters("sample_patrol") == {"pause": (float, 0.5), "rounds": (int, 2)}
    machine = lib.instantiate("sample_patrol", {"rounds": 3, "pause": 0.2})
    runner, clock, events = make_runner(machine, name="sample_patrol")
    runner.start()
    assert run_to_end(runner, clock) == "done"
    assert runner.userdata == {"count": 3}
    logs = [e.data["message"] for e in events if e.kind == "log"]
    assert logs == ["patrolled 3 rounds"]


def test_embedding_passes_parameters_down_and_userdata_through_remap(tmp_path):
    write(tmp_path, "outer", """\
        behavior:
          parameters:
            times: {type: int, default: 1}
          output_keys: [total]
          outcomes: [finished]
          initial: patrol
          states:
            patrol:
              behavior: sample_patrol
              parameters: {rounds: $times, pause: 0.1}
              remap: {count: total}
              transitions: {done: finished}
        """)
    lib = BehaviorLibrary([tmp_path])
    assert validate_document(loads((tmp_path / "outer.yaml").read_text(), "outer.yaml"), library=lib) == []
    runner, clock, events = make_runner(lib.instantiate("outer", {"times": 4}), name="outer")
    runner.start()
    assert run_to_end(runner, clock) == "finished"
    assert runner.userdata == {"total": 4}
    assert "/outer/patrol/round/there" in {e.path for e in events}


def test_retry_recovery_and_autonomy_from_yaml(tmp_path):
    path = write(tmp_path, "careful", """\
        behavior:
          userdata: {n: 0}
          outcomes: [done, failed]
          initial: try
          states:
            try:
              type: utility.decide
              parameters: {cases: {ok: "n >= 3"}, otherwise: failed}
              retry: {times: 1, on: [failed]}
              recovery: bump
              transitions: {ok: done}
              autonomy: {ok: full}
            bump:
              type: utility.increment
              parameters: {key: n}
              transitions: {done: try}
        """)
    runner, clock, events = make_runner(load_behavior(path), name="careful")
    runner.autonomy = "high"
    runner.start()
    for _ in range(50):
        runner.tick()
        clock.advance(0.1)
    assert [a.path for a in runner.pending_approvals()] == ["/careful/try"]
    runner.approve("/careful/try")
    assert run_to_end(runner, clock) == "done"
    counted = [e.kind for e in events if e.kind in ("state.retry", "state.recovery")]
    assert counted == ["state.retry", "state.recovery"] * 3


def test_concurrency_from_yaml_ends_with_the_first_condition(tmp_path):
    path = write(tmp_path, "race", """\
        behavior:
          outcomes: [fast, slow]
          initial: both
          states:
            both:
              type: concurrency
              outcomes: [fast, slow]
              states:
                quick: {type: utility.wait, parameters: {duration: 0.3}}
                long: {type: utility.wait, parameters: {duration: 5}}
              conditions:
                - {outcome: fast, any: {quick: done}}
                - {outcome: slow, all: {long: done}}
              transitions: {fast: fast, slow: slow}
        """)
    runner, clock, events = make_runner(load_behavior(path), name="race")
    runner.start()
    assert run_to_end(runner, clock) == "fast"
    assert ("state.exited", "/race/both/long", "preempted") in [
        (e.kind, e.path, e.data.get("outcome")) for e in events]
    assert clock.now() < 1.0


def test_library_tolerates_broken_files_and_user_folders_override(tmp_path):
    (tmp_path / "broken.yaml").write_text("behavior: [\n")
    (tmp_path / "robot_like.yaml").write_text("robot: {kind: x}\n")
    write(tmp_path, "sample_patrol", """\
        behavior:
          outcomes: [done]
          initial: w
          states:
            w: {type: utility.wait, parameters: {duration: 0}, transitions: {done: done}}
        """)
    lib = BehaviorLibrary([tmp_path])
    assert "broken" in lib.names() and "robot_like" not in lib.names()
    assert lib.parameters("sample_patrol") == {}  # the user's file replaced ours
    with pytest.raises(UserFileError) as err:
        lib.instantiate("broken")
    assert "YAML syntax error" in str(err.value)
    with pytest.raises(KeyError):
        lib.instantiate("nothing_like_this")


def test_instantiate_reports_bad_parameters_located_in_the_file():
    lib = BehaviorLibrary()
    with pytest.raises(UserFileError) as err:
        lib.instantiate("sample_patrol", {"rounds": "many", "speed": 2})
    text = str(err.value)
    assert "sample_patrol.yaml:" in text and "value given for 'rounds': expected int" in text
    assert "has no parameter 'speed'" in text


def test_validate_lists_problems_for_required_parameters_not_given(tmp_path):
    path = write(tmp_path, "needs", """\
        behavior:
          parameters: {region: {type: str}}
          outcomes: [done]
          initial: say
          states:
            say: {type: utility.log, parameters: {message: $region}, transitions: {done: done}}
        """)
    with pytest.raises(UserFileError, match="required parameter 'region'"):
        BehaviorLibrary([tmp_path]).instantiate("needs")
    machine = BehaviorLibrary([tmp_path]).instantiate("needs", {"region": "A2"})
    runner, clock, events = make_runner(machine, name="needs")
    runner.start()
    run_to_end(runner, clock)
    assert [e.data["message"] for e in events if e.kind == "log"] == ["A2"]


def test_schema_names_the_same_keys_as_the_loader():
    schema = json.loads((PACKAGE_DIR / "schema.json").read_text())
    defs = schema["$defs"]
    assert set(defs["behavior"]["properties"]) == set(loader.BEHAVIOR_KEYS)
    assert set(defs["leaf"]["properties"]) == set(loader.LEAF_KEYS)
    assert set(defs["embedded"]["properties"]) == set(loader.EMBED_KEYS)
    assert set(defs["machine"]["properties"]) == set(loader.MACHINE_KEYS)
    assert set(defs["concurrency"]["properties"]) == set(loader.CONCURRENCY_KEYS)
    assert defs["behavior"]["properties"]["parameters"]["additionalProperties"]["properties"]["type"]["enum"] \
        == list(loader.PARAM_TYPES)


# -- the validator never fails with a traceback, whatever the file holds --------------

keys = st.sampled_from(["behavior", "outcomes", "initial", "states", "type", "behavior", "parameters",
                        "transitions", "retry", "recovery", "times", "on", "remap", "conditions",
                        "all", "any", "outcome", "autonomy", "userdata", "input_keys", "a", "b", "done"])
scalars = st.one_of(st.none(), st.booleans(), st.integers(-2, 3), st.sampled_from(
    ["done", "a", "b", "utility.wait", "utility.decide", "concurrency", "statemachine", "sample_patrol",
     "$x", "high", "n > 1", "failed"]))
values = st.recursive(scalars, lambda sub: st.one_of(st.lists(sub, max_size=3),
                                                       st.dictionaries(keys, sub, max_size=4)), max_leaves=25)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.dictionaries(keys, values, max_size=5))
def test_validator_reports_problems_never_raises(body):
    doc = loads(json.dumps({"behavior": body}), "fuzz.yaml")
    problems = validate_document(doc, library=_LIB)
    assert all(isinstance(p, Problem) and p.file == "fuzz.yaml" for p in problems)
    if not problems:  # what passes validation must build
        loader.build(doc, {}, _LIB)


_LIB = BehaviorLibrary()


def test_the_complete_examples_in_docs_behaviors_md_are_valid():
    text = (Path(__file__).parents[1] / "docs" / "behaviors.md").read_text()
    blocks = [b.split("```", 1)[0] for b in text.split("```yaml\n")[1:]]
    complete = [b for b in blocks if b.startswith("behavior:")]
    assert len(complete) >= 2
    for i, block in enumerate(complete):
        assert validate_document(loads(block, f"example{i}.yaml"), library=_LIB) == []
