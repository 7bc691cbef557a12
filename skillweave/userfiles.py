"""Loading the files users write: safe YAML with the line and column of every key kept.

Every validator reports through :class:`Problems`, so that each mistake becomes one line
``file:line:col: key.path: message`` and a file reports all its mistakes at once.
"""

from __future__ import annotations

import os
import re
from array import array
from dataclasses import dataclass
from typing import Any, Iterable

import yaml
import yaml.composer
import yaml.constructor
import yaml.resolver

from skillweave import plainyaml
from skillweave.errors import InputError

KeyPath = tuple  # where a value sits in a document: str keys and int indices, e.g. ("states", 0, "x")


@dataclass(frozen=True, order=True)
class Problem:
    file: str
    line: int
    col: int
    path: str
    message: str

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.col}: {self.path}: {self.message}"


class UserFileError(InputError):
    """Raised with every problem of one or more user files; ``str`` is one line per problem."""

    def __init__(self, problems: Iterable[Problem]):
        self.problems = sorted(problems)
        super().__init__("\n".join(str(p) for p in self.problems))


def format_path(path: KeyPath) -> str:
    """``("states", "go", "transitions")`` -> ``states.go.transitions``; indices as ``[2]``."""
    out = ""
    for part in path:
        if type(part) is str and out:  # the commonest: a key after the first
            out += "." + part
        elif isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out or "(document)"


class Document:
    """A loaded YAML file: ``data`` holds plain Python values, ``where`` finds their position.

    Positions live in one flat table (two ints a mapping entry, one a list item) indexed by
    container, not in an object per value: a big file costs little more than its values.
    """

    def __init__(self, file: str, data: Any, positions: "_Positions"):
        self.file = file
        self.data = data
        self._positions = positions

    def where(self, path: KeyPath, key: bool = False) -> tuple[int, int]:
        """1-based (line, col) of the value at ``path`` (of its key with ``key=True``).

        A path that does not exist falls back to its nearest existing ancestor, so a
        message about a missing key points at the mapping that lacks it; below a value
        written as an alias, everything answers with the alias.
        """
        return self._positions.where(self.data, tuple(path), key)

    def get(self, path: KeyPath, default: Any = None) -> Any:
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

    def error(self, path: KeyPath, message: str, key: bool = False,
              at: tuple[int, int] | None = None) -> None:
        self.items.append(self.located(path, message, key, at))

    def located(self, path: KeyPath, message: str, key: bool = False,
                at: tuple[int, int] | None = None) -> Problem:
        """The problem ``error`` reports, not yet reported."""
        line, col = at if at else (self.doc.where(path, key=key) if self.doc else (1, 1))
        return Problem(self.file, line, col, format_path(tuple(path)), message)

    def extend(self, problems: Iterable[Problem]) -> None:
        self.items.extend(problems)

    # -- the checks every format shares ------------------------------------------------

    def unknown_keys(self, mapping: dict, path: KeyPath, allowed, what: str = "") -> None:
        """One line per key of ``mapping`` not in ``allowed``, at the key, with a suggestion."""
        for key in mapping:
            if key not in allowed:
                self.error(tuple(path) + (key,), unknown_key(key, allowed, what), key=True)

    def expect(self, path: KeyPath, value: Any, types, what: str) -> bool:
        """``value`` is one of ``types`` (a bool is not a number); else one line 'expected what'."""
        if isinstance(value, types) and not (isinstance(value, bool) and bool not in _tuple(types)):
            return True
        self.error(path, f"expected {what}, got {describe(value)}")
        return False

    def in_range(self, path: KeyPath, value: Any, low: float | None = None, high: float | None = None,
                 what: str = "a number", low_open: bool = False) -> bool:
        """A number within [low, high] (``low_open``: above low); else one line saying so."""
        if not self.expect(path, value, (int, float), what):
            return False
        ok = (low is None or (value > low if low_open else value >= low)) and (high is None or value <= high)
        if not ok:
            self.error(path, f"expected {what}, got {value!r}")
        return ok

    def reference(self, path: KeyPath, name: Any, known, what: str, key: bool = False) -> bool:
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
    from difflib import get_close_matches  # only when a name is wrong: spared at every start-up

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


