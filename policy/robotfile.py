"""Robot files (top-level key ``robot:``): a robot's kind, components and skill MDP.

The format is described in docs/skills.md. Every entry of ``variables``, ``labels`` and
a skill's ``actions`` may be a *family*: with ``for: {p: [v1, v2]}`` (or ``for: {p: var}``
for the domain of a variable) the entry is repeated for each value, with ``{p}`` replaced
in its key and in every string inside it. Validation reports every mistake of a file as
one located line and never raises for a user mistake.

A robot file is written for any world: ``$regions``, ``$stations``, ``$targets`` and
``$supplies`` stand for the lists of the scenario it runs in (:class:`WorldNames`). A
family over a mapping (``$supplies``: supply -> pick-up region) binds ``{k}`` to the key
and ``{k.value}`` to its value; a domain lists values or families of them
(``{for: {s: $stations}, value: "p{s}"}``).
"""

from __future__ import annotations

import inspect
import itertools
import math
import os
import re
from dataclasses import dataclass
from typing import Sequence

from skillweave.policy.mdp import Action, Duration, Effect, SkillMDP, Variable
from skillweave.states.base import REQUIRED, check_value
from skillweave.userfiles import Document, Problem, Problems, UserFileError, load, suggest

NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
PLACEHOLDER = re.compile(r"\{(\w*(?:\.value)?)\}")
QUOTED = re.compile(r"""'((?:[^'\\]|\\.)*)'|"((?:[^"\\]|\\.)*)\"""")
FAILED = "failed"
PROBABILITY_TOLERANCE = 1e-6


@dataclass(frozen=True)
class WorldNames:
    """The names of the world a robot file is read for: the scenario's map and task.

    ``regions``: every region of the map; ``stations``: its product and assembly stations;
    ``targets``: where the task delivers products; ``supplies``: supply -> pick-up region.
    """

    regions: tuple[str, ...]
    stations: tuple[str, ...] = ()
    targets: tuple[str, ...] = ()
    supplies: tuple[tuple[str, str], ...] = ()

    def lists(self) -> dict:
        return {"regions": list(self.regions), "stations": list(self.stations),
                "targets": list(self.targets), "supplies": dict(self.supplies)}


# Read on its own, a robot file is checked against a world of made-up names that has
# one of everything, so a file written for any world validates by itself.
STAND_IN = WorldNames(("station1", "station2", "target1", "pickup1", "region1"),
                      ("station1", "station2"), ("target1",), (("supply1", "pickup1"),))
REGION_PARAMS = ("region", "station")  # behaviour parameters that name a region of the map


class _WorldList(list):
    """A list that came from the world: it may be empty."""


class _WorldMap(dict):
    """A mapping that came from the world (``$supplies``)."""


@dataclass(frozen=True)
class Skill:
    """A skill: the behaviour it runs and the names of its MDP actions."""

    name: str
    behavior: str
    actions: tuple[str, ...]


@dataclass(frozen=True)
class RobotModel:
    """A validated robot file."""

    file: str
    kind: str
    description: str
    components: dict  # config for robots.build_components(kind, name, world, config)
    mdp: SkillMDP
    skills: tuple[Skill, ...]


def load_robot(path: str | os.PathLike, behavior_dirs: Sequence[str] = (),
               world: WorldNames | None = None) -> RobotModel:
    """Load and validate a robot file for ``world``; raises ``UserFileError`` listing every problem."""
    doc = load(path)
    model, problems = _read(doc, behavior_dirs, world)
    problems.raise_if_any()
    return model


def validate_document(doc: Document, behavior_dirs: Sequence[str] = (),
                      world: WorldNames | None = None) -> list[Problem]:
    """All problems of a robot file read for ``world`` (on its own: :data:`STAND_IN`)."""
    return _read(doc, behavior_dirs, world)[1].items


