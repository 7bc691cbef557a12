"""Execution events: what every layer reports, delivered to subscribers and to durable sinks."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator


@dataclass(frozen=True)
class Event:
    """One thing that happened. ``kind`` is a dotted name such as ``state.entered`` or ``auction.award``."""

    time: float
    kind: str
    source: str = ""
    path: str = ""
    data: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> str:
        return json.dumps(
            {"time": round(self.time, 6), "kind": self.kind, "source": self.source,
             "path": self.path, "data": self.data},
            sort_keys=True, separators=(",", ":"), default=_jsonable)

    @staticmethod
    def from_json(line: str) -> "Event":
        d = json.loads(line)
        return Event(d["time"], d["kind"], d.get("source", ""), d.get("path", ""), d.get("data", {}))


def _jsonable(value: Any) -> Any:
    if isinstance(value, (set, frozenset, tuple)):
        return sorted(value) if isinstance(value, (set, frozenset)) else list(value)
    if hasattr(value, "item"):  # numpy scalars
        return value.item()
    if hasattr(value, "tolist"):
        return value.tolist()
    return str(value)


Subscriber = Callable[[Event], None]


class EventBus:
    """Fan-out of events to subscribers. One bus per robot or per run: never a global."""

    def __init__(self):
        self._subscribers: list[Subscriber] = []

    def subscribe(self, callback: Subscriber) -> Callable[[], None]:
        self._subscribers.append(callback)
        return lambda: self._subscribers.remove(callback)

    def emit(self, event: Event) -> None:
        for callback in list(self._subscribers):
            callback(event)


class JsonlSink:
    """Appends each event as one JSON line, flushed and fsynced per event.

    A line is written with a single ``os.write`` of the whole line, so a crash leaves
    either the full line or nothing of it; ``read_jsonl`` skips a torn final line.
    """

    def __init__(self, path: str | os.PathLike, fsync: bool = True):
        self.path = os.fspath(path)
        os.makedirs(os.path.dirname(os.path.abspath(self.path)), exist_ok=True)
        self._fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
        self._fsync = fsync

    def __call__(self, event: Event) -> None:
        os.write(self._fd, (event.to_json() + "\n").encode())
        if self._fsync:
            os.fsync(self._fd)

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1

    def __enter__(self) -> "JsonlSink":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def read_jsonl(path: str | os.PathLike) -> Iterator[Event]:
    """The events of a JSONL log; an incomplete last line (a crash mid-write) is ignored."""
    with open(path, encoding="utf-8") as f:
        for line in f:
            if not line.endswith("\n"):
                break
            if line.strip():
                yield Event.from_json(line)
