"""The State base class, the context the engine gives each state, and the registry of state types.

A state is ticked: ``execute`` returns an outcome or ``None`` and never blocks. Its
constructor only stores parameters (the validator instantiates states to learn their
outcomes and userdata keys), resources come later through ``self.context``.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import collections.abc
import functools
import threading
import types
import typing
from typing import Any, Callable, Iterator, Mapping

from skillweave.errors import InputError
from skillweave.events import STATE_FEEDBACK

PREEMPTED = "preempted"


class _Required:
    """Marks a parameter without default."""

    def __repr__(self) -> str:
        return "REQUIRED"


REQUIRED = _Required()


class _Nothing:
    """What the run hands out when no operator input is waiting (``None`` is a valid input)."""

    def __repr__(self) -> str:
        return "NOTHING"


NOTHING = _Nothing()


class ParameterError(InputError, ValueError):
    """A constructor's complaint about one of its parameters; the validator reports it at that key."""

    def __init__(self, parameter: str, message: str):
        super().__init__(f"{parameter}: {message}")
        self.parameter = parameter
        self.message = message


class StateContext:
    """What a running state may use: time, the robot's components, events, randomness.

    One context per state (it carries the state's path); everything else lives in the
    runner's shared ``run`` object, so two robots never share anything.
    """

    __slots__ = ("run", "path")

    def __init__(self, run, path: str):
        self.run = run
        self.path = path

    @property
    def clock(self):
        return self.run.clock

    @property
    def resources(self) -> Mapping[str, Any]:
        return self.run.resources

    @property
    def rng(self):
        return self.run.rng

    @property
    def robot(self) -> str:
        return self.run.robot

    def emit(self, kind: str, **data) -> None:
        """An event with this state's path and the robot's name."""
        self.run.emit(kind, self.path, data)


class State:
    """A skill step with declared outcomes and userdata keys.

    Lifecycle, called by the engine: ``on_start`` / ``on_stop`` once per behaviour run,
    ``on_enter(ud)`` when it becomes active, ``execute(ud)`` per tick, ``on_exit(ud)``
    when it leaves (also when preempted), ``on_pause()`` / ``on_resume(ud)``.
    Subclasses may set ``outcomes`` / ``input_keys`` / ``output_keys`` per instance
    in ``__init__`` when they depend on parameters.
    """

    outcomes: tuple[str, ...] = ()
    input_keys: tuple[str, ...] = ()
    output_keys: tuple[str, ...] = ()
    type_name: str = ""          # set by @register

    context: StateContext | None = None
    name: str = ""
    path: str = ""
    feedback_message: str = ""   # what the state is doing now, in a few words (see ``feedback``)

    def on_start(self) -> None: ...

    def on_enter(self, userdata) -> None: ...

    def execute(self, userdata) -> str | None:
        raise NotImplementedError(f"{type(self).__name__} must implement execute")

    def on_exit(self, userdata) -> None: ...

    def on_pause(self) -> None: ...

    def on_resume(self, userdata) -> None: ...

    def on_stop(self) -> None: ...

    def feedback(self, message: str) -> None:
        """Tell the operator what this state is doing now (a short text, as py_trees'
        ``feedback_message``); an event only when the text changes."""
        if message != self.feedback_message:
            self.feedback_message = message
            self.context.emit(STATE_FEEDBACK, message=message)

    # -- engine hooks (containers override them) -----------------------------------

    def all_outcomes(self) -> tuple[str, ...]:
        """Declared outcomes plus the implicit ``preempted``."""
        return tuple(self.outcomes) + ((PREEMPTED,) if PREEMPTED not in self.outcomes else ())

    def children(self) -> Iterator["State"]:
        return iter(())

    def active_children(self) -> tuple:
        """``(state, userdata view)`` of the children running now (containers)."""
        return ()

    def bind(self, run, path: str, userdata) -> None:
        """Attach the state to a run; containers also bind their children."""
        self.path = path
        self.context = StateContext(run, path)

    def stop_active(self, userdata) -> None:
        """Preempt what is running inside (containers); a leaf has nothing inside."""

    def pause_active(self) -> None:
        """Pause what is running inside (containers)."""

    def resume_active(self) -> None:
        """Resume what is running inside (containers)."""

    def active_path(self) -> str:
        return self.path

    @classmethod
    def parameters(cls) -> dict[str, tuple[Any, Any]]:
        """``{name: (annotation, default or REQUIRED)}`` from the constructor's signature."""
        return dict(_parameters(cls))


@functools.cache
def _parameters(cls: type) -> dict[str, tuple[Any, Any]]:
    init = cls.__init__
    if init is object.__init__:
        out: dict = {}
    else:
        try:
            hints = typing.get_type_hints(init)
        except Exception:
            hints = {}
        out = {}
        for name, p in inspect.signature(init).parameters.items():
            if name == "self" or p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
                continue
            default = REQUIRED if p.default is inspect.Parameter.empty else p.default
            out[name] = (hints.get(name, Any), default)
    return out


