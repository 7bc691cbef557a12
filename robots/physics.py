"""pybullet, imported once with its build banner kept off standard output.

pybullet's C code prints "pybullet build time: ..." to the process's stdout when it is
first imported; that line would land in the middle of a command's own output (a
report path, a validation result). Every component imports ``pb`` from here.
"""

from __future__ import annotations

import ctypes
import os
import sys


def _import_quietly():
    sys.stdout.flush()
    sys.stderr.flush()
    libc = ctypes.CDLL(None)
    saved = {fd: os.dup(fd) for fd in (1, 2)}
    try:
        with open(os.devnull, "w") as devnull:
            for fd in saved:
                os.dup2(devnull.fileno(), fd)
            import pybullet  # here, not at the top: its banner must go to /dev/null
            import pybullet_data
            libc.fflush(None)  # the banner may sit in C's stdio buffers: empty them here
    finally:
        for fd, copy in saved.items():
            os.dup2(copy, fd)
            os.close(copy)
    return pybullet, pybullet_data


pb, pybullet_data = _import_quietly()
