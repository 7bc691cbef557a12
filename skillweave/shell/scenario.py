"""Scenario files: a world, a team, a task spec and run settings, validated before anything runs.

```yaml
scenario: experiment1
description: two TIAGo bases check and deliver at A1-A3
world:
  map: lab                  # robots/maps/lab.yaml, or a path relative to this file
  products: {A1: {interval: [90, 240]}}   # the rest: see robots.world.validate_world_config
team:
  - {name: M1, robot: tiago_base, start: home}
task: tasks/phi1.yaml       # relative to this file
behaviors: behaviors        # optional: folder(s) of the user's behaviours, relative to this file
run: {duration: 900, seed: 1, tick: 0.1}
```

The format is documented in docs/scenarios.md.
"""

from __future__ import annotations

import os
from importlib import resources
from dataclasses import dataclass, field
from typing import Any

from skillweave.coordinator import feasibility, taskspec
from skillweave.policy.robotfile import RobotFileReader, WorldNames
from skillweave.robots import check_settings
from skillweave.robots.worldfile import DEFAULT_MAP, resolve_map, validate_world_config, world_stations
from skillweave.shell.filekinds import file_kind
from skillweave.shell.report import REFERENCES
from skillweave.userfiles import Document, Problem, Problems, UserFileError, load

# the shipped robot files, wherever the package is installed
PACKAGE_ROBOTS = str(resources.files("skillweave.robots"))

TOP_KEYS = {"scenario": str, "description": str, "world": dict, "team": list, "task": str, "run": dict,
            "behaviors": (str, list), "compare": str}
REQUIRED = ("scenario", "world", "team", "task")
MEMBER_KEYS = {"name": str, "robot": str, "start": str, "components": dict}
RUN_KEYS = {"duration": (int, float), "seed": int, "tick": (int, float), "retries": int,
            "failure_penalty": (int, float)}
RUN_DEFAULTS = {"duration": 900.0, "seed": 1, "tick": 0.1, "retries": 2, "failure_penalty": 60.0}


@dataclass
class Member:
    name: str
    robot_file: str
    start: str | None
    components: dict = field(default_factory=dict)


@dataclass
class Scenario:
    name: str
    description: str
    file: str
    map_file: str
    world: dict  # as written, for robots.world.World
    team: list[Member]
    task_file: str
    run: dict[str, Any]
    behavior_dirs: tuple[str, ...] = ()  # the scenario's folders, then the command line's
    names: Any = None  # policy.robotfile.WorldNames: what the robot files are read for
    stations: tuple[str, ...] = ()  # the task's stations, in order (the report's columns)
    compare: str | None = None  # the reference run the report sets this run next to
    # what validation read, so that a run does not read it again: the task (a
    # coordinator.taskspec.Task; `load_scenario` always sets it) and the robot models by
    # robot file, read for ``behavior_dirs`` and ``names``
    task: Any = None
    models: dict = field(default_factory=dict)
    # `SkillMDP.compile`'s memo as the feasibility check left it (stand-in durations):
    # the states it found reachable, which a run's compiles need not search again
    compiled: dict = field(default_factory=dict)


def _type_name(t) -> str:
    if t == (int, float):
        return "a number"
    if isinstance(t, tuple):
        return " or ".join(_type_name(x) for x in t)
    return {str: "a string", dict: "a mapping", list: "a list", int: "an integer"}[t]


def _check_keys(problems: Problems, data: dict, path: tuple, spec: dict) -> None:
    problems.unknown_keys(data, path, spec)
    for key, value in data.items():
        if key in spec:
            problems.expect(path + (key,), value, spec[key], _type_name(spec[key]))


def resolve(base_file: str, ref: str, package_dir: str | None = None, suffix: str = ".yaml") -> str:
    """A file named in a user file: relative to that file, else a name in the package folder."""
    here = os.path.normpath(os.path.join(os.path.dirname(base_file), ref))  # as the user would write it
    if os.path.exists(here):
        return here
    if package_dir:
        for candidate in (os.path.join(package_dir, ref), os.path.join(package_dir, ref + suffix)):
            if os.path.exists(candidate):
                return candidate
    return here


def robot_file(doc_file: str, ref: str) -> str:
    return resolve(doc_file, ref, PACKAGE_ROBOTS)


def validate_document(doc: Document, behavior_dirs=()) -> list[Problem]:
    """All problems of a scenario and of the files it names (robots, task, map)."""
    return _read(doc, behavior_dirs)[1]


