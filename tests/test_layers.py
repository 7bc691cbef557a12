"""The layering of DESIGN.md, checked rather than only written: every import of every
module of the package (at the top, inside a function or for type checking only) points
down the layers or stays in its own, and no chain of imports closes a cycle."""

import ast
import tomllib
from pathlib import Path

import networkx as nx

ROOT = Path(__file__).resolve().parent.parent

# DESIGN.md §1, bottom to top: a module may import its own layer and those below it.
# The foundation is every module of skillweave/ outside the shell; states come before
# behaviours (behaviors/ imports states/, never the other way).
LAYERS = ("foundation", "skillweave.robots", "skillweave.states", "skillweave.behaviors",
          "skillweave.policy", "skillweave.coordinator", "skillweave.shell")



def package_folders(root: Path) -> dict[str, Path]:
    """Package name -> its folder, as pyproject.toml maps them."""
    with open(root / "pyproject.toml", "rb") as f:
        dirs = tomllib.load(f)["tool"]["setuptools"]["package-dir"]
    return {name: root / folder for name, folder in dirs.items()}


def modules(folders: dict[str, Path]) -> dict[str, Path]:
    """Every module's dotted name -> its file (a package is its ``__init__.py``)."""
    found = {}
    for package, folder in folders.items():
        for path in folder.rglob("*.py"):
            parts = list(path.relative_to(folder).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            found[".".join([package, *parts])] = path
    return found


def imported(name: str, path: Path, known: dict[str, Path]) -> set[str]:
    """The project's modules that ``name`` imports anywhere in its file; ``from p import x``
    counts as importing ``p.x`` when that is a module, else ``p``."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    targets = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            candidates = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                base = f"{anchor}.{base}" if base else anchor
            candidates = [f"{base}.{a.name}" if f"{base}.{a.name}" in known else base
                          for a in node.names]
        else:
            continue
        for target in candidates:
            while target and target not in known:
                target = target.rpartition(".")[0]
            if target and target != name:
                targets.add(target)
    return targets


def import_graph(folders: dict[str, Path]) -> nx.DiGraph:
    known = modules(folders)
    graph = nx.DiGraph()
    for name, path in known.items():
        graph.add_node(name)
        graph.add_edges_from((name, target) for target in imported(name, path, known))
    return graph


def layer(module: str) -> int:
    for rank in range(len(LAYERS) - 1, 0, -1):
        if module == LAYERS[rank] or module.startswith(LAYERS[rank] + "."):
            return rank
    return 0


def upward(graph: nx.DiGraph) -> list[str]:
    """Each import that points up a layer, as ``importer -> imported``."""
    return sorted(f"{a} -> {b}" for a, b in graph.edges if layer(b) > layer(a))


def cycles(graph: nx.DiGraph) -> set[frozenset[str]]:
    """The groups of modules that import each other, directly or through others."""
    return {frozenset(c) for c in nx.strongly_connected_components(graph) if len(c) > 1}


def test_every_module_is_seen():
    names = modules(package_folders(ROOT))
    for expected in ("skillweave.userfiles", "skillweave.shell.cli", "skillweave.shell.monitor.server",
                     "skillweave.robots", "skillweave.coordinator.automata", "skillweave.behaviors.loader"):
        assert expected in names
    assert all(n == "skillweave" or n.startswith("skillweave.") for n in names)


def test_no_import_points_up_a_layer():
    bad = upward(import_graph(package_folders(ROOT)))
    assert bad == [], "imports that point up a layer:\n" + "\n".join(bad)


def test_no_imports_close_a_cycle():
    found = cycles(import_graph(package_folders(ROOT)))
    assert found == set(), "modules that import each other: " + "; ".join(
        ", ".join(sorted(c)) for c in found)


def _write(root: Path, files: dict[str, str]) -> None:
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)


def test_a_bad_tree_fails_both_checks(tmp_path):
    """A synthetic package: the components import the task layer inside a function, and
    two task modules import each other (one of them relatively)."""
    _write(tmp_path, {
        "sw/__init__.py": "",
        "sw/clock.py": "import os\n",
        "robots/__init__.py": "from skillweave import clock\n",
        "robots/arm.py": ("from skillweave.robots import base\n\n"
                          "def plan():\n    from skillweave.coordinator.agent import Agent\n"),
        "robots/base.py": "import skillweave.clock\n",
        "coordinator/__init__.py": "",
        "coordinator/agent.py": "from . import bus\nfrom skillweave.robots.arm import plan\n",
        "coordinator/bus.py": "from skillweave.coordinator.agent import Agent\n",
    })
    folders = {"skillweave": tmp_path / "sw", "skillweave.robots": tmp_path / "robots",
               "skillweave.coordinator": tmp_path / "coordinator"}
    graph = import_graph(folders)
    assert set(graph.successors("skillweave.robots")) == {"skillweave.clock"}
    assert set(graph.successors("skillweave.coordinator.agent")) == {
        "skillweave.coordinator.bus", "skillweave.robots.arm"}
    assert upward(graph) == ["skillweave.robots.arm -> skillweave.coordinator.agent"]
    assert cycles(graph) == {frozenset({"skillweave.coordinator.agent", "skillweave.coordinator.bus",
                                        "skillweave.robots.arm"})}
    fixed = graph.copy()
    fixed.remove_edge("skillweave.robots.arm", "skillweave.coordinator.agent")
    fixed.remove_edge("skillweave.coordinator.bus", "skillweave.coordinator.agent")
    assert upward(fixed) == [] and cycles(fixed) == set()
