"""Running recovery test cases (``skillweave test``, the pytest plugin) and reporting them.

Every case runs on a simulated clock of its own, with seeded randomness, so a case
gives the same events every time. A failed expectation is reported at its own place in
the test file, with what was expected, what happened and the events that led there.
"""

from __future__ import annotations

import dataclasses
import json
import fnmatch
import math
import os
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any, Callable, Sequence

import numpy as np

from skillweave.behaviors.containers import StateMachine
from skillweave.behaviors.runner import Runner
from skillweave.clock import SimClock
from skillweave.durable import atomic_write
from skillweave.events import (AUCTION_AWARD, Event, EventBus, KNOWLEDGE_OBSERVED, OPTION_FAILED, OPTION_FINISHED,
                               OPTION_STARTED)
from skillweave.robots import build_components
from skillweave.states.base import PREEMPTED, State
from skillweave.shell.testcases import (DEFAULT_TIMEOUT, Case, Step, Suite, find, load_case_robot,
                                        load_case_scenario, make_state, parse_condition, read_suite,
                                        steps_of, substitutions)
from skillweave.userfiles import Problem, UserFileError, format_path, load

DT = 0.1          # s of simulated time per step, the runner's 10 Hz
ROBOT = "robot"   # the robot's name in state, behaviour and policy cases
TRACE = 12        # events shown before a contradiction


@dataclass
class Failure:
    """An expectation that did not hold: where it is written, what happened instead."""

    path: tuple
    message: str
    trace: list[Event] = field(default_factory=list)


@dataclass
class Result:
    case: Case
    failures: list[Failure]
    events: list[Event]
    simulated: float
    wall: float

    @property
    def passed(self) -> bool:
        return not self.failures

    def failure_lines(self) -> list[str]:
        """``file:line:col: key.path: message``, then the events that led there, indented."""
        doc = self.case.suite.doc
        lines, shown = [], None
        for f in self.failures:
            line, col = doc.where(f.path)
            lines.append(str(Problem(doc.file, line, col, format_path(f.path), f.message)))
            if f.trace and f.trace == shown:
                lines.append("    (the same events as above)")
            else:
                lines.extend("    " + describe(e) for e in f.trace)
            shown = f.trace
        return lines

    def summary(self) -> str:
        c = self.case
        return (f"{'ok  ' if self.passed else 'FAIL'} {c.suite.file}:{c.line}: {c.suite.name}: {c.name} "
                f"[{c.level}, {self.simulated:.1f} s simulated, {self.wall * 1000:.0f} ms]")


@dataclass
class Observed:
    """What a run gave: the values the expectations are about, and every event."""

    values: dict
    events: list[Event]
    end: float   # simulated time at which the subject ended (or the run stopped)


def describe(e: Event) -> str:
    data = " ".join(f"{k}={_short(v)}" for k, v in sorted(e.data.items()))
    return " ".join(x for x in (f"t={e.time:.1f}", e.source, e.kind, e.path, data) if x)[:160]


def _short(v) -> str:
    text = ",".join(map(str, v)) if isinstance(v, (list, tuple)) else str(v)
    return text if len(text) <= 40 else text[:37] + "..."


# -- scripted stand-ins ------------------------------------------------------------------

class Scripted(State):
    """Stands in for a state or a whole behaviour: its n-th entry ends with the n-th step
    of the script (the last step repeats) once the step's delay has passed."""

    def __init__(self, outcomes, input_keys, output_keys, steps: Sequence[Step],
                 delay: Callable[[Step], float] = lambda step: step.after or 0.0,
                 on_end: Callable[[Step], None] | None = None):
        self.outcomes = tuple(o for o in outcomes if o != PREEMPTED)
        self.input_keys, self.output_keys = tuple(input_keys), tuple(output_keys)
        self.steps, self.delay, self.on_end = list(steps), delay, on_end
        self.entries = 0
        self._step = self.steps[0]
        self._until = 0.0

    def on_enter(self, userdata) -> None:
        self._step = self.steps[min(self.entries, len(self.steps) - 1)]
        self.entries += 1
        self._until = self.context.clock.now() + self.delay(self._step)

    def execute(self, userdata) -> str | None:
        if self.context.clock.now() < self._until - 1e-9:
            return None
        for key, value in self._step.userdata:
            userdata[key] = value
        if self.on_end is not None:
            self.on_end(self._step)
        return self._step.outcome