class _Resolver(yaml.resolver.Resolver):
    """YAML 1.2 booleans: only true/false, so ``on:``, ``yes`` and ``no`` stay strings
    (``retry: {on: [failed]}`` must not become ``{True: [...]}``)."""


_Resolver.yaml_implicit_resolvers = {
    first: [(tag, regexp) for tag, regexp in resolvers if tag != "tag:yaml.org,2002:bool"]
    for first, resolvers in yaml.resolver.Resolver.yaml_implicit_resolvers.items()
}
_Resolver.add_implicit_resolver("tag:yaml.org,2002:bool",
                                re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
                                list("tTfF"))
# A plain scalar whose first character no resolver knows is a string; the commonest
# numbers are read directly (the same values PyYAML's resolver and constructor give).
_MAYBE_NOT_STR = frozenset(first for first, resolvers in _Resolver.yaml_implicit_resolvers.items() if resolvers)
_DECIMAL = re.compile(r"-?[0-9]+\.[0-9]+").fullmatch
_INTEGER = re.compile(r"-?(?:0|[1-9][0-9]*)").fullmatch
_SCALARS = yaml.SafeLoader.yaml_constructors
_CONSTRUCTOR = yaml.constructor.SafeConstructor()
_STR, _INT, _FLOAT = "tag:yaml.org,2002:str", "tag:yaml.org,2002:int", "tag:yaml.org,2002:float"
_MAP, _SEQ = "tag:yaml.org,2002:map", "tag:yaml.org,2002:seq"


def loads(text: str, file: str = "<string>") -> Document:
    """Parse YAML text safely; syntax errors, duplicate keys and files beyond the limits
    (size, nesting, alias expansion) raise :class:`UserFileError`, located."""
    if len(text) > MAX_BYTES:
        raise UserFileError([Problem(file, 1, 1, "(document)",
                                     f"the file is larger than {MAX_BYTES // 2**20} MB")])
    try:
        return _plain(plainyaml.lines_of(text), file, lambda: text)
    except plainyaml.NotPlain:
        return _libyaml(text, file)  # which locates the mistakes


def _plain(lines, file: str, text) -> Document:
    """The document read by ``plainyaml`` (NotPlain if it leaves it to libyaml); ``text()``
    gives the whole text when a message needs a row's item."""
    positions = _Positions(text)
    data, positions.root = plainyaml.compose(lines, _PlainScalars().value, positions.add)
    return Document(file, data, positions)


def _libyaml(text: str, file: str) -> Document:
    parser = _Parser(text)
    composer = _Composer(file, text)
    try:
        data = composer.document(parser.get_event)
        if composer.size > composer.distinct + ALIAS_BUDGET:
            line, col = composer.first_alias or (1, 1)
            raise UserFileError([Problem(file, line, col, "(document)",
                                         f"aliases expand the file to {composer.size} values; at most "
                                         f"{ALIAS_BUDGET} may come from aliases (write the values out)")])
        if composer.problems:
            raise UserFileError(composer.problems)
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
        parser.dispose()
    return Document(file, data, composer.positions)


class _PlainScalars:
    """The values of plain scalars for ``plainyaml``: what the composer below gives them,
    equal ones shared; a scalar the composer would report (a bad date) is left to it."""

    def __init__(self):
        self.known: dict[str, Any] = {}
        self.resolve = _Resolver().resolve

    def value(self, raw: str):
        known = self.known
        if raw in known:
            return known[raw]
        if raw[:1] not in _MAYBE_NOT_STR:
            value = raw
        elif _DECIMAL(raw):
            value = float(raw)
        elif _INTEGER(raw):
            value = int(raw)
        else:
            tag = self.resolve(yaml.ScalarNode, raw, (True, False))
            if tag == _STR:
                value = raw
            else:
                make = _SCALARS.get(tag)
                try:
                    return make(_CONSTRUCTOR, yaml.ScalarNode(tag, raw))
                except Exception:  # noqa: BLE001 - no constructor, or a value it refuses
                    raise plainyaml.NotPlain from None
        if len(known) >= _CACHED:
            known.clear()
        known[raw] = value
        return value


