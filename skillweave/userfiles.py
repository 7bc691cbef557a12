"""Loading the files users write: safe YAML with the line and column of every key kept.

Every validator reports through :class:`Problems`, so that each mistake becomes one line
``file:line:col: key.path: message`` and a file reports all its mistakes at once.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from typing import Any, Iterable

import yaml

Path = tuple  # of str keys and int indices


@dataclass(frozen=True, order=True)
class Problem:
    file: str
    line: int
    col: int
    path: str
    message: str

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.col}: {self.path}: {self.message}"


class UserFileError(Exception):
    """Raised with every problem of one or more user files; ``str`` is one line per problem."""

    def __init__(self, problems: Iterable[Problem]):
        self.problems = sorted(problems)
        super().__init__("\n".join(str(p) for p in self.problems))


def format_path(path: Path) -> str:
    """``("states", "go", "transitions")`` -> ``states.go.transitions``; indices as ``[2]``."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out or "(document)"


class Document:
    """A loaded YAML file: ``data`` holds plain Python values, ``where`` finds their position."""

    def __init__(self, file: str, data: Any, value_pos: dict, key_pos: dict):
        self.file = file
        self.data = data
        self._value_pos = value_pos
        self._key_pos = key_pos

    def where(self, path: Path, key: bool = False) -> tuple[int, int]:
        """1-based (line, col) of the value at ``path`` (of its key with ``key=True``).

        A path that does not exist falls back to its nearest existing ancestor, so a
        message about a missing key points at the mapping that lacks it.
        """
        path = tuple(path)
        if key and path in self._key_pos:
            return self._key_pos[path]
        while path not in self._value_pos and path:
            path = path[:-1]
        return self._value_pos.get(path, (1, 1))

    def get(self, path: Path, default: Any = None) -> Any:
        node = self.data
        for part in path:
            try:
                node = node[part]
            except (KeyError, IndexError, TypeError):
                return default
        return node


class Problems:
    """Collects the problems of one document; ``raise_if_any`` turns them into one error."""

    def __init__(self, doc: Document | None = None, file: str | None = None):
        self.doc = doc
        self.file = file if file is not None else (doc.file if doc else "<input>")
        self.items: list[Problem] = []

    def error(self, path: Path, message: str, key: bool = False,
              at: tuple[int, int] | None = None) -> None:
        line, col = at if at else (self.doc.where(path, key=key) if self.doc else (1, 1))
        self.items.append(Problem(self.file, line, col, format_path(tuple(path)), message))

    def extend(self, problems: Iterable[Problem]) -> None:
        self.items.extend(problems)

    def __bool__(self) -> bool:
        return bool(self.items)

    def __len__(self) -> int:
        return len(self.items)

    def raise_if_any(self) -> None:
        if self.items:
            raise UserFileError(self.items)


class _Loader(yaml.SafeLoader):
    """Safe loading with YAML 1.2 booleans: only true/false, so ``on:``, ``yes`` and ``no``
    stay strings (``retry: {on: [failed]}`` must not become ``{True: [...]}``)."""


class _FastLoader(getattr(yaml, "CSafeLoader", _Loader)):
    """The same with libyaml's parser, several times faster; a file it rejects is parsed
    again by `_Loader`, whose error messages are the ones we document."""


for _cls in (_Loader, _FastLoader):
    _cls.yaml_implicit_resolvers = {
        first: [(tag, regexp) for tag, regexp in resolvers if tag != "tag:yaml.org,2002:bool"]
        for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
    }
    _cls.add_implicit_resolver("tag:yaml.org,2002:bool",
                               re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
                               list("tTfF"))


def loads(text: str, file: str = "<string>") -> Document:
    """Parse YAML text safely; syntax errors and duplicate keys raise :class:`UserFileError`."""
    try:
        return _loads(text, file, _FastLoader)
    except UserFileError:
        if _FastLoader is _Loader:
            raise
        return _loads(text, file, _Loader)


def _loads(text: str, file: str, loader_class) -> Document:
    loader = loader_class(text)
    try:
        node = loader.get_single_node()
        if node is None:
            raise UserFileError([Problem(file, 1, 1, "(document)", "the file is empty")])
        problems: list[Problem] = []
        value_pos: dict = {}
        key_pos: dict = {}
        _index(node, (), value_pos, key_pos, problems, file)
        if problems:
            raise UserFileError(problems)
        data = loader.construct_document(node)
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        what = (e.problem or e.context or "invalid YAML").strip()
        raise UserFileError([Problem(file, line, col, "(document)", f"YAML syntax error: {what}")]) from None
    except yaml.YAMLError as e:
        raise UserFileError([Problem(file, 1, 1, "(document)", f"YAML error: {e}")]) from None
    finally:
        loader.dispose()
    return Document(file, data, value_pos, key_pos)


def load(path: str | os.PathLike) -> Document:
    """Read and parse a user file; an unreadable file is a problem, not a traceback."""
    path = os.fspath(path)
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise UserFileError([Problem(path, 1, 1, "(document)", f"cannot read file: {e.strerror}")]) from None
    except UnicodeDecodeError:
        raise UserFileError([Problem(path, 1, 1, "(document)", "file is not UTF-8 text")]) from None
    return loads(text, path)


def _pos(node) -> tuple[int, int]:
    return node.start_mark.line + 1, node.start_mark.column + 1


def _index(node, path, value_pos, key_pos, problems, file) -> None:
    value_pos[path] = _pos(node)
    if isinstance(node, yaml.MappingNode):
        seen: dict = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                line, col = _pos(key_node)
                problems.append(Problem(file, line, col, format_path(path), "keys must be plain scalars"))
                continue
            key = key_node.value
            if key_node.tag == "tag:yaml.org,2002:int":
                try:
                    key = int(key)
                except ValueError:
                    pass
            if key in seen:
                line, col = _pos(key_node)
                problems.append(Problem(file, line, col, format_path(path + (key,)),
                                        f"duplicate key (first at line {seen[key]})"))
                continue
            seen[key] = key_node.start_mark.line + 1
            key_pos[path + (key,)] = _pos(key_node)
            _index(value_node, path + (key,), value_pos, key_pos, problems, file)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            _index(item, path + (i,), value_pos, key_pos, problems, file)
