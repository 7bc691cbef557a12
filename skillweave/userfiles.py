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
import yaml.composer
import yaml.constructor
import yaml.resolver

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

    # -- the checks every format shares ------------------------------------------------

    def unknown_keys(self, mapping: dict, path: Path, allowed, what: str = "") -> None:
        """One line per key of ``mapping`` not in ``allowed``, at the key, with a suggestion."""
        for key in mapping:
            if key not in allowed:
                self.error(tuple(path) + (key,), unknown_key(key, allowed, what), key=True)

    def expect(self, path: Path, value: Any, types, what: str) -> bool:
        """``value`` is one of ``types`` (a bool is not a number); else one line 'expected what'."""
        if isinstance(value, types) and not (isinstance(value, bool) and bool not in _tuple(types)):
            return True
        self.error(path, f"expected {what}, got {describe(value)}")
        return False

    def in_range(self, path: Path, value: Any, low: float | None = None, high: float | None = None,
                 what: str = "a number", low_open: bool = False) -> bool:
        """A number within [low, high] (``low_open``: above low); else one line saying so."""
        if not self.expect(path, value, (int, float), what):
            return False
        ok = (low is None or (value > low if low_open else value >= low)) and (high is None or value <= high)
        if not ok:
            self.error(path, f"expected {what}, got {value!r}")
        return ok

    def reference(self, path: Path, name: Any, known, what: str, key: bool = False) -> bool:
        """``name`` is one of ``known`` (a region, a state, a behaviour); else a line with a suggestion."""
        if name in known:
            return True
        listed = ", ".join(map(str, known)) or "none"
        self.error(path, f"unknown {what} {name!r}{suggest(name, known)} (known: {listed})", key=key)
        return False

    def __bool__(self) -> bool:
        return bool(self.items)

    def __len__(self) -> int:
        return len(self.items)

    def raise_if_any(self) -> None:
        if self.items:
            raise UserFileError(self.items)


# Limits that keep any file answered quickly and in little memory (docs/scenarios.md).
MAX_BYTES = 16 * 2**20     # a user file is text written by hand: 16 MB is far beyond any
MAX_DEPTH = 64             # nesting of mappings and lists
ALIAS_BUDGET = 100_000     # values that aliases may add on top of those written out

try:  # libyaml scans and parses; the composing stays ours, so the limits hold either way
    from yaml._yaml import CParser as _Parser
except ImportError:  # pragma: no cover - PyYAML without libyaml: its own scanner and parser
    class _Parser(yaml.reader.Reader, yaml.scanner.Scanner, yaml.parser.Parser):  # type: ignore[no-redef]
        def __init__(self, stream):
            yaml.reader.Reader.__init__(self, stream)
            yaml.scanner.Scanner.__init__(self)
            yaml.parser.Parser.__init__(self)


