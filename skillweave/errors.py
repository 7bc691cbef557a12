"""The roots of the errors skillweave raises on purpose, so that a caller can tell them
from bugs with one ``except`` and tell the user's mistakes from trouble while running.

Each error also keeps the built-in class it had before (``ValueError``, ``RuntimeError``,
...), so code that catches those goes on working.
"""

from __future__ import annotations


class SkillweaveError(Exception):
    """An error skillweave raises on purpose; anything else escaping is a bug."""


class InputError(SkillweaveError):
    """What the user gave is wrong or cannot be used: a file, a formula, a parameter,
    an operator's command, an output folder or a port. ``str`` is what to print, one
    line per problem; the command line prints it and exits 1, without a traceback."""


class RunError(SkillweaveError):
    """Something went wrong while running, not in the user's input: a process left, a
    remote call failed, a limit was hit, a signal came."""
