"""pybullet, imported once with its build banner kept off standard output.

pybullet's C code prints "pybullet build time: ..." to the process's stdout when it is
first imported; that line would land in the middle of a command's own output (a
report path, a validation result). Every component imports ``pb`` from here.
"""

from __future__ import annotations

import os
import sys


def _import_quietly():
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), 1)
            import pybullet
            import pybullet_data
    finally:
        os.dup2(saved, 1)
        os.close(saved)
    return pybullet, pybullet_data


pb, pybullet_data = _import_quietly()
