"""Robot files: families expand, models compile, and every mistake is one located line."""

import math
import textwrap

import pytest
from hypothesis import given, settings, strategies as st

from skillweave.policy.robotfile import load_robot, validate_document
from skillweave.userfiles import UserFileError, loads

BEHAVIORS = {
    "t_go": """
        behavior:
          name: t_go
          parameters:
            region: {type: str}
          outcomes: [arrived, failed]
          initial: wait
          states:
            wait: {type: utility.wait, parameters: {duration: 1.0}, transitions: {done: arrived}}
    """,
    "t_check": """
        behavior:
          name: t_check
          parameters:
            station: {type: str}
          outcomes: [ready, busy, failed]
          initial: wait
          states:
            wait: {type: utility.wait, parameters: {duration: 1.0}, transitions: {done: ready}}
    """,
}

ROBOT = """
robot:
  kind: tiago_base
  variables:
    loc: {domain: [home, A1, A2], initial: home}
    status_{s}: {for: {s: [A1, A2]}, domain: [u, b, r], initial: u, shared: true, reset: iteration}
  labels:
    at_{r}: {for: {r: loc}, when: "loc == '{r}'"}
    "{s}_ready": {for: {s: [A1, A2]}, when: "status_{s} == 'r'"}
  skills:
    navigate:
      behavior: t_go
      actions:
        goto_{target}:
          for: {target: loc}
          params: {region: "{target}"}
          precondition: "loc != '{target}'"
          duration: 12
          effects:
            - {p: 0.9, outcome: arrived, set: {loc: "{target}"}}
            - {p: 0.1, outcome: failed}
    check:
      behavior: t_check
      actions:
        check_{s}:
          for: {s: [A1, A2]}
          params: {station: "{s}"}
          precondition: "loc == '{s}' and status_{s} == 'u'"
          duration: 5
          effects:
            - {p: 0.3, outcome: ready, set: {"status_{s}": r}}
            - {p: 0.7, outcome: busy, set: {"status_{s}": b}}
"""


@pytest.fixture
def dirs(tmp_path):
    folder = tmp_path / "behaviors"
    folder.mkdir()
    for name, text in BEHAVIORS.items():
        (folder / f"{name}.yaml").write_text(textwrap.dedent(text))
    return [str(folder)]


def problems(text, dirs):
    return [str(p) for p in validate_document(loads(text, "robot.yaml"), behavior_dirs=dirs)]


def test_valid_file_expands_families_and_compiles(tmp_path, dirs):
    path = tmp_path / "robot.yaml"
    path.write_text(ROBOT)
    robot = load_robot(path, behavior_dirs=dirs)
    assert robot.kind == "tiago_base"
    assert [s.name for s in robot.skills] == ["navigate", "check"]
    assert robot.skills[0].actions == ("goto_home", "goto_A1", "goto_A2")
    mdp = robot.mdp.compile()
    assert mdp.n_states == 3 * 3 * 3
    assert mdp.shared_variables == ("status_A1", "status_A2")
    assert mdp.iteration_reset() == {"status_A1": "u", "status_A2": "u"}
    s = mdp.index({"loc": "A1", "status_A1": "r", "status_A2": "u"})
    assert mdp.labels(s) == {"at_A1", "A1_ready"}
    check = mdp.action_index("check_A1")
    assert check not in mdp.enabled(s)  # status already known
    u = mdp.with_values(s, {"status_A1": "u"})
    assert check in mdp.enabled(u)
    assert mdp.successor(u, check, "busy") == mdp.with_values(u, {"status_A1": "b"})
    assert mdp.successor(u, check, "failed") is None
    assert mdp.duration(u, check) == 5
    assert mdp.actions[check].parameters == {"station": "A1"}


def test_robot_files_of_the_package_are_valid():
    from pathlib import Path

    import skillweave.robots as robots_pkg

    folder = Path(robots_pkg.__file__).parent
    for path in sorted(folder.glob("*.yaml")):
        found = [str(p) for p in validate_document(loads(path.read_text(), str(path)))
                 if "unknown behaviour" not in p.message]
        assert found == [], found