def load(path: str | os.PathLike) -> Document:
    """Read and parse a user file; an unreadable file is a problem, not a traceback."""
    path = os.fspath(path)
    try:
        with open(path, encoding="utf-8") as f:
            if os.fstat(f.fileno()).st_size <= MAX_BYTES:  # read line by line, never held whole
                try:
                    return _plain(f, path, lambda: _text(path))
                except plainyaml.NotPlain:
                    f.seek(0)
            text = f.read()
    except OSError as e:
        raise UserFileError([Problem(path, 1, 1, "(document)", f"cannot read file: {e.strerror}")]) from None
    except UnicodeDecodeError:
        raise UserFileError([Problem(path, 1, 1, "(document)", "file is not UTF-8 text")]) from None
    if len(text) > MAX_BYTES:
        raise UserFileError([Problem(path, 1, 1, "(document)",
                                     f"the file is larger than {MAX_BYTES // 2**20} MB")])
    return _libyaml(text, path)


def _text(path: str) -> str:
    """A file's text read again, for the position of a row's item in a message (the file
    read line by line is not kept: it would double the memory a big file takes)."""
    with open(path, encoding="utf-8") as f:
        return f.read()


def _at(mark) -> int:
    """A position packed into one int: line above bit 32, column below (both 1-based)."""
    return (mark.line + 1) << 32 | (mark.column + 1)


_ROW = 1 << 62  # flags a packed position: a flow list of scalars on one line, items not stored
_LINE = (1 << 30) - 1
_BREAKS = re.compile("\r\n|[\r\n\x85\u2028\u2029]")  # libyaml's line breaks
_CACHED = 1 << 14  # distinct plain scalars shared before the cache starts over


