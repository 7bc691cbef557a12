"""Task-spec files (top-level key ``task:``): parametrized patterns and their composition.

```yaml
task:
  name: phi1
  patterns:                      # all of them must hold (conjunction)
    - {pattern: check_and_deliver, station: A1}
    - {pattern: check_and_deliver, station: A2, target: F}
    - ltl: "G (at_A3 -> F at_home)"          # any LTL formula
    - any:                                    # disjunction of items
        - {pattern: visit, locations: [at_S1]}
        - {pattern: visit, locations: [at_S2]}
```

Every top-level item becomes one component of the task automaton (``composition.py``
lists the operators). A task whose automaton accepts no word is rejected, naming the
patterns involved.
"""

from __future__ import annotations

import os

import yaml

from skillweave.coordinator.automata import Product, TooLarge
from skillweave.coordinator.composition import Compiled, compile_item
from skillweave.coordinator.ltl import And, props
from skillweave.coordinator.patterns import Pattern
from skillweave.coordinator.shapes import Shapes
from skillweave.userfiles import Document, Problem, Problems, load, loads

__all__ = ["Task", "load_task", "read_document", "validate_document", "task_from_data"]

_TASK_KEYS = {"name", "description", "patterns"}


class Task:
    """A loaded task: its formula, its items and the lazy product automaton."""

    def __init__(self, name: str, items: list[Compiled], description: str = "",
                 automata: list | None = None):
        self.name = name
        self.description = description
        self.items = items
        self.formula = And(*(i.formula for i in items))
        self._parts = automata
        self._aut: Product | None = None

    @property
    def patterns(self) -> list[Pattern]:
        return [i.pattern for i in self.items if i.pattern is not None]

    @property
    def propositions(self) -> frozenset[str]:
        return props(self.formula)

    def stations(self) -> list[str]:
        """The stations the task's patterns name, in order (the report's columns)."""
        out: list[str] = []
        for pattern in self.patterns:
            station = pattern.params.get("station")
            if isinstance(station, str) and station not in out:
                out.append(station)
        return out

    def automaton(self) -> Product:
        """The product of the items' automata, one component (and acceptance set) each."""
        if self._aut is None:
            parts = self._parts or [i.build() for i in self.items]
            self._aut = Product(parts, [i.label for i in self.items])
        return self._aut

    def empty_groups(self, max_states: int | None = None) -> list[list[str]]:
        """Labels of the items whose conjunction accepts no word (empty list: satisfiable);
        TooLarge when a group of items sharing propositions has more than ``max_states``
        states and edges."""
        aut = self.automaton()
        return [[self.items[i].label for i in group] for group in aut.empty_clusters(max_states)]


# What validation checks, bounded so that any file is answered in seconds and a few
# hundred MB: a pattern of a new shape costs about 5 ms and 0.1 MB (a BDD manager), one
# of a shape met before a tenth of a millisecond (shapes.py), and patterns sharing
# propositions are checked in one product, whose states and edges multiply (independent
# groups are checked one by one, exactly).
MAX_PATTERNS = 1000
MAX_GROUP_STATES = 200_000  # states and edges of one group


def validate_document(doc: Document, max_patterns: int = MAX_PATTERNS,
                      max_states: int = MAX_GROUP_STATES) -> list[Problem]:
    """Every problem of a task-spec document, one located line each (never raises)."""
    problems = Problems(doc)
    _items_of(doc, problems, max_patterns, max_states)
    return problems.items


def read_document(doc: Document) -> tuple[Task | None, list[Problem]]:
    """The task of a document (None when it has problems) and its problems: what
    ``validate_document`` and ``load_task`` find, for a caller that needs both."""
    problems = Problems(doc)
    task = _items_of(doc, problems)
    return (None if problems else task), problems.items


def _items_of(doc: Document, problems: Problems, max_patterns: int = MAX_PATTERNS,
              max_states: int = MAX_GROUP_STATES) -> Task | None:
    data = doc.data
    if not isinstance(data, dict) or "task" not in data:
        problems.error((), "a task spec needs the top-level key 'task'")
        return None
    for key in data:
        if key != "task":
            problems.error((key,), "unknown top-level key (a task spec holds only 'task')", key=True)
    task = data["task"]
    if not isinstance(task, dict):
        problems.error(("task",), "expected a mapping with 'patterns'")
        return None
    problems.unknown_keys(task, ("task",), sorted(_TASK_KEYS))
    name = task.get("name", os.path.splitext(os.path.basename(doc.file))[0])
    if not isinstance(name, str):
        problems.error(("task", "name"), "expected text")
    description = task.get("description", "")
    if not isinstance(description, str):
        problems.error(("task", "description"), "expected text")
    entries = task.get("patterns")
    if not isinstance(entries, list) or not entries:
        problems.error(("task", "patterns"), "expected a non-empty list of patterns")
        return None
    if len(entries) > max_patterns:
        problems.error(("task", "patterns", max_patterns),
                       f"too large to check: the task has {len(entries)} patterns, at most "
                       f"{max_patterns} are checked; split it into several tasks")
        return None
    before = len(problems)
    items, automata = [], []
    shapes = Shapes()  # patterns of one shape share their automaton's making
    for i, entry in enumerate(entries):
        item = compile_item(entry, ("task", "patterns", i), problems, shapes)
        if item is not None:
            items.append(item)
            if len(problems) == before:  # built at once, so its blocks are freed at once
                try:
                    automata.append(item.build())
                except TooLarge as e:
                    problems.error(("task", "patterns", i), f"{e}; write this part as patterns")
    if len(problems) > before or not isinstance(name, str):
        return None
    result = Task(name, items, description if isinstance(description, str) else "", automata)
    try:
        empty = result.empty_groups(max_states)
    except TooLarge as e:
        first = min(e.members)
        problems.error(("task", "patterns", first),
                       f"too large to check: {len(e.members)} patterns share propositions and "
                       f"have {e}; give them fewer shared propositions or split the task")
        return None
    for group in empty:
        which = ", ".join(group)
        problems.error(("task", "patterns"),
                       f"the task can never be satisfied: no run fulfils {which} together"
                       if len(group) > 1 else f"the task can never be satisfied: {which} accepts no run")
    return None if empty else result


def task_from_data(data: dict, file: str = "<task>") -> Task:
    """Build a task from plain data (for tests and tools); raises ``UserFileError``."""
    return _checked(loads(yaml.safe_dump(data, sort_keys=False), file))


def _checked(doc: Document) -> Task:
    problems = Problems(doc)
    task = _items_of(doc, problems)
    problems.raise_if_any()
    assert task is not None
    return task


def load_task(path: str | os.PathLike) -> Task:
    """Load and validate a task spec; every mistake is reported as ``UserFileError``."""
    return _checked(load(path))