def test_all_mistakes_reported_with_lines(dirs):
    text = ROBOT.replace("initial: home", "initial: office") \
        .replace("when: \"status_{s} == 'r'\"", "when: \"state_{s} == 'r'\"") \
        .replace("- {p: 0.1, outcome: failed}", "- {p: 0.2, outcome: failed}") \
        .replace('set: {"status_{s}": b}', 'set: {"status_{s}": x}') \
        .replace("behavior: t_check", "behavior: t_inspect") \
        .replace("duration: 12", "duration: -3")
    found = problems(text, dirs)
    assert found == [
        "robot.yaml:5:44: robot.variables.loc.initial: initial value 'office' is not in the domain "
        "['home', 'A1', 'A2']",
        "robot.yaml:9:45: robot.labels.{s}_ready.when: label A1_ready: unknown variable 'state_A1' (did you mean 'status_A1'?)",
        "robot.yaml:18:21: robot.skills.navigate.actions.goto_{target}.duration: "
        "a duration must be a positive number of seconds",
        "robot.yaml:20:13: robot.skills.navigate.actions.goto_{target}.effects: "
        "effect probabilities sum to 1.1, not 1",
        "robot.yaml:23:17: robot.skills.check.behavior: unknown behaviour 't_inspect'",
        "robot.yaml:32:44: robot.skills.check.actions.check_{s}.effects[1].set: "
        "status_A1: 'x' is not in the domain ['u', 'b', 'r']",
    ]  # a mistake in a family's template is reported once, by its first member


@pytest.mark.parametrize("old,new,message", [
    ("params: {station: \"{s}\"}", "params: {station: \"{s}\", speed: 3}",
     "behaviour 't_check' has no parameter 'speed'"),
    ("params: {station: \"{s}\"}", "params: {}", "behaviour 't_check' needs parameter 'station'"),
    ("params: {region: \"{target}\"}", "params: {region: 4}", "expected str"),
    ("outcome: busy", "outcome: occupied", "the behaviour has no outcome 'occupied'"),
    ("precondition: \"loc != '{target}'\"", "precondition: \"loc != '{dest}'\"",
     "unknown family parameter {dest}"),
    ("precondition: \"loc != '{target}'\"", "precondition: \"loc != 'A7'\"",
     "precondition: 'A7' is not a value of loc"),
    ("precondition: \"loc != '{target}'\"", "precondition: \"loc !=\"",
     "precondition: expected a value"),
    ("check_{s}:", "goto_{s}:", "duplicate action 'goto_A1'"),
    ("for: {target: loc}", "for: {target: place}", "unknown variable 'place'"),
    ("{p: 0.1, outcome: failed}", "{p: 0.1, outcome: failed, set: {loc: home}}",
     "a failed outcome leaves the state unchanged"),
    ("reset: iteration", "reset: always", "expected 'iteration'"),
    ("reset: iteration", "reset: iteration, forget_on: delivered", "expected a list of proposition names"),
    ("initial: home}", "initial: home, forget_on: [at_A1]}", "only shared variables are reset by the team"),
    ("duration: 5", "duration: {of: base.travel_time, args: {origin: loc}}", "arguments do not fit"),
    ("duration: 5", "duration: {of: arm.move_time, args: {a: loc}}", "robot kind 'tiago_base' has no component 'arm'"),
    ("initial: home}", "initial: home, estimate: base.nowhere}", "MobileBase has no attribute 'nowhere'"),
    ("initial: home}", "initial: home, estimate: arm.region}", "robot kind 'tiago_base' has no component 'arm'"),
    ("      behavior: t_go\n", "      behavior: t_go\n      preemptible: sometimes\n", "expected true or false"),
    ("duration: 5", "duration: [5, {of: base.nowhere}]", "MobileBase.nowhere is not a duration function"),
    ("duration: 5", "duration: [5, -1]", "a duration must be a positive number"),
    ("  kind: tiago_base\n", "", "kind: expected the robot kind"),
    ("  labels:", "  colour: red\n  labels:", "colour: unknown key;"),
])
def test_each_mistake_is_named(dirs, old, new, message):
    text = ROBOT.replace(old, new, 1)
    assert text != ROBOT
    found = problems(text, dirs)
    assert found, "expected a problem"
    assert any(message in line for line in found), found
    for line in found:
        file, lineno, col, rest = line.split(":", 3)
        assert file == "robot.yaml" and int(lineno) >= 1 and int(col) >= 1 and rest.strip()


def test_load_robot_raises_all_problems_at_once(tmp_path, dirs):
    path = tmp_path / "bad.yaml"
    path.write_text(ROBOT.replace("initial: home", "initial: office").replace("duration: 5", "duration: 0"))
    with pytest.raises(UserFileError) as e:
        load_robot(path, behavior_dirs=dirs)
    assert len(e.value.problems) == 2
    assert str(e.value).count(str(path)) == 2