class ScriptedSkills:
    """A behaviour library for the policy executor whose behaviours follow the case's
    script, per MDP action: an unscripted action ends with its most likely success."""

    def __init__(self, library, mdp, script: dict, sensors: dict, executor_state: Callable[[], int]):
        self._machine = StateMachine
        self.library, self.mdp, self.sensors, self._state = library, mdp, sensors, executor_state
        self._scripts: dict[str, list[Step]] = {}
        self._runs: dict[str, int] = {}
        for a in mdp.actions:
            pattern = next((p for p in script if fnmatch.fnmatchcase(a.name, p)), None)
            if pattern is not None:
                self._scripts[a.name] = steps_of(script[pattern])
            else:
                likely = max((e for e in a.effects if e.assign), key=lambda e: e.probability,
                             default=a.effects[0])
                self._scripts[a.name] = [Step(likely.outcome)]

    def instantiate(self, name: str, params: dict) -> State:
        action = next(a for a in self.mdp.actions if a.behavior == name and a.parameters == dict(params))
        index = self.mdp.action_index(action.name)
        n = self._runs.get(action.name, 0)
        self._runs[action.name] = n + 1
        steps = self._scripts[action.name]
        step = steps[min(n, len(steps) - 1)]
        for sensor in self.sensors.values():   # a reading lasts until the next skill starts
            for attr in vars(sensor):
                setattr(sensor, attr, None)
        duration = step.after if step.after is not None else self.mdp.duration(self._state(), index)
        root = self._machine(self.library.outcomes(name), initial="scripted")
        root.name = root.behavior_name = name
        root.add("scripted", Scripted(self.library.outcomes(name), (), (), [step],
                                      delay=lambda s: duration, on_end=self._sense))
        return root

    def _sense(self, step: Step) -> None:
        for name, value in step.sense:
            role, attr = self.mdp.variables[name].estimate.split(".")
            setattr(self.sensors[role], attr, value)


# -- the levels ------------------------------------------------------------------------

def _recorder():
    clock, bus, events = SimClock(), EventBus(), []
    bus.subscribe(events.append)
    return clock, bus, events


def _world(case: Case, config: dict, bus, clock):
    # each level of case imports what runs it when one runs: the world (pybullet), the
    # planner (scipy) and the team's simulation take most of a second between them
    from skillweave.robots.world import DEFAULT_MAP, World, resolve_map

    folder = os.path.dirname(os.path.abspath(case.suite.file))
    return World(resolve_map(config.get("map", DEFAULT_MAP), folder), seed=case.seed, config=config,
                 events=bus, clock=clock)


def _on_components(case: Case, root, userdata: dict) -> Observed:
    """Run a state machine on the case's components (if any) until it ends or times out."""
    clock, bus, events = _recorder()
    world, resources = None, {}
    kind = case.data.get("kind")
    if kind is not None:
        world = _world(case, case.data.get("world", {}), bus, clock)
        resources = build_components(kind, ROBOT, world, case.data.get("components", {}))
        for fault, times in case.data.get("faults", {}).items():
            world.faults.force(ROBOT, fault, times)
    try:
        runner = Runner(root, clock, bus, resources, robot=ROBOT, rate=1 / DT,
                        rng=np.random.default_rng(case.seed))
        runner.start(userdata)
        timeout = float(case.data.get("timeout", DEFAULT_TIMEOUT))
        while not runner.done and clock.now() < timeout - 1e-9:
            clock.advance(DT)
            if world is not None:
                world.step(DT)
            runner.tick()
    finally:
        if world is not None:
            world.close()
    values = {"outcome": runner.outcome, "userdata": dict(runner.userdata)}
    return Observed(values, events, clock.now())


