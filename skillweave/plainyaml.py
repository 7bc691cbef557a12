"""A line reader for the YAML most user files are: block mappings and lists, one-line
flow lists and mappings of scalars, plain and simply quoted scalars, comments.

Why: the events of libyaml's parser cost more to create (two marks each) than these
files take to read line by line, and a big map or behaviour must be answered in well
under a second per MB. What it does not know for certain it refuses (:class:`NotPlain`):
anchors, tags, block scalars, multi-line scalars or flow collections, tabs, characters
beyond printable ASCII, duplicate keys, empty values, anything that may be a mistake. The
caller then reads the file with libyaml, which gives the same values and positions
for what this reader accepts and the located messages for what it refuses.
"""

from __future__ import annotations

import functools
import re
from typing import Any, Callable, Iterable, Iterator

from skillweave.errors import InputError

DEPTH = 32  # deeper files are left to the full reader, which enforces the nesting limit
SHARED = 1 << 14  # distinct keys shared before the sharing starts over


class NotPlain(InputError):
    """The text holds something this reader leaves to libyaml (never reaches the user:
    `userfiles` catches it and reads the file with libyaml, whose errors are located)."""


_KEY = r"[A-Za-z_][A-Za-z0-9_.\-]*"
_FIRST = r"(?:[A-Za-z0-9_.+/$~(]|-(?=[A-Za-z0-9_.+/$~(]))"          # a plain scalar's first character
_QUOTED = r"\"[ !#-\[\]-~]*\"|'[ -&(-~]*'"                         # no escapes, no doubled quotes
_BLOCK_CHARS = r"[A-Za-z0-9_.+\-/$~()',;=<>!?*&%@^\"]"
_FLOW_CHARS = r"[A-Za-z0-9_.+\-/$~()';=<>!?*&%@^]"
_BLOCK_PLAIN = rf"{_FIRST}{_BLOCK_CHARS}*(?: +{_BLOCK_CHARS}+)*"
_FLOW_PLAIN = rf"{_FIRST}{_FLOW_CHARS}*(?: +{_FLOW_CHARS}+)*"

# One line: indentation, a dash, a key, then a value in one of the commonest forms (a row
# of plain scalars, a plain or a quoted scalar) or nothing or any other text (read below).
_LINE = re.compile(
    rf"( *)(- +)?(?:({_KEY}):(?= |$) *)?"
    rf"(?:(?:(\[ *((?:{_FLOW_PLAIN})(?: *, *(?:{_FLOW_PLAIN}))*)? *\])|({_BLOCK_PLAIN})|({_QUOTED}))(?: +#.*| *)$"
    rf"|(?:#.*)?$|(.+)$)").match
_END = re.compile(r" *| +#.*").fullmatch  # what may follow a value on its line
_FLOW_ITEM = re.compile(rf" *(?:({_QUOTED})|({_FLOW_PLAIN})) *([,\]}}])").match
_FLOW_KEY = re.compile(rf" *({_KEY}): +").match
_FLOW_PAIR = re.compile(rf" *({_KEY}): +(?:({_QUOTED})|({_FLOW_PLAIN})) *([,}}])").match  # key: scalar, at once
_FLOW_STOP = re.compile(r" *([,}])").match
_FLOW_EMPTY = re.compile(r" *[\]}]").match
_BLOCK_VALUE = re.compile(rf"({_QUOTED})|({_BLOCK_PLAIN})").match
_ROW = 1 << 62
_VALUE, _TEXT = 1, 2  # a token's value: read already, or text to read


def compose(lines: Iterable[str], scalar: Callable[[str], Any], add: Callable[[Any, list], None]) -> tuple[Any, int]:
    """The value of the document whose lines (each may end with its newline) are ``lines``,
    and its root position (line << 32 | column, both 1-based): a file is read as it goes,
    never held whole. ``scalar(raw)`` gives a plain scalar's value (raising NotPlain to
    refuse it); ``add(container, positions)`` records a container's entries (a mapping's as
    key and value positions, a list's as its items'), except a row (a flow list of scalars),
    whose position has bit 62 set instead. Raises NotPlain for what it leaves to libyaml."""
    reader = _Reader(_tokens(lines, scalar), scalar, add)
    if reader.tok is None:
        raise NotPlain
    value, at = reader.node(0, 0)
    if reader.tok is not None:
        raise NotPlain
    return value, at


