"""skillweave: heterogeneous multi-robot collaboration from formal task specifications.

The subpackages live in the repository's top-level folders (see pyproject.toml):
``skillweave.states``, ``skillweave.behaviors``, ``skillweave.policy``,
``skillweave.coordinator`` and ``skillweave.robots``.
"""

__version__ = "0.1.0"
