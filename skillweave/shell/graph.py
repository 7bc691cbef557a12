"""``skillweave graph FILE``: a behaviour's state machine or a task's automata in graphviz dot.

A behaviour is drawn from the structure its machine has when built (the same the monitor
page draws), with parameters it requires filled by placeholders of their type.
"""

from __future__ import annotations

import os

from skillweave.behaviors.containers import structure
from skillweave.behaviors.library import REQUIRED, BehaviorLibrary
from skillweave.behaviors.reading import interface
from skillweave.userfiles import Problem, UserFileError, load
from skillweave.shell.filekinds import file_kind

PLACEHOLDERS = {str: "<{}>", int: 1, float: 1.0, bool: False, list: []}


def graph_of(path: str) -> str:
    """Dot text of the behaviour or task spec in ``path``; other files: UserFileError."""
    doc = load(path)
    kind = file_kind(doc.data)
    if kind == "task":
        from skillweave.coordinator.taskspec import load_task  # with dd and lark: a behaviour's graph needs neither

        return load_task(path).automaton().to_dot()
    if kind == "behavior":
        return behavior_dot(path)
    raise UserFileError([Problem(path, 1, 1, "(document)", "expected a behaviour or a task spec to draw")])


def behavior_dot(path: str) -> str:
    info = interface(load(path))
    library = BehaviorLibrary([os.path.dirname(os.path.abspath(path))])
    params = {name: (PLACEHOLDERS.get(kind, "<{}>").format(name) if kind is str else PLACEHOLDERS.get(kind, 1))
              for name, (kind, default) in info.parameters.items() if default is REQUIRED}
    root = library.instantiate(info.name, params)
    root.name = info.name
    return structure_dot(structure(root))


def structure_dot(root: dict) -> str:
    """One cluster per container, an edge per transition labelled with its outcome."""
    lines = ["digraph behavior {", "  rankdir=LR;", '  node [shape=box, style=rounded, fontname="sans"];',
             '  edge [fontname="sans", fontsize=10];']
    _container(root, "n", lines, "  ")
    lines.append("}")
    return "\n".join(lines)


def _quote(text: str) -> str:
    """A dot string: quotes and backslashes escaped, a newline as dot's line break."""
    return '"' + str(text).replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def _container(node: dict, prefix: str, lines: list[str], pad: str) -> None:
    """Nodes ``prefix_<child>``; the container's outcomes are ``prefix__<outcome>`` ellipses."""
    names = {c["name"]: f"{prefix}_{k}" for k, c in enumerate(node["children"])}
    lines.append(f"{pad}subgraph cluster_{prefix} {{")
    lines.append(f"{pad}  label={_quote(node['name'] + ' (' + node['kind'] + ')')};")
    for child in node["children"]:
        n = names[child["name"]]
        if "children" in child:
            _container(child, n, lines, pad + "  ")
        else:
            label = _quote(child["name"] + "\n" + child["type"])
            lines.append(f"{pad}  {n} [label={label}];")
    for outcome in (o for o in node["outcomes"] if o != "preempted"):
        lines.append(f"{pad}  {prefix}__{outcome} [shape=ellipse, label={_quote(outcome)}];")
    lines.append(f"{pad}}}")
    first = names.get(node.get("initial"))
    if first:
        lines.append(f"{pad}{prefix}__start [shape=point];")
        lines.append(f"{pad}{prefix}__start -> {_anchor(node, node['initial'], names)};")
    for child in node["children"]:
        source = _anchor(node, child["name"], names)
        for outcome, target in child["transitions"].items():
            goal = _anchor(node, target, names) if target in names else f"{prefix}__{target}"
            need = child["autonomy"].get(outcome)
            label = outcome + (f" [autonomy {need}]" if need else "")
            lines.append(f"{pad}{source} -> {goal} [label={_quote(label)}];")
        if child.get("recovery"):
            lines.append(f"{pad}{source} -> {_anchor(node, child['recovery'], names)} "
                         f"[label=\"recovery\", style=dashed];")


def _anchor(node: dict, name: str, names: dict) -> str:
    """A child's node id; a nested container is entered at its start point."""
    child = next(c for c in node["children"] if c["name"] == name)
    return f"{names[name]}__start" if "children" in child and child.get("initial") else names[name]
