"""Recovery tests that users write (``*.test.yaml``): the format and its validation.

A test file holds cases at four levels -- a state type on components, a behaviour
with scripted states or injected faults, a robot's option with scripted behaviour
outcomes, a scenario's team -- each with what must happen. Validation reports every
mistake of a file as one located line before anything runs, like every other user
file; :mod:`skillweave.shell.testrun` runs the cases. docs/testing.md has the format,
``skillweave/shell/testcase.schema.json`` the schema for editors.
"""

from __future__ import annotations

import difflib
import fnmatch
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

from skillweave.userfiles import Document, Problem, Problems, UserFileError, load

# The layers are imported inside the checks that use them: `skillweave validate` of a
# test file then starts without the automata and the planner (0.5-0.6 s against 0.9-1.2 s
# with every import here, measured at this module's commit).

SUFFIX = ".test.yaml"
SCHEMA = Path(__file__).with_name("testcase.schema.json")
LEVELS = ("state", "behavior", "policy", "team")
STATUSES = ("succeeded", "violated", "failed", "stopped")
NUMBER = (int, float)

TOP_KEYS = {"test": str, "description": str, "behaviors": (str, list), "cases": list}
COMMON_KEYS = {"name": str, "level": str, "description": str, "seed": int, "expect": dict}
COMPONENT_KEYS = {"kind": str, "components": dict, "world": dict, "faults": dict}
LEVEL_KEYS = {
    "state": {"state": str, "parameters": dict, "userdata": dict, "timeout": NUMBER, **COMPONENT_KEYS},
    "behavior": {"behavior": str, "parameters": dict, "userdata": dict, "substitute": dict,
                 "timeout": NUMBER, **COMPONENT_KEYS},
    "policy": {"robot": str, "scenario": str, "start": dict, "option": dict, "script": dict,
               "observe": list, "retries": int, "timeout": NUMBER, "components": dict,
               "world": dict},
    "team": {"scenario": str, "duration": NUMBER, "without": list, "world": dict, "faults": dict,
             "run": dict},
}
REQUIRED = {"state": ("state",), "behavior": ("behavior",), "policy": ("robot", "option"),
            "team": ("scenario", "duration")}
EVENT_KEYS = {"events": list, "any_order": list, "absent": list}
EXPECT_KEYS = {
    "state": {"outcome": str, "userdata": dict, "within": NUMBER, **EVENT_KEYS},
    "behavior": {"outcome": str, "userdata": dict, "within": NUMBER, **EVENT_KEYS},
    "policy": {"status": str, "state": dict, "within": NUMBER, **EVENT_KEYS},
    "team": {"task_holds": bool, "iterations": int, "reawarded": dict, "infeasible": bool, **EVENT_KEYS},
}
STEP_KEYS = {"outcome": str, "after": NUMBER, "userdata": dict, "sense": dict}
DEFAULT_TIMEOUT = 600.0


@dataclass
class Suite:
    """One validated test file."""

    doc: Document
    name: str
    behavior_dirs: list[str]
    cases: list["Case"] = field(default_factory=list)
    library: Any = None   # the BehaviorLibrary of the file's folders (parsed once)
    models: dict = field(default_factory=dict)   # compiled skill MDPs of policy cases, shared
    loaded: dict = field(default_factory=dict)   # robot files and scenarios, loaded once per file

    @property
    def file(self) -> str:
        return self.doc.file

    def resolve(self, ref: str) -> str:
        return os.path.join(os.path.dirname(os.path.abspath(self.file)), ref)


@dataclass
class Case:
    """One case of a suite: ``data`` is its validated mapping, ``path`` where it sits."""

    suite: Suite
    index: int
    name: str
    level: str
    data: dict

    @property
    def path(self) -> tuple:
        return ("cases", self.index)

    @property
    def line(self) -> int:
        return self.suite.doc.where(self.path)[0]

    @property
    def expect(self) -> dict:
        return self.data["expect"]

    @property
    def seed(self) -> int:
        return int(self.data.get("seed", 0))


@dataclass(frozen=True)
class Step:
    """One scripted outcome after ``after`` s (``None``: at the first tick of a state;
    the model's duration of a skill), with userdata written and, for a behaviour
    standing in for a skill, the readings of the robot's estimated variables."""

    outcome: str
    after: float | None = None
    userdata: tuple = ()
    sense: tuple = ()