def suggest(name: Any, options) -> str:
    """`` (did you mean 'x'?)`` for the closest of ``options``, or nothing."""
    from difflib import get_close_matches

    close = get_close_matches(str(name), [str(o) for o in options], n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def unknown_key(key: Any, allowed, what: str = "", noun: str = "key") -> str:
    """The message for a key that is not one of ``allowed`` (the line's path names the key)."""
    where = f" in {what}" if what else ""
    return f"unknown {noun}{where}{suggest(key, allowed)}; expected one of: {', '.join(map(str, allowed))}"


def describe(value: Any) -> str:
    """How a value reads in a message: its YAML kind and, briefly, itself."""
    if value is None:
        return "null"
    kind = {bool: "a boolean", int: "an integer", float: "a number", str: "a string",
            list: "a list", dict: "a mapping"}.get(type(value), type(value).__name__)
    return kind if isinstance(value, (list, dict)) else f"{kind} ({value!r})"[:60]


def _tuple(types) -> tuple:
    return types if isinstance(types, tuple) else (types,)


class _Limit(Exception):
    def __init__(self, mark, message: str):
        self.mark, self.message = mark, message


class _Loader(yaml.composer.Composer, _Parser, yaml.resolver.Resolver):
    """Safe loading with YAML 1.2 booleans: only true/false, so ``on:``, ``yes`` and ``no``
    stay strings (``retry: {on: [failed]}`` must not become ``{True: [...]}``); nesting
    deeper than MAX_DEPTH is refused while composing, before it can exhaust the stack."""

    def __init__(self, text: str):
        _Parser.__init__(self, text)
        yaml.composer.Composer.__init__(self)
        yaml.resolver.Resolver.__init__(self)
        self.depth = 0
        self.aliases: dict[tuple[int, Any], tuple[int, int]] = {}  # (parent, index) -> where

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            mark = self.peek_event().start_mark
            self.aliases[(id(parent), index if isinstance(index, int) else id(index))] = (
                mark.line + 1, mark.column + 1)
        self.depth += 1
        try:
            if self.depth > MAX_DEPTH:
                raise _Limit(self.peek_event().start_mark, f"nested more than {MAX_DEPTH} levels deep")
            return super().compose_node(parent, index)
        finally:
            self.depth -= 1


_Loader.yaml_implicit_resolvers = {
    first: [(tag, regexp) for tag, regexp in resolvers if tag != "tag:yaml.org,2002:bool"]
    for first, resolvers in yaml.resolver.Resolver.yaml_implicit_resolvers.items()
}
_Loader.add_implicit_resolver("tag:yaml.org,2002:bool",
                              re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
                              list("tTfF"))
_SCALARS = yaml.SafeLoader.yaml_constructors
_CONSTRUCTOR = yaml.constructor.SafeConstructor()
_MAP, _SEQ = "tag:yaml.org,2002:map", "tag:yaml.org,2002:seq"


def loads(text: str, file: str = "<string>") -> Document:
    """Parse YAML text safely; syntax errors, duplicate keys and files beyond the limits
    (size, nesting, alias expansion) raise :class:`UserFileError`, located."""
    if len(text) > MAX_BYTES:
        raise UserFileError([Problem(file, 1, 1, "(document)",
                                     f"the file is larger than {MAX_BYTES // 2**20} MB")])
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            raise UserFileError([Problem(file, 1, 1, "(document)", "the file is empty")])
        reader = _Reader(file, loader.aliases)
        data = reader.value(node, ())
        if reader.size > reader.distinct + ALIAS_BUDGET:
            line, col = min(loader.aliases.values(), default=(1, 1))
            raise UserFileError([Problem(file, line, col, "(document)",
                                         f"aliases expand the file to {reader.size} values; at most "
                                         f"{ALIAS_BUDGET} may come from aliases (write the values out)")])
        if reader.problems:
            raise UserFileError(reader.problems)
    except _Limit as e:
        raise UserFileError([Problem(file, e.mark.line + 1, e.mark.column + 1, "(document)", e.message)]) from None
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        what = (e.problem or e.context or "invalid YAML").strip()
        raise UserFileError([Problem(file, line, col, "(document)", f"YAML syntax error: {what}")]) from None
    except yaml.YAMLError as e:
        raise UserFileError([Problem(file, 1, 1, "(document)", f"YAML error: {e}")]) from None
    finally:
        loader.dispose()
    return Document(file, data, reader.value_pos, reader.key_pos)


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


class _Reader:
    """Turns composed nodes into plain values in one walk, keeping the position of every
    value and key. A node reached again through an alias is the same value (not walked
    again), and ``size`` counts what the aliases would expand to."""

    def __init__(self, file: str, aliases: dict):
        self.file = file
        self.aliases = aliases
        self.value_pos: dict = {}
        self.key_pos: dict = {}
        self.problems: list[Problem] = []
        self.done: dict[int, tuple[Any, int]] = {}  # id(node) -> (value, expanded size)
        self.size = 0
        self.distinct = 0

    def value(self, node, path):
        self.value_pos[path] = _pos(node)
        value, size = self._value(node, path)
        self.size = size
        return value

    def _value(self, node, path) -> tuple[Any, int]:
        if id(node) in self.done:
            return self.done[id(node)]
        self.distinct += 1
        if isinstance(node, yaml.ScalarNode):
            make = _SCALARS.get(node.tag)
            if make is None:
                self._problem(node, path, f"unsupported tag {node.tag}")
                return None, 1
            result = (make(_CONSTRUCTOR, node) if node.tag != "tag:yaml.org,2002:str" else node.value), 1
        elif isinstance(node, yaml.SequenceNode):
            out: list = []
            size = 1
            for i, item in enumerate(node.value):
                self.value_pos[path + (i,)] = self.aliases.get((id(node), i)) or _pos(item)
                value, n = self._value(item, path + (i,))
                out.append(value)
                size += n
            result = out, size
        else:
            result = self._mapping(node, path)
        if node.tag not in (_MAP, _SEQ) and not isinstance(node, yaml.ScalarNode):
            self._problem(node, path, f"unsupported tag {node.tag}")
        self.done[id(node)] = result
        return result

    def _mapping(self, node, path) -> tuple[dict, int]:
        out: dict = {}
        seen: dict = {}
        size = 1
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                self._problem(key_node, path, "keys must be plain scalars")
                continue
            key = key_node.value
            if key_node.tag == "tag:yaml.org,2002:int":
                try:
                    key = int(key)
                except ValueError:
                    pass
            if key in seen:
                self._problem(key_node, path + (key,), f"duplicate key (first at line {seen[key]})")
                continue
            seen[key] = key_node.start_mark.line + 1
            self.key_pos[path + (key,)] = _pos(key_node)
            self.value_pos[path + (key,)] = self.aliases.get((id(node), id(key_node))) or _pos(value_node)
            value, n = self._value(value_node, path + (key,))
            out[key] = value
            size += n
        return out, size

    def _problem(self, node, path, message) -> None:
        line, col = _pos(node)
        self.problems.append(Problem(self.file, line, col, format_path(path), message))