def _run_state(case: Case) -> Observed:
    state = make_state(case)
    root = StateMachine(state.outcomes, initial="state", input_keys=state.input_keys,
                        output_keys=state.output_keys)
    root.name = case.data["state"].replace(".", "_")
    root.add("state", state)
    return _on_components(case, root, dict(case.data.get("userdata", {})))


def _run_behavior(case: Case) -> Observed:
    root = case.suite.library.instantiate(case.data["behavior"], case.data.get("parameters", {}))
    patterns = case.data.get("substitute", {})
    chosen, _ = substitutions(root, patterns)
    for rel, (pattern, container, state) in chosen.items():
        container.replace(state.name, Scripted(state.outcomes, state.input_keys, state.output_keys,
                                               steps_of(patterns[pattern])))
    return _on_components(case, root, dict(case.data.get("userdata", {})))


def _compiled(case: Case):
    """The robot's compiled skill MDP; the components only give it its durations (the
    behaviours are scripted), so cases on the same robot, start and world share it."""
    spec = case.data
    key = json.dumps([spec["robot"], spec.get("scenario"), spec.get("components"), spec.get("start"), spec.get("world"),
                      case.seed], sort_keys=True)
    if key not in case.suite.models:
        robot = load_case_robot(case)
        world = _world(case, spec.get("world", {}), None, None)
        try:
            resources = build_components(robot.kind, ROBOT, world, {**robot.components,
                                                                    **spec.get("components", {})})
            case.suite.models[key] = robot.mdp.compile(resources, initial=spec.get("start"))
        finally:
            world.close()
    return case.suite.models[key]


def _run_policy(case: Case) -> Observed:
    from skillweave.policy.executor import ExecutorSettings, PolicyExecutor  # (see _world)
    from skillweave.policy.planner import plan

    clock, bus, events = _recorder()
    mdp = _compiled(case)
    sensors: dict[str, SimpleNamespace] = {}
    for v in mdp.variables.values():
        if v.estimate:
            role, attr = v.estimate.split(".")
            setattr(sensors.setdefault(role, SimpleNamespace()), attr, None)
    holder: list = []
    skills = ScriptedSkills(case.suite.library, mdp, case.data.get("script", {}),
                            sensors, lambda: holder[0].state)
    executor = PolicyExecutor(mdp, skills, sensors, clock, bus, ROBOT,
                              ExecutorSettings(retries=case.data.get("retries", 2)),
                              rng=np.random.default_rng(case.seed))
    holder.append(executor)
    option_spec = case.data["option"]
    goal = parse_condition(option_spec["goal"])
    constraint = parse_condition(option_spec.get("constraint", "true"))
    option = plan(mdp, mdp.initial, goal, constraint)
    values: dict[str, Any] = {"status": "no option", "state": mdp.state(mdp.initial)}
    if option is None:
        return Observed(values, events, 0.0)
    name = "reach " + option_spec["goal"]
    emit = lambda kind, **data: bus.emit(Event(clock.now(), kind, ROBOT, "", data))
    results: list = []
    emit(OPTION_STARTED, option=name, success_probability=option.success_probability,
         expected_duration=option.expected_duration)
    executor.start(option, results.append)
    observations = sorted(case.data.get("observe", []), key=lambda o: o["at"])
    timeout = float(case.data.get("timeout", DEFAULT_TIMEOUT))
    while executor.busy and clock.now() < timeout - 1e-9:
        clock.advance(DT)
        while observations and observations[0]["at"] <= clock.now() + 1e-9:
            seen = observations.pop(0)["values"]
            for variable, value in seen.items():
                emit(KNOWLEDGE_OBSERVED, variable=variable, value=value)
            executor.observe(seen)
        executor.tick()
    if results:
        r = results[0]
        emit(OPTION_FINISHED, option=name, status=r.status, reason=r.reason)
        if r.status == "failed":
            emit(OPTION_FAILED, option=name, reason=r.reason)
        values = {"status": r.status, "state": mdp.state(r.state)}
    else:
        values = {"status": None, "state": mdp.state(executor.state)}
    return Observed(values, events, clock.now())