def steps_of(value) -> list[Step]:
    """The steps of a validated script entry (an outcome, a mapping, or a list of them)."""
    items = value if isinstance(value, list) else [value]
    out = []
    for item in items:
        if isinstance(item, str):
            out.append(Step(item))
        else:
            after = item.get("after")
            out.append(Step(item["outcome"], None if after is None else float(after),
                            tuple(item.get("userdata", {}).items()), tuple(item.get("sense", {}).items())))
    return out


# -- finding and loading -------------------------------------------------------------

def find(paths: Sequence[str]) -> tuple[list[str], list[Problem]]:
    """The test files named by ``paths`` (files, or folders searched for ``*.test.yaml``)."""
    files, problems = [], []
    for p in paths:
        if os.path.isdir(p):
            found = sorted(str(f) for f in Path(p).rglob("*" + SUFFIX))
            if not found:
                problems.append(Problem(p, 1, 1, "(document)", f"no {SUFFIX} files in this folder"))
            files.extend(found)
        elif os.path.isfile(p):
            files.append(p)
        else:
            problems.append(Problem(p, 1, 1, "(document)", "no such file or folder"))
    return list(dict.fromkeys(files)), problems


def load_suite(path: str | os.PathLike) -> Suite:
    """Load and validate a test file; every mistake raises :class:`UserFileError`."""
    doc = load(path)
    suite, problems = read_suite(doc)
    problems.raise_if_any()
    return suite


def validate_document(doc: Document, behavior_dirs: Sequence[str] = ()) -> list[Problem]:
    """All problems of a test file (for ``skillweave validate``)."""
    return read_suite(doc, behavior_dirs)[1].items


# -- validation ---------------------------------------------------------------------