class _Problems(Problems):
    """Problems without repeats: a family's mistake is reported once, at the template, by
    its first member; later members add only mistakes at places the first had none."""

    def __init__(self, doc):
        super().__init__(doc)
        self.repeat = False  # checking a family's second or later member
        self.spots: set = set()
        self.broken: set = set()  # variables reported as invalid: their uses say nothing more

    def error(self, path, message, key=False, at=None) -> None:
        before = len(self.items)
        super().error(path, message, key=key, at=at)
        last = self.items[-1]
        spot = (last.line, last.col, last.path)
        if last in self.items[:before] or (self.repeat and spot in self.spots):
            self.items.pop()
        self.spots.add(spot)


def _members(p, members):
    """A family's members, with ``p.repeat`` set from the second on."""
    for i, member in enumerate(members):
        p.repeat = i > 0
        yield member
    p.repeat = False


def _read(doc: Document, behavior_dirs, world: WorldNames | None = None
          ) -> tuple[RobotModel | None, Problems]:
    p = _Problems(doc)
    root = doc.data.get("robot") if isinstance(doc.data, dict) else None
    if not isinstance(root, dict):
        p.error(("robot",), "expected a mapping with kind, variables, labels and skills")
        return None, p
    root = _world_lists(p, root, (world or STAND_IN).lists(), ("robot",))
    for key in doc.data:
        if key != "robot":
            p.error((key,), f"unknown top-level key {key!r} (a robot file holds only 'robot')", key=True)
    base = ("robot",)
    _known_keys(p, root, base, ("kind", "description", "components", "variables", "labels", "skills"))
    kind = root.get("kind")
    if not isinstance(kind, str) or not kind:
        p.error(base + ("kind",), "kind: expected the robot kind, e.g. tiago_base")
        kind = None
    description = root.get("description", "")
    if not isinstance(description, str):
        p.error(base + ("description",), "expected text")
    classes = _component_classes(p, kind, base)
    components = _components(p, root.get("components", {}), kind, base + ("components",))
    variables = _variables(p, root.get("variables"), base + ("variables",), classes, kind)
    labels = _labels(p, root.get("labels", {}), variables, base + ("labels",))
    skills, actions = _skills(p, root.get("skills"), variables, classes, kind, behavior_dirs,
                              base + ("skills",))
    if world is not None:
        _check_regions(p, root, variables, actions, world, base)
    if p:
        return None, p
    mdp = SkillMDP(tuple(variables.values()), tuple(labels), tuple(actions))
    return RobotModel(doc.file, kind, description, components, mdp, tuple(skills)), p


# -- helpers --------------------------------------------------------------------------

def _world_lists(p, value, lists: dict, path):
    """``value`` with every ``$name`` replaced by that list of the world."""
    if isinstance(value, str) and value.startswith("$"):
        name = value[1:]
        if name not in lists:
            p.error(path, f"unknown world list {value!r}{suggest(value, ['$' + k for k in lists])}; "
                    f"known: {', '.join('$' + k for k in lists)}")
            return value
        found = lists[name]
        return _WorldMap(found) if isinstance(found, dict) else _WorldList(found)
    if isinstance(value, dict):
        return {k: _world_lists(p, v, lists, path + (k,)) for k, v in value.items()}
    if isinstance(value, list):
        return [_world_lists(p, v, lists, path + (i,)) for i, v in enumerate(value)]
    return value


