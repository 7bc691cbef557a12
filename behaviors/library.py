"""The behaviour library: finds behaviour files, validates them and builds their machines;
with it the entry points that take a file and folders (``validate_document``,
``load_behavior``), since resolving what a behaviour embeds needs a library.

Folders given by the user come before the package's own ``behaviors/`` folder, so a
user's behaviour of the same name replaces ours. Files are parsed once per library.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Mapping, Sequence

from skillweave.behaviors.containers import StateMachine

from skillweave.behaviors.building import build
from skillweave.behaviors.loader import check_given, document_problems
from skillweave.behaviors.reading import Interface, interface
from skillweave.states.base import REQUIRED, State
from skillweave.userfiles import Document, Problem, UserFileError, load

__all__ = ["BehaviorLibrary", "REQUIRED", "validate_document", "load_behavior"]

PACKAGE_DIR = Path(__file__).resolve().parent


class BehaviorLibrary:
    """Behaviours by name, from ``search_dirs`` and the package's ``behaviors/`` folder."""

    def __init__(self, search_dirs: Sequence[str | os.PathLike] = ()):
        self.search_dirs = [Path(d) for d in search_dirs] + [PACKAGE_DIR]
        self._files: dict[str, Path] | None = None
        self._docs: dict[str, Document | UserFileError] = {}
        self._problems: dict[str, list[Problem]] = {}
        self._checking: set[str] = set()

    def _scan(self) -> dict[str, Path]:
        if self._files is None:
            files: dict[str, Path] = {}
            for folder in self.search_dirs:
                if not folder.is_dir():
                    continue
                for path in sorted(folder.glob("*.yaml")):
                    doc = self._load(path)
                    if isinstance(doc, Document):
                        if not (isinstance(doc.data, dict) and "behavior" in doc.data):
                            continue
                        name = interface(doc).name
                    else:
                        name = path.stem
                    files.setdefault(name, path)
            self._files = files
        return self._files

    def _load(self, path: Path) -> Document | UserFileError:
        key = str(path)
        if key not in self._docs:
            try:
                self._docs[key] = load(path)
            except UserFileError as e:
                self._docs[key] = e
        return self._docs[key]

    def names(self) -> list[str]:
        return sorted(self._scan())

    def path(self, name: str) -> Path:
        try:
            return self._scan()[name]
        except KeyError:
            raise KeyError(f"unknown behaviour {name!r}; known: {', '.join(self.names())}") from None

    def document(self, name: str) -> Document:
        doc = self._load(self.path(name))
        if isinstance(doc, UserFileError):
            raise doc
        return doc

    def interface(self, name: str) -> Interface | None:
        """The behaviour's outcomes, parameters and keys; None if there is no such behaviour."""
        if name not in self._scan():
            return None
        doc = self._load(self._scan()[name])
        if isinstance(doc, UserFileError):
            return Interface(name, str(self._scan()[name]))
        return interface(doc)

    def outcomes(self, name: str) -> tuple[str, ...]:
        return self._known(name).outcomes

    def parameters(self, name: str) -> dict[str, tuple[Any, Any]]:
        """``{param: (type, default or REQUIRED)}``."""
        return dict(self._known(name).parameters)

    def _known(self, name: str) -> Interface:
        info = self.interface(name)
        if info is None:
            raise KeyError(f"unknown behaviour {name!r}; known: {', '.join(self.names())}")
        return info

    def problems(self, name: str) -> list[Problem]:
        """Every problem of the behaviour's file (cached; an embedding cycle is not re-entered)."""
        if name in self._problems:
            return self._problems[name]
        if name in self._checking:
            return []
        doc = self._load(self.path(name))
        if isinstance(doc, UserFileError):
            return doc.problems
        self._checking.add(name)
        try:
            found = document_problems(doc, self)
        finally:
            self._checking.discard(name)
        self._problems[name] = found
        return found

    def cycle_from(self, start: str, target: str) -> list[str] | None:
        """The chain of embeddings from ``start`` back to ``target``, if there is one."""
        todo: list[tuple[str, list[str]]] = [(start, [start])]
        seen: set[str] = set()
        while todo:
            name, chain = todo.pop()
            if name == target:
                return chain
            if name in seen:
                continue
            seen.add(name)
            info = self.interface(name)
            if info is not None:
                todo.extend((n, chain + [n]) for n in sorted(info.embeds))
        return None

    def instantiate(self, name: str, params: Mapping[str, Any] | None = None) -> State:
        """A fresh state machine of the behaviour; mistakes raise :class:`UserFileError`."""
        params = dict(params or {})
        doc = self.document(name)
        problems = list(self.problems(name)) or check_given(doc, params)
        if problems:
            raise UserFileError(problems)
        return build(doc, params, self)


def validate_document(doc: Document, search_dirs=(), library: BehaviorLibrary | None = None) -> list[Problem]:
    """Every problem of a behaviour document; ``[]`` means it can be built and run."""
    return document_problems(doc, library or BehaviorLibrary(search_dirs))


def load_behavior(path, params: Mapping[str, Any] | None = None, library: BehaviorLibrary | None = None,
                  search_dirs=()) -> StateMachine:
    """Validate and build the behaviour in ``path``; mistakes raise :class:`UserFileError`."""
    library = library or BehaviorLibrary(search_dirs)
    doc = load(path)
    problems = document_problems(doc, library) or check_given(doc, params or {})
    if problems:
        raise UserFileError(problems)
    return build(doc, params or {}, library)