def lines_of(text: str) -> Iterator[str]:
    """The lines of ``text`` split at newlines only (libyaml's other line breaks are
    characters this reader refuses), without a list of them all."""
    start, end = 0, text.find("\n")
    while end >= 0:
        yield text[start:end]
        start, end = end + 1, text.find("\n", end + 1)
    yield text[start:]


def _tokens(lines: Iterable[str], scalar) -> Iterator[tuple]:
    """(line, column, key or None or "-", kind, value or text, its column) of each line
    that holds more than a comment; a dash first gives a token of its own."""
    number, keys = 0, {}
    for line in lines:
        number += 1
        if line.endswith("\n"):
            line = line[:-1]
        if not (line.isascii() and line.isprintable()) or line.startswith(("---", "...", "%")):
            raise NotPlain  # beyond printable ASCII (a line holds no newline), or a directive or document mark
        m = _LINE(line)
        indent, dash, key, row, inner, plain, quoted, other = m.groups()
        if key is not None:
            key = keys.setdefault(key, key)  # one string for a key written on many lines
            if len(keys) > SHARED:
                keys.clear()
        col = len(indent) + 1
        if dash:
            yield number, col, "-", 0, None, 0
            col += len(dash)
        if row is not None:
            at = m.start(4) + 1
            value = list(tuple(scalar(item.strip()) for item in inner.split(","))) if inner else []
            yield number, col, key, _VALUE, (value, number << 32 | at | _ROW), at
        elif plain is not None:
            yield number, col, key, _VALUE, (scalar(plain), number << 32 | (m.start(6) + 1)), 0
        elif quoted is not None:
            yield number, col, key, _VALUE, (quoted[1:-1], number << 32 | (m.start(7) + 1)), 0
        elif other is not None:
            yield number, col, key, _TEXT, other, m.start(8) + 1
        elif key is not None:
            yield number, col, key, 0, None, 0
        elif dash:
            raise NotPlain  # a '-' with its item on the next lines