def _check_regions(p, root: dict, variables: dict, actions, world: WorldNames, base) -> None:
    """Every region the file names must be a region of the scenario's map."""
    regions = set(world.regions)
    known = ", ".join(world.regions)
    reported = set()  # a value reported in a domain is not reported again in each use
    for key, body in (root.get("variables") or {}).items():
        if not isinstance(body, dict) or not str(body.get("estimate", "")).endswith(".region"):
            continue
        for name, var in variables.items():
            if var.estimate == body["estimate"]:
                for value in var.domain:
                    if value not in regions:
                        reported.add(value)
                        p.error(base + ("variables", key, "domain"),
                                f"{name}: {value!r} is not a region of the map (regions: {known})")
    for key, skill in (root.get("skills") or {}).items():
        for akey, abody in ((skill or {}).get("actions") or {}).items() if isinstance(skill, dict) else ():
            names = {a.name: a for a in actions if a.skill == str(key)}
            for name, _, apath in _family(_Problems(None), akey, abody, base + ("skills", key, "actions", akey),
                                          variables):
                action = names.get(str(name))
                for param, value in (action.params if action else ()):
                    if param in REGION_PARAMS and isinstance(value, str) and value not in regions | reported:
                        p.error(apath + ("params", param),
                                f"{param} {value!r} is not a region of the map (regions: {known})")

def _known_keys(p, mapping: dict, path, allowed) -> None:
    p.unknown_keys(mapping, path, allowed)


def _mapping(p, value, path, what) -> dict:
    if value is None:
        p.error(path, f"missing: expected a mapping of {what}")
        return {}
    if not isinstance(value, dict):
        p.error(path, f"expected a mapping of {what}")
        return {}
    return value


def _substitute(value, params: dict, p, path):
    """``value`` with ``{name}`` replaced by the family parameters, recursively."""
    if isinstance(value, str):
        def repl(m):
            if m.group(1) not in params:
                known = ", ".join(k for k in params if "." not in k) or "none"
                p.error(path, f"unknown family parameter {{{m.group(1)}}} (parameters: {known})")
                return m.group(0)
            return str(params[m.group(1)])
        return PLACEHOLDER.sub(repl, value)
    if isinstance(value, dict):
        return {_substitute(k, params, p, path + (k,)) if isinstance(k, str) else k:
                _substitute(v, params, p, path + (k,)) for k, v in value.items()}
    if isinstance(value, list):
        return [_substitute(v, params, p, path + (i,)) for i, v in enumerate(value)]
    return value


def _family(p, key, value, path, variables: dict | None):
    """The members of an entry: [(name, body, path)]; a plain entry is its own member."""
    if not isinstance(value, dict) or "for" not in value:
        if isinstance(key, str) and PLACEHOLDER.search(key):
            p.error(path, f"{key!r} has a {{parameter}} but no 'for:'", key=True)
            return []
        return [(key, value, path)]
    spec = value["for"]
    fpath = path + ("for",)
    if not isinstance(spec, dict) or not spec:
        p.error(fpath, "expected a mapping of parameter -> list of values (or a variable name)")
        return []
    axes = []
    for param, values in spec.items():
        if not isinstance(param, str) or not NAME.match(param):
            p.error(fpath + (param,), "a family parameter must be a name", key=True)
            return []
        if isinstance(values, str) and variables is not None and not values.startswith("$"):
            if values in p.broken:
                return []
            if values not in variables:
                p.error(fpath + (param,), f"unknown variable {values!r}{suggest(values, variables)} "
                        "(expected a list or a variable name)")
                return []
            values = list(variables[values].domain)
        if isinstance(values, _WorldMap):
            axes.append((param, list(values.items())))
            continue
        if isinstance(values, _WorldList) and all(isinstance(v, str) for v in values):
            axes.append((param, values))
            continue
        if not isinstance(values, list) or not values or \
                not all(isinstance(v, (str, int)) and not isinstance(v, bool) for v in values):
            p.error(fpath + (param,), "expected a non-empty list of names"
                    + (" or a variable name" if variables is not None else ""))
            return []
        axes.append((param, values))
    body = {k: v for k, v in value.items() if k != "for"}
    members = []
    for combo in itertools.product(*(vals for _, vals in axes)):
        params = {}
        for (name, _), v in zip(axes, combo):
            if isinstance(v, tuple):  # a mapping's (key, value)
                params[name], params[name + ".value"] = v
            else:
                params[name] = v
        name = _substitute(key, params, p, path) if isinstance(key, str) else key
        members.append((name, _substitute(body, params, p, path), path))
    return members


