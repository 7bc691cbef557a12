"""A robot's components across a process boundary: services in the world, clients in the robot.

The world process holds every robot's real components (its base, scanner, camera, arm
in the simulated factory) in `Bodies`. A robot process holds one `Component` client per
role, which its states and its MDP use exactly as they would use the real one:

- a *method* call (``base.goto("A1")``) is a request to the world, answered once the
  world ran it on the body; an exception the states expect (``KeyError``, ``ValueError``,
  the planner's ``Unreachable``) is raised again in the robot;
- an *attribute* (``base.status``) is read from the robot's copy of the body's state.
  The first read of a name asks the world; from then on the world sends the name's new
  value with every tick and every reply in which it changed, and only to that robot;
- a value that lives on in the world (a worker's ``Handover``, whose status the worker
  changes) comes back as a handle: a client of its own, read and called the same way.

The messages are JSON text on a link (`BodyLink`) that only needs ``send(text)`` and a
blocking ``reply(id)``; `skillweave.shell.lockstep` carries them on the bus.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable

import numpy as np

from skillweave.errors import RunError
from skillweave.robots.navigation import Unreachable
from skillweave.robots.perception import Frame

# Values that cross by copy: frozen records of what a sensor saw.
RECORDS = {"Frame": Frame}
# Exceptions the states catch, raised again on the robot's side by name.
ERRORS = {"KeyError": KeyError, "ValueError": ValueError, "Unreachable": Unreachable}
HANDLES_KEPT = 256  # live values remembered per robot (a handover lives for one behaviour)


class RemoteError(RunError, RuntimeError):
    """The world could not run a call for a reason the states do not handle."""


def methods_of(obj) -> list[str]:
    """The public methods of a component: what a client forwards as calls."""
    return sorted(n for n in dir(type(obj)) if not n.startswith("_")
                  and callable(getattr(type(obj), n, None)) and not isinstance(getattr(type(obj), n), type))


def _plain(value) -> bool:
    return value is None or isinstance(value, (bool, int, float, str))


def encode(value, handle: Callable[[Any], int]):
    """A value as JSON data; ``handle(obj)`` names a live object the world keeps."""
    if _plain(value):
        return value
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return {"$": "array", "v": value.tolist()}
    if isinstance(value, (list, tuple)):
        items = [encode(v, handle) for v in value]
        return items if isinstance(value, list) else {"$": "tuple", "v": items}
    if isinstance(value, dict) and all(isinstance(k, str) for k in value):
        return {"$": "dict", "v": {k: encode(v, handle) for k, v in value.items()}}
    name = type(value).__name__
    if RECORDS.get(name) is type(value):
        return {"$": name, "v": {f.name: encode(getattr(value, f.name), handle)
                                 for f in dataclasses.fields(value)}}
    return {"$": "handle", "id": handle(value), "methods": methods_of(value)}


def decode(data, handle: Callable[[int, list], Any]):
    """The value ``encode`` wrote; ``handle(id, methods)`` makes the client of a live object."""
    if not isinstance(data, (dict, list)):
        return data
    if isinstance(data, list):
        return [decode(v, handle) for v in data]
    kind, v = data.get("$"), data.get("v")
    if kind == "array":
        return np.array(v, dtype=float)
    if kind == "tuple":
        return tuple(decode(x, handle) for x in v)
    if kind == "dict":
        return {k: decode(x, handle) for k, x in v.items()}
    if kind == "handle":
        return handle(data["id"], data["methods"])
    if kind in RECORDS:
        return RECORDS[kind](**{k: decode(x, handle) for k, x in v.items()})
    raise ValueError(f"unknown value kind {kind!r}")


class _Robot:
    """What the world keeps for one robot: its components, live handles and what it reads."""

    def __init__(self, components: dict):
        self.objects: dict[str, Any] = dict(components)   # role or handle id -> object
        self.reads: dict[str, set[str]] = {}               # target -> attribute names
        self.sent: dict[str, dict[str, Any]] = {}          # target -> attribute -> last sent
        self.handles: list[str] = []
        self.next_handle = 0


class Bodies:
    """The world's side: every robot's components, the calls on them, their changes."""

    def __init__(self, components: dict[str, dict[str, Any]]):
        """``components``: robot name -> role -> component (as ``build_components`` made them)."""
        self._robots = {name: _Robot(c) for name, c in components.items()}

    def shape(self, robot: str) -> dict[str, list[str]]:
        """Role -> the component's methods: what the robot's clients are made from."""
        return {role: methods_of(obj) for role, obj in self._components(robot).items()}

    def _components(self, robot: str) -> dict:
        r = self._robots[robot]
        return {k: v for k, v in r.objects.items() if not k.startswith("#")}

    def call(self, robot: str, target: str, method: str, args: list, kwargs: dict) -> dict:
        """Run ``target.method(*args, **kwargs)`` (``method`` "" reads the attribute ``args[0]``) and
        answer with its value or error; the attributes that changed go in ``changes``."""
        r = self._robots[robot]
        obj = r.objects.get(target)
        try:
            if obj is None:
                raise KeyError(f"{robot} has no component or value {target!r}")
            if method == "":
                name = args[0]
                r.reads.setdefault(target, set()).add(name)
                value = getattr(obj, name)
            elif method.startswith("_") or method not in methods_of(obj):
                raise KeyError(f"{target} has no method {method!r}")
            else:
                def value_of(a):
                    return decode(a, lambda i, m: r.objects[f"#{i}"])
                value = getattr(obj, method)(*map(value_of, args),
                                             **{k: value_of(v) for k, v in kwargs.items()})
            reply = {"value": encode(value, lambda o: self._keep(r, o))}
        except tuple(ERRORS.values()) as e:
            kind = type(e).__name__ if type(e).__name__ in ERRORS else \
                next(n for n, t in ERRORS.items() if isinstance(e, t))
            reply = {"error": [kind, str(e.args[0]) if e.args else str(e)]}
        except Exception as e:  # noqa: BLE001 (a fault of the world's: say it, do not die of it)
            reply = {"error": ["RemoteError", f"{type(e).__name__}: {e}"]}
        reply["changes"] = self.changes(robot)
        return reply

    def _keep(self, r: _Robot, obj) -> int:
        r.next_handle += 1
        key = f"#{r.next_handle}"
        r.objects[key] = obj
        r.handles.append(key)
        if len(r.handles) > HANDLES_KEPT:
            old = r.handles.pop(0)
            for table in (r.objects, r.reads, r.sent):
                table.pop(old, None)
        return r.next_handle

    def changes(self, robot: str) -> dict:
        """target -> attribute -> value, for what the robot reads and what changed since
        it was last told."""
        r = self._robots[robot]
        out: dict = {}
        for target, names in r.reads.items():
            obj = r.objects[target]
            sent = r.sent.setdefault(target, {})
            for name in names:
                value = encode(getattr(obj, name), lambda o: self._keep(r, o))
                if name not in sent or sent[name] != value:
                    sent[name] = value
                    out.setdefault(target, {})[name] = value
        return out

    def forget_reads(self, robot: str) -> None:
        """A new process of this robot knows nothing yet: send everything it reads afresh."""
        r = self._robots[robot]
        r.reads, r.sent = {}, {}

    def stop(self, robot: str) -> None:
        """The robot's process is gone: brake whatever of its body moves."""
        for obj in self._components(robot).values():
            if callable(getattr(obj, "stop", None)):
                obj.stop()