def _read(doc: Document, extra_dirs=()) -> tuple[Scenario | None, list[Problem]]:
    problems = Problems(doc)
    data = doc.data
    if not isinstance(data, dict):
        problems.error((), "a scenario must be a mapping")
        return None, problems.items
    _check_keys(problems, data, (), TOP_KEYS)
    for key in REQUIRED:
        if key not in data:
            problems.error((), f"missing required key '{key}'")
    if problems:
        return None, problems.items

    dirs = _behavior_dirs(problems, doc, data.get("behaviors", [])) + tuple(extra_dirs)
    regions = _validate_world(problems, doc, data["world"])

    task = task_doc = None
    tfile = resolve(doc.file, data["task"])
    if not os.path.exists(tfile):
        problems.error(("task",), f"no task spec '{data['task']}'")
    else:
        task_doc, task_problems = _document(tfile, "task")
        if task_doc is not None:
            task, task_problems = taskspec.read_document(task_doc)
        problems.extend(task_problems)
        if task is not None:
            task = _check_trackable(problems, task)
    names = world_names(data["world"], regions, task) if regions and task else None

    team: list[Member] = []
    seen: dict[str, int] = {}
    checked: dict[str, tuple | None] = {}  # robot file -> its reader and parts, None: invalid (checked once)
    for i, member in enumerate(data["team"]):
        path = ("team", i)
        if not isinstance(member, dict):
            problems.error(path, "a team member must be a mapping with name and robot")
            continue
        _check_keys(problems, member, path, MEMBER_KEYS)
        for key in ("name", "robot"):
            if key not in member:
                problems.error(path, f"missing required key '{key}'")
        name = member.get("name")
        if isinstance(name, str):
            if name in seen:
                problems.error(path + ("name",), f"duplicate robot name '{name}' (first at team[{seen[name]}])")
            seen.setdefault(name, i)
        start = member.get("start")
        if isinstance(start, str) and regions:
            problems.reference(path + ("start",), start, list(regions), "region")
        ref = member.get("robot")
        if isinstance(ref, str):
            rfile = robot_file(doc.file, ref)
            if not os.path.exists(rfile):
                problems.error(path + ("robot",), f"no robot description '{ref}'")
            elif names is not None and rfile not in checked:
                found, checked[rfile] = _check_robot(rfile, dirs, names)
                problems.extend(found)
            if checked.get(rfile) and isinstance(member.get("components"), dict):
                _check_components(problems, path + ("components",), checked[rfile][0].kind,
                                  member["components"])
            if checked.get(rfile) and isinstance(name, str):
                team.append(Member(name, rfile, start if isinstance(start, str) else None,
                                   member.get("components", {})))
    if not data["team"]:
        problems.error(("team",), "the team has no robot")

    if isinstance(data.get("compare"), str):
        problems.reference(("compare",), data["compare"], sorted(REFERENCES), "reference run")
    run = data.get("run", {})
    _check_keys(problems, run, ("run",), RUN_KEYS)
    for key in ("duration", "tick"):
        if isinstance(run.get(key), (int, float)) and not isinstance(run[key], bool):
            problems.in_range(("run", key), run[key], 0, what="a positive number of seconds", low_open=True)
    if problems:
        return None, problems.items
    map_path = resolve_map(data["world"].get("map", DEFAULT_MAP), os.path.dirname(os.path.abspath(doc.file)))
    models = {rfile: reader.model(parts) for rfile, (reader, parts) in checked.items()}
    scenario = Scenario(data["scenario"], data.get("description", ""), doc.file, map_path,
                        dict(data["world"]), team, tfile, {**RUN_DEFAULTS, **run}, dirs, names,
                        tuple(task.stations()), data.get("compare"), task, models)
    problems.extend(_check_team(scenario, doc, task, task_doc))
    return (None if problems else scenario), problems.items


def _check_components(problems: Problems, path: tuple, kind: str, settings: dict) -> None:
    """A member's own component settings: the same checks as the robot file's (ranges too)."""
    for key_path, message in check_settings(kind, settings):
        problems.error(path + tuple(key_path), message, key=message.startswith("unknown"))


def _behavior_dirs(problems: Problems, doc: Document, value) -> tuple[str, ...]:
    """The scenario's behaviour folders, relative to its file; each must exist."""
    folders = [value] if isinstance(value, str) else value
    out = []
    for i, folder in enumerate(folders):
        path = ("behaviors",) if isinstance(value, str) else ("behaviors", i)
        if not isinstance(folder, str):
            problems.error(path, "expected a folder of behaviour files")
            continue
        full = os.path.join(os.path.dirname(os.path.abspath(doc.file)), folder)
        if not os.path.isdir(full):
            problems.error(path, f"no folder '{folder}' beside the scenario")
        out.append(full)
    return tuple(out)


