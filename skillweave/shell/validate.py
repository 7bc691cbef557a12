"""``skillweave validate``: find each file's kind by its top-level key and run its validator."""

from __future__ import annotations

import os
from typing import Sequence

from skillweave.shell.filekinds import KINDS, file_kind
from skillweave.userfiles import Problem, UserFileError, load


def validate_paths(paths: Sequence[str], behavior_dirs: Sequence[str] = ()) -> list[Problem]:
    """All problems of all files, in file order; an empty list means every file is valid."""
    problems: list[Problem] = []
    for path in paths:
        try:
            doc = load(path)
        except UserFileError as e:
            problems.extend(e.problems)
            continue
        kind = file_kind(doc.data)
        if kind is None:
            problems.append(Problem(path, 1, 1, "(document)",
                                    "unknown file kind: expected one of the top-level keys "
                                    + ", ".join(KINDS)))
            continue
        problems.extend(_validator(kind)(doc, behavior_dirs))
    return _once(problems)


def _once(problems: list[Problem]) -> list[Problem]:
    """Each problem once, however often its file was reached (a robot and its scenario)."""
    seen: set = set()
    files: dict[str, str] = {}  # file -> its absolute path, made once per file, not per problem
    out = []
    for p in problems:
        if p.file not in files:
            files[p.file] = os.path.abspath(p.file)
        key = (files[p.file], p.line, p.col, p.path, p.message)
        if key not in seen:
            seen.add(key)
            out.append(p)
    return out


def _validator(kind: str):
    """The validator of one kind of file, imported when a file of that kind comes: each pulls
    its own layer (a task's the automata and dd, a scenario's all of them), which a command
    that validates a map or a behaviour must not wait for (docs/performance.md, start-up)."""
    if kind == "behavior":
        from skillweave.behaviors.library import validate_document

        return lambda doc, dirs: validate_document(doc, search_dirs=dirs)
    if kind == "robot":
        from skillweave.policy.robotfile import validate_document

        return lambda doc, dirs: validate_document(doc, behavior_dirs=dirs)
    if kind == "task":
        from skillweave.coordinator.taskspec import validate_document

        return lambda doc, dirs: validate_document(doc)
    if kind == "scenario":
        from skillweave.shell.scenario import validate_document

        return lambda doc, dirs: validate_document(doc, behavior_dirs=dirs)
    if kind == "test":
        from skillweave.shell.testcases import validate_document

        return lambda doc, dirs: validate_document(doc, behavior_dirs=dirs)
    from skillweave.robots.mapfile import validate_map_document

    return lambda doc, dirs: validate_map_document(doc)
