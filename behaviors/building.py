"""Building the state machine of a valid behaviour document (validated by behaviors/loader.py)."""

from __future__ import annotations

from typing import Any, Mapping, Protocol

from skillweave.behaviors.containers import Concurrency, Priority, StateMachine
from skillweave.behaviors.reading import Interface, stem
from skillweave.states.base import State, registry
from skillweave.userfiles import Document, Problem


class Behaviors(Protocol):
    """What building and validating a behaviour ask of the behaviours it embeds:
    :class:`~skillweave.behaviors.library.BehaviorLibrary` offers it (declared here, so
    the modules below the library need not import it)."""

    def names(self) -> list[str]: ...

    def interface(self, name: str) -> Interface | None: ...

    def problems(self, name: str) -> list[Problem]: ...

    def cycle_from(self, start: str, target: str) -> list[str] | None: ...

    def instantiate(self, name: str, params: Mapping[str, Any] | None = None) -> State: ...

CONTAINERS = {"statemachine": StateMachine, "concurrency": Concurrency, "priority": Priority}


def build(doc: Document, params: Mapping[str, Any], library: Behaviors) -> StateMachine:
    """The state machine of a valid behaviour document, with ``params`` over the defaults."""
    b = doc.data["behavior"]
    values = {}
    for pname, spec in (b.get("parameters") or {}).items():
        if pname in params:
            values[pname] = params[pname]
        elif "default" in spec:
            values[pname] = spec["default"]
    name = b.get("name", stem(doc.file))
    machine = StateMachine(b["outcomes"], initial=b["initial"], input_keys=b.get("input_keys", ()),
                           output_keys=b.get("output_keys", ()), userdata=b.get("userdata"))
    machine.behavior_name = name
    machine.name = name
    _fill(machine, b["states"], values, library)
    return machine


def _substitute(value, values: Mapping[str, Any]):
    if isinstance(value, str) and value.startswith("$"):
        return value[1:] if value.startswith("$$") else values[value[1:]]
    if isinstance(value, list):
        return [_substitute(v, values) for v in value]
    if isinstance(value, dict):
        return {k: _substitute(v, values) for k, v in value.items()}
    return value


def _fill(container, states: dict, values, library) -> None:
    for sname, spec in states.items():
        state = _state(spec, values, library)
        retry = spec.get("retry")
        kw = dict(remap=spec.get("remap"), autonomy=spec.get("autonomy"),
                  retry=(retry["times"], retry["on"], retry.get("delay", 0)) if retry else None)
        if isinstance(container, Concurrency):
            container.add(sname, state, None, **kw)
        else:
            container.add(sname, state, spec.get("transitions"), recovery=spec.get("recovery"), **kw)


def _state(spec: dict, values, library) -> State:
    params = _substitute(spec.get("parameters") or {}, values)
    if "behavior" in spec:
        return library.instantiate(spec["behavior"], params)
    t = spec["type"]
    if t in ("statemachine", "priority"):
        machine = CONTAINERS[t](spec["outcomes"], initial=spec["initial"], scoped=False)
        _fill(machine, spec["states"], values, library)
        return machine
    if t == "concurrency":
        conditions = [(c["outcome"], "all" if "all" in c else "any", c.get("all", c.get("any")))
                      for c in spec["conditions"]]
        conc = Concurrency(spec["outcomes"], conditions, scoped=False)
        _fill(conc, spec["states"], values, library)
        return conc
    return registry[t](**params)
