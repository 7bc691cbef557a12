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

import copy
import inspect
import itertools
import math
import os
import re
from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

from skillweave.behaviors.library import BehaviorLibrary
from skillweave.behaviors.reading import parameter_mistakes
from skillweave.policy.model import Action, Duration, Effect, Variable
from skillweave.robots import ROLES, Role, check_settings, component_schema
from skillweave.states.base import check_value
from skillweave.states.expressions import ExpressionError, compile_expression
from skillweave.userfiles import Document, Problem, Problems, UserFileError, load, suggest

if TYPE_CHECKING:
    from skillweave.policy.mdp import SkillMDP

NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
PLACEHOLDER = re.compile(r"\{(\w*(?:\.value)?)\}")
QUOTED = re.compile(r"""'((?:[^'\\]|\\.)*)'|"((?:[^"\\]|\\.)*)\"""")
FAILED = "failed"
PROBABILITY_TOLERANCE = 1e-6


def _names_at(value) -> list[tuple]:
    """The key paths (below ``value``, in the file's order) of every ``$name`` it holds:
    one loop over the whole file with no call or path built per container."""
    if not isinstance(value, (dict, list)):
        return [()] if isinstance(value, str) and value.startswith("$") else []
    found, keys = [], []
    entries = [iter(value.items() if isinstance(value, dict) else enumerate(value))]
    while entries:
        for k, v in entries[-1]:
            if type(v) is str:
                if v[:1] == "$":
                    found.append((*keys, k))
            elif (type(v) is dict or type(v) is list) and v:
                keys.append(k)
                entries.append(iter(v.items() if type(v) is dict else enumerate(v)))
                break
        else:
            entries.pop()
            if keys:
                keys.pop()
    return found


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
    reader = RobotFileReader(load(path), behavior_dirs, world)
    model = reader.read()
    reader.problems.raise_if_any()
    return model


def validate_document(doc: Document, behavior_dirs: Sequence[str] = (),
                      world: WorldNames | None = None) -> list[Problem]:
    """All problems of a robot file read for ``world`` (on its own: :data:`STAND_IN`)."""
    reader = RobotFileReader(doc, behavior_dirs, world)
    reader.check()
    return reader.problems.items


class _Problems(Problems):
    """Problems without repeats: a family's mistake is reported once, at the template, by
    its first member; later members add only mistakes at places the first had none."""

    def __init__(self, doc):
        super().__init__(doc)
        self.repeat = False  # checking a family's second or later member
        self.spots: set = set()
        self.seen: set = set()  # items[:counted], so that a repeat is found in a set, not a scan
        self.counted = 0

    def error(self, path, message, key=False, at=None) -> None:
        problem, items = self.located(path, message, key, at), self.items
        if len(items) > self.counted:
            self.seen.update(items[self.counted:])  # items added by extend()
        spot = (problem.line, problem.col, problem.path)
        if problem not in self.seen and not (self.repeat and spot in self.spots):
            items.append(problem)
            self.seen.add(problem)
        self.counted = len(items)
        self.spots.add(spot)