def _expression(p, text, variables: dict, path, what):
    """Compile a precondition or label; check its names and quoted values."""
    from skillweave.states.expressions import ExpressionError, compile_expression

    if not isinstance(text, (str, bool)):
        p.error(path, f"{what}: expected an expression (text)")
        return None
    try:
        expr = compile_expression(text)
    except ExpressionError as e:
        p.error(path, f"{what}: {e}")
        return None
    unknown = sorted(set(expr.names) - set(variables))
    for name in (n for n in unknown if n not in p.broken):
        p.error(path, f"{what}: unknown variable {name!r}{suggest(name, variables)}")
    if unknown or not isinstance(text, str):
        return expr
    values = {v for name in expr.names for v in variables[name].domain}
    for m in QUOTED.finditer(text):
        literal = m.group(1) if m.group(1) is not None else m.group(2)
        if literal not in values:
            p.error(path, f"{what}: {literal!r} is not a value of "
                    + (", ".join(sorted(expr.names)) or "any variable it mentions"))
    return expr


# -- sections ---------------------------------------------------------------------------

def _component_classes(p, kind, base):
    """``robots.component_classes(kind)``, or None (with a problem) if it cannot be had."""
    if kind is None:
        return None
    try:
        from skillweave.robots import component_classes
    except ImportError:
        return "missing"
    try:
        return dict(component_classes(kind))
    except (KeyError, ValueError, LookupError):
        p.error(base + ("kind",), f"unknown robot kind {kind!r}")
        return None


def _components(p, value, kind, path) -> dict:
    if value is None:
        return {}
    if not isinstance(value, dict):
        p.error(path, "expected a mapping of component settings")
        return {}
    if kind is None or not value:
        return dict(value)
    try:
        from skillweave.robots import check_settings, component_schema
        schema = dict(component_schema(kind))
    except ImportError:
        p.error(path, f"cannot check the components of {kind!r}: robots.component_schema is missing")
        return dict(value)
    except (KeyError, ValueError, LookupError):
        return dict(value)  # the kind itself is reported as unknown
    for key_path, message in check_settings(kind, value):  # types and ranges, the arm's reach
        if len(key_path) == 1 and key_path[0] not in schema:
            p.error(path + tuple(key_path), f"unknown component setting {key_path[0]!r}"
                    f"{suggest(key_path[0], schema)}; known: {', '.join(sorted(schema))}", key=True)
        else:
            p.error(path + tuple(key_path), check_value(value.get(key_path[0]), schema[key_path[0]][0])
                    or message if key_path[0] in schema else message)
    return dict(value)


def _estimate(p, value, classes, kind, path) -> str | None:
    """``role.attribute`` of a component whose reading gives the variable's value."""
    if value is None:
        return None
    if not isinstance(value, str) or value.count(".") != 1:
        p.error(path, "expected role.attribute, e.g. base.region")
        return None
    role, attribute = value.split(".")
    if classes == "missing":
        p.error(path, f"cannot check component role {role!r} of {kind!r}: robots.component_classes is missing")
    elif classes is not None:
        if role not in classes:
            p.error(path, f"robot kind {kind!r} has no component {role!r}; "
                    f"roles: {', '.join(sorted(classes)) or 'none'}")
        elif not hasattr(classes[role], attribute):
            p.error(path, f"{classes[role].__name__} has no attribute {attribute!r}")
    return value