def _run_team(case: Case) -> Observed:
    from skillweave.coordinator.feasibility import TaskInfeasible  # (see _world)
    from skillweave.shell.simulation import Run, check_trace

    scenario = load_case_scenario(case)
    without = set(case.data.get("without", []))
    world = {**scenario.world, **case.data.get("world", {})}
    if "faults" in case.data:
        faults = {**world.get("faults", {}), **case.data["faults"]}
        faults["robots"] = {**world.get("faults", {}).get("robots", {}),
                            **case.data["faults"].get("robots", {})}
        world["faults"] = faults
    scenario = dataclasses.replace(scenario, world=world, run={**scenario.run, **case.data.get("run", {})},
                                   team=[m for m in scenario.team if m.name not in without])
    seed = int(case.data.get("seed", scenario.run["seed"]))
    run = Run(scenario, seed, case.suite.behavior_dirs)
    events: list[Event] = []
    run.events.subscribe(events.append)
    try:
        run.team.start()
        for _ in range(int(round(float(case.data["duration"]) / run.tick))):
            run.step()
    except TaskInfeasible as e:   # refused before anything ran
        return Observed({"infeasible": True, "refused": str(e).replace("\n", "; ")}, events, 0.0)
    finally:
        run.cache.close()
        run.world.close()
    verdict = check_trace(run.task, events)
    values = {"task_holds": verdict["holds"], "iterations": verdict["accepting_visits"],
              "violated_at": verdict.get("violated_at"), "infeasible": False}
    return Observed(values, events, run.clock.now())


RUNNERS = {"state": _run_state, "behavior": _run_behavior, "policy": _run_policy, "team": _run_team}


# -- expectations ----------------------------------------------------------------------

def _interesting(case: Case, e: Event) -> bool:
    if case.level == "team":
        return e.kind.startswith(("option.", "executor.", "world.fault", "iteration.", "state.re")) \
            or e.kind in ("auction.award", "progress.changed")
    return not e.kind.startswith(("log", "operator."))


def _before(case: Case, events: list[Event], upto: int | None = None, start: int = 0) -> list[Event]:
    chosen = [e for e in events[start:upto] if _interesting(case, e)]
    return chosen[-TRACE:]


def _relative(path: str) -> str:
    parts = path.split("/", 2)
    return parts[2] if len(parts) == 3 else ""


def _same(want, got) -> bool:
    """``want`` as a test file writes it: a glob for strings, ``{between: [lo, hi]}``."""
    if isinstance(want, dict) and set(want) == {"between"}:
        lo, hi = want["between"]
        return _number(got) and lo <= got <= hi
    if isinstance(want, str):
        return isinstance(got, str) and fnmatch.fnmatchcase(got, want)
    if _number(want) and _number(got):
        return math.isclose(want, got, rel_tol=1e-9, abs_tol=1e-9)
    if isinstance(want, list) and isinstance(got, (list, tuple)):
        return len(want) == len(got) and all(_same(w, g) for w, g in zip(want, got))
    return want == got


def _number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def matches(pattern, e: Event) -> bool:
    """An event pattern: a kind (glob), or ``{kind, path, source, data key: value}``; a
    ``path`` without a leading ``/`` is relative to the behaviour (``go``, ``*/back_off``)."""
    if isinstance(pattern, str):
        return fnmatch.fnmatchcase(e.kind, pattern)
    for key, want in pattern.items():
        if key == "kind":
            got = e.kind
        elif key == "path":
            got = e.path if str(want).startswith("/") else _relative(e.path)
        elif key == "source":
            got = e.source
        elif key in e.data:
            got = e.data[key]
        else:
            return False
        if not _same(want, got):
            return False
    return True


