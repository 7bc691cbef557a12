"""The output folder of a run: one run at a time, and nothing of the previous run left in it.

A lock file held with ``flock`` marks the folder in use; the kernel frees it when its
process ends however it ends, so a killed run never leaves a stale lock. The lock file
itself stays (unlinking it would let two runs lock two different files of one name).

A new run clears the previous outputs in place rather than writing a fresh folder and
moving it into place at the end: with the move, a run killed half-way would leave the
old, complete report standing next to nothing of its own, and ``report`` of the folder
would tell the old story. Clearing goes derived files first, the log last, and the log
is then replaced in one atomic rename, so at every instant the folder holds the outputs
of one run only: the old run's (possibly fewer of them) or the new one's.
"""

from __future__ import annotations

import errno
import fcntl
import os
import shutil

from skillweave.durable import atomic_write
from skillweave.errors import InputError

LOCK = ".skillweave.lock"
LOG = "mission.jsonl"
# What a run writes, in the order a new run removes it (the log, the primary record, last).
FILES = ("report.md", "timeline.png")
FOLDERS = ("policies",)


class Refused(InputError):
    """A command that cannot start; ``lines`` are what to print, one per reason."""

    def __init__(self, lines: list[str]):
        self.lines = list(lines)
        super().__init__("\n".join(self.lines))


class FolderBusy(Refused):
    """Another process holds the folder's lock."""


def refusals(path: str, log: bool = True) -> list[str]:
    """Why ``path`` cannot take a run's outputs (``log=False``: a report's), one line per
    reason; checked before anything runs."""
    problem = folder_problem(path)
    return [problem] if problem else output_problems(path, log)


def folder_problem(path: str) -> str | None:
    """Why ``path`` cannot be an output folder (it is a file, or it cannot be created or
    written), or ``None``."""
    if not path:
        return "the output folder is an empty path"
    if os.path.exists(path) and not os.path.isdir(path):
        return f"{path}: is a file, not a folder"
    existing = os.path.abspath(path)
    while not os.path.exists(existing):
        existing = os.path.dirname(existing)
    if not os.path.isdir(existing):
        return f"{path}: cannot be created: {existing} is a file"
    if not os.access(existing, os.W_OK | os.X_OK):
        verb = "written" if existing == os.path.abspath(path) else "created"
        return f"{path}: cannot be {verb}: no write permission on {existing}"
    return None


def output_problems(path: str, log: bool = True) -> list[str]:
    """Outputs whose place is taken by the wrong kind of thing (a folder named report.md):
    found before the run, not after it."""
    problems = []
    for name in FILES + ((LOG,) if log else ()):
        if os.path.isdir(os.path.join(path, name)):
            problems.append(f"{os.path.join(path, name)}: a folder is in the way of an output file")
    for name in FOLDERS if log else ():
        target = os.path.join(path, name)
        if os.path.lexists(target) and not os.path.isdir(target):
            problems.append(f"{target}: a file is in the way of an output folder")
    return problems


class OutFolder:
    """``with OutFolder(path):`` holds the folder for one process; a second one is refused."""

    def __init__(self, path: str):
        self.path = path
        self._fd = -1

    def __enter__(self) -> "OutFolder":
        lock = os.path.join(self.path, LOCK)
        try:
            os.makedirs(self.path, exist_ok=True)
            self._fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o666)
        except OSError as e:
            raise OSError(e.errno, f"cannot lock the output folder: {e.strerror}", self.path) from None
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as e:
            holder = os.pread(self._fd, 32, 0).decode(errors="replace").strip() or "unknown"
            self.close()
            if e.errno not in (errno.EWOULDBLOCK, errno.EAGAIN):
                raise OSError(e.errno, f"cannot lock the output folder: {e.strerror}", self.path) from None
            raise FolderBusy([f"{self.path}: in use by another run (pid {holder}); "
                              "wait for it to end or choose another --out"]) from None
        os.ftruncate(self._fd, 0)
        os.pwrite(self._fd, f"{os.getpid()}\n".encode(), 0)
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)  # releases the lock
            self._fd = -1

    def start_log(self, first_line: str) -> str:
        """Remove the previous run's outputs, then put a new log holding ``first_line`` in
        the old one's place with one rename; returns the log's path."""
        for name in FILES:
            _remove(os.path.join(self.path, name))
        for name in os.listdir(self.path):  # an atomic write of ours killed before its rename
            if name.startswith(".tmp-") and name.endswith(FILES + (LOG,)):
                _remove(os.path.join(self.path, name))
        for name in FOLDERS:
            try:
                shutil.rmtree(os.path.join(self.path, name))
            except FileNotFoundError:
                pass
            except OSError as e:
                raise OSError(e.errno, f"cannot remove the previous run's output: {e.strerror}",
                              e.filename) from None
        log = os.path.join(self.path, LOG)
        atomic_write(log, first_line + "\n")
        return log


def _remove(path: str) -> None:
    try:
        os.unlink(path)
    except FileNotFoundError:
        pass
    except OSError as e:
        raise OSError(e.errno, f"cannot remove the previous run's output: {e.strerror}", path) from None
