"""The YAML behaviour format: validation, every mistake of a file located
(behaviors/reading.py reads interfaces leniently, behaviors/building.py builds).

A behaviour file has one top-level key, ``behavior:``, holding a state machine whose
states name registered state types (``type: utility.wait``), other behaviours
(``behavior: navigate_to``) or inline containers (``type: concurrency``). Nothing in
a file imports or evaluates code: types are looked up in the registry, expressions
are parsed by :mod:`skillweave.states.expressions`. docs/behaviors.md has the format.
"""

from __future__ import annotations

import itertools
from typing import Any, Mapping

from skillweave.behaviors.building import CONTAINERS, Behaviors
from skillweave.behaviors.containers import AUTONOMY
from skillweave.behaviors.reading import PARAM_TYPES, interface, parameter_mistakes, stem, strings
from skillweave.states.base import PREEMPTED, REQUIRED, ParameterError, check_value, describe_type, registry
from skillweave.userfiles import Document, Problem, Problems, suggest

_SAMPLES = {str: "x", int: 1, float: 1.5, bool: True, list: [], dict: {}}

BEHAVIOR_KEYS = ("name", "description", "parameters", "input_keys", "output_keys",
                 "userdata", "outcomes", "initial", "states")
COMMON_KEYS = ("description", "transitions", "remap", "retry", "recovery", "autonomy")
LEAF_KEYS = ("type", "parameters") + COMMON_KEYS
EMBED_KEYS = ("behavior", "parameters") + COMMON_KEYS
MACHINE_KEYS = ("type", "outcomes", "initial", "states") + COMMON_KEYS
CONCURRENCY_KEYS = ("type", "outcomes", "states", "conditions") + COMMON_KEYS
PARAM_KEYS = ("type", "default", "description")
MAX_COMBINATIONS = 4096


_BOOLEAN_HINT = " (unquoted true and false are booleans: quote the name)"


def _hint(value) -> str:
    """The boolean hint when ``value`` holds a boolean somewhere, as a name YAML misread would."""
    if isinstance(value, bool):
        return _BOOLEAN_HINT
    if isinstance(value, dict):
        return _BOOLEAN_HINT if any(_hint(k) or _hint(v) for k, v in value.items()) else ""
    if isinstance(value, list):
        return _BOOLEAN_HINT if any(_hint(v) for v in value) else ""
    return ""



# -- validation ------------------------------------------------------------------------

def document_problems(doc: Document, library: Behaviors) -> list[Problem]:
    """Every problem of a behaviour document, the behaviours it embeds found in
    ``library``; ``[]`` means it can be built and run."""
    return sorted(_Validator(doc, library).run())


def check_given(doc: Document, params: Mapping[str, Any]) -> list[Problem]:
    """Problems of the parameters given to the behaviour of ``doc`` (unknown, wrong type, missing)."""
    info = interface(doc)
    found = Problems(doc)
    where = ("behavior", "parameters")
    for kind, pname, message in parameter_mistakes(info.parameters, dict(params)):
        if kind == "unknown":
            found.error(where, f"behaviour {info.name!r} has no parameter {pname!r} "
                        f"(its parameters: {', '.join(info.parameters) or 'none'})")
        elif kind == "value":
            found.error(where + (pname,), f"value given for {pname!r}: {message}")
        else:
            found.error(where, f"required parameter {pname!r} of behaviour {info.name!r} not given")
    return found.items


class _Scope:
    """Userdata keys read and written in one behaviour (inline containers share it)."""

    def __init__(self):
        self.reads: dict[str, tuple] = {}
        self.writes: set[str] = set()