def world_names(world: dict, regions: dict, task):
    """What the robot files of a scenario are read for: its map's regions, its stations,
    the task's delivery targets and the supplies with their pick-up regions."""
    targets = []
    for pattern in task.patterns:
        target = pattern.params.get("target")
        if isinstance(target, str) and target in regions and target not in targets:
            targets.append(target)
    supplies = world.get("supplies", {})
    return WorldNames(tuple(map(str, regions)), tuple(world_stations(world, regions)), tuple(targets),
                      tuple(supplies.items()))


class _AnyDuration(dict):
    """Components for compiling a model whose durations do not matter: which states are
    reachable (and so which propositions a robot can make true) does not depend on them."""

    def __contains__(self, role) -> bool:
        return True

    def __bool__(self) -> bool:
        return True

    def __missing__(self, role):
        return _OneSecond()


class _OneSecond:
    def __getattr__(self, method):
        return lambda **args: 1.0


def _check_team(scenario: Scenario, doc: Document, task, task_doc: Document) -> list[Problem]:
    """The task (read from ``task_doc``) must be feasible for the team: reported at the
    task item it concerns.

    Compiling the robots' models needs numpy and scipy (0.6 s of start-up), imported here:
    a scenario with problems of its own never comes this far, and is answered without them."""
    from skillweave.policy.regions import OpenMDP

    producible: set[str] = set()
    for path, start in dict.fromkeys((m.robot_file, m.start) for m in scenario.team):
        model = scenario.models[path]  # members of one robot file and start are alike here
        initial = {"loc": start} if start and "loc" in {v.name for v in model.mdp.variables} else None
        # members that start apart share one compiled MDP where they can
        compiled = model.mdp.compile(_AnyDuration(), initial, scenario.compiled, open_mdp=OpenMDP.of)
        producible |= compiled.producible()
    problems = Problems(task_doc)
    for item, message in feasibility.problems(task.automaton(), frozenset(producible)):
        problems.error(("task", "patterns", item), f"infeasible for the team of {doc.file}: {message}")
    return problems.items


def _validate_world(problems: Problems, doc: Document, world: dict) -> dict:
    """The world section is the components layer's to check; the regions are ours to use."""
    world_problems = validate_world_config(world, doc, ("world",))
    problems.extend(world_problems)
    if world_problems or not isinstance(world, dict):
        return {}
    folder = os.path.dirname(os.path.abspath(doc.file))
    regions = load(resolve_map(world.get("map", DEFAULT_MAP), folder)).data.get("regions", {})
    return dict(regions) if isinstance(regions, dict) else {}


def _check_trackable(problems: Problems, task):
    """The team follows progress on a deterministic automaton; a nondeterministic one
    (an ``ltl:`` item such as ``F G p``) is valid as a spec but cannot be run."""
    if not task.automaton().is_deterministic:
        problems.error(("task",), "the task's automaton is not deterministic (an ltl: item such as "
                                  "'F G p'); a team can only run tasks whose progress is deterministic")
        return None
    return task


def _document(path: str, kind: str) -> tuple[Document | None, list[Problem]]:
    """The file at ``path`` if it reads as a ``kind`` file, else None and why not."""
    try:
        doc = load(path)
    except UserFileError as e:
        return None, e.problems
    found = file_kind(doc.data)
    if found != kind:
        return None, [Problem(path, 1, 1, "(document)", f"expected a {kind} file, found {found or 'no known kind'}")]
    return doc, []


def _check_robot(path: str, behavior_dirs, names) -> tuple[list[Problem], tuple | None]:
    """The problems of a robot file read for the scenario's world, and (when it has
    none) its reader and the parts it read, which build the model without a second check."""
    doc, problems = _document(path, "robot")
    if doc is None:
        return problems, None
    reader = RobotFileReader(doc, behavior_dirs, names)
    parts = reader.check()
    return reader.problems.items, (None if parts is None else (reader, parts))


def load_scenario(path: str, behavior_dirs=()) -> Scenario:
    """Validate a scenario and everything it names; raise UserFileError with all problems."""
    scenario, problems = _read(load(path), behavior_dirs)
    if problems:
        raise UserFileError(problems)
    return scenario