# -- type checks of parameter values --------------------------------------------------

_UNIONS = (typing.Union, types.UnionType)

def describe_type(annotation: Any) -> str:
    """A short human name of an annotation: ``float``, ``list[str]``, ``str or None``."""
    if annotation is Any:
        return "any value"
    if annotation is type(None):
        return "None"
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if origin in _UNIONS:
        return " or ".join(describe_type(a) for a in args)
    if origin is typing.Literal:
        return "one of " + ", ".join(repr(a) for a in args)
    if origin is not None:
        name = getattr(origin, "__name__", str(origin))
        return f"{name}[{', '.join(describe_type(a) for a in args)}]" if args else name
    return getattr(annotation, "__name__", str(annotation))


def check_value(value: Any, annotation: Any) -> str | None:
    """``None`` if ``value`` fits ``annotation``, else what was expected (plain YAML values only)."""
    return None if _fits(value, annotation) else f"expected {describe_type(annotation)}, got {_kind(value)}"


def _kind(value: Any) -> str:
    if value is None:
        return "null"
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string",
            list: "a list", dict: "a mapping"}.get(type(value), type(value).__name__) + f" ({value!r})"[:60]


def _fits(value: Any, ann: Any) -> bool:
    if ann is Any or ann is inspect.Parameter.empty:
        return True
    if ann is type(None) or ann is None:
        return value is None
    if ann is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if ann is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if ann in (str, bool, list, dict, tuple):
        return isinstance(value, list if ann is tuple else ann)
    origin = typing.get_origin(ann)
    args = typing.get_args(ann)
    if origin in _UNIONS:
        return any(_fits(value, a) for a in args)
    if origin is typing.Literal:
        return value in args
    if origin in (list, tuple, collections.abc.Sequence):
        if not isinstance(value, list):
            return False
        if origin is tuple and args and args[-1] is not Ellipsis:
            return len(args) == len(value) and all(_fits(v, a) for v, a in zip(value, args))
        return all(_fits(v, args[0]) for v in value) if args else True
    if origin in (dict, collections.abc.Mapping):
        if not isinstance(value, dict):
            return False
        if len(args) == 2:
            return all(_fits(k, args[0]) and _fits(v, args[1]) for k, v in value.items())
        return True
    if isinstance(ann, type):
        return isinstance(value, ann)
    return True


# -- registry ---------------------------------------------------------------------------

_TYPES: dict[str, type[State]] = {}
_LOADED = False
_LOAD_LOCK = threading.RLock()
ENTRY_POINT_GROUP = "skillweave.states"


def register(type_name: str) -> Callable[[type[State]], type[State]]:
    """Class decorator: make a State subclass available to behaviour files as ``type_name``."""
    if not type_name or not all(part.isidentifier() for part in type_name.split(".")) or "." not in type_name:
        raise ValueError(f"state type names are dotted identifiers like 'utility.wait', not {type_name!r}")

    def deco(cls: type[State]) -> type[State]:
        if not (isinstance(cls, type) and issubclass(cls, State)):
            raise TypeError(f"@register({type_name!r}) needs a State subclass, got {cls!r}")
        known = _TYPES.get(type_name)
        if known is not None and known is not cls and (known.__module__, known.__qualname__) != (cls.__module__, cls.__qualname__):
            raise ValueError(f"state type {type_name!r} is registered twice: {known!r} and {cls!r}")
        cls.type_name = type_name
        _TYPES[type_name] = cls
        return cls

    return deco


def register_entry_points(entry_points) -> None:
    """Load each entry point: a module registers its own states, a State class is
    registered under the entry point's name."""
    for ep in entry_points:
        obj = ep.load()
        if isinstance(obj, type) and issubclass(obj, State) and ep.name not in _TYPES:
            register(ep.name)(obj)


class Registry:
    """Read-only view of the registered state types.

    The first lookup imports every module of ``skillweave.states`` and every entry point
    of the group ``skillweave.states``; after that the table never changes.
    """

    def _ensure(self) -> None:
        global _LOADED
        if _LOADED:
            return
        with _LOAD_LOCK:
            if _LOADED:
                return
            package = importlib.import_module("skillweave.states")
            for info in pkgutil.iter_modules(package.__path__, "skillweave.states."):
                importlib.import_module(info.name)
            from importlib import metadata  # with email and more: imported when first looked up, not at start-up

            register_entry_points(metadata.entry_points(group=ENTRY_POINT_GROUP))
            _LOADED = True

    def get(self, type_name: str) -> type[State] | None:
        self._ensure()
        return _TYPES.get(type_name)

    def __getitem__(self, type_name: str) -> type[State]:
        cls = self.get(type_name)
        if cls is None:
            raise KeyError(f"unknown state type {type_name!r}")
        return cls

    def __contains__(self, type_name: str) -> bool:
        return self.get(type_name) is not None

    def names(self) -> list[str]:
        self._ensure()
        return sorted(_TYPES)


registry = Registry()
