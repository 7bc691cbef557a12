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
run: {duration: 900, seed: 1, tick: 0.1}
```
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

from skillweave.userfiles import Document, Problem, Problems, UserFileError, load

PACKAGE_ROBOTS = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "robots")

TOP_KEYS = {"scenario": str, "description": str, "world": dict, "team": list, "task": str, "run": dict}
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


def _type_name(t) -> str:
    if isinstance(t, tuple):
        return "a number"
    return {str: "a string", dict: "a mapping", list: "a list", int: "an integer"}[t]


def _check_keys(problems: Problems, data: dict, path: tuple, spec: dict) -> None:
    for key, value in data.items():
        if key not in spec:
            problems.error(path + (key,), f"unknown key (expected one of {', '.join(spec)})", key=True)
        elif not isinstance(value, spec[key]) or isinstance(value, bool):
            problems.error(path + (key,), f"expected {_type_name(spec[key])}, got {type(value).__name__}")


def resolve(base_file: str, ref: str, package_dir: str | None = None, suffix: str = ".yaml") -> str:
    """A file named in a user file: relative to that file, else a name in the package folder."""
    here = os.path.join(os.path.dirname(os.path.abspath(base_file)), ref)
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
    problems = Problems(doc)
    data = doc.data
    if not isinstance(data, dict):
        problems.error((), "a scenario must be a mapping")
        return problems.items
    _check_keys(problems, data, (), TOP_KEYS)
    for key in REQUIRED:
        if key not in data:
            problems.error((), f"missing required key '{key}'")
    if problems:
        return problems.items

    regions = _validate_world(problems, doc, data["world"])

    names: dict[str, int] = {}
    checked: set[str] = set()  # robot files validated already (a team of one kind: once)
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
            if name in names:
                problems.error(path + ("name",), f"duplicate robot name '{name}' (first at team[{names[name]}])")
            names.setdefault(name, i)
        start = member.get("start")
        if isinstance(start, str) and regions and start not in regions:
            problems.error(path + ("start",), f"unknown region '{start}' (map has {', '.join(sorted(regions))})")
        ref = member.get("robot")
        if isinstance(ref, str):
            rfile = robot_file(doc.file, ref)
            if not os.path.exists(rfile):
                problems.error(path + ("robot",), f"no robot description '{ref}'")
            elif rfile not in checked:
                checked.add(rfile)
                problems.extend(_validate_other(rfile, "robot", behavior_dirs))
    if not data["team"]:
        problems.error(("team",), "the team has no robot")

    tfile = resolve(doc.file, data["task"])
    if not os.path.exists(tfile):
        problems.error(("task",), f"no task spec '{data['task']}'")
    else:
        task_problems = _validate_other(tfile, "task", behavior_dirs)
        problems.extend(task_problems)
        if not task_problems:
            _check_trackable(problems, tfile)

    run = data.get("run", {})
    _check_keys(problems, run, ("run",), RUN_KEYS)
    for key in ("duration", "tick"):
        if isinstance(run.get(key), (int, float)) and run[key] <= 0:
            problems.error(("run", key), "must be positive")
    return problems.items


def _validate_world(problems: Problems, doc: Document, world: dict) -> set[str]:
    """The world section is the components layer's to check; the regions are ours to use."""
    from skillweave.robots.world import DEFAULT_MAP, resolve_map, validate_world_config

    world_problems = validate_world_config(world, doc, ("world",))
    problems.extend(world_problems)
    if world_problems or not isinstance(world, dict):
        return set()
    folder = os.path.dirname(os.path.abspath(doc.file))
    regions = load(resolve_map(world.get("map", DEFAULT_MAP), folder)).data.get("regions", {})
    return set(regions) if isinstance(regions, dict) else set()


def _check_trackable(problems: Problems, task_file: str) -> None:
    """The team follows progress on a deterministic automaton; a nondeterministic one
    (an ``ltl:`` item such as ``F G p``) is valid as a spec but cannot be run."""
    from skillweave.coordinator.taskspec import load_task

    if not load_task(task_file).automaton().is_deterministic:
        problems.error(("task",), "the task's automaton is not deterministic (an ltl: item such as "
                                  "'F G p'); a team can only run tasks whose progress is deterministic")


def _validate_other(path: str, kind: str, behavior_dirs) -> list[Problem]:
    from skillweave.validate import file_kind, validate_paths

    try:
        found = file_kind(load(path).data)
    except UserFileError as e:
        return e.problems
    if found != kind:
        return [Problem(path, 1, 1, "(document)", f"expected a {kind} file, found {found or 'no known kind'}")]
    return validate_paths([path], behavior_dirs)


def load_scenario(path: str, behavior_dirs=()) -> Scenario:
    """Validate a scenario and everything it names; raise UserFileError with all problems."""
    doc = load(path)
    problems = validate_document(doc, behavior_dirs)
    if problems:
        raise UserFileError(problems)
    from skillweave.robots.world import DEFAULT_MAP, resolve_map

    data = doc.data
    world = dict(data["world"])
    map_path = resolve_map(world.get("map", DEFAULT_MAP), os.path.dirname(os.path.abspath(doc.file)))
    run = {**RUN_DEFAULTS, **data.get("run", {})}
    team = [Member(m["name"], robot_file(doc.file, m["robot"]), m.get("start"), m.get("components", {}))
            for m in data["team"]]
    return Scenario(data["scenario"], data.get("description", ""), doc.file,
                    map_path, world, team,
                    resolve(doc.file, data["task"]), run)
