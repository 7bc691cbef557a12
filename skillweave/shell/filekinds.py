"""The kinds of user file and how a file's kind is told: by its top-level key.

Its own module because both ``validate`` (which dispatches on the kind) and ``scenario``
(which checks that a file it names is of the kind it expects) ask, and ``validate`` reaches
``scenario``: with the question here neither imports the other back.
"""

from __future__ import annotations

KINDS = ("scenario", "behavior", "robot", "task", "map", "test")  # scenario first: it also has a task key


def file_kind(data) -> str | None:
    """The kind of a user file: the first of KINDS that is a top-level key."""
    if isinstance(data, dict):
        for kind in KINDS:
            if kind in data:
                return kind
    return None
