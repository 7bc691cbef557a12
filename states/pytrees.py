"""A state that ticks a py_trees behaviour tree: SUCCESS and FAILURE become outcomes.

Trees are named by factories registered in Python (``@register_tree("demo.fetch")``),
so a behaviour file names a tree, it never builds one. py_trees keeps one blackboard
per process; the adapter therefore gives each tree a namespace of its own (robot and
state path) and copies userdata in and out of it, so two robots' trees never meet.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Callable

from skillweave.states.base import ParameterError, State, register

if TYPE_CHECKING:
    import py_trees

TreeFactory = Callable[[str], "py_trees.behaviour.Behaviour"]
_TREES: dict[str, TreeFactory] = {}


def register_tree(name: str) -> Callable[[TreeFactory], TreeFactory]:
    """Make ``factory(namespace) -> root behaviour`` available as ``pytrees.tree`` ``tree: name``."""
    def deco(factory: TreeFactory) -> TreeFactory:
        known = _TREES.get(name)
        if known is not None and known is not factory:
            raise ValueError(f"tree {name!r} is registered twice")
        _TREES[name] = factory
        return factory
    return deco


def _py_trees():
    """py_trees, imported when a tree first runs: every behaviour that is read or checked
    loads this module (the registry of states), and py_trees costs it a tenth of a second."""
    import py_trees

    return py_trees


def tree_names() -> list[str]:
    return sorted(_TREES)


class PyTreeState(State):
    """Ticks a tree once per tick; ``inputs``/``outputs`` map userdata keys to blackboard keys.

    ``factory(namespace)`` builds the tree; its behaviours keep their blackboard keys
    under ``namespace``. Inputs are written on entry, outputs read when the tree ends.
    """

    outcomes = ("succeeded", "failed")

    def __init__(self, factory: TreeFactory, inputs: dict[str, str] | None = None,
                 outputs: dict[str, str] | None = None):
        self.factory = factory
        self.inputs = dict(inputs or {})
        self.outputs = dict(outputs or {})
        self.input_keys = tuple(self.inputs)
        self.output_keys = tuple(self.outputs)
        self.root: py_trees.behaviour.Behaviour | None = None
        self._board: py_trees.blackboard.Client | None = None

    @property
    def namespace(self) -> str:
        return "/" + (self.context.robot or "robot") + self.path

    def on_start(self) -> None:
        self.root = self.factory(self.namespace)
        self.root.setup_with_descendants()
        py_trees = _py_trees()
        self._board = py_trees.blackboard.Client(name=self.path, namespace=self.namespace)
        for key in self.inputs.values():
            self._board.register_key(key, access=py_trees.common.Access.WRITE)
        for key in self.outputs.values():
            self._board.register_key(key, access=py_trees.common.Access.READ)

    def on_enter(self, userdata) -> None:
        for ud_key, bb_key in self.inputs.items():
            self._board.set(bb_key, userdata[ud_key])

    def execute(self, userdata) -> str | None:
        self.root.tick_once()
        status, Status = self.root.status, _py_trees().common.Status
        if status == Status.SUCCESS:
            outcome = "succeeded"
        elif status == Status.FAILURE:
            outcome = "failed"
        else:
            return None
        for ud_key, bb_key in self.outputs.items():
            if self._board.exists(bb_key):
                userdata[ud_key] = self._board.get(bb_key)
        return outcome

    def on_exit(self, userdata) -> None:
        Status = _py_trees().common.Status
        if self.root.status == Status.RUNNING:
            self.root.stop(Status.INVALID)

    def on_stop(self) -> None:
        if self.root is not None:
            self.root.shutdown()
            for key in [*self.inputs.values(), *self.outputs.values()]:
                _py_trees().blackboard.Blackboard.unset(f"{self.namespace}/{key}")


@register("pytrees.tree")
class NamedTree(PyTreeState):
    """The adapter for behaviour files: ``tree`` names a registered tree factory."""

    def __init__(self, tree: str, inputs: dict[str, str] | None = None,
                 outputs: dict[str, str] | None = None):
        if tree not in _TREES:
            known = ", ".join(tree_names()) or "none registered"
            raise ParameterError("tree", f"unknown tree {tree!r} (known: {known})")
        super().__init__(_TREES[tree], inputs, outputs)
        self.tree = tree
