"""The policy cache: solved options keyed by a content hash of (MDP, goal, constraint).

A robot plans dozens of options per auction and mostly the same ones again, run after
run (paper 8.2: 245 cached policies after two days). Entries are `Solution`s (every
start state at once) and live in memory and, if a folder is given, on disk, one file
each, written atomically with a checksum -- but not synced: an entry is derived data,
so one lost in a crash is recomputed, and any entry that cannot be used (checksum,
payload, shape) is a counted miss, logged and recomputed. Both tiers keep at most
``capacity`` entries and ``max_bytes``; beyond that the least used entries (then the
least recent) are dropped. The run's cache lives in the user's cache folder
(`default_folder`), so a second run starts warm.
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
from skillweave.policy.mdp import CompiledMDP
from skillweave.policy.planner import Solution

log = logging.getLogger(__name__)

MAGIC = b"skillweave-policy 2\n"
SUFFIX = ".policy"
INDEX = "index.json"
FLUSH_EVERY = 256  # use-count changes between writes of the index


def default_folder(environ=os.environ) -> Path:
    """``$XDG_CACHE_HOME/skillweave/policies``, by default under ``~/.cache``."""
    base = environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "skillweave" / "policies"


class PolicyCache:
    """In-memory LRU of solutions, backed by an optional folder."""

    def __init__(self, folder: str | os.PathLike | None = None, capacity: int = 2048,
                 max_bytes: int = 256 * 2 ** 20):
        if capacity < 1 or max_bytes < 1:
            raise ValueError("capacity and max_bytes must be positive")
        self.folder = Path(folder) if folder is not None else None
        self.capacity = capacity
        self.max_bytes = max_bytes
        self.hits = 0
        self.misses = 0
        self.corrupted = 0
        self._memory: OrderedDict[str, tuple[Solution, int]] = OrderedDict()
        self._memory_bytes = 0
        self._uses: dict[str, int] = {}
        self._disk: OrderedDict[str, int] = OrderedDict()  # key -> file size, oldest first
        self._unsaved = 0  # use-count changes since the index was last written
        self.disk_error: str | None = None  # why the folder was given up, if it was
        if self.folder is not None:
            try:
                self.folder.mkdir(parents=True, exist_ok=True)
                for stale in self.folder.glob(".tmp-*"):  # a write killed before its rename
                    stale.unlink(missing_ok=True)
                self._uses = self._read_index()
                files = sorted(self.folder.glob("*" + SUFFIX), key=lambda p: p.stat().st_mtime)
                self._disk.update((p.name[: -len(SUFFIX)], p.stat().st_size) for p in files)
            except OSError as e:
                self._give_up_disk(e)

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

    def lookup(self, key: str, mdp: CompiledMDP) -> Solution | None:
        """The solution stored under ``key`` (for ``mdp``, whose digest the key holds),
        or ``None``: a miss, also for an entry on disk that cannot be used."""
        if key in self._memory:
            self._memory.move_to_end(key)
            return self._hit(key, self._memory[key][0])
        if self.folder is not None:
            data = self._read(key)
            if data is not None:
                try:
                    solution = _decode(data, mdp)
                except (ValueError, KeyError, TypeError, IndexError) as e:
                    self._discard(key, f"holds no solution for this model ({e})")
                else:
                    self._remember(key, solution)
                    return self._hit(key, solution)
        self.misses += 1
        return None

    def store(self, key: str, solution: Solution) -> None:
        self._uses.setdefault(key, 0)
        self._remember(key, solution)
        if self.folder is not None:
            framed = _frame(_encode(solution))
            if not self._write(self.folder / (key + SUFFIX), framed):
                return
            self._disk.pop(key, None)
            self._disk[key] = len(framed)
            self._prune_disk()
            self._count_change()

    def flush(self) -> None:
        """Write the use counts (they decide what pruning keeps).

        Written every ``FLUSH_EVERY`` changes and by ``flush``/``close``, unsynced like
        the entries: a crash loses some counts or entries, which only cost recomputing.
        """
        if self.folder is not None and self._write(self.folder / INDEX,
                                                   json.dumps(self._uses, sort_keys=True)):
            self._unsaved = 0

    close = flush

    def _write(self, path: Path, data) -> bool:
        """Write a file of the folder; a failure (disk full, permissions) gives the folder
        up for the rest of the run: entries are derived data, the mission needs none."""
        try:
            atomic_write(path, data, sync=False)
            return True
        except OSError as e:
            self._give_up_disk(e)
            return False

    def _give_up_disk(self, error: OSError) -> None:
        self.disk_error = f"{error.filename or self.folder}: {error.strerror or error}"
        self.folder = None
        self._disk.clear()

    def view(self) -> "CacheView":
        """This cache with hits and misses of its own: one per robot of a team that
        shares the cache (entries are content-keyed, so one robot's plan serves another)."""
        return CacheView(self)

    def _count_change(self) -> None:
        self._unsaved += 1
        if self._unsaved >= FLUSH_EVERY:
            self.flush()

    # -- internals --------------------------------------------------------------

    def _hit(self, key: str, solution: Solution) -> Solution:
        self.hits += 1
        self._uses[key] = self._uses.get(key, 0) + 1
        if self.folder is not None:
            self._count_change()
        return solution

    def _remember(self, key: str, solution: Solution) -> None:
        if key in self._memory:
            self._memory_bytes -= self._memory[key][1]
        size = solution.nbytes + 512
        self._memory[key] = (solution, size)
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
            self._discard(key, "is corrupted or truncated")
        return data

    def _discard(self, key: str, why: str) -> None:
        path = self.folder / (key + SUFFIX)
        self._disk.pop(key, None)
        self.corrupted += 1
        log.warning("policy cache: %s %s; ignoring and recomputing", path, why)
        path.unlink(missing_ok=True)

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


class CacheView:
    """A `PolicyCache` seen by one user: shared entries, separate hits and misses."""

    def __init__(self, cache: PolicyCache):
        self.cache = cache
        self.hits = 0
        self.misses = 0

    def lookup(self, key: str, mdp: CompiledMDP) -> Solution | None:
        found = self.cache.lookup(key, mdp)
        if found is None:
            self.misses += 1
        else:
            self.hits += 1
        return found

    def store(self, key: str, solution: Solution) -> None:
        self.cache.store(key, solution)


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


def _encode(solution: Solution) -> bytes:
    header = {
        "variables": list(solution.variables), "size": solution.projection.size,
        "dtype": solution.class_policy.dtype.str,
        "goal": solution.goal, "constraint": solution.constraint, "digest": solution.digest,
    }
    return b"".join((json.dumps(header).encode(), b"\n", solution.class_policy.tobytes(),
                     solution.class_success.astype("<f8").tobytes(),
                     solution.class_duration.astype("<f8").tobytes()))


def _decode(payload: bytes, mdp: CompiledMDP) -> Solution:
    """The solution in ``payload``; ``ValueError`` (and kin) for anything that does not fit."""
    head, sep, body = payload.partition(b"\n")
    h = json.loads(head)
    if not sep or not isinstance(h, dict) or h.get("digest") != mdp.digest:
        raise ValueError("not an entry of this model")
    size, dtype = int(h["size"]), np.dtype(h["dtype"])
    if dtype.kind != "i" or len(body) != size * (dtype.itemsize + 16):
        raise ValueError(f"{len(body)} bytes of arrays for {size} states")
    policy = np.frombuffer(body, dtype=dtype, count=size).copy()
    rest = np.frombuffer(body, dtype="<f8", offset=size * dtype.itemsize).astype(float)
    if policy.size and (policy.min() < -1 or policy.max() >= len(mdp.actions)):
        raise ValueError("actions out of range")
    return Solution(mdp, _condition(h["goal"]), _condition(h["constraint"]),
                    tuple(str(v) for v in h["variables"]), policy, rest[:size], rest[size:])


def _condition(data) -> tuple:
    return tuple(tuple(tuple((str(p), bool(v)) for p, v in cube) for cube in dnf) for dnf in data)
