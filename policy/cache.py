"""The policy cache: options keyed by a content hash of (MDP, goal, constraint, start).

A robot plans dozens of options per auction and mostly the same ones again (paper 8.2:
245 cached policies after two days). Entries live in memory and, if a folder is given,
on disk, one file each, written atomically with a checksum; a file that does not verify
is ignored, logged and recomputed. Both tiers keep at most ``capacity`` entries and
``max_bytes``; beyond that the least used entries (then the least recent) are dropped.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
from collections import OrderedDict
from pathlib import Path

import numpy as np

from skillweave.durable import atomic_write
from skillweave.policy.planner import Option

log = logging.getLogger(__name__)

MAGIC = b"skillweave-policy 1\n"
SUFFIX = ".policy"
INDEX = "index.json"
_NONE = b"none"  # a cached "no option"
FLUSH_EVERY = 64  # use-count changes between writes of the index


class PolicyCache:
    """In-memory LRU of options, backed by an optional folder."""

    def __init__(self, folder: str | os.PathLike | None = None, capacity: int = 512,
                 max_bytes: int = 64 * 2 ** 20):
        if capacity < 1 or max_bytes < 1:
            raise ValueError("capacity and max_bytes must be positive")
        self.folder = Path(folder) if folder is not None else None
        self.capacity = capacity
        self.max_bytes = max_bytes
        self.hits = 0
        self.misses = 0
        self.corrupted = 0
        self._memory: OrderedDict[str, tuple[Option | None, int]] = OrderedDict()
        self._memory_bytes = 0
        self._uses: dict[str, int] = {}
        self._disk: OrderedDict[str, int] = OrderedDict()  # key -> file size, oldest first
        self._unsaved = 0  # use-count changes since the index was last written
        if self.folder is not None:
            self.folder.mkdir(parents=True, exist_ok=True)
            for stale in self.folder.glob(".tmp-*"):  # a write killed before its rename
                stale.unlink(missing_ok=True)
            self._uses = self._read_index()
            files = sorted(self.folder.glob("*" + SUFFIX), key=lambda p: p.stat().st_mtime)
            self._disk.update((p.name[: -len(SUFFIX)], p.stat().st_size) for p in files)

    # -- figures ----------------------------------------------------------------

    @property
    def count(self) -> int:
        return len(self._memory)

    @property
    def bytes(self) -> int:
        return self._memory_bytes

    def disk_bytes(self) -> int:
        return sum(self._disk.values())

    # -- use --------------------------------------------------------------------

    def lookup(self, key: str) -> tuple[bool, Option | None]:
        """``(True, option)`` on a hit (option may be None: "no option"), else ``(False, None)``."""
        if key in self._memory:
            self._memory.move_to_end(key)
            return self._hit(key, self._memory[key][0])
        if self.folder is not None:
            data = self._read(key)
            if data is not None:
                option = _decode(data)
                self._remember(key, option)
                return self._hit(key, option)
        self.misses += 1
        return False, None

    def store(self, key: str, option: Option | None) -> None:
        self._uses.setdefault(key, 0)
        self._remember(key, option)
        if self.folder is not None:
            framed = _frame(_encode(option))
            atomic_write(self.folder / (key + SUFFIX), framed)
            self._disk.pop(key, None)
            self._disk[key] = len(framed)
            self._prune_disk()
            self._count_change()

    def flush(self) -> None:
        """Write the use counts (they decide what pruning keeps).

        The entries themselves are durable when ``store`` returns; the counts are
        written every ``FLUSH_EVERY`` changes and by ``flush``/``close``, so a crash
        loses at most that many counts, never an entry.
        """
        if self.folder is not None:
            atomic_write(self.folder / INDEX, json.dumps(self._uses, sort_keys=True))
            self._unsaved = 0

    close = flush

    def _count_change(self) -> None:
        self._unsaved += 1
        if self._unsaved >= FLUSH_EVERY:
            self.flush()

    # -- internals --------------------------------------------------------------

    def _hit(self, key, option):
        self.hits += 1
        self._uses[key] = self._uses.get(key, 0) + 1
        if self.folder is not None:
            self._count_change()
        return True, option

    def _remember(self, key: str, option: Option | None) -> None:
        if key in self._memory:
            self._memory_bytes -= self._memory[key][1]
        size = _size(option)
        self._memory[key] = (option, size)
        self._memory_bytes += size
        self._memory.move_to_end(key)
        while len(self._memory) > self.capacity or self._memory_bytes > self.max_bytes:
            victim = self._least_used(list(self._memory))
            if victim == key and len(self._memory) == 1:
                break
            self._memory_bytes -= self._memory.pop(victim)[1]

    def _least_used(self, keys: list[str]) -> str:
        # keys come least recent first; min() keeps the first of equal use counts
        return min(keys, key=lambda k: self._uses.get(k, 0))

    def _prune_disk(self) -> None:
        total = sum(self._disk.values())
        while self._disk and (len(self._disk) > self.capacity or total > self.max_bytes):
            victim = self._least_used(list(self._disk))
            total -= self._disk.pop(victim)
            (self.folder / (victim + SUFFIX)).unlink(missing_ok=True)
            self._uses.pop(victim, None)

    def _read(self, key: str) -> bytes | None:
        path = self.folder / (key + SUFFIX)
        try:
            raw = path.read_bytes()
        except FileNotFoundError:
            return None
        except OSError as e:
            log.warning("policy cache: cannot read %s (%s); recomputing", path, e.strerror)
            return None
        data = _unframe(raw)
        if data is None:
            self._disk.pop(key, None)
            self.corrupted += 1
            log.warning("policy cache: %s is corrupted or truncated; ignoring and recomputing", path)
            path.unlink(missing_ok=True)
        return data

    def _read_index(self) -> dict[str, int]:
        path = self.folder / INDEX
        try:
            uses = json.loads(path.read_text())
            if isinstance(uses, dict) and all(isinstance(v, int) for v in uses.values()):
                return {str(k): v for k, v in uses.items()}
        except FileNotFoundError:
            return {}
        except (OSError, ValueError):
            pass
        log.warning("policy cache: %s is unreadable; use counts start again", path)
        return {}


def _frame(payload: bytes) -> bytes:
    digest = hashlib.sha256(payload).hexdigest().encode()
    return MAGIC + digest + b" " + str(len(payload)).encode() + b"\n" + payload


def _unframe(raw: bytes) -> bytes | None:
    if not raw.startswith(MAGIC):
        return None
    head, sep, payload = raw[len(MAGIC):].partition(b"\n")
    parts = head.split(b" ")
    if not sep or len(parts) != 2 or not parts[1].isdigit() or int(parts[1]) != len(payload):
        return None
    if hashlib.sha256(payload).hexdigest().encode() != parts[0]:
        return None
    return payload


def _encode(option: Option | None) -> bytes:
    if option is None:
        return _NONE
    header = {
        "dtype": option.policy.dtype.str, "n": int(option.policy.size),
        "expected_duration": option.expected_duration,
        "success_probability": option.success_probability,
        "outcomes": [[p, s] for p, s in option.outcomes],
        "goal": option.goal, "constraint": option.constraint,
        "start": option.start, "digest": option.digest,
    }
    return json.dumps(header).encode() + b"\n" + option.policy.tobytes()


def _decode(payload: bytes) -> Option | None:
    if payload == _NONE:
        return None
    head, _, body = payload.partition(b"\n")
    h = json.loads(head)
    policy = np.frombuffer(body, dtype=np.dtype(h["dtype"])).copy()
    return Option(policy, h["expected_duration"], h["success_probability"],
                  [(float(p), int(s)) for p, s in h["outcomes"]],
                  _condition(h["goal"]), _condition(h["constraint"]), h["start"], h["digest"])


def _condition(data) -> tuple:
    return tuple(tuple(tuple((str(p), bool(v)) for p, v in cube) for cube in dnf) for dnf in data)


def _size(option: Option | None) -> int:
    """Approximate memory of an entry: the policy array plus a fixed overhead."""
    if option is None:
        return 64
    return int(option.policy.nbytes) + 64 * len(option.outcomes) + 512