def _show(pattern) -> str:
    if isinstance(pattern, str):
        return pattern
    return "{" + ", ".join(f"{k}: {v}" for k, v in pattern.items()) + "}"


def check(case: Case, seen: Observed) -> list[Failure]:
    """Every expectation of the case that the run contradicts."""
    expect, events, failures = case.expect, seen.events, []
    base = ("expect",)

    def fail(key, message, trace=None):
        failures.append(Failure(case.path + base + tuple(key), message,
                                _before(case, events) if trace is None else trace))

    for key in ("outcome", "status", "task_holds", "iterations", "infeasible"):
        if key not in expect:
            continue
        want, got = expect[key], seen.values.get(key)
        if "refused" in seen.values and key != "infeasible":
            fail((key,), f"expected {key} {want!r}; the team refused the task: {seen.values['refused']}")
            continue
        if key == "iterations":
            if got is None or got < want:
                fail((key,), f"expected at least {want} completed task iteration(s), happened {got}")
        elif want != got:
            extra = f" (violated at t={seen.values['violated_at']:.1f})" if seen.values.get("violated_at") else ""
            fail((key,), f"expected {key} {want!r}, happened {got!r}{extra}")
    for key in ("userdata", "state"):
        for name, want in expect.get(key, {}).items():
            got = seen.values.get(key, {}).get(name, "nothing")
            if not _same(want, got):
                fail((key, name), f"expected {key} {name} = {want!r}, happened {got!r}")
    if "within" in expect and seen.end > expect["within"] + 1e-9:
        fail(("within",), f"expected the end within {expect['within']:g} s, happened at {seen.end:.1f} s")
    at, after = 0, "the start"
    for j, pattern in enumerate(expect.get("events", [])):
        hit = next((i for i in range(at, len(events)) if matches(pattern, events[i])), None)
        if hit is None:
            fail(("events", j), f"expected event {_show(pattern)} after {after}; it did not happen "
                 f"(the events since, of {len(events)} in all:)", _before(case, events, start=at))
            break
        at, after = hit + 1, describe(events[hit])
    for j, pattern in enumerate(expect.get("any_order", [])):
        if not any(matches(pattern, e) for e in events):
            fail(("any_order", j), f"expected event {_show(pattern)} at some time; it did not happen")
    for j, pattern in enumerate(expect.get("absent", [])):
        hit = next((i for i, e in enumerate(events) if matches(pattern, e)), None)
        if hit is not None:
            fail(("absent", j), f"expected no event {_show(pattern)}; happened: {describe(events[hit])}",
                 _before(case, events, hit + 1))
    if "reawarded" in expect:
        message = _reawarded(events, float(expect["reawarded"]["within"]), expect["reawarded"].get("from"))
        if message:
            fail(("reawarded",), message)
    return failures


def _reawarded(events: list[Event], within: float, robot: str | None) -> str | None:
    """Some option that failed (on ``robot``, if given) was awarded to another robot within
    ``within`` s: its task item (the pattern of its ``transition``) won by a robot that is
    not the one it failed on. (The failing robot may first try another move of the same
    item: its penalty is for the move that failed.)"""
    failed = [e for e in events if e.kind == OPTION_FAILED and (robot is None or e.source == robot)]
    if not failed:
        return (f"expected an option to fail{' on ' + robot if robot else ''} and be re-awarded to "
                "another robot; no option.failed happened")
    seen = []
    for f in failed:
        started = [e for e in events if e.kind == OPTION_STARTED and e.source == f.source
                   and e.data.get("option") == f.data.get("option") and e.time <= f.time]
        item = _item(started[-1]) if started else None
        nxt = next((e for e in events if e.kind == AUCTION_AWARD and e.time >= f.time
                    and _item(e) == item and e.source != f.source), None)
        if nxt is not None and nxt.time <= f.time + within + 1e-9:
            return None
        seen.append(f"{item} failed on {f.source} at t={f.time:.1f}, "
                    + (f"next won by {nxt.source} at t={nxt.time:.1f}" if nxt else "never won by another robot"))
    return (f"expected a failed option to be awarded to another robot within {within:g} s; "
            + "; ".join(seen[:3]) + (f"; and {len(seen) - 3} more" if len(seen) > 3 else ""))