def _variables(p, value, path, classes=None, kind=None) -> dict[str, Variable]:
    out: dict[str, Variable] = {}
    for key, body in _mapping(p, value, path, "variable -> {domain, initial}").items():
        for name, spec, vpath in _members(p, _family(p, key, body, path + (key,), None)):
            if not isinstance(name, str) or not NAME.match(name):
                p.error(vpath, f"variable name {name!r} is not a name", key=True)
                continue
            if name in out:
                p.error(vpath, f"duplicate variable {name!r}", key=True)
                continue
            if not isinstance(spec, dict):
                p.error(vpath, "expected a mapping with domain and initial")
                continue
            _known_keys(p, spec, vpath, ("for", "domain", "initial", "shared", "reset", "forget_on", "transient",
                                         "estimate"))
            domain = _domain(p, spec.get("domain"), vpath + ("domain",))
            if not isinstance(domain, list) or not domain or not all(isinstance(v, str) for v in domain):
                if not (isinstance(domain, str) and domain.startswith("$")):  # else: reported as unknown
                    p.error(vpath + ("domain",), "expected a non-empty list of value names (quote numbers)")
                p.broken.add(name)
                continue
            if len(set(domain)) != len(domain):
                p.error(vpath + ("domain",), "domain values must be distinct")
                continue
            initial = spec.get("initial", domain[0])
            if initial not in domain:  # reported; the variable is kept so its uses are checked
                p.error(vpath + ("initial",), f"initial value {initial!r} is not in the domain {domain}")
                initial = domain[0]
            flags = {}
            for flag in ("shared", "transient"):
                flags[flag] = spec.get(flag, False)
                if not isinstance(flags[flag], bool):
                    p.error(vpath + (flag,), "expected true or false")
            reset = spec.get("reset")
            if reset is not None and reset != "iteration":
                p.error(vpath + ("reset",), "expected 'iteration' (the team resets it when an iteration completes)")
            elif reset is not None and flags["shared"] is not True:
                p.error(vpath + ("reset",), "only shared variables are reset by the team")
            if flags["shared"] is True and flags["transient"] is True:
                p.error(vpath, "a variable cannot be both shared and transient")
            forget = spec.get("forget_on", [])
            if not (isinstance(forget, list) and all(isinstance(x, str) and NAME.match(x) for x in forget)):
                p.error(vpath + ("forget_on",), "expected a list of proposition names")
                forget = []
            elif forget and flags["shared"] is not True:
                p.error(vpath + ("forget_on",), "only shared variables are reset by the team")
            estimate = _estimate(p, spec.get("estimate"), classes, kind, vpath + ("estimate",))
            out[name] = Variable(name, tuple(domain), initial, flags["shared"] is True, reset,
                                 flags["transient"] is True, estimate, tuple(forget))
    return out


def _domain(p, value, path):
    """A domain's values: items are names or families ``{for: {...}, value: "p{s}"}``."""
    if not isinstance(value, list):
        return value
    out = []
    for i, item in enumerate(value):
        if isinstance(item, dict) and "for" in item:
            _known_keys(p, item, path + (i,), ("for", "value"))
            out.extend(body.get("value") for _, body, _ in _family(p, None, item, path + (i,), None))
        else:
            out.append(item)
    return out


def _labels(p, value, variables, path) -> list[tuple[str, str]]:
    out: dict[str, str] = {}
    if not isinstance(value, dict):
        p.error(path, "expected a mapping of proposition -> expression")
        return []
    for key, body in value.items():
        for name, spec, lpath in _members(p, _family(p, key, body, path + (key,), variables)):
            if isinstance(spec, dict):
                _known_keys(p, spec, lpath, ("for", "when"))
                spec = spec.get("when")
                lpath = lpath + ("when",)
            if not isinstance(name, str) or not NAME.match(name):
                p.error(lpath, f"proposition {name!r} is not a name", key=True)
                continue
            if name in out:
                p.error(lpath, f"duplicate proposition {name!r}", key=True)
                continue
            if _expression(p, spec, variables, lpath, f"label {name}") is not None:
                out[name] = spec if isinstance(spec, str) else str(spec).lower()
    return list(out.items())