def test_component_durations_are_called_once_per_combination(tmp_path, dirs):
    text = ROBOT.replace("duration: 12", "duration: {of: base.travel_time, args: {origin: loc, goal: \"{target}\"}}")
    (tmp_path / "robot.yaml").write_text(text)
    model = load_robot(tmp_path / "robot.yaml", behavior_dirs=dirs)
    calls = []

    class Base:
        def travel_time(self, origin, goal):
            calls.append((origin, goal))
            if goal == "A1" and origin == "A2":
                raise ValueError("no path")  # like the navigation planner's Unreachable
            return math.inf if goal == "A2" and origin == "home" else 10.0 + len(origin)

    mdp = model.mdp.compile({"base": Base()})
    assert len(calls) == len(set(calls)) <= 9
    (tmp_path / "summed.yaml").write_text(text.replace("duration: 5", "duration: [1.5, {of: base.travel_time, "
                                                       "args: {origin: loc, goal: A1}}]"))
    summed = load_robot(tmp_path / "summed.yaml", behavior_dirs=dirs)
    checks = summed.mdp.compile({"base": Base()})
    at_a1 = checks.index({"loc": "A1", "status_A1": "u", "status_A2": "u"})
    assert checks.duration(at_a1, checks.action_index("check_A1")) == 1.5 + 12.0
    home = mdp.index({"loc": "home", "status_A1": "u", "status_A2": "u"})
    assert mdp.action_index("goto_A2") not in mdp.enabled(home)  # unreachable: disabled
    assert mdp.duration(home, mdp.action_index("goto_A1")) == 14.0
    a2 = mdp.index({"loc": "A2", "status_A1": "u", "status_A2": "u"})
    assert mdp.action_index("goto_A1") not in mdp.enabled(a2)


scalars = st.one_of(st.none(), st.booleans(), st.integers(-3, 3), st.floats(-2, 2, allow_nan=False),
                    st.sampled_from(["loc", "A1", "{s}", "{x}", "loc == 'A1'", "arrived", "t_go", "1 +", ""]))
values = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=3),
    st.dictionaries(st.sampled_from(["for", "domain", "initial", "p", "outcome", "set", "when", "params",
                                     "precondition", "duration", "effects", "of", "args", "behavior",
                                     "actions", "shared", "reset", "s", "loc"]), inner, max_size=4)),
    max_leaves=12)


def _paths(node, path=()):
    yield path
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, path + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, path + (i,))


@settings(max_examples=200, deadline=None)
@given(st.data())
def test_damaged_files_get_problems_never_exceptions(data):
    """Replace any node of a valid file by junk: the validator answers with located lines."""
    import yaml

    from skillweave.userfiles import UserFileError

    doc = yaml.safe_load(ROBOT)
    paths = sorted(_paths(doc), key=repr)
    for _ in range(data.draw(st.integers(1, 3))):
        path = data.draw(st.sampled_from(paths))
        if not path:
            continue
        parent = doc
        try:
            for part in path[:-1]:
                parent = parent[part]
            parent[path[-1]] = data.draw(values)
        except (KeyError, IndexError, TypeError):
            continue
    try:
        loaded = loads(yaml.safe_dump(doc), "fuzz.yaml")
    except UserFileError:
        return
    for p in validate_document(loaded, behavior_dirs=()):
        assert str(p).startswith("fuzz.yaml:")


def test_component_settings_are_checked(dirs):
    text = ROBOT.replace("  kind: tiago_base\n", "  kind: tiago_base\n  components: {max_speed: fast, wheels: 4}\n")
    found = problems(text, dirs)
    assert any("components.max_speed: expected float, got a string ('fast')" in line for line in found)
    assert any("unknown component setting 'wheels'" in line for line in found)
    kind = problems(ROBOT.replace("kind: tiago_base", "kind: hovercraft"), dirs)
    assert any("unknown robot kind 'hovercraft'" in line for line in kind)


def test_the_roles_a_robot_file_is_checked_against_are_those_of_the_component_classes():
    import inspect

    from skillweave.robots import KINDS, ROLES, component_classes

    for kind in KINDS:
        classes = component_classes(kind)
        assert set(ROLES[kind]) == set(classes), kind
        for role, cls in classes.items():
            declared = ROLES[kind][role]
            assert declared.cls == cls.__name__
            assert set(declared.readings) == {n for n, v in inspect.getmembers(cls) if isinstance(v, property)}
            assert tuple(declared.durations) == tuple(cls.DURATIONS)
            for method, arguments in declared.durations.items():
                assert tuple(inspect.signature(getattr(cls, method)).parameters)[1:] == arguments
