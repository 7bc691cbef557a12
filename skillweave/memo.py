"""A bounded memo: the least recently used entries go first once it is full.

Planning and valuing memoize pure results per robot; a run of hours meets ever new
keys, so every such memo is bounded, and dropping the least recently used keeps what
the present situation needs (clearing everything at the limit would not). A `lazy`
attribute is the unbounded case of one object: a value derived from it once.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Callable, Hashable

_MISSING = object()


class Memo:
    """``get(key, compute)`` returns the remembered value or computes and keeps it."""

    def __init__(self, limit: int):
        if limit < 1:
            raise ValueError("a memo must hold at least one entry")
        self.limit = limit
        self._data: OrderedDict = OrderedDict()

    def get(self, key: Hashable, compute: Callable[[], object]):
        value = self._data.get(key, _MISSING)
        if value is _MISSING:
            value = self._data[key] = compute()
            if len(self._data) > self.limit:
                self._data.popitem(last=False)
        else:
            self._data.move_to_end(key)
        return value

    def peek(self, key: Hashable, default=None):
        """The remembered value (kept as recently used), or ``default``: nothing computed."""
        value = self._data.get(key, _MISSING)
        if value is _MISSING:
            return default
        self._data.move_to_end(key)
        return value

    def __len__(self) -> int:
        return len(self._data)

    def __contains__(self, key) -> bool:
        return key in self._data

    def clear(self) -> None:
        self._data.clear()


class lazy:
    """A value computed on its first read and kept in the instance, as Python 3.12's
    ``functools.cached_property`` does: 3.11's takes a lock shared by every instance
    of the class on each first read, which costs more than many of the arrays
    planning derives (a fresh MDP's first selection reads some two hundred). Two
    threads reading one first may both compute it: the values are pure."""

    def __init__(self, func: Callable):
        self.func, self.name, self.__doc__ = func, func.__name__, func.__doc__

    def __set_name__(self, owner, name: str) -> None:
        self.name = name

    def __get__(self, instance, owner=None):
        if instance is None:
            return self
        value = instance.__dict__[self.name] = self.func(instance)
        return value