class _Validator:
    def __init__(self, doc: Document, library: Behaviors):
        self.doc = doc
        self.library = library
        self.p = Problems(doc)
        self.params: dict[str, Any] = {}
        self.guessed = False  # a required behaviour parameter's stand-in value was used

    def error(self, path, message, key=False):
        self.p.error(path, message, key=key)

    def unknown_keys(self, node: dict, path: tuple, allowed, what: str) -> None:
        self.p.unknown_keys(node, path, allowed, what)

    def run(self) -> list[Problem]:
        data = self.doc.data
        if not isinstance(data, dict) or "behavior" not in data:
            self.error((), "a behaviour file has the top-level key 'behavior'")
            return self.p.items
        self.unknown_keys(data, (), ("behavior",), "a behaviour file")
        b = data["behavior"]
        root = ("behavior",)
        if not isinstance(b, dict):
            self.error(root, "expected a mapping with outcomes, initial and states")
            return self.p.items
        self.unknown_keys(b, root, BEHAVIOR_KEYS, "a behaviour")
        name = b.get("name", stem(self.doc.file))
        if not isinstance(name, str) or not name.replace("_", "a").replace("-", "a").isalnum():
            self.error(root + ("name",), "expected a name of letters, digits, '_' and '-'")
            name = stem(self.doc.file)
        self.name = name
        if "description" in b and not isinstance(b["description"], str):
            self.error(root + ("description",), "expected a string")
        self.check_parameters(b.get("parameters", {}), root + ("parameters",))
        inputs = self.key_list(b, "input_keys", root)
        outputs = self.key_list(b, "output_keys", root)
        scope = _Scope()
        scope.writes |= set(inputs)
        defaults = b.get("userdata", {})
        if not isinstance(defaults, dict):
            self.error(root + ("userdata",), "expected a mapping of userdata keys to initial values")
        else:
            scope.writes |= {str(k) for k in defaults}
        self.check_machine(b, root, scope)
        for i, key in enumerate(outputs):
            if key not in scope.writes:
                self.error(root + ("output_keys", i), f"output key {key!r} is never written by any state")
        for key, where in scope.reads.items():
            if key not in scope.writes:
                self.error(where, f"userdata key {key!r} is read but never written "
                           "(not an input key of the behaviour, not in its userdata, no state outputs it)")
        return self.p.items

    def key_list(self, node: dict, key: str, path: tuple) -> tuple[str, ...]:
        value = node.get(key, [])
        if not isinstance(value, list) or not all(isinstance(v, str) and v.isidentifier() for v in value):
            self.error(path + (key,), "expected a list of userdata key names")
            return strings(value)
        return tuple(value)

    # -- behaviour parameters
    def check_parameters(self, params, path: tuple) -> None:
        if not isinstance(params, dict):
            self.error(path, "expected a mapping of parameter names to {type, default}")
            return
        for pname, spec in params.items():
            ppath = path + (pname,)
            if not isinstance(pname, str) or not pname.isidentifier():
                self.error(ppath, "parameter names are identifiers", key=True)
                continue
            if not isinstance(spec, dict):
                self.error(ppath, "expected a mapping with 'type' and optionally 'default'")
                continue
            self.unknown_keys(spec, ppath, PARAM_KEYS, "a parameter")
            t = spec.get("type")
            if not isinstance(t, str) or t not in PARAM_TYPES:
                self.error(ppath + ("type",), f"unknown parameter type {t!r}; expected one of {', '.join(PARAM_TYPES)}")
                annotation = Any
            else:
                annotation = PARAM_TYPES[t]
            if "default" in spec:
                msg = check_value(spec["default"], annotation)
                if msg:
                    self.error(ppath + ("default",), f"default does not fit type {t}: {msg}")
            self.params[pname] = (annotation, spec.get("default", REQUIRED))

    # -- containers
    def check_machine(self, node: dict, path: tuple, scope: _Scope) -> tuple[str, ...]:
        outcomes = self.outcome_list(node, path)
        states = self.states_of(node, path)
        if states is None:
            return outcomes
        declared = {}
        for sname, spec in states.items():
            declared[sname] = self.check_state(spec, path + ("states", sname), scope, in_concurrency=False)
        initial = node.get("initial")
        if initial is None:
            self.error(path, "missing initial state: add 'initial:' naming one of "
                       + ", ".join(map(str, states)))
        elif not isinstance(initial, str) or initial not in states:
            self.error(path + ("initial",), f"initial state {initial!r} is not one of the states"
                       f"{suggest(str(initial), map(str, states))}")
            initial = None
        graph: dict[str, set[str]] = {s: set() for s in states}
        for sname, spec in states.items():
            if not isinstance(spec, dict) or declared[sname] is None:
                continue
            spath = path + ("states", sname)
            state_outcomes = declared[sname]
            transitions = spec.get("transitions", {})
            retry_on, recovery = self.retry_and_recovery(spec, spath, state_outcomes, states)
            if recovery is not None:
                graph[sname].add(recovery)
            if not isinstance(transitions, dict):
                self.error(spath + ("transitions",), "expected a mapping of outcomes to states or outcomes")
                transitions = {}
            for outcome, target in transitions.items():
                tpath = spath + ("transitions", outcome)
                if not isinstance(outcome, str):
                    self.error(spath + ("transitions",), f"outcome {outcome!r} is not a name" + _hint(outcome))
                    continue
                if outcome not in state_outcomes and outcome != PREEMPTED:
                    self.error(tpath, f"state {sname!r} has no outcome {outcome!r}"
                               f"{suggest(str(outcome), state_outcomes)}; its outcomes are "
                               + ", ".join(state_outcomes), key=True)
                if not isinstance(target, str):
                    self.error(tpath, "expected the name of a state or an outcome of the container" + _hint(target))
                elif target in states:
                    graph[sname].add(target)
                elif target not in outcomes and target != PREEMPTED:
                    self.error(tpath, f"transition to a missing state {target!r}"
                               f"{suggest(target, list(map(str, states)) + list(outcomes))}: "
                               "not a state here nor an outcome of the container")
            for outcome in state_outcomes:
                if outcome in transitions or outcome in outcomes:
                    continue
                if recovery is not None and outcome in retry_on:
                    continue
                self.error(spath + ("transitions",) if "transitions" in spec else spath,
                           f"outcome {outcome!r} of state {sname!r} has no transition "
                           "(and the container has no outcome of that name to pass it up as)")
            self.check_autonomy(spec, spath, state_outcomes)
        if initial is not None:
            seen, todo = {initial}, [initial]
            while todo:
                for nxt in graph[todo.pop()]:
                    if nxt not in seen:
                        seen.add(nxt)
                        todo.append(nxt)
            for sname in states:
                if sname not in seen:
                    self.error(path + ("states", sname), f"state {sname!r} is unreachable from "
                               f"the initial state {initial!r}", key=True)
        return outcomes

    def outcome_list(self, node: dict, path: tuple) -> tuple[str, ...]:
        outcomes = node.get("outcomes")
        if outcomes is None:
            self.error(path, "missing 'outcomes': the list of outcomes this container can end with")
            return ()
        if (not isinstance(outcomes, list) or not outcomes
                or not all(isinstance(o, str) and o.isidentifier() for o in outcomes)):
            self.error(path + ("outcomes",), "expected a non-empty list of outcome names" + _hint(outcomes))
            return strings(outcomes)
        if PREEMPTED in outcomes:
            self.error(path + ("outcomes",), f"'{PREEMPTED}' is implicit; do not declare it")
        return tuple(outcomes)

    def states_of(self, node: dict, path: tuple) -> dict | None:
        states = node.get("states")
        if states is None:
            self.error(path, "missing 'states'")
            return None
        if not isinstance(states, dict) or not states:
            self.error(path + ("states",), "expected a non-empty mapping of state names to states")
            return None
        for sname in states:
            if not isinstance(sname, str) or not sname or "/" in sname:
                self.error(path + ("states",), f"state name {sname!r}: state names are strings without '/'"
                           + _hint(sname))
        return states

    def retry_and_recovery(self, spec: dict, spath: tuple, outcomes, siblings) -> tuple[frozenset, str | None]:
        retry_on: frozenset = frozenset()
        if "retry" in spec:
            retry = spec["retry"]
            if not isinstance(retry, dict):
                self.error(spath + ("retry",), "expected {times: N, on: [outcomes], delay: seconds}")
            else:
                self.unknown_keys(retry, spath + ("retry",), ("times", "on", "delay"), "retry")
                delay = retry.get("delay", 0)
                if not isinstance(delay, (int, float)) or isinstance(delay, bool) or not 0 <= delay < float("inf"):
                    self.error(spath + ("retry", "delay"), "expected seconds to wait before each retry (>= 0)")
                times = retry.get("times")
                if not isinstance(times, int) or isinstance(times, bool) or times < 0:
                    self.error(spath + ("retry", "times"), "expected a whole number of retries >= 0")
                on = retry.get("on")
                if not isinstance(on, list) or not on or not all(isinstance(o, str) for o in on):
                    self.error(spath + ("retry", "on"), "expected a non-empty list of outcomes to retry on")
                else:
                    for i, o in enumerate(on):
                        if o not in outcomes:
                            self.error(spath + ("retry", "on", i), f"retry on {o!r}, which is not an "
                                       f"outcome of this state ({', '.join(outcomes)})")
                    retry_on = frozenset(on)
        recovery = spec.get("recovery")
        if recovery is not None:
            if siblings is None:
                self.error(spath + ("recovery",), "recovery states are for states of a state machine, "
                           "not of a concurrency (use retry, or handle it in the conditions)")
                return retry_on, None
            if not isinstance(recovery, str) or recovery not in siblings:
                self.error(spath + ("recovery",), f"recovery state {recovery!r} is not a state here"
                           f"{suggest(str(recovery), map(str, siblings))}")
                return retry_on, None
            if not retry_on:
                self.error(spath + ("recovery",), "recovery needs 'retry: {times, on}' to say "
                           "which outcomes it handles")
        return retry_on, recovery

    def check_autonomy(self, spec: dict, spath: tuple, outcomes) -> None:
        autonomy = spec.get("autonomy")
        if autonomy is None:
            return
        if not isinstance(autonomy, dict):
            self.error(spath + ("autonomy",), "expected a mapping of outcomes to levels "
                       + ", ".join(AUTONOMY))
            return
        for outcome, level in autonomy.items():
            if outcome not in outcomes:
                self.error(spath + ("autonomy", outcome), f"state has no outcome {outcome!r}", key=True)
            if not (isinstance(level, str) and level in AUTONOMY) and not (isinstance(level, int) and not isinstance(level, bool)
                                              and 0 <= level <= 3):
                self.error(spath + ("autonomy", outcome), f"unknown autonomy level {level!r}; "
                           f"expected one of {', '.join(AUTONOMY)}")

    def check_concurrency(self, node: dict, path: tuple, scope: _Scope) -> tuple[str, ...]:
        outcomes = self.outcome_list(node, path)
        states = self.states_of(node, path)
        if states is None:
            return outcomes
        declared = {}
        for sname, spec in states.items():
            spath = path + ("states", sname)
            declared[sname] = self.check_state(spec, spath, scope, in_concurrency=True)
            if isinstance(spec, dict):
                if "transitions" in spec:
                    self.error(spath + ("transitions",), "states of a concurrency have no transitions; "
                               "the container's conditions decide its outcome", key=True)
                if declared[sname] is not None:
                    self.retry_and_recovery(spec, spath, declared[sname], None)
                    if "autonomy" in spec:
                        self.error(spath + ("autonomy",), "autonomy applies to transitions of a state "
                                   "machine", key=True)
        conditions = node.get("conditions")
        cpath = path + ("conditions",)
        if not isinstance(conditions, list) or not conditions:
            self.error(cpath if conditions is not None else path,
                       "expected 'conditions': a list of {outcome, all|any: {state: outcome}}")
            return outcomes
        parsed = []
        for i, cond in enumerate(conditions):
            ipath = cpath + (i,)
            if not isinstance(cond, dict):
                self.error(ipath, "expected {outcome: X, all: {state: outcome}} or with 'any'")
                continue
            self.unknown_keys(cond, ipath, ("outcome", "all", "any"), "a condition")
            if cond.get("outcome") not in outcomes:
                self.error(ipath + ("outcome",), f"{cond.get('outcome')!r} is not an outcome of the "
                           f"concurrency ({', '.join(outcomes)})")
            modes = [m for m in ("all", "any") if m in cond]
            if len(modes) != 1:
                self.error(ipath, "give exactly one of 'all' or 'any'")
                continue
            when = cond[modes[0]]
            if not isinstance(when, dict) or not when:
                self.error(ipath + (modes[0],), "expected a mapping of states to an outcome or a list of outcomes")
                continue
            ok = True
            wanted = {}
            for sname, outs in when.items():
                wpath = ipath + (modes[0], sname)
                if sname not in states:
                    self.error(wpath, f"no state {sname!r} in this concurrency{suggest(str(sname), map(str, states))}",
                               key=True)
                    ok = False
                    continue
                outs_list = [outs] if isinstance(outs, str) else outs
                if not isinstance(outs_list, list) or not all(isinstance(o, str) for o in outs_list):
                    self.error(wpath, "expected an outcome or a list of outcomes" + _hint(outs))
                    ok = False
                    continue
                own = declared.get(sname)
                for o in outs_list:
                    if own is not None and o not in own and o != PREEMPTED:
                        self.error(wpath, f"state {sname!r} has no outcome {o!r}; its outcomes are {', '.join(own)}")
                        ok = False
                wanted[sname] = frozenset(outs_list)
            if ok:
                parsed.append((modes[0], wanted))
        if len(parsed) == len(conditions) and all(declared.get(s) is not None for s in states):
            self.check_coverage(states, declared, parsed, path)
        return outcomes

    def check_coverage(self, states, declared, conditions, path) -> None:
        names = list(states)
        sizes = 1
        for n in names:
            sizes *= max(1, len(declared[n]))
        if sizes > MAX_COMBINATIONS:
            return
        for combo in itertools.product(*(declared[n] for n in names)):
            results = dict(zip(names, combo))
            if not any((all if mode == "all" else any)(results[s] in w for s, w in wanted.items())
                       for mode, wanted in conditions):
                self.error(path + ("conditions",), "no condition holds when the states end with "
                           + ", ".join(f"{n}={o}" for n, o in results.items()))
                return

    # -- one state
    def check_state(self, spec, spath: tuple, scope: _Scope, in_concurrency: bool) -> tuple[str, ...] | None:
        """Check a state; returns its outcomes (None when they cannot be known)."""
        if not isinstance(spec, dict):
            self.error(spath, "expected a mapping with 'type' or 'behavior'")
            return None
        if ("type" in spec) == ("behavior" in spec):
            self.error(spath, "a state has exactly one of 'type' (a state type or container) "
                       "or 'behavior' (an embedded behaviour)")
            return None
        if "behavior" in spec:
            self.unknown_keys(spec, spath, EMBED_KEYS, "an embedded behaviour")
            return self.check_embedded(spec, spath, scope)
        t = spec["type"]
        if t in ("statemachine", "priority"):
            self.unknown_keys(spec, spath, MACHINE_KEYS, f"a {t}")
            self.no_remap(spec, spath)
            return self.check_machine(spec, spath, scope)
        if t == "concurrency":
            self.unknown_keys(spec, spath, CONCURRENCY_KEYS, "a concurrency")
            self.no_remap(spec, spath)
            return self.check_concurrency(spec, spath, scope)
        self.unknown_keys(spec, spath, LEAF_KEYS, "a state")
        cls = registry.get(t) if isinstance(t, str) else None
        if cls is None:
            self.error(spath + ("type",), f"unknown state type {t!r}"
                       f"{suggest(str(t), list(registry.names()) + list(CONTAINERS))}")
            return None
        values = self.check_arguments(spec, spath, cls.parameters(), f"state type {t!r}")
        instance = None
        if values is not None:
            # With a required behaviour parameter's stand-in value, a complaint of the
            # constructor is not the user's mistake; the class's declarations are used then.
            try:
                instance = cls(**values)
            except ParameterError as e:
                if not self.guessed:
                    self.error(spath + ("parameters", e.parameter), e.message)
            except Exception as e:  # a constructor refusing what the file gave it
                if not self.guessed:
                    self.error(spath + ("parameters",), f"{t}: {e}")
        source = instance if instance is not None else cls
        self.use_keys(spec, spath, scope, tuple(source.input_keys), tuple(source.output_keys))
        if instance is None and values is not None and not self.guessed:
            return None
        return tuple(source.outcomes)

    def no_remap(self, spec, spath) -> None:
        if "remap" in spec:
            self.error(spath + ("remap",), "inline containers share their behaviour's userdata; "
                       "remap the states inside them", key=True)

    def check_embedded(self, spec: dict, spath: tuple, scope: _Scope) -> tuple[str, ...] | None:
        name = spec["behavior"]
        info = self.library.interface(name) if isinstance(name, str) else None
        if info is None:
            self.error(spath + ("behavior",), f"unknown behaviour {name!r}"
                       f"{suggest(str(name), self.library.names())}")
            return None
        self.check_arguments(spec, spath, info.parameters, f"behaviour {name!r}")
        self.use_keys(spec, spath, scope, info.input_keys, info.output_keys)
        cycle = self.library.cycle_from(name, self.name)
        if cycle is not None:
            self.error(spath + ("behavior",), "behaviour embeds itself: " + " -> ".join([self.name, *cycle]))
            return info.outcomes
        own = self.library.problems(name)
        if own:
            self.error(spath + ("behavior",), f"behaviour {name!r} has {len(own)} problem(s) "
                       f"in {info.file}; validate that file")
        return info.outcomes

    def check_arguments(self, spec: dict, spath: tuple, declared: dict, what: str) -> dict | None:
        """Check ``parameters:`` against the declared ones; the values to construct with, or None."""
        given = spec.get("parameters", {})
        ppath = spath + ("parameters",)
        if not isinstance(given, dict):
            self.error(ppath, "expected a mapping of parameter names to values")
            return None
        values: dict[str, Any] = {}
        concrete = True
        self.guessed = False
        for pname, value in given.items():
            if pname not in declared:
                self.error(ppath + (pname,), f"unknown parameter {pname!r} of {what}"
                           f"{suggest(str(pname), declared)}; its parameters are "
                           + (", ".join(declared) or "none"), key=True)
                concrete = False
                continue
            annotation = declared[pname][0]
            resolved = self.resolve(value, ppath + (pname,), annotation)
            if resolved is _UNKNOWN:
                concrete = False
                continue
            msg = check_value(resolved, annotation)
            if msg:
                self.error(ppath + (pname,), f"parameter {pname!r} of {what}: {msg}"
                           + ("" if annotation is bool else _hint(resolved)))
                concrete = False
            values[pname] = resolved
        missing = [p for p, (_, d) in declared.items() if d is REQUIRED and p not in given]
        for pname in missing:
            self.error(ppath if "parameters" in spec else spath,
                       f"missing required parameter {pname!r} of {what}")
        return values if concrete and not missing else None

    def resolve(self, value, vpath: tuple, annotation) -> Any:
        """A ``$name`` reference replaced by the behaviour parameter's default (or its type's sample)."""
        if isinstance(value, str) and value.startswith("$") and not value.startswith("$$"):
            ref = value[1:]
            if ref not in self.params:
                self.error(vpath, f"{value!r} refers to an unknown behaviour parameter"
                           f"{suggest(ref, self.params)}")
                return _UNKNOWN
            ptype, default = self.params[ref]
            sample = default if default is not REQUIRED else _SAMPLES.get(ptype, _UNKNOWN)
            if sample is _UNKNOWN:
                return _UNKNOWN
            if check_value(sample, annotation):
                self.error(vpath, f"behaviour parameter {ref!r} is {describe_type(ptype)}, "
                           f"but this parameter needs {describe_type(annotation)}")
                return _UNKNOWN
            if default is REQUIRED:
                self.guessed = True
            return sample
        if isinstance(value, list):
            items = [self.resolve(v, vpath + (i,), Any) for i, v in enumerate(value)]
            return _UNKNOWN if any(v is _UNKNOWN for v in items) else items
        if isinstance(value, dict):
            items = {k: self.resolve(v, vpath + (k,), Any) for k, v in value.items()}
            return _UNKNOWN if any(v is _UNKNOWN for v in items.values()) else items
        return _unescape(value)

    def use_keys(self, spec: dict, spath: tuple, scope: _Scope, inputs, outputs) -> None:
        remap = spec.get("remap", {})
        if not isinstance(remap, dict) or not all(isinstance(v, str) for v in remap.values()):
            self.error(spath + ("remap",), "expected a mapping of the state's keys to the behaviour's keys")
            remap = {}
        for k in remap:
            if k not in inputs and k not in outputs:
                self.error(spath + ("remap", k), f"remaps {k!r}, which is not a userdata key of this "
                           f"state (its keys: {', '.join(dict.fromkeys([*inputs, *outputs])) or 'none'})",
                           key=True)
        for k in inputs:
            scope.reads.setdefault(remap.get(k, k), spath + (("remap", k) if k in remap else ()))
        for k in outputs:
            scope.writes.add(remap.get(k, k))


class _Unknown:
    pass


_UNKNOWN = _Unknown()


def _unescape(value):
    return value[1:] if isinstance(value, str) and value.startswith("$$") else value