class RobotFileReader:
    """Reads one robot file for one world: what every section's check shares (the problems
    found so far, the variables read, the kind's component roles, the behaviour library)
    lives here rather than in each helper's parameters."""

    def __init__(self, doc: Document, behavior_dirs: Sequence[str] = (), world: WorldNames | None = None):
        self.doc = doc
        self.behavior_dirs = tuple(behavior_dirs)
        self.world = world
        self.p = _Problems(doc)
        self.kind: str | None = None
        self.roles: dict[str, Role] | None = None  # None: the kind is unknown, nothing to check
        self.variables: dict[str, Variable] = {}
        self.broken: set[str] = set()  # variables reported as invalid: their uses say nothing more
        self.shapes: dict[str, frozenset] = {}  # an expression's text, quoted values as '' -> its names
        self.close: dict = {}  # a name that is no variable -> the suggestion for it

    @property
    def problems(self) -> Problems:
        return self.p

    def read(self) -> RobotModel | None:
        """The model of the file, or None when it has problems (then see ``problems``)."""
        parts = self.check()
        return None if parts is None else self.model(parts)

    def model(self, parts: tuple) -> RobotModel:
        """The model of the parts that ``check`` gave: a file checked once is not checked
        again to be built (a scenario checks its robot files before it builds them)."""
        # the MDP's module compiles models with numpy and scipy, which checking a file
        # (``validate``) does not need and would wait for at start-up
        from skillweave.policy.mdp import SkillMDP

        description, components, labels, skills, actions = parts
        mdp = SkillMDP(tuple(self.variables.values()), tuple(labels), tuple(actions))
        return RobotModel(self.doc.file, self.kind, description, components, mdp, tuple(skills))

    def check(self) -> tuple | None:
        """Every problem of the file; the parts of its model when there is none."""
        p, doc = self.p, self.doc
        root = doc.data.get("robot") if isinstance(doc.data, dict) else None
        if not isinstance(root, dict):
            p.error(("robot",), "expected a mapping with kind, variables, labels and skills")
            return None
        root = self.world_lists(root, (self.world or STAND_IN).lists(), ("robot",))
        for key in doc.data:
            if key != "robot":
                p.error((key,), f"unknown top-level key {key!r} (a robot file holds only 'robot')", key=True)
        base = ("robot",)
        p.unknown_keys(root, base, ("kind", "description", "components", "variables", "labels", "skills"))
        kind = root.get("kind")
        if not isinstance(kind, str) or not kind:
            p.error(base + ("kind",), "kind: expected the robot kind, e.g. tiago_base")
        elif kind not in ROLES:
            p.error(base + ("kind",), f"unknown robot kind {kind!r}")
        else:
            self.kind, self.roles = kind, dict(ROLES[kind])
        description = root.get("description", "")
        if not isinstance(description, str):
            p.error(base + ("description",), "expected text")
        components = self.components(root.get("components", {}), base + ("components",))
        self.variables = self.read_variables(root.get("variables"), base + ("variables",))
        labels = self.labels(root.get("labels", {}), base + ("labels",))
        skills, actions = self.skills(root.get("skills"), base + ("skills",))
        if self.world is not None:
            self.check_regions(root, actions, base)
        if p:
            return None
        return description, components, labels, skills, actions

    # -- helpers ------------------------------------------------------------------------

    def world_lists(self, value, lists: dict, path):
        """``value`` with every ``$name`` replaced by that list of the world: the containers
        on the way to one are copied, all others (most) are the document's own."""
        holding = {path + where[:i] for where in _names_at(value) for i in range(len(where) + 1)}
        return self._replace_names(value, lists, path, holding) if holding else value

    def _replace_names(self, value, lists: dict, path, holding: set):
        """``world_lists`` below ``path``, which is or holds a ``$name`` (one of ``holding``)."""
        if isinstance(value, str):
            name = value[1:]
            if name not in lists:
                self.p.error(path, f"unknown world list {value!r}{suggest(value, ['$' + k for k in lists])}; "
                             f"known: {', '.join('$' + k for k in lists)}")
                return value
            found = lists[name]
            return _WorldMap(found) if isinstance(found, dict) else _WorldList(found)
        out = type(value)(value)
        for k, v in value.items() if isinstance(value, dict) else enumerate(value):
            if path + (k,) in holding:
                out[k] = self._replace_names(v, lists, path + (k,), holding)
        return out

    def check_regions(self, root: dict, actions, base) -> None:
        """Every region the file names must be a region of the scenario's map."""
        regions = set(self.world.regions)
        known = ", ".join(self.world.regions)
        reported = set()  # a value reported in a domain is not reported again in each use
        for key, body in (root.get("variables") or {}).items():
            if not isinstance(body, dict) or not str(body.get("estimate", "")).endswith(".region"):
                continue
            for name, var in self.variables.items():
                if var.estimate == body["estimate"]:
                    for value in var.domain:
                        if value not in regions:
                            reported.add(value)
                            self.p.error(base + ("variables", key, "domain"),
                                         f"{name}: {value!r} is not a region of the map (regions: {known})")
        quiet = copy.copy(self)  # lists the actions' members again: their mistakes are reported already
        quiet.p = _Problems(None)
        for key, skill in (root.get("skills") or {}).items():
            for akey, abody in ((skill or {}).get("actions") or {}).items() if isinstance(skill, dict) else ():
                names = {a.name: a for a in actions if a.skill == str(key)}
                for name, _, apath in quiet.family(akey, abody, base + ("skills", key, "actions", akey), True):
                    action = names.get(str(name))
                    for param, value in (action.params if action else ()):
                        if param in REGION_PARAMS and isinstance(value, str) and value not in regions | reported:
                            self.p.error(apath + ("params", param),
                                         f"{param} {value!r} is not a region of the map (regions: {known})")

    def mapping(self, value, path, what) -> dict:
        if value is None:
            self.p.error(path, f"missing: expected a mapping of {what}")
            return {}
        if not isinstance(value, dict):
            self.p.error(path, f"expected a mapping of {what}")
            return {}
        return value

    def substitute(self, value, params: dict, path):
        """``value`` with ``{name}`` replaced by the family parameters, recursively."""
        if isinstance(value, str):
            def repl(m):
                if m.group(1) not in params:
                    known = ", ".join(k for k in params if "." not in k) or "none"
                    self.p.error(path, f"unknown family parameter {{{m.group(1)}}} (parameters: {known})")
                    return m.group(0)
                return str(params[m.group(1)])
            return PLACEHOLDER.sub(repl, value)
        if isinstance(value, dict):
            return {self.substitute(k, params, path + (k,)) if isinstance(k, str) else k:
                    self.substitute(v, params, path + (k,)) for k, v in value.items()}
        if isinstance(value, list):
            return [self.substitute(v, params, path + (i,)) for i, v in enumerate(value)]
        return value

    def members(self, members):
        """A family's members, with ``p.repeat`` set from the second on."""
        for i, member in enumerate(members):
            self.p.repeat = i > 0
            yield member
        self.p.repeat = False

    def family(self, key, value, path, over_variables: bool):
        """The members of an entry: [(name, body, path)]; a plain entry is its own member.
        ``over_variables``: ``for: {p: var}`` may name a variable (its domain)."""
        p = self.p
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
            if isinstance(values, str) and over_variables and not values.startswith("$"):
                if values in self.broken:
                    return []
                if values not in self.variables:
                    p.error(fpath + (param,), f"unknown variable {values!r}{self.close_variable(values)} "
                            "(expected a list or a variable name)")
                    return []
                values = list(self.variables[values].domain)
            if isinstance(values, _WorldMap):
                axes.append((param, list(values.items())))
                continue
            if isinstance(values, _WorldList) and all(isinstance(v, str) for v in values):
                axes.append((param, values))
                continue
            if not isinstance(values, list) or not values or \
                    not all(isinstance(v, (str, int)) and not isinstance(v, bool) for v in values):
                p.error(fpath + (param,), "expected a non-empty list of names"
                        + (" or a variable name" if over_variables else ""))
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
            name = self.substitute(key, params, path) if isinstance(key, str) else key
            members.append((name, self.substitute(body, params, path), path))
        return members

    def expression(self, text, path, what) -> bool:
        """Check a precondition or label: that it parses, its names and its quoted values."""
        p, variables = self.p, self.variables
        if not isinstance(text, (str, bool)):
            p.error(path, f"{what}: expected an expression (text)")
            return False
        try:
            names, literals = self.parse(text)
        except ExpressionError as e:
            p.error(path, f"{what}: {e}")
            return False
        unknown = sorted(names - set(variables))
        for name in (n for n in unknown if n not in self.broken):
            p.error(path, f"{what}: unknown variable {name!r}{self.close_variable(name)}")
        if unknown or not literals:
            return True
        values = {v for name in names for v in variables[name].domain}
        for literal in literals:
            if literal not in values:
                p.error(path, f"{what}: {literal!r} is not a value of "
                        + (", ".join(sorted(names)) or "any variable it mentions"))
        return True

    def parse(self, text) -> tuple[frozenset, list]:
        """The names an expression reads and its quoted values as written; its ExpressionError
        if it does not parse. Texts that differ only in quoted values (``loc != 'R1'``, a
        family's members or a long list of actions) parse alike: one parse per shape."""
        if not isinstance(text, str):
            return compile_expression(text).names, []
        literals, pieces, end = [], [], 0
        for m in QUOTED.finditer(text):
            pieces.append(text[end:m.start()])
            literals.append(m.group(1) if m.group(1) is not None else m.group(2))
            end = m.end()
        pieces.append(text[end:])
        if any("'" in piece or '"' in piece for piece in pieces):  # a quote left open
            return compile_expression(text).names, literals
        shape = "''".join(pieces)
        names = self.shapes.get(shape)
        if names is None:
            try:
                names = self.shapes[shape] = compile_expression(shape).names
            except ExpressionError:  # the text's own error, at its own offset
                names = compile_expression(text).names
        return names, literals

    def close_variable(self, name) -> str:
        """``suggest(name, variables)``, once per name: a big file repeats its mistakes."""
        if name not in self.close:
            self.close[name] = suggest(name, self.variables)
        return self.close[name]

    def role(self, role: str, path) -> Role | None:
        """The kind's component ``role``, or None (reported unless the kind is unknown)."""
        if self.roles is None:
            return None
        if role not in self.roles:
            self.p.error(path, f"robot kind {self.kind!r} has no component {role!r}; "
                         f"roles: {', '.join(sorted(self.roles)) or 'none'}")
            return None
        return self.roles[role]

    # -- sections -----------------------------------------------------------------------

    def components(self, value, path) -> dict:
        p = self.p
        if value is None:
            return {}
        if not isinstance(value, dict):
            p.error(path, "expected a mapping of component settings")
            return {}
        if self.kind is None or not value:
            return dict(value)
        schema = component_schema(self.kind)
        for key_path, message in check_settings(self.kind, value):  # types and ranges, the arm's reach
            if len(key_path) == 1 and key_path[0] not in schema:
                p.error(path + tuple(key_path), f"unknown component setting {key_path[0]!r}"
                        f"{suggest(key_path[0], schema)}; known: {', '.join(sorted(schema))}", key=True)
            else:
                p.error(path + tuple(key_path), check_value(value.get(key_path[0]), schema[key_path[0]][0])
                        or message if key_path[0] in schema else message)
        return dict(value)

    def estimate(self, value, path) -> str | None:
        """``role.attribute`` of a component whose reading gives the variable's value."""
        if value is None:
            return None
        if not isinstance(value, str) or value.count(".") != 1:
            self.p.error(path, "expected role.attribute, e.g. base.region")
            return None
        role, attribute = value.split(".")
        found = self.role(role, path)
        if found is not None and attribute not in found.readings:
            self.p.error(path, f"{found.cls} has no attribute {attribute!r}")
        return value

    def read_variables(self, value, path) -> dict[str, Variable]:
        p = self.p
        out: dict[str, Variable] = {}
        for key, body in self.mapping(value, path, "variable -> {domain, initial}").items():
            for name, spec, vpath in self.members(self.family(key, body, path + (key,), False)):
                if not isinstance(name, str) or not NAME.match(name):
                    p.error(vpath, f"variable name {name!r} is not a name", key=True)
                    continue
                if name in out:
                    p.error(vpath, f"duplicate variable {name!r}", key=True)
                    continue
                if not isinstance(spec, dict):
                    p.error(vpath, "expected a mapping with domain and initial")
                    continue
                p.unknown_keys(spec, vpath, ("for", "domain", "initial", "shared", "reset", "forget_on",
                                             "transient", "estimate"))
                domain = self.domain(spec.get("domain"), vpath + ("domain",))
                if not isinstance(domain, list) or not domain or not all(isinstance(v, str) for v in domain):
                    if not (isinstance(domain, str) and domain.startswith("$")):  # else: reported as unknown
                        p.error(vpath + ("domain",), "expected a non-empty list of value names (quote numbers)")
                    self.broken.add(name)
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
                estimate = self.estimate(spec.get("estimate"), vpath + ("estimate",))
                out[name] = Variable(name, tuple(domain), initial, flags["shared"] is True, reset,
                                     flags["transient"] is True, estimate, tuple(forget))
        return out

    def domain(self, value, path):
        """A domain's values: items are names or families ``{for: {...}, value: "p{s}"}``."""
        if not isinstance(value, list):
            return value
        out = []
        for i, item in enumerate(value):
            if isinstance(item, dict) and "for" in item:
                self.p.unknown_keys(item, path + (i,), ("for", "value"))
                out.extend(body.get("value") for _, body, _ in self.family(None, item, path + (i,), False))
            else:
                out.append(item)
        return out

    def labels(self, value, path) -> list[tuple[str, str]]:
        p = self.p
        out: dict[str, str] = {}
        if not isinstance(value, dict):
            p.error(path, "expected a mapping of proposition -> expression")
            return []
        for key, body in value.items():
            for name, spec, lpath in self.members(self.family(key, body, path + (key,), True)):
                if isinstance(spec, dict):
                    p.unknown_keys(spec, lpath, ("for", "when"))
                    spec = spec.get("when")
                    lpath = lpath + ("when",)
                if not isinstance(name, str) or not NAME.match(name):
                    p.error(lpath, f"proposition {name!r} is not a name", key=True)
                    continue
                if name in out:
                    p.error(lpath, f"duplicate proposition {name!r}", key=True)
                    continue
                if self.expression(spec, lpath, f"label {name}"):
                    out[name] = spec if isinstance(spec, str) else str(spec).lower()
        return list(out.items())

    def skills(self, value, path):
        p = self.p
        skills: list[Skill] = []
        actions: list[Action] = []
        names: set[str] = set()
        try:
            library = BehaviorLibrary(search_dirs=self.behavior_dirs)
        except UserFileError as e:
            p.extend(e.problems)
            library = None
        for skill, body in self.mapping(value, path, "skill -> {behavior, actions}").items():
            spath = path + (skill,)
            if not isinstance(body, dict):
                p.error(spath, "expected a mapping with behavior and actions")
                continue
            p.unknown_keys(body, spath, ("behavior", "preemptible", "actions"))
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
                    info = _Behavior(behavior, set(library.outcomes(behavior)), dict(library.parameters(behavior)))
            mine = []
            for key, abody in self.mapping(body.get("actions"), spath + ("actions",), "action -> {...}").items():
                for name, spec, apath in self.members(self.family(key, abody, spath + ("actions", key), True)):
                    action = self.action(str(name), str(skill), str(behavior), spec, info, apath,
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

    def action(self, name: str, skill: str, behavior: str, spec, info: "_Behavior | None", path,
               preemptible: bool) -> Action | None:
        p = self.p
        if not NAME.match(name):
            p.error(path, f"action name {name!r} is not a name", key=True)
            return None
        if not isinstance(spec, dict):
            p.error(path, "expected a mapping with params, precondition, duration and effects")
            return None
        errors = len(p)
        p.unknown_keys(spec, path, ("for", "params", "precondition", "duration", "effects"))
        params = spec.get("params", {})
        if not isinstance(params, dict):
            p.error(path + ("params",), "expected a mapping of behaviour parameter -> value")
            params = {}
        if info is not None:
            for kind, key, message in parameter_mistakes(info.parameters, params):
                if kind == "unknown":
                    p.error(path + ("params", key), f"behaviour {behavior!r} has no parameter {key!r}", key=True)
                elif kind == "value":
                    p.error(path + ("params", key), f"behaviour parameter {key!r}: {message}")
                else:
                    p.error(path + ("params",), f"behaviour {behavior!r} needs parameter {key!r}")
        precondition = spec.get("precondition")
        if precondition is not None:
            self.expression(precondition, path + ("precondition",), "precondition")
            precondition = precondition if isinstance(precondition, str) else str(precondition).lower()
        duration = self.duration(spec.get("duration"), path + ("duration",))
        effects = self.effects(spec.get("effects"), info, path + ("effects",))
        if len(p) > errors:
            return None
        return Action(name, skill, behavior, tuple(sorted(params.items())), precondition,
                      effects, duration, preemptible)

    def duration(self, value, path) -> Duration:
        p = self.p
        if isinstance(value, list) and value:  # terms that add up
            terms = [self.duration(v, path + (i,)) for i, v in enumerate(value)]
            return Duration(terms[0].value, terms[0].function, terms[0].args, tuple(terms[1:]))
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            if not math.isfinite(value) or value <= 0:
                p.error(path, "a duration must be a positive number of seconds")
            return Duration(value=float(value))
        if not isinstance(value, dict):
            p.error(path, "expected seconds, {of: role.method, args: {...}}, or a list of them (added up)")
            return Duration(value=1.0)
        p.unknown_keys(value, path, ("of", "args"))
        of = value.get("of")
        args = value.get("args", {})
        if not isinstance(args, dict) or not all(isinstance(v, str) for v in args.values()):
            p.error(path + ("args",), "expected a mapping of argument -> variable name or value")
            args = {}
        if not isinstance(of, str) or of.count(".") != 1:
            p.error(path + ("of",), "expected role.method, e.g. base.travel_time")
            return Duration(value=1.0)
        role, method = of.split(".")
        found = self.role(role, path + ("of",))
        if found is not None:
            if method not in found.durations:
                p.error(path + ("of",), f"{found.cls}.{method} is not a duration function; "
                        f"available: {', '.join(found.durations) or 'none'}")
            else:
                try:
                    _signature(found.durations[method]).bind(None, **args)
                except TypeError as e:
                    p.error(path + ("args",), f"arguments do not fit {found.cls}.{method}: {e}")
        return Duration(function=of, args=tuple(sorted(args.items())))

    def effects(self, value, info: "_Behavior | None", path) -> tuple[Effect, ...]:
        """An action's effects; none when they have a mistake (the action is not built then)."""
        p, variables = self.p, self.variables
        if not isinstance(value, list) or not value:
            p.error(path, "expected a list of effects [{p, outcome, set}]")
            return ()
        out = []
        seen = set()
        total = 0.0
        errors = len(p)
        for i, spec in enumerate(value):
            epath = path + (i,)
            if not isinstance(spec, dict):
                p.error(epath, "expected a mapping {p, outcome, set}")
                continue
            p.unknown_keys(spec, epath, ("p", "outcome", "set"))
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
            if info is not None and outcome not in info.outcomes:
                p.error(epath + ("outcome",), f"the behaviour has no outcome {outcome!r}; "
                        f"outcomes: {', '.join(sorted(info.outcomes))}")
            assign = spec.get("set", {})
            if not isinstance(assign, dict):
                p.error(epath + ("set",), "expected a mapping of variable -> value")
                assign = {}
            if assign and outcome == FAILED:
                p.error(epath + ("set",), "a failed outcome leaves the state unchanged; remove set")
            for var, val in assign.items():  # keys may be expanded family names: locate the mapping
                if var not in variables:
                    p.error(epath + ("set",), f"unknown variable {var!r}{self.close_variable(var)}")
                elif val not in variables[var].domain:
                    p.error(epath + ("set",), f"{var}: {val!r} is not in the domain {list(variables[var].domain)}")
            out.append((prob, outcome, assign))
        if value and abs(total - 1.0) > PROBABILITY_TOLERANCE:
            p.error(path, f"effect probabilities sum to {total:.6g}, not 1")
        if len(p) > errors:  # the action is not built: its effects are not either
            return ()
        return tuple(Effect(float(prob), outcome, tuple(sorted((str(k), str(v)) for k, v in assign.items())))
                     for prob, outcome, assign in out)


@dataclass(frozen=True)
class _Behavior:
    """What an action checks of the behaviour its skill runs."""

    name: str
    outcomes: set
    parameters: dict


def _signature(arguments: tuple[str, ...]) -> inspect.Signature:
    """The signature of a duration method (``self`` first) from the names ``robots.ROLES`` declares."""
    return inspect.Signature([inspect.Parameter(name, inspect.Parameter.POSITIONAL_OR_KEYWORD)
                              for name in ("self",) + arguments])