def _item(e: Event) -> str:
    return str(e.data.get("transition", "")).split(": ")[0]


# -- running ---------------------------------------------------------------------------

def run_case(case: Case) -> Result:
    """Run one case and check its expectations; an error inside the run is a failure too."""
    started = time.perf_counter()
    try:
        seen = RUNNERS[case.level](case)
        failures = check(case, seen)
    except UserFileError as e:
        seen, failures = Observed({}, [], 0.0), [Failure(case.path, str(p)) for p in e.problems]
    except Exception as e:  # the engine refused (an undeclared outcome, a missing input...)
        seen = Observed({}, [], 0.0)
        failures = [Failure(case.path, f"the run stopped with {type(e).__name__}: {e}")]
    return Result(case, failures, seen.events, seen.end, time.perf_counter() - started)


def junit(results: Sequence[Result]) -> str:
    """A JUnit XML report: one testsuite per test file, one testcase per case."""
    root = ET.Element("testsuites", name="skillweave test", tests=str(len(results)),
                      failures=str(sum(not r.passed for r in results)),
                      time=f"{sum(r.wall for r in results):.3f}")
    suites: dict[str, ET.Element] = {}
    for r in results:
        suite = r.case.suite
        node = suites.get(suite.file)
        if node is None:
            mine = [x for x in results if x.case.suite is suite]
            node = suites[suite.file] = ET.SubElement(
                root, "testsuite", name=suite.name, file=suite.file, tests=str(len(mine)),
                failures=str(sum(not x.passed for x in mine)), errors="0", skipped="0",
                time=f"{sum(x.wall for x in mine):.3f}")
        case = ET.SubElement(node, "testcase", classname=suite.name, name=r.case.name,
                             file=suite.file, line=str(r.case.line), time=f"{r.wall:.3f}")
        if not r.passed:
            lines = r.failure_lines()
            failure = ET.SubElement(case, "failure", message=lines[0], type="expectation")
            failure.text = "\n".join(lines)
    ET.indent(root)
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"


def run_paths(paths: Sequence[str], junit_file: str | None = None, behavior_dirs: Sequence[str] = (),
              out: Callable[[str], None] = print) -> int:
    """``skillweave test``: validate every file first, run every case, one line per case;
    0 if all passed, 1 if a file is invalid or a case failed."""
    files, problems = find(paths)
    suites: list[Suite] = []
    for f in files:
        try:
            suite, found = read_suite(load(f), behavior_dirs)
        except UserFileError as e:
            problems.extend(e.problems)
            continue
        problems.extend(found.items)
        suites.append(suite)
    if problems:
        for p in problems:
            out(str(p))
        return 1
    started = time.perf_counter()
    results = []
    for suite in suites:
        for case in suite.cases:
            r = run_case(case)
            results.append(r)
            out(r.summary())
            for line in r.failure_lines():
                out("  " + line)
    failed = sum(not r.passed for r in results)
    out(f"{len(results) - failed} passed, {failed} failed ({len(results)} cases in {len(suites)} file(s), "
        f"{time.perf_counter() - started:.2f} s)")
    if junit_file:
        try:
            atomic_write(junit_file, junit(results))
        except OSError as e:
            out(f"{junit_file}:1:1: (document): cannot write the JUnit report: {e.strerror or e}")
            return 1
    return 1 if failed else 0