class BodyLink:
    """The robot's side: its components' clients, fed by the world's answers and ticks.

    ``send(message)`` hands a dict to the world; ``wait_reply(id)`` blocks until the
    world's reply to that request came and returns it."""

    def __init__(self, send: Callable[[dict], None], wait_reply: Callable[[int], dict]):
        self._send, self._wait_reply = send, wait_reply
        self._values: dict[str, dict[str, Any]] = {}     # target -> attribute -> value
        self._clients: dict[str, Component] = {}
        self._n = 0

    def components(self, shape: dict[str, list[str]]) -> dict[str, "Component"]:
        """A client per role of the world's ``shape``."""
        return {role: self._client(role, methods) for role, methods in shape.items()}

    def _client(self, target: str, methods) -> "Component":
        if target not in self._clients:
            self._clients[target] = Component(self, target, frozenset(methods))
        return self._clients[target]

    def apply(self, changes: dict) -> None:
        """New values of what the robot reads (with every tick and every reply)."""
        for target, values in changes.items():
            self._values.setdefault(target, {}).update(values)

    def read(self, target: str, name: str):
        values = self._values.get(target)
        if values is None or name not in values:
            return self.call(target, "", [name])
        return self._decode(values[name])

    def call(self, target: str, method: str, args: list, kwargs: dict | None = None):
        self._n += 1
        self._send({"w": "call", "id": self._n, "target": target, "method": method,
                    "args": [encode(a, self._handle_of) for a in args],
                    "kwargs": {k: encode(v, self._handle_of) for k, v in (kwargs or {}).items()}})
        reply = self._wait_reply(self._n)
        self.apply(reply.get("changes", {}))
        if "error" in reply:
            kind, message = reply["error"]
            raise ERRORS.get(kind, RemoteError)(message)
        return self._decode(reply["value"])

    def _decode(self, data):
        return decode(data, lambda i, methods: self._client(f"#{i}", methods))

    def _handle_of(self, obj) -> int:
        if isinstance(obj, Component) and obj._target.startswith("#"):
            return int(obj._target[1:])
        raise TypeError(f"cannot send {type(obj).__name__} to the world")


class Component:
    """A client of one component (or live value) in the world: calls go there, reads are local."""

    def __init__(self, link: BodyLink, target: str, methods: frozenset):
        self._link, self._target, self._methods = link, target, methods

    def __getattr__(self, name: str):
        if name.startswith("_"):
            raise AttributeError(name)
        if name in self._methods:
            return lambda *args, **kwargs: self._link.call(self._target, name, list(args), kwargs)
        return self._link.read(self._target, name)

    def __repr__(self) -> str:
        return f"<component {self._target} in the world>"
