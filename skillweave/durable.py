"""Atomic file writes: a reader sees the old file or the whole new one, never a torn one."""

from __future__ import annotations

import os
import secrets


def atomic_write(path: str | os.PathLike, data: bytes | str, sync: bool = True) -> None:
    """Write to a temporary file in the same folder, fsync, then rename over ``path``.

    The temporary file is created with mode 0666 so the umask decides, like any other file
    the user's tools write (``mkstemp`` would force 0600). A failure raises ``OSError``
    naming ``path`` itself, not the temporary file. ``sync=False`` skips the fsyncs, for
    derived data a checksum guards (a cache entry): the rename still never shows a torn
    file, a crash may only lose the entry.
    """
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    if isinstance(data, str):
        data = data.encode("utf-8")
    tmp = os.path.join(folder, f".tmp-{secrets.token_hex(6)}-{os.path.basename(path)}")
    try:
        os.makedirs(folder, exist_ok=True)
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(data)
                if sync:
                    f.flush()
                    os.fsync(f.fileno())
            os.replace(tmp, path)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise
        if not sync:
            return
        dirfd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(dirfd)
        finally:
            os.close(dirfd)
    except OSError as e:
        raise OSError(e.errno, f"cannot write: {e.strerror}", path) from None
