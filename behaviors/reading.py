"""Reading behaviour files leniently: a behaviour's interface (outcomes, parameters, keys,
what it embeds) from whatever a file holds, valid or not, so the library can list and
embed behaviours before any of them is validated (behaviors/loader.py validates,
behaviors/building.py builds)."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

from skillweave.states.base import REQUIRED, check_value
from skillweave.userfiles import Document

PARAM_TYPES: dict[str, Any] = {"str": str, "int": int, "float": float, "bool": bool,
                               "list": list, "dict": dict, "any": Any}


@dataclass
class Interface:
    """What a behaviour shows to those who embed or run it."""

    name: str
    file: str
    outcomes: tuple[str, ...] = ()
    parameters: dict[str, tuple[Any, Any]] = field(default_factory=dict)
    input_keys: tuple[str, ...] = ()
    output_keys: tuple[str, ...] = ()
    embeds: frozenset[str] = frozenset()



def parameter_mistakes(declared: dict[str, tuple[Any, Any]], given: dict) -> list[tuple[str, str, str]]:
    """Each mistake in the parameters ``given`` to a behaviour that declares ``declared``, as
    ``(kind, name, detail)``: kind "unknown", "value" (detail: what is wrong with it) or
    "missing" (a required one); each caller words them for its own file."""
    found = []
    for name, value in given.items():
        if name not in declared:
            found.append(("unknown", name, ""))
        elif (message := check_value(value, declared[name][0])) is not None:
            found.append(("value", name, message))
    found += [("missing", name, "") for name, (_, default) in declared.items()
              if default is REQUIRED and name not in given]
    return found


def strings(value) -> tuple[str, ...]:
    return tuple(v for v in value if isinstance(v, str)) if isinstance(value, list) else ()


def interface(doc: Document) -> Interface:
    """The interface of a behaviour document, read leniently (no validation)."""
    b = doc.data.get("behavior") if isinstance(doc.data, dict) else None
    b = b if isinstance(b, dict) else {}
    name = b.get("name") if isinstance(b.get("name"), str) else stem(doc.file)
    params: dict[str, tuple[Any, Any]] = {}
    if isinstance(b.get("parameters"), dict):
        for pname, spec in b["parameters"].items():
            spec = spec if isinstance(spec, dict) else {}
            params[str(pname)] = (PARAM_TYPES.get(spec.get("type"), Any), spec.get("default", REQUIRED))
    return Interface(name, doc.file, strings(b.get("outcomes")), params,
                     strings(b.get("input_keys")), strings(b.get("output_keys")),
                     frozenset(_embedded(b.get("states"))))


def _embedded(states) -> set[str]:
    out: set[str] = set()
    if isinstance(states, dict):
        for spec in states.values():
            if isinstance(spec, dict):
                if isinstance(spec.get("behavior"), str):
                    out.add(spec["behavior"])
                out |= _embedded(spec.get("states"))
    return out


def stem(file: str) -> str:
    return os.path.splitext(os.path.basename(file))[0]