class _Positions:
    """Where every value and key of a document was written, without an object per value:
    one flat ``array`` of packed positions, a mapping's entries as (key, value) pairs and a
    list's as its items, found through the container (kept alive here, so its ``id`` is its own).
    A row (a flow list of scalars on one line, such as ``[1.0, 2.5]``) keeps nothing: its items
    are found again by re-reading that line when a message needs one."""

    def __init__(self, text):
        self._text = text  # the text, or a function that gives it when first asked
        self._lines: array | None = None  # where each line starts in text, built when first asked
        self.table = array("q")
        # id(container) -> its first entry in table; a mapping's packed with its keys as written
        # (first entry << 24 | index in key_sets): mappings of the same keys share one tuple
        self.start: dict[int, int] = {}
        self.key_sets: list[tuple] = []
        self._key_set: dict[tuple, int] = {}
        self.kept: list = []
        self.aliased: set[tuple[int, int]] = set()  # (id(container), slot) written as an alias
        self.root = 1 << 32 | 1
        self._slots: dict[int, dict] = {}  # index in key_sets -> key -> slot, built when first asked
        self._walked: list[tuple[int, Any]] = []  # (position, node) entering each part of _walked_path
        self._walked_path: tuple = ()

    def add(self, container, entries: list) -> None:
        if type(container) is dict:
            keys = tuple(container)
            index = self._key_set.setdefault(keys, len(self.key_sets))
            if index == len(self.key_sets):
                self.key_sets.append(keys)
            self.start[id(container)] = len(self.table) << 24 | index
        else:
            self.start[id(container)] = len(self.table)
        self.table.extend(entries)
        self.kept.append(container)

    def where(self, data, path: tuple, key: bool) -> tuple[int, int]:
        # one call per problem, tens of thousands in a big broken file: the lookups are local,
        # and a path resumes below the parts that are the very objects of the last path's
        # (problems come in runs at one place: the walk there is the same)
        walked, before = self._walked, self._walked_path
        if not walked or walked[0][1] is not data:
            walked[:], before = [(self.root, data)], ()
        i, top = 0, min(len(path) - 1 if key else len(path), len(walked) - 1)  # a key's is in its level
        while i < top and path[i] is before[i]:
            i += 1
        del walked[i + 1:]
        self._walked_path = path
        pos, node = walked[i]
        starts, table, aliased, slots_of = self.start, self.table, self.aliased, self._slots
        last = len(path) - 1
        for i in range(i, len(path)):
            part = path[i]
            start = starts.get(id(node))
            if start is None:
                if pos & _ROW and type(node) is list and type(part) is int and 0 <= part < len(node):
                    pos = self._item(pos, part)
                break
            if type(node) is dict:
                slots = slots_of.get(start & 0xFFFFFF)
                if slots is None:
                    slots = slots_of[start & 0xFFFFFF] = {k: n for n, k in enumerate(self.key_sets[start & 0xFFFFFF])}
                try:
                    slot = slots.get(part)
                except TypeError:  # an unhashable path part names nothing
                    break
                if slot is None:
                    break
                start >>= 24
                if key and i == last:
                    pos = table[start + 2 * slot]
                    break
                pos = table[start + 2 * slot + 1]
            else:
                if type(part) is not int or not 0 <= part < len(node):
                    break
                slot = part
                pos = table[start + slot]
            if aliased and (id(node), slot) in aliased:
                break  # below an alias, its own position answers
            node = node[part]
            walked.append((pos, node))
        return pos >> 32 & _LINE, pos & 0xFFFFFFFF

    def _item(self, pos: int, index: int) -> int:
        """The position of a row's item ``index``, read again from the row's line (columns kept
        by blanking what precedes the row)."""
        line, col = pos >> 32 & _LINE, pos & 0xFFFFFFFF
        if callable(self._text):
            self._text = self._text()
        text = self._text
        if self._lines is None:
            self._lines = array("q", [1 if text[:1] == "\ufeff" else 0])  # a BOM is no column
            self._lines.extend(m.end() for m in _BREAKS.finditer(text))
        begin = self._lines[line - 1]
        end = self._lines[line] if line < len(self._lines) else len(text)
        parser = _Parser(" " * (col - 1) + text[begin + col - 1:end])
        try:
            for _ in range(3):  # the stream, the document, the row
                event = parser.get_event()
            if type(event) is not yaml.SequenceStartEvent or event.start_mark.column != col - 1:
                return pos & ~_ROW
            for _ in range(index + 1):
                event = parser.get_event()
            if type(event) is not yaml.ScalarEvent:
                return pos & ~_ROW
            return (line + event.start_mark.line) << 32 | (event.start_mark.column + 1)
        except yaml.YAMLError:
            return pos & ~_ROW
        finally:
            parser.dispose()


class _Open:
    """A mapping or list being composed; ``key`` is _KEY while the next node is a key (None in a list)."""

    __slots__ = ("value", "entries", "size", "is_map", "key", "key_at", "skip", "mark", "distinct",
                 "tag", "at", "anchor", "row")

    def __init__(self, value, is_map, tag, at, anchor, problems, distinct, row):
        self.value, self.is_map, self.tag, self.at, self.anchor = value, is_map, tag, at, anchor
        self.row = row  # a flow list that so far holds only scalars written out
        self.entries: list[int] = []
        self.size = 1
        self.key = _KEY if is_map else None
        self.key_at = 0
        self.skip = False
        self.mark, self.distinct = problems, distinct


_KEY = object()
_KEY_NOT_KEPT = object()  # a mapping's key that is not a plain scalar: its value is skipped
_PENDING = object()  # an anchor whose node is still being composed


