"""A bounded memo: the least recently used entries go first once it is full.

Planning and valuing memoize pure results per robot; a run of hours meets ever new
keys, so every such memo is bounded, and dropping the least recently used keeps what
the present situation needs (clearing everything at the limit would not).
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
