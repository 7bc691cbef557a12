"""The catalogue of event kinds: every layer emits only catalogued names, through the constants."""

import ast
import os

from skillweave.events import CATALOGUE, RUNGS

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PACKAGES = ("skillweave", "behaviors", "states", "policy", "coordinator", "robots")


def _calls():
    for package in PACKAGES:
        for folder, _, files in os.walk(os.path.join(ROOT, package)):
            for name in files:
                if name.endswith(".py"):
                    path = os.path.join(folder, name)
                    tree = ast.parse(open(path, encoding="utf-8").read(), path)
                    for node in ast.walk(tree):
                        if isinstance(node, ast.Call):
                            yield path, node


def _callee(node: ast.Call) -> str:
    f = node.func
    return f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")


def test_no_kind_is_written_as_a_literal():
    """An ``emit("...")`` or ``Event(t, "...")`` with a literal kind bypasses the catalogue."""
    literal = []
    for path, node in _calls():
        callee = _callee(node)
        index = {"emit": 0, "_emit": 0, "Event": 1}.get(callee)
        if index is None or len(node.args) <= index:
            continue
        arg = node.args[index]
        if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
            literal.append(f"{os.path.relpath(path, ROOT)}:{node.lineno}: {arg.value}")
    assert literal == []


def test_catalogue_is_documented_and_dotted():
    assert len(CATALOGUE) >= 33
    for kind, text in CATALOGUE.items():
        assert kind == "log" or kind.count(".") == 1, kind
        assert len(text) > 10, kind
    assert set(RUNGS) <= set(CATALOGUE)