def _suggest(name: str, options) -> str:
    close = difflib.get_close_matches(str(name), [str(o) for o in options], n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _type_name(t) -> str:
    if t is NUMBER:
        return "a number"
    if isinstance(t, tuple):
        return " or ".join(_type_name(x) for x in t)
    return {str: "a string", dict: "a mapping", list: "a list", int: "an integer",
            bool: "true or false"}[t]


def _fits(value, t) -> bool:
    if t is bool:
        return isinstance(value, bool)
    if isinstance(value, bool):
        return False
    return isinstance(value, t)


def check_keys(p: Problems, node: dict, path: tuple, spec: dict, what: str) -> None:
    """Unknown keys (with a suggestion) and values of the wrong type."""
    for key, value in node.items():
        if key not in spec:
            p.error(path + (key,), f"unknown key{_suggest(key, spec)} in {what}; expected one of "
                    + ", ".join(spec), key=True)
        elif not _fits(value, spec[key]):
            p.error(path + (key,), f"expected {_type_name(spec[key])}")


def read_suite(doc: Document, extra_dirs: Sequence[str] = ()) -> tuple[Suite, Problems]:
    p = Problems(doc)
    data = doc.data
    suite = Suite(doc, "", [])
    if not isinstance(data, dict) or "test" not in data:
        p.error((), "a test file has the top-level keys 'test' (its name) and 'cases'")
        return suite, p
    check_keys(p, data, (), TOP_KEYS, "a test file")
    suite.name = str(data["test"])
    dirs = data.get("behaviors", [])
    dirs = [dirs] if isinstance(dirs, str) else dirs
    for i, d in enumerate(dirs if isinstance(dirs, list) else []):
        where = ("behaviors", i) if isinstance(data["behaviors"], list) else ("behaviors",)
        if not isinstance(d, str):
            p.error(where, "expected a folder (relative to this file)")
        elif not os.path.isdir(suite.resolve(d)):
            p.error(where, f"no folder {d!r} (relative to this file)")
        else:
            suite.behavior_dirs.append(suite.resolve(d))
    suite.behavior_dirs.extend(extra_dirs)
    cases = data.get("cases")
    if not isinstance(cases, list) or not cases:
        p.error(("cases",) if "cases" in data else (), "expected 'cases': a non-empty list of test cases")
        return suite, p
    from skillweave.behaviors.library import BehaviorLibrary

    library = suite.library = BehaviorLibrary(suite.behavior_dirs)
    names: dict[str, int] = {}
    for i, spec in enumerate(cases):
        case = _check_case(p, suite, library, i, spec)
        if case is None:
            continue
        if case.name in names:
            p.error(case.path + ("name",), f"duplicate case name (first at cases[{names[case.name]}])")
        names.setdefault(case.name, i)
        suite.cases.append(case)
    return suite, p


def _check_case(p: Problems, suite: Suite, library, i: int, spec) -> Case | None:
    path = ("cases", i)
    if not isinstance(spec, dict):
        p.error(path, "expected a mapping with name, level and expect")
        return None
    level = spec.get("level")
    if level not in LEVELS:
        p.error(path + ("level",) if "level" in spec else path,
                f"expected 'level': one of {', '.join(LEVELS)}" + (_suggest(level, LEVELS) if level else ""))
        return None
    before = len(p)
    check_keys(p, spec, path, {**COMMON_KEYS, **LEVEL_KEYS[level]}, f"a {level} case")
    for key in ("name", "expect") + REQUIRED[level]:
        if key not in spec:
            p.error(path, f"missing required key {key!r} of a {level} case")
    if len(p) > before:
        return None
    name = spec["name"]
    if not name.strip() or "::" in name:
        p.error(path + ("name",), "expected a non-empty name without '::'")
    check_keys(p, spec["expect"], path + ("expect",), EXPECT_KEYS[level], f"the expectations of a {level} case")
    if not spec["expect"]:
        p.error(path + ("expect",), "expect nothing? name at least one expectation: "
                + ", ".join(EXPECT_KEYS[level]))
    for key in EVENT_KEYS:
        for j, pattern in enumerate(spec["expect"].get(key, []) if isinstance(spec["expect"].get(key), list) else []):
            _check_pattern(p, path + ("expect", key, j), pattern)
    if isinstance(spec.get("timeout"), NUMBER) and spec["timeout"] <= 0:
        p.error(path + ("timeout",), "must be positive")
    if isinstance(spec["expect"].get("within"), NUMBER) and spec["expect"]["within"] <= 0:
        p.error(path + ("expect", "within"), "must be positive")
    if len(p) > before:
        return None
    case = Case(suite, i, name, level, spec)
    {"state": _check_state, "behavior": _check_behavior, "policy": _check_policy,
     "team": _check_team}[level](p, case, library)
    return case if len(p) == before else None


def _check_pattern(p: Problems, path: tuple, pattern) -> None:
    if isinstance(pattern, str):
        return
    if not isinstance(pattern, dict) or not isinstance(pattern.get("kind"), str):
        p.error(path, "expected an event kind, or a mapping with 'kind' and data to match "
                "(path, source and data keys)")


def _check_components(p: Problems, case: Case) -> None:
    """``kind``, ``components``, ``world`` and forced ``faults`` of state and behaviour cases."""
    from skillweave.robots import KINDS, check_settings
    from skillweave.robots.faults import KINDS as FAULTS
    from skillweave.robots.worldfile import validate_world_config

    spec, path = case.data, case.path
    kind = spec.get("kind")
    if kind is None:
        for key in ("components", "world", "faults"):
            if key in spec:
                p.error(path + (key,), f"'{key}' needs 'kind': the robot kind whose components run the case",
                        key=True)
        return
    if kind not in KINDS:
        p.error(path + ("kind",), f"unknown robot kind {kind!r}{_suggest(kind, KINDS)}; known: {', '.join(KINDS)}")
        return
    for key, message in check_settings(kind, spec.get("components", {})):
        p.error(path + ("components",) + tuple(key), message)
    p.extend(validate_world_config(spec.get("world", {}), case.suite.doc, path + ("world",)))
    for fault, times in spec.get("faults", {}).items():
        if fault not in FAULTS:
            p.error(path + ("faults", fault), f"unknown fault{_suggest(fault, FAULTS)}; known: "
                    + ", ".join(FAULTS), key=True)
        elif not _fits(times, int) or times < 0:
            p.error(path + ("faults", fault), "expected how many times it is forced (a whole number >= 0)")


def _check_steps(p: Problems, path: tuple, value, outcomes, keys=(), sense=None) -> None:
    """A script: an outcome or a list of outcomes / {outcome, after, userdata, sense}."""
    items = value if isinstance(value, list) else [value]
    if not items:
        p.error(path, "expected at least one outcome")
    for j, item in enumerate(items):
        ipath = path + (j,) if isinstance(value, list) else path
        if isinstance(item, dict):
            check_keys(p, item, ipath, {k: t for k, t in STEP_KEYS.items()
                                        if k != ("sense" if sense is None else "userdata")}, "a scripted step")
            outcome = item.get("outcome")
            if not isinstance(outcome, str):
                p.error(ipath, "expected 'outcome'")
                continue
            if isinstance(item.get("after"), NUMBER) and item["after"] < 0:
                p.error(ipath + ("after",), "must not be negative")
            for k in item.get("userdata", {}) if isinstance(item.get("userdata"), dict) else ():
                if k not in keys:
                    p.error(ipath + ("userdata", k), f"the state has no output key {k!r} "
                            f"(its output keys: {', '.join(keys) or 'none'})", key=True)
            for k, v in item.get("sense", {}).items() if isinstance(item.get("sense"), dict) else ():
                if k not in sense:
                    p.error(ipath + ("sense", k), f"{k!r} is no variable with an estimate "
                            f"(those with one: {', '.join(sense) or 'none'})", key=True)
                elif v not in sense[k]:
                    p.error(ipath + ("sense", k), f"{v!r} is not in the domain of {k} ({', '.join(sense[k])})")
            ipath = ipath + ("outcome",)
        elif isinstance(item, str):
            outcome = item
        else:
            p.error(ipath, "expected an outcome, or a mapping with 'outcome'")
            continue
        if outcome not in outcomes:
            p.error(ipath, f"{outcome!r} is not an outcome here{_suggest(outcome, outcomes)}; "
                    f"the outcomes: {', '.join(outcomes)}")


def _check_outcome(p: Problems, case: Case, outcomes) -> None:
    want = case.expect.get("outcome")
    if want is not None and want not in outcomes:
        p.error(case.path + ("expect", "outcome"), f"{want!r} is not an outcome{_suggest(want, outcomes)}; "
                f"expected one of {', '.join(outcomes)}")


def _check_arguments(p: Problems, path: tuple, given: dict, declared: dict, what: str) -> bool:
    from skillweave.states.base import REQUIRED as MISSING, check_value

    ok = True
    for name, value in given.items():
        if name not in declared:
            p.error(path + ("parameters", name), f"unknown parameter{_suggest(name, declared)} of {what}; "
                    f"its parameters: {', '.join(declared) or 'none'}", key=True)
            ok = False
            continue
        message = check_value(value, declared[name][0])
        if message:
            p.error(path + ("parameters", name), f"parameter {name!r} of {what}: {message}")
            ok = False
    for name, (_, default) in declared.items():
        if default is MISSING and name not in given:
            p.error(path + ("parameters",) if "parameters" in given else path,
                    f"missing required parameter {name!r} of {what}")
            ok = False
    return ok


def make_state(case: Case):
    """The state of a state case (constructor complaints raise)."""
    from skillweave.states.base import registry

    return registry[case.data["state"]](**case.data.get("parameters", {}))


def _check_state(p: Problems, case: Case, library) -> None:
    from skillweave.states.base import PREEMPTED, ParameterError, registry

    spec, path = case.data, case.path
    _check_components(p, case)
    cls = registry.get(spec["state"])
    if cls is None:
        p.error(path + ("state",), f"unknown state type {spec['state']!r}{_suggest(spec['state'], registry.names())}")
        return
    if not _check_arguments(p, path, spec.get("parameters", {}), cls.parameters(), f"state type {spec['state']!r}"):
        return
    try:
        state = make_state(case)
    except ParameterError as e:
        p.error(path + ("parameters", e.parameter), e.message)
        return
    except Exception as e:  # the constructor refused what the file gave it
        p.error(path + ("parameters",), f"{spec['state']}: {e}")
        return
    _check_userdata(p, case, state.input_keys, state.output_keys)
    _check_outcome(p, case, tuple(state.outcomes) + (PREEMPTED,))


def _check_userdata(p: Problems, case: Case, inputs, outputs) -> None:
    for key in inputs:
        if key not in case.data.get("userdata", {}):
            p.error(case.path + ("userdata",) if "userdata" in case.data else case.path,
                    f"input userdata {key!r} not given")
    for key, value in case.expect.get("userdata", {}).items():
        if key not in outputs:
            p.error(case.path + ("expect", "userdata", key), f"{key!r} is not an output key "
                    f"(output keys: {', '.join(outputs) or 'none'})", key=True)
        check_range(p, case.path + ("expect", "userdata", key), value)


def check_range(p: Problems, path: tuple, value) -> None:
    """A mapping where a value is expected must be ``{between: [lo, hi]}``."""
    if isinstance(value, dict) and not (
            set(value) == {"between"} and isinstance(value["between"], list) and len(value["between"]) == 2
            and all(_fits(v, NUMBER) for v in value["between"]) and value["between"][0] <= value["between"][1]):
        p.error(path, "expected a value, or {between: [low, high]} for a number")


def state_paths(root) -> list[tuple[str, Any, Any]]:
    """``(path relative to the root, container, state)`` of every state inside ``root``,
    parents first; a substitution pattern is matched against these paths."""
    out = []

    def visit(container, prefix):
        for child in container.children():
            rel = prefix + child.name
            out.append((rel, container, child))
            visit(child, rel + "/")

    visit(root, "")
    return out


def substitutions(root, patterns: dict) -> tuple[dict[str, tuple], dict[str, list[str]]]:
    """Which state each pattern replaces: ``{path: (pattern, container, state)}``, outermost
    match first (what is inside a replaced state is gone), and ``{pattern: [paths]}``."""
    chosen: dict[str, tuple] = {}
    matched: dict[str, list[str]] = {pat: [] for pat in patterns}
    for rel, container, state in state_paths(root):
        if any(rel.startswith(p + "/") for p in chosen):
            continue
        for pat in patterns:
            if fnmatch.fnmatchcase(rel, pat):
                chosen[rel] = (pat, container, state)
                matched[pat].append(rel)
                break
    return chosen, matched


def _check_behavior(p: Problems, case: Case, library) -> None:
    from skillweave.states.base import PREEMPTED

    spec, path = case.data, case.path
    _check_components(p, case)
    name = spec["behavior"]
    if library.interface(name) is None:
        p.error(path + ("behavior",), f"unknown behaviour {name!r}{_suggest(name, library.names())}; "
                f"known: {', '.join(library.names())}")
        return
    if not _check_arguments(p, path, spec.get("parameters", {}), library.parameters(name), f"behaviour {name!r}"):
        return
    try:
        root = library.instantiate(name, spec.get("parameters", {}))
    except UserFileError as e:
        p.extend(e.problems)
        return
    except ValueError as e:  # a state's constructor refused a value given here
        p.error(path + ("parameters",), f"{name}: {e}")
        return
    _check_userdata(p, case, root.input_keys, root.output_keys)
    _check_outcome(p, case, tuple(root.outcomes) + (PREEMPTED,))
    patterns = spec.get("substitute", {})
    if not _names(p, path + ("substitute",), patterns, "a state path or glob"):
        return
    chosen, matched = substitutions(root, patterns)
    paths = [rel for rel, _, _ in state_paths(root)]
    for pat, hits in matched.items():
        if not hits:
            p.error(path + ("substitute", pat), f"{pat!r} matches no state of {name} (outside states "
                    f"already substituted); its states: {', '.join(paths)}", key=True)
    for rel, (pat, _, state) in chosen.items():
        _check_steps(p, path + ("substitute", pat), patterns[pat], tuple(state.outcomes) + (PREEMPTED,),
                     keys=state.output_keys)


def parse_condition(text: str):
    """A propositional formula over labels -> the planner's Condition (a tuple of DNFs)."""
    from skillweave.coordinator import guards, ltl

    return (guards.of_formula(ltl.parse(text)),)


def _condition_problem(text, propositions) -> str | None:
    from skillweave.coordinator import guards, ltl

    if not isinstance(text, str):
        return "expected a formula over the robot's propositions (a string)"
    try:
        dnf = guards.of_formula(ltl.parse(text))
    except ValueError as e:  # a syntax error, or a temporal operator
        return str(e)
    unknown = sorted(guards.props(dnf) - set(propositions))
    if unknown:
        return (f"the robot has no proposition {unknown[0]!r}{_suggest(unknown[0], propositions)}; "
                f"its propositions: {', '.join(propositions)}")
    return None


def load_case_robot(case: Case):
    """The robot model of a policy case (a robot file relative to the test file, or shipped),
    read for the world of the case's ``scenario`` when it names one (its map's regions, its
    stations, the task's delivery targets and supplies)."""
    from skillweave.policy.robotfile import load_robot
    from skillweave.shell.scenario import robot_file

    path = robot_file(case.suite.file, case.data["robot"])
    names = load_case_scenario(case).names if "scenario" in case.data else None
    return _once(case.suite, (path, names),
                 lambda: load_robot(path, case.suite.behavior_dirs, names))


def _once(suite: Suite, path: str, load_it):
    """A robot file or scenario of the suite, loaded (and validated) once; a failure is kept."""
    if path not in suite.loaded:
        try:
            suite.loaded[path] = load_it()
        except UserFileError as e:
            suite.loaded[path] = e
    found = suite.loaded[path]
    if isinstance(found, UserFileError):
        raise found
    return found


def _check_policy(p: Problems, case: Case, library) -> None:
    from skillweave.robots import check_settings
    from skillweave.robots.worldfile import validate_world_config
    from skillweave.shell.scenario import robot_file

    spec, path = case.data, case.path
    if not os.path.exists(robot_file(case.suite.file, spec["robot"])):
        p.error(path + ("robot",), f"no robot file {spec['robot']!r} (relative to this file, or a "
                "shipped robot such as tiago_base)")
        return
    if "scenario" in spec and _no_scenario(p, case):
        return
    try:
        robot = load_case_robot(case)
    except UserFileError as e:
        p.extend(e.problems)
        return
    mdp = robot.mdp
    variables = {v.name: v for v in mdp.variables}
    propositions = [name for name, _ in mdp.labels]
    for key, message in check_settings(robot.kind, spec.get("components", {})):
        p.error(path + ("components",) + tuple(key), message)
    p.extend(validate_world_config(spec.get("world", {}), case.suite.doc, path + ("world",)))
    _check_assignment(p, path + ("start",), spec.get("start", {}), variables)
    _check_assignment(p, path + ("expect", "state"), case.expect.get("state", {}), variables)
    check_keys(p, spec["option"], path + ("option",), {"goal": str, "constraint": str}, "an option")
    if "goal" not in spec["option"]:
        p.error(path + ("option",), "missing 'goal': a formula over the robot's propositions")
    for key in ("goal", "constraint"):
        if isinstance(spec["option"].get(key), str):
            message = _condition_problem(spec["option"][key], propositions)
            if message:
                p.error(path + ("option", key), message)
    actions = {a.name: a for a in mdp.actions}
    estimated = {v.name: v.domain for v in mdp.variables if v.estimate}
    if not _names(p, path + ("script",), spec.get("script", {}), "an action name or glob"):
        return
    for pat, value in spec.get("script", {}).items():
        hits = [a for n, a in actions.items() if fnmatch.fnmatchcase(n, pat)]
        if not hits:
            p.error(path + ("script", pat), f"{pat!r} matches no action of the robot{_suggest(pat, actions)}",
                    key=True)
            continue
        outcomes = sorted({o for a in hits for o in library_outcomes(library, a.behavior)} | {"preempted"})
        _check_steps(p, path + ("script", pat), value, outcomes, sense=estimated)
    for j, item in enumerate(spec.get("observe", [])):
        ipath = path + ("observe", j)
        if not isinstance(item, dict):
            p.error(ipath, "expected {at: seconds, values: {shared variable: value}}")
            continue
        check_keys(p, item, ipath, {"at": NUMBER, "values": dict}, "an observation")
        if not isinstance(item.get("at"), NUMBER) or item["at"] < 0:
            p.error(ipath, "expected 'at': when the team learns it (simulated seconds >= 0)")
        shared = {n: v for n, v in variables.items() if v.shared}
        _check_assignment(p, ipath + ("values",), item.get("values", {}), shared, "shared variable")
    if spec.get("retries", 0) < 0:
        p.error(path + ("retries",), "must not be negative")
    if case.expect.get("status") is not None and case.expect["status"] not in STATUSES:
        p.error(path + ("expect", "status"), f"expected one of {', '.join(STATUSES)}"
                + _suggest(case.expect["status"], STATUSES))


def _names(p: Problems, path: tuple, mapping: dict, what: str) -> bool:
    """Keys that are patterns must be strings (YAML reads ``1:`` as a number)."""
    bad = [k for k in mapping if not isinstance(k, str)]
    for k in bad:
        p.error(path + (k,), f"expected {what} (quote it)", key=True)
    return not bad


def library_outcomes(library, behavior: str) -> tuple[str, ...]:
    return library.outcomes(behavior) if library.interface(behavior) is not None else ()


def _check_assignment(p: Problems, path: tuple, values, variables: dict, what: str = "variable") -> None:
    if not isinstance(values, dict):
        return
    for name, value in values.items():
        if name not in variables:
            p.error(path + (name,), f"no {what} {name!r}{_suggest(name, variables)}; known: "
                    + ", ".join(variables), key=True)
        elif value not in variables[name].domain:
            p.error(path + (name,), f"{value!r} is not in the domain of {name} "
                    f"({', '.join(variables[name].domain)})")


def load_case_scenario(case: Case):
    from skillweave.shell.scenario import load_scenario

    path = case.suite.resolve(case.data["scenario"])
    return _once(case.suite, path, lambda: load_scenario(path, case.suite.behavior_dirs))


def _no_scenario(p: Problems, case: Case) -> bool:
    """Whether the case's ``scenario`` names no file (then said, at that key)."""
    name = case.data["scenario"]
    if os.path.isfile(case.suite.resolve(name)):
        return False
    p.error(case.path + ("scenario",), f"no scenario file {name!r} (relative to this file)")
    return True


def _check_team(p: Problems, case: Case, library) -> None:
    from skillweave.robots.worldfile import validate_world_config

    spec, path = case.data, case.path
    if _no_scenario(p, case):
        return
    try:
        scenario = load_case_scenario(case)
    except UserFileError as e:
        p.extend(e.problems)
        return
    if spec["duration"] <= 0:
        p.error(path + ("duration",), "must be positive")
    members = [m.name for m in scenario.team]
    for j, name in enumerate(spec.get("without", [])):
        if not isinstance(name, str):
            p.error(path + ("without", j), "expected a robot's name")
        elif name not in members:
            p.error(path + ("without", j), f"no robot {name!r} in the scenario's team{_suggest(name, members)}; "
                    f"its robots: {', '.join(members)}")
    if len({n for n in spec.get("without", []) if isinstance(n, str)}) >= len(members):
        p.error(path + ("without",), "the case removes every robot of the team")
    if "world" in spec:
        p.extend(validate_world_config(spec["world"], case.suite.doc, path + ("world",)))
    if "faults" in spec:
        p.extend(validate_world_config({"faults": spec["faults"]}, case.suite.doc, path))
    from skillweave.shell.scenario import RUN_KEYS

    check_keys(p, spec.get("run", {}), path + ("run",), {k: v for k, v in RUN_KEYS.items()
                                                        if k in ("retries", "failure_penalty")},
               "the run settings a team case may change")
    reawarded = case.expect.get("reawarded")
    if reawarded is not None:
        check_keys(p, reawarded, path + ("expect", "reawarded"), {"within": NUMBER, "from": str},
                   "a re-award expectation")
        if not isinstance(reawarded.get("within"), NUMBER) or reawarded["within"] <= 0:
            p.error(path + ("expect", "reawarded"), "expected 'within': the bound in simulated seconds "
                    "from option.failed to its award to another robot")
        if "from" in reawarded and reawarded["from"] not in members:
            p.error(path + ("expect", "reawarded", "from"), f"no robot {reawarded['from']!r} in the team")
    if isinstance(case.expect.get("iterations"), int) and case.expect["iterations"] < 0:
        p.error(path + ("expect", "iterations"), "must not be negative")