class _Reader:
    """Reads the block structure from the tokens, one node at a time (``tok`` is the next)."""

    def __init__(self, tokens: Iterator[tuple], scalar, add):
        self.next = functools.partial(next, tokens, None)
        self.scalar, self.add = scalar, add
        self.keys: dict[str, str] = {}  # a flow mapping's keys, shared as _tokens shares the others
        self.tok = self.next()

    def node(self, above: int, depth: int) -> tuple[Any, int]:
        """The node at the current token, which must stand right of column ``above``."""
        tok = self.tok
        if depth > DEPTH or tok is None or tok[1] <= above:
            raise NotPlain  # too deep for this reader, or an empty value
        key = tok[2]
        if key == "-":
            return self.sequence(tok[1], depth)
        if key is not None:
            return self.mapping(tok[1], depth)
        self.tok = self.next()
        return self.inline(tok, depth)

    def inline(self, tok: tuple, depth: int) -> tuple[Any, int]:
        if tok[3] == _VALUE:
            return tok[4]
        return self.value(tok[4], tok[0], tok[5], depth)

    def mapping(self, col: int, depth: int) -> tuple[dict, int]:
        out, entries = {}, []
        tok = self.tok
        first = tok[0]
        while True:
            number, _, key, kind, payload, text_col = tok
            if key in out:
                raise NotPlain  # a duplicate: libyaml's reading says where the first is
            tok = self.tok = self.next()
            if kind == _VALUE:
                value, at = payload
            elif kind:
                value, at = self.value(payload, number, text_col, depth + 1)
            elif tok is not None and tok[1] == col and tok[2] == "-":
                value, at = self.sequence(col, depth + 1)  # a list under its key, not indented
                tok = self.tok
            else:
                value, at = self.node(col, depth + 1)
                tok = self.tok
            out[key] = value
            entries += (number << 32 | col, at)
            if tok is None or tok[1] < col:
                break
            if tok[1] > col or tok[2] is None or tok[2] == "-":
                raise NotPlain  # a continued value, or a list where a key belongs
        self.add(out, entries)
        return out, first << 32 | col

    def sequence(self, col: int, depth: int) -> tuple[list, int]:
        out, entries = [], []
        first = self.tok[0]
        while True:
            self.tok = self.next()  # past the dash; its item follows on the same line
            item, at = self.node(col, depth + 1)
            out.append(item)
            entries.append(at)
            tok = self.tok
            if tok is None or tok[1] < col or (tok[1] == col and tok[2] != "-"):
                break  # the caller decides whether that line may follow
            if tok[1] > col:
                raise NotPlain
        self.add(out, entries)
        return out, first << 32 | col

    def value(self, rest: str, number: int, col: int, depth: int) -> tuple[Any, int]:
        """A value written on one line at column ``col`` that the line's regex left: a flow
        list with a quoted scalar, a flow mapping of scalars and rows."""
        at = number << 32 | col
        head = rest[0]
        if head == "[":
            items, end = self.flow_list(rest, 1)
            if not _END(rest, end):
                raise NotPlain
            return list(items), at | _ROW
        if head == "{" and depth <= DEPTH:
            out, end = self.flow_map(rest, number, col, depth)
            if not _END(rest, end):
                raise NotPlain
            return out, at
        raise NotPlain

    def flow_list(self, rest: str, pos: int) -> tuple[tuple, int]:
        """The scalars of ``[a, 'b', 2]`` from just after its bracket; the end after ``]``."""
        empty = _FLOW_EMPTY(rest, pos)
        if empty:
            if rest[empty.end() - 1] != "]":
                raise NotPlain
            return (), empty.end()
        items = []
        while True:
            m = _FLOW_ITEM(rest, pos)
            if m is None:
                raise NotPlain
            quoted, plain, stop = m.groups()
            items.append(quoted[1:-1] if quoted else self.scalar(plain))
            pos = m.end()
            if stop == "]":
                return tuple(items), pos
            if stop != "," or _FLOW_EMPTY(rest, pos):
                raise NotPlain  # a '}' in a list, or a trailing comma

    def flow_map(self, rest: str, number: int, col: int, depth: int, start: int = 0) -> tuple[dict, int]:
        """``{a: 1, b: [2, 3], c: {d: 4}}`` from its brace at ``rest[start]`` (``rest`` begins at
        column ``col``); the end after ``}``."""
        out, entries, pos = {}, [], start + 1
        empty = _FLOW_EMPTY(rest, pos)
        if empty:
            if rest[empty.end() - 1] != "}":
                raise NotPlain
            self.add(out, entries)
            return out, empty.end()
        while True:
            pair = _FLOW_PAIR(rest, pos)  # the commonest entry: a key and a scalar, at once
            k = pair or _FLOW_KEY(rest, pos)
            if k is None or k.group(1) in out:
                raise NotPlain
            if pair is not None:
                _, quoted, plain, stop = pair.groups()
                value = quoted[1:-1] if quoted else self.scalar(plain)
                at, pos = number << 32 | (col + pair.start(2 if quoted else 3)), pair.end()
            else:  # a flow collection (a scalar here is one the pair did not match: no plain entry)
                pos = k.end()
                at = number << 32 | (col + pos)
                if rest.startswith("{", pos):
                    if depth >= DEPTH:
                        raise NotPlain
                    value, pos = self.flow_map(rest, number, col, depth + 1, pos)
                elif rest.startswith("[", pos):
                    items, pos = self.flow_list(rest, pos + 1)
                    value, at = list(items), at | _ROW
                else:
                    raise NotPlain
                m = _FLOW_STOP(rest, pos)
                if m is None:
                    raise NotPlain
                stop, pos = m.group(1), m.end()
            key = k.group(1)
            out[self.keys.setdefault(key, key)] = value
            if len(self.keys) > SHARED:
                self.keys.clear()
            entries += (number << 32 | (col + k.start(1)), at)
            if stop == "}":
                self.add(out, entries)
                return out, pos
            if stop != "," or _FLOW_EMPTY(rest, pos):
                raise NotPlain