def _skills(p, value, variables, classes, kind, behavior_dirs, path):
    skills: list[Skill] = []
    actions: list[Action] = []
    names: set[str] = set()
    library = _library(p, behavior_dirs, path)
    for skill, body in _mapping(p, value, path, "skill -> {behavior, actions}").items():
        spath = path + (skill,)
        if not isinstance(body, dict):
            p.error(spath, "expected a mapping with behavior and actions")
            continue
        _known_keys(p, body, spath, ("behavior", "preemptible", "actions"))
        preemptible = body.get("preemptible", True)
        if not isinstance(preemptible, bool):
            p.error(spath + ("preemptible",), "expected true or false")
        behavior = body.get("behavior")
        info = None
        if not isinstance(behavior, str):
            p.error(spath + ("behavior",), "expected the name of the behaviour this skill runs")
        elif library is not None:
            if behavior not in library.names():
                p.error(spath + ("behavior",), f"unknown behaviour {behavior!r}")
            else:
                info = (set(library.outcomes(behavior)), dict(library.parameters(behavior)))
        mine = []
        for key, abody in _mapping(p, body.get("actions"), spath + ("actions",), "action -> {...}").items():
            for name, spec, apath in _members(p, _family(p, key, abody, spath + ("actions", key), variables)):
                action = _action(p, str(name), skill, behavior, spec, variables, classes, kind, info, apath,
                                 preemptible is not False)
                if action is None:
                    continue
                if action.name in names:
                    p.error(apath, f"duplicate action {action.name!r}", key=True)
                    continue
                names.add(action.name)
                mine.append(action)
        actions.extend(mine)
        skills.append(Skill(str(skill), str(behavior), tuple(a.name for a in mine)))
    return skills, actions


def _library(p, behavior_dirs, path):
    try:
        from skillweave.behaviors.library import BehaviorLibrary
    except ImportError:
        p.error(path, "cannot check the skills' behaviours: the behaviour library is missing")
        return None
    try:
        return BehaviorLibrary(search_dirs=tuple(behavior_dirs))
    except UserFileError as e:
        p.extend(e.problems)
        return None


def _action(p, name, skill, behavior, spec, variables, classes, kind, info, path,
            preemptible=True) -> Action | None:
    if not NAME.match(name):
        p.error(path, f"action name {name!r} is not a name", key=True)
        return None
    if not isinstance(spec, dict):
        p.error(path, "expected a mapping with params, precondition, duration and effects")
        return None
    errors = len(p)
    _known_keys(p, spec, path, ("for", "params", "precondition", "duration", "effects"))
    params = spec.get("params", {})
    if not isinstance(params, dict):
        p.error(path + ("params",), "expected a mapping of behaviour parameter -> value")
        params = {}
    if info is not None:
        outcomes, parameters = info
        for key, value in params.items():
            if key not in parameters:
                p.error(path + ("params", key), f"behaviour {behavior!r} has no parameter {key!r}", key=True)
            elif (message := check_value(value, parameters[key][0])) is not None:
                p.error(path + ("params", key), f"behaviour parameter {key!r}: {message}")
        for key, (_, default) in parameters.items():
            if key not in params and default is REQUIRED:
                p.error(path + ("params",), f"behaviour {behavior!r} needs parameter {key!r}")
    precondition = spec.get("precondition")
    if precondition is not None:
        _expression(p, precondition, variables, path + ("precondition",), "precondition")
        precondition = precondition if isinstance(precondition, str) else str(precondition).lower()
    duration = _duration(p, spec.get("duration"), variables, classes, kind, path + ("duration",))
    effects = _effects(p, spec.get("effects"), variables, info, path + ("effects",))
    if len(p) > errors:
        return None
    return Action(name, str(skill), str(behavior), tuple(sorted(params.items())), precondition,
                  effects, duration, preemptible)


