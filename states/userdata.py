"""Userdata as each state sees it: only its declared keys, renamed by its remapping.

A view is built once when a behaviour is bound to a runner and reused on every tick,
so a read costs a set lookup and a dict lookup.
"""

from __future__ import annotations

from typing import Any, Iterable, Iterator, Mapping

from skillweave.errors import RunError


class UserdataError(RunError, KeyError):
    """A state used userdata it did not declare, or read a key nobody wrote."""

    def __init__(self, path: str, key: str, message: str):
        super().__init__(f"{path or '/'}: userdata key {key!r}: {message}")
        self.path = path
        self.key = key

    def __str__(self) -> str:
        return self.args[0]


class Userdata:
    """The userdata of one state: ``ud[key]`` reads, ``ud[key] = v`` writes.

    ``data`` is the dict of the enclosing scope (shared with the state's siblings);
    ``remap`` maps the state's own key names to the scope's names.
    """

    __slots__ = ("_data", "_read", "_write", "_remap", "_path")

    def __init__(self, data: dict, input_keys: Iterable[str] = (), output_keys: Iterable[str] = (),
                 remap: Mapping[str, str] | None = None, path: str = ""):
        self._data = data
        self._write = frozenset(output_keys)
        self._read = frozenset(input_keys) | self._write
        self._remap = dict(remap or {})
        self._path = path

    def __getitem__(self, key: str) -> Any:
        if key not in self._read:
            raise UserdataError(self._path, key, "not declared as an input or output key of this state")
        try:
            return self._data[self._remap.get(key, key)]
        except KeyError:
            raise UserdataError(self._path, key, "read before anything wrote it") from None

    def get(self, key: str, default: Any = None) -> Any:
        if key not in self._read:
            raise UserdataError(self._path, key, "not declared as an input or output key of this state")
        return self._data.get(self._remap.get(key, key), default)

    def __setitem__(self, key: str, value: Any) -> None:
        if key not in self._write:
            what = "an input-only key" if key in self._read else "not declared as an output key"
            raise UserdataError(self._path, key, f"cannot be written: {what} of this state")
        self._data[self._remap.get(key, key)] = value

    def __contains__(self, key: str) -> bool:
        return key in self._read and self._remap.get(key, key) in self._data

    def __iter__(self) -> Iterator[str]:
        return (k for k in sorted(self._read) if self._remap.get(k, k) in self._data)

    def to_dict(self) -> dict[str, Any]:
        """A copy of the readable keys that are set (for logging and adapters)."""
        return {k: self._data[self._remap.get(k, k)] for k in self}

    def child(self, input_keys: Iterable[str], output_keys: Iterable[str],
              remap: Mapping[str, str] | None, path: str) -> "Userdata":
        """A view for a state nested in a container that has no scope of its own.

        The child's remapping is composed with this view's, and the child may only use
        keys this view may use (an inline container declares no keys: it passes all).
        """
        remap = dict(remap or {})
        inputs, outputs = list(input_keys), list(output_keys)
        composed = {k: self._remap.get(remap.get(k, k), remap.get(k, k)) for k in set(inputs) | set(outputs)}
        return Userdata(self._data, inputs, outputs, composed, path)

    def __repr__(self) -> str:
        return f"Userdata({self._path!r}, {self.to_dict()!r})"