class _Composer:
    """Builds plain values from the parser's events in one loop without recursion (so depth
    is a count, never the stack), keeping positions in a :class:`_Positions`. A node reached
    again through an alias is the same value, and ``size`` counts what aliases would expand to.
    A mapping's keys are its plain scalars as written (an ``!!int`` key as an int), as before."""

    def __init__(self, file: str, text: str):
        self.file = file
        self.positions = _Positions(text)
        self.plain: dict[str, tuple] = {}  # plain scalar -> (its text, tag, value), to share equal ones
        self.problems: list[Problem] = []
        self.anchors: dict[str, Any] = {}
        self.resolve = _Resolver().resolve
        self.size = 0
        self.distinct = 0
        self.first_alias: tuple[int, int] | None = None

    def document(self, get_event):
        get_event()  # the stream's start
        event = get_event()
        if type(event) is yaml.StreamEndEvent:
            raise UserFileError([Problem(self.file, 1, 1, "(document)", "the file is empty")])
        data = self._root(get_event)
        get_event()  # the document's end
        event = get_event()
        if type(event) is not yaml.StreamEndEvent:
            raise yaml.composer.ComposerError("expected a single document in the stream", None,
                                              "but found another document", event.start_mark)
        return data

    def _root(self, get_event):
        stack: list[_Open] = []
        top: _Open | None = None
        positions, problems, plain = self.positions, self.problems, self.plain
        scalar_event, alias_event, mapping_event = yaml.ScalarEvent, yaml.AliasEvent, yaml.MappingStartEvent
        while True:
            event = get_event()
            kind = type(event)
            if kind is scalar_event or kind is alias_event:
                if len(stack) >= MAX_DEPTH:
                    raise _Limit(event.start_mark, f"nested more than {MAX_DEPTH} levels deep")
                mark = event.start_mark
                at = (mark.line + 1) << 32 | (mark.column + 1)
                is_key = top is not None and top.key is _KEY
                if kind is alias_event:
                    value, size, anchor_at, raw, tag = self._alias(event, at)
                    alias = True
                    if is_key:
                        at = anchor_at  # a key written as an alias is where its anchor is
                else:
                    raw = value = event.value
                    tag, anchor, size, alias = event.tag, event.anchor, 1, False
                    if anchor is not None:
                        self._anchor(anchor, mark)
                    if tag is None and event.implicit[0] and raw in plain:
                        raw, tag, value = plain[raw]
                    elif tag is None:
                        if not event.implicit[0] or raw[:1] not in _MAYBE_NOT_STR:
                            tag = _STR
                        elif _DECIMAL(raw):
                            tag, value = _FLOAT, float(raw)
                        elif _INTEGER(raw):
                            tag, value = _INT, int(raw)
                        else:
                            tag = self.resolve(yaml.ScalarNode, raw, event.implicit)
                        if event.implicit[0] and (tag is _STR or value is not raw):
                            if len(plain) >= _CACHED:
                                plain.clear()
                            plain[raw] = (raw, tag, value)
                    elif tag == "!":
                        tag = _STR
                    if value is raw and tag != _STR and not (is_key and anchor is None):
                        value = self._construct(tag, raw, event, stack)
                    if anchor is not None:
                        self.anchors[anchor] = (value, 1, at, raw, tag)
                    if not is_key:
                        self.distinct += 1
            elif kind is mapping_event or kind is yaml.SequenceStartEvent:
                if len(stack) >= MAX_DEPTH:
                    raise _Limit(event.start_mark, f"nested more than {MAX_DEPTH} levels deep")
                mark = event.start_mark
                if event.anchor is not None:
                    self._anchor(event.anchor, mark)
                self.distinct += 1
                is_map = kind is mapping_event
                tag = event.tag if event.tag not in (None, "!") else _MAP if is_map else _SEQ
                top = _Open({} if is_map else [], is_map, tag, (mark.line + 1) << 32 | (mark.column + 1),
                            event.anchor, len(problems), self.distinct, not is_map and event.flow_style)
                stack.append(top)
                continue
            else:  # the end of a mapping or list
                done = stack.pop()
                value, at, size, alias, raw, tag = done.value, done.at, done.size, False, None, None
                if done.row and event.end_mark.line + 1 == at >> 32:
                    value, at = list(value), at | _ROW  # a copy: no room left for appending
                else:
                    positions.add(value, done.entries)
                if done.tag not in (_MAP, _SEQ):
                    self._problem(at, stack, f"unsupported tag {done.tag}")
                if done.anchor is not None:
                    self.anchors[done.anchor] = (value, size, at, None, None)
                top = stack[-1] if stack else None
                if top is not None and top.key is _KEY:  # a key: nothing inside it counts
                    del problems[done.mark:]
                    self.distinct = done.distinct - 1
            # a node is complete: it is the root, a list's item, a mapping's key or value
            if top is None:
                positions.root, self.size = at, size
                return value
            key = top.key
            if key is None:  # a list
                top.value.append(value)
                if top.row and (alias or raw is None):
                    top.row = False
                top.entries.append(at)
                top.size += size
                if alias:
                    positions.aliased.add((id(top.value), len(top.value) - 1))
            elif key is _KEY:
                if raw is None or raw in top.value or tag == _INT:
                    self._key(top, stack, raw, tag, at)
                else:
                    top.key, top.key_at = raw, at
            elif top.skip:  # a value not kept is not read
                del problems[top.mark:]
                self.distinct = top.distinct
                top.key, top.skip = _KEY, False
            else:
                top.value[key] = value
                top.entries += (top.key_at, at)
                top.size += size
                if alias:
                    positions.aliased.add((id(top.value), len(top.value) - 1))
                top.key = _KEY

    def _anchor(self, anchor: str, mark) -> None:
        if anchor in self.anchors:
            raise _Limit(mark, f"YAML syntax error: found duplicate anchor {anchor!r}")
        self.anchors[anchor] = _PENDING

    def _alias(self, event, at: int) -> tuple:
        found = self.anchors.get(event.anchor)
        if found is None:
            raise _Limit(event.start_mark, f"YAML syntax error: found undefined alias {event.anchor!r}")
        if found is _PENDING:
            raise _Limit(event.start_mark, f"the alias *{event.anchor} is inside the value it names")
        if self.first_alias is None:  # events come in the order of the text
            self.first_alias = (at >> 32, at & 0xFFFFFFFF)
        return found

    def _key(self, top: _Open, stack: list, raw, tag, at: int) -> None:
        """A mapping's key that is not a new plain string: an int, a duplicate, or not a scalar
        (the value that follows is then skipped)."""
        if raw is None:
            self._problem(at, stack[:-1], "keys must be plain scalars")
            top.skip, top.key = True, _KEY_NOT_KEPT
        else:
            key = raw
            if tag == _INT:
                try:
                    key = int(raw)
                except ValueError:
                    pass
            top.key, top.key_at = key, at
            if key in top.value:
                first = top.entries[2 * list(top.value).index(key)] >> 32
                self._problem(at, stack, f"duplicate key (first at line {first})")
                top.skip = True
        top.mark, top.distinct = len(self.problems), self.distinct

    def _construct(self, tag: str, raw: str, event, stack):
        make = _SCALARS.get(tag)
        if make is None:
            self._problem(_at(event.start_mark), stack, f"unsupported tag {tag}")
            return None
        try:
            return make(_CONSTRUCTOR, yaml.ScalarNode(tag, raw, event.start_mark, event.end_mark, event.style))
        except (ValueError, TypeError):
            self._problem(_at(event.start_mark), stack, f"{raw!r} is not a valid {tag.rsplit(':', 1)[-1]}")
            return None

    def _problem(self, at: int, stack, message: str) -> None:
        path = tuple(o.key if o.is_map else len(o.value) for o in stack)
        self.problems.append(Problem(self.file, at >> 32 & _LINE, at & 0xFFFFFFFF, format_path(path), message))