def _duration(p, value, variables, classes, kind, path) -> Duration:
    if isinstance(value, list) and value:  # terms that add up
        terms = [_duration(p, v, variables, classes, kind, path + (i,)) for i, v in enumerate(value)]
        return Duration(terms[0].value, terms[0].function, terms[0].args, tuple(terms[1:]))
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        if not math.isfinite(value) or value <= 0:
            p.error(path, "a duration must be a positive number of seconds")
        return Duration(value=float(value))
    if not isinstance(value, dict):
        p.error(path, "expected seconds, {of: role.method, args: {...}}, or a list of them (added up)")
        return Duration(value=1.0)
    _known_keys(p, value, path, ("of", "args"))
    of = value.get("of")
    args = value.get("args", {})
    if not isinstance(args, dict) or not all(isinstance(v, str) for v in args.values()):
        p.error(path + ("args",), "expected a mapping of argument -> variable name or value")
        args = {}
    if not isinstance(of, str) or of.count(".") != 1:
        p.error(path + ("of",), "expected role.method, e.g. base.travel_time")
        return Duration(value=1.0)
    role, method = of.split(".")
    if classes == "missing":
        p.error(path + ("of",), f"cannot check component role {role!r} of {kind!r}: "
                "robots.component_classes is missing")
    elif classes is not None:
        if role not in classes:
            p.error(path + ("of",), f"robot kind {kind!r} has no component {role!r}; "
                    f"roles: {', '.join(sorted(classes)) or 'none'}")
        else:
            cls = classes[role]
            if method not in getattr(cls, "DURATIONS", ()):
                p.error(path + ("of",), f"{cls.__name__}.{method} is not a duration function; "
                        f"available: {', '.join(getattr(cls, 'DURATIONS', ())) or 'none'}")
            else:
                try:
                    sig = inspect.signature(getattr(cls, method))
                    sig.bind(None, **args)
                except TypeError as e:
                    p.error(path + ("args",), f"arguments do not fit {cls.__name__}.{method}: {e}")
                except ValueError:
                    pass
    return Duration(function=of, args=tuple(sorted(args.items())))


def _effects(p, value, variables, info, path) -> tuple[Effect, ...]:
    if not isinstance(value, list) or not value:
        p.error(path, "expected a list of effects [{p, outcome, set}]")
        return ()
    out = []
    seen = set()
    total = 0.0
    for i, spec in enumerate(value):
        epath = path + (i,)
        if not isinstance(spec, dict):
            p.error(epath, "expected a mapping {p, outcome, set}")
            continue
        _known_keys(p, spec, epath, ("p", "outcome", "set"))
        prob = spec.get("p")
        if not isinstance(prob, (int, float)) or isinstance(prob, bool) or not 0 < prob <= 1:
            p.error(epath + ("p",), "expected a probability in (0, 1]")
            prob = 0.0
        total += prob
        outcome = spec.get("outcome")
        if not isinstance(outcome, str):
            p.error(epath + ("outcome",), "expected the behaviour outcome this effect stands for")
            continue
        if outcome in seen:
            p.error(epath + ("outcome",), f"outcome {outcome!r} has two effects")
        seen.add(outcome)
        if info is not None and outcome not in info[0]:
            p.error(epath + ("outcome",), f"the behaviour has no outcome {outcome!r}; "
                    f"outcomes: {', '.join(sorted(info[0]))}")
        assign = spec.get("set", {})
        if not isinstance(assign, dict):
            p.error(epath + ("set",), "expected a mapping of variable -> value")
            assign = {}
        if assign and outcome == FAILED:
            p.error(epath + ("set",), "a failed outcome leaves the state unchanged; remove set")
        for var, val in assign.items():  # keys may be expanded family names: locate the mapping
            if var not in variables:
                p.error(epath + ("set",), f"unknown variable {var!r}{suggest(var, variables)}")
            elif val not in variables[var].domain:
                p.error(epath + ("set",), f"{var}: {val!r} is not in the domain {list(variables[var].domain)}")
        out.append(Effect(float(prob), outcome, tuple(sorted((str(k), str(v)) for k, v in assign.items()))))
    if value and abs(total - 1.0) > PROBABILITY_TOLERANCE:
        p.error(path, f"effect probabilities sum to {total:.6g}, not 1")
    return tuple(out)
