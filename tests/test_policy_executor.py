"""The executor and the recovery ladder: each injected fault is absorbed at its rung."""

import textwrap
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from skillweave.behaviors.library import BehaviorLibrary
from skillweave.clock import SimClock
from skillweave.events import EventBus
from skillweave.policy.executor import ExecutorSettings, PolicyExecutor
from skillweave.policy.planner import Option, plan
from skillweave.policy.robotfile import load_robot
from skillweave.shell.scenario import load_scenario
from skillweave.states.base import State, register


@register("test_policy.scripted")
class Scripted(State):
    """Takes ``duration`` seconds, then ends with the next outcome scripted for ``key`` in
    the robot's ``script`` resource (a dict of lists; an empty list means ``ok``). Like
    a real base, the ``base`` resource is in ``region`` after ``ok``; ``failed@C`` fails
    with the base left in region C."""

    outcomes = ("ok", "failed", "other")

    def __init__(self, key: str, region: str = "", duration: float = 1.0):
        self.key = key
        self.region = region
        self.duration = duration
        self._until = 0.0

    def on_enter(self, userdata):
        self._until = self.context.clock.now() + self.duration

    def execute(self, userdata):
        if self.context.clock.now() < self._until - 1e-9:
            return None
        script = self.context.resources["script"].setdefault(self.key, [])
        outcome = script.pop(0) if script else "ok"
        outcome, _, region = outcome.partition("@")  # "failed@C": the base ends up at C
        if outcome == "ok":
            region = region or self.region
        if region:
            self.context.resources["base"].region = region
        return outcome


MOVE = """
behavior:
  name: tp_move
  parameters:
    region: {type: str}
    route: {type: str}
  outcomes: [arrived, slipped, failed]
  initial: go
  states:
    go:
      type: test_policy.scripted
      parameters: {key: $route, region: $region}
      retry: {times: 1, on: [failed]}
      recovery: recover
      transitions: {ok: arrived, other: slipped, failed: failed}
    recover:
      type: test_policy.scripted
      parameters: {key: recovery}
      transitions: {ok: arrived, other: failed, failed: failed}
"""

ROBOT = """
robot:
  kind: tiago_base
  variables:
    loc: {domain: [A, B, C, X], initial: A, estimate: base.region}
    door: {domain: [open, closed], initial: open, shared: true}
  labels:
    at_{r}: {for: {r: loc}, when: "loc == '{r}'"}
    door_open: "door == 'open'"
  skills:
    move:
      behavior: tp_move
      actions:
        direct_{t}:
          for: {t: [A, B, C]}
          params: {region: "{t}", route: "direct_{t}"}
          precondition: "loc != '{t}' and door == 'open'"
          duration: 10
          effects:
            - {p: 0.9, outcome: arrived, set: {loc: "{t}"}}
            - {p: 0.1, outcome: failed}
        detour_{t}:
          for: {t: [A, B, C]}
          params: {region: "{t}", route: "detour_{t}"}
          precondition: "loc != '{t}'"
          duration: 30
          effects:
            - {p: 0.85, outcome: arrived, set: {loc: "{t}"}}
            - {p: 0.05, outcome: slipped, set: {loc: X}}
            - {p: 0.1, outcome: failed}
"""

AT_B = ((( ("at_B", True),),),)
SAFE = ((( ("at_X", False),),),)


class FakeBase:
    """Where the robot is, as a component would tell; None: between regions."""

    region = None


class Robot:
    """One robot's executor on a simulated clock, with its events recorded."""

    def __init__(self, tmp_path, script=None, retries=2, robot=ROBOT):
        folder = tmp_path / "behaviors"
        folder.mkdir(exist_ok=True)
        (folder / "tp_move.yaml").write_text(textwrap.dedent(MOVE))
        (tmp_path / "robot.yaml").write_text(robot)
        robot = load_robot(tmp_path / "robot.yaml", behavior_dirs=[str(folder)])
        self.mdp = robot.mdp.compile()
        self.clock = SimClock()
        self.bus = EventBus()
        self.events = []
        self.bus.subscribe(self.events.append)
        self.script = dict(script or {})
        self.base = FakeBase()
        self.executor = PolicyExecutor(self.mdp, BehaviorLibrary([str(folder)]),
                                       {"script": self.script, "base": self.base},
                                       self.clock, self.bus, "r1", ExecutorSettings(retries=retries),
                                       rng=np.random.default_rng(0))
        self.results = []
        self.visited = []
        self.executor.on_state(self.visited.append)

    def run(self, goal=AT_B, constraint=SAFE, limit=2000, start=True):
        if start:
            option = plan(self.mdp, self.executor.state, goal, constraint)
            self.executor.start(option, self.results.append)
        for _ in range(limit):
            if not self.executor.busy:
                break
            self.clock.advance(0.1)
            self.executor.tick()
        return self.results[-1]

    def kinds(self, prefix=("executor.", "state.retry", "state.recovery")):
        def what(e):
            if e.kind == "executor.alternative":
                return f"{e.data['failed']} -> {e.data['action']}"
            return e.data.get("action") or e.data.get("status") or ""
        return [(e.kind, what(e)) for e in self.events if e.kind.startswith(prefix)]

    def loc(self):
        return self.mdp.state(self.executor.state)["loc"]


def test_plain_run_succeeds_and_reports_every_outcome(tmp_path):
    r = Robot(tmp_path)
    result = r.run()
    assert result.status == "succeeded" and r.loc() == "B"
    assert r.kinds() == [("executor.action", "direct_B")]
    assert not any(e.kind.startswith("option.") for e in r.events)  # the task layer emits those
    assert r.visited == [r.executor.state]
    assert any(e.kind == "behavior.finished" and e.data["outcome"] == "arrived" for e in r.events)


def test_rung1_state_fails_once_and_its_own_retry_absorbs_it(tmp_path):
    r = Robot(tmp_path, {"direct_B": ["failed"]})
    assert r.run().status == "succeeded"
    assert r.kinds() == [("executor.action", "direct_B"), ("state.retry", "")]


def test_rung2_behaviour_recovery_branch_absorbs_it(tmp_path):
    r = Robot(tmp_path, {"direct_B": ["failed", "failed"]})
    assert r.run().status == "succeeded"
    assert r.kinds() == [("executor.action", "direct_B"), ("state.retry", ""), ("state.recovery", "")]


def test_rung3_executor_retries_then_takes_the_alternative_action(tmp_path):
    r = Robot(tmp_path, {"direct_B": ["failed"] * 6, "recovery": ["failed"] * 3})
    assert r.run().status == "succeeded"
    kinds = [k for k in r.kinds() if k[0].startswith("executor")]
    assert kinds == [("executor.action", "direct_B"),
                     ("executor.retry", "direct_B"), ("executor.action", "direct_B"),
                     ("executor.retry", "direct_B"), ("executor.action", "direct_B"),
                     # the best remaining way is through C (10 + 10 s), not the 30 s detour
                     ("executor.alternative", "direct_B -> direct_C"), ("executor.action", "direct_C"),
                     ("executor.action", "direct_B")]
    assert r.loc() == "B"
    a, c, b = (r.mdp.index({"loc": x, "door": "open"}) for x in "ACB")
    assert r.visited == [a, a, a, c, b]  # after every skill outcome, failures too


def test_rung4_option_fails_through_and_is_reported_upward(tmp_path):
    always = ["failed"] * 50
    r = Robot(tmp_path, {"direct_B": always, "detour_B": always, "direct_C": always,
                         "detour_C": always, "recovery": always}, retries=1)
    result = r.run()
    assert result.status == "failed"
    assert "no other action can still reach the goal" in result.reason
    alternatives = [e.data["action"] for e in r.events if e.kind == "executor.alternative"]
    assert alternatives[0] == "direct_C"
    assert set(alternatives) <= {"detour_B", "direct_C", "detour_C"}
    assert len(r.results) == 1 and result.state == r.executor.state
    assert r.mdp.state(result.state)["loc"] in ("A", "C")
    assert not r.executor.busy


def test_violation_ends_the_option(tmp_path):
    r = Robot(tmp_path)
    r.executor.observe({"door": "closed"})  # only the detour remains, and it may slip
    r.script["detour_B"] = ["other"]
    result = r.run()
    assert result.status == "violated" and r.loc() == "X"
    assert "at_X" in result.reason


def test_changed_knowledge_is_covered_by_the_policy(tmp_path):
    """The option was solved for every state: what the team learnt meanwhile leads to the
    policy's action there, without planning again."""
    r = Robot(tmp_path)
    option = plan(r.mdp, r.executor.state, AT_B, SAFE)
    r.executor.start(option, r.results.append)
    assert r.executor.action == "direct_B"
    r.executor.observe({"door": "closed"})  # the team learnt the door is shut
    r.script["direct_B"] = ["failed"] * 10  # the running attempt cannot pass it
    r.script["recovery"] = ["failed"]
    result = r.run(start=False)
    assert result.status == "succeeded"
    assert "executor.replan" not in [k[0] for k in r.kinds()]
    actions = [e.data["action"] for e in r.events if e.kind == "executor.action"]
    assert actions[-1] == "detour_B"


def test_stop_preempts_the_behaviour(tmp_path):
    r = Robot(tmp_path)
    r.executor.start(plan(r.mdp, r.executor.state, AT_B, SAFE), r.results.append)
    r.clock.advance(0.1)
    r.executor.tick()
    r.executor.stop()
    result = r.run(start=False)
    assert result.status == "stopped" and r.loc() == "A"
    assert any(e.kind == "behavior.finished" and e.data["outcome"] == "preempted" for e in r.events)


def test_observe_only_shared_variables(tmp_path):
    r = Robot(tmp_path)
    with pytest.raises(KeyError, match="not a shared variable"):
        r.executor.observe({"loc": "B"})
    r.executor.observe({"door": "closed"})
    assert r.mdp.state(r.executor.state)["door"] == "closed"


def test_two_executors_side_by_side_share_nothing(tmp_path):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    a = Robot(tmp_path / "a", {"direct_B": ["failed"] * 6, "recovery": ["failed"] * 3})
    b = Robot(tmp_path / "b")
    a.executor.start(plan(a.mdp, a.executor.state, AT_B, SAFE), a.results.append)
    b.executor.start(plan(b.mdp, b.executor.state, AT_B, SAFE), b.results.append)
    for _ in range(2000):
        for r in (a, b):
            r.clock.advance(0.1)
            r.executor.tick()
        if not a.executor.busy and not b.executor.busy:
            break
    assert a.results[0].status == b.results[0].status == "succeeded"
    assert any(e.kind == "executor.alternative" for e in a.events)
    assert not any(e.kind == "executor.alternative" for e in b.events)


def test_the_state_estimate_overrides_the_model(tmp_path):
    r = Robot(tmp_path)
    r.base.region = "C"  # the model says A; the base stands at C
    option = plan(r.mdp, r.executor.state, AT_B, SAFE)
    r.executor.start(option, r.results.append)
    assert r.loc() == "C" and r.visited == [r.executor.state]
    assert r.run(start=False).status == "succeeded"
    actions = [e.data["action"] for e in r.events if e.kind == "executor.action"]
    assert actions == ["direct_B"] and r.events[0].data["state"] == r.mdp.index({"loc": "C", "door": "open"})


def test_a_failure_that_moved_the_robot_is_decided_afresh(tmp_path):
    # the behaviour fails, but the base got as far as C: no retry from A, go on from C
    r = Robot(tmp_path, {"direct_B": ["failed", "failed@C"], "recovery": ["failed"]})
    assert r.run().status == "succeeded"
    assert r.kinds() == [("executor.action", "direct_B"), ("state.retry", ""), ("state.recovery", ""),
                         ("executor.action", "direct_B")]
    assert r.visited == [r.mdp.index({"loc": x, "door": "open"}) for x in "CB"]


def test_a_skill_that_is_not_preemptible_finishes_before_the_stop(tmp_path):
    text = ROBOT.replace("      behavior: tp_move\n", "      behavior: tp_move\n      preemptible: false\n")
    assert text != ROBOT
    r = Robot(tmp_path, robot=text)
    far = ((( ("at_C", True),),),)
    r.executor.start(plan(r.mdp, r.executor.state, far, SAFE), r.results.append)
    r.clock.advance(0.1)
    r.executor.tick()
    r.executor.stop()
    result = r.run(start=False)
    assert result.status == "succeeded" and r.loc() == "C"  # it arrived, and that was the goal
    assert not any(e.data.get("outcome") == "preempted" for e in r.events)
    # a move that fails while the stop waits: no retry, the option ends as stopped
    (tmp_path / "again").mkdir()
    r2 = Robot(tmp_path / "again", {"direct_B": ["failed", "failed"], "recovery": ["failed"]}, robot=text)
    r2.executor.start(plan(r2.mdp, r2.executor.state, AT_B, SAFE), r2.results.append)
    r2.executor.stop()
    assert r2.executor.busy  # still moving
    assert r2.run(start=False).status == "stopped"
    assert r2.kinds() == [("executor.action", "direct_B"), ("state.retry", ""), ("state.recovery", "")]


def test_tiago_checks_a_station_in_the_simulated_world():
    """End to end: the package's robot file, behaviours and components."""
    import skillweave.robots
    from skillweave.robots import build_components
    from skillweave.robots.world import World

    folder = Path(skillweave.robots.__file__).parent
    bus, clock = EventBus(), SimClock()
    events = []
    bus.subscribe(events.append)
    world = World(str(folder / "maps" / "lab.yaml"), 3, {}, events=bus)
    resources = build_components("tiago_base", "m1", world, {})
    lab = load_scenario(Path(__file__).parents[1] / "scenarios" / "experiment4.yaml").names
    mdp = load_robot(folder / "tiago_base.yaml", world=lab).mdp.compile(resources, {"loc": "home"})
    executor = PolicyExecutor(mdp, BehaviorLibrary(), resources, clock, bus, "m1",
                              rng=np.random.default_rng(0))
    results = []
    executor.start(plan(mdp, mdp.initial, ((( ("A1_unknown", False),),),), ()), results.append)
    for _ in range(3000):
        if not executor.busy:
            break
        clock.advance(0.1)
        world.step(0.1)
        executor.tick()
    assert results[0].status == "succeeded"
    state = mdp.state(executor.state)
    assert state["loc"] == "A1" and state["status_A1"] in ("b", "r")
    assert resources["base"].region == "A1"
    actions = [e.data["action"] for e in events if e.kind == "executor.action"]
    assert actions[0] == "goto_A1" and actions[-1] == "check_A1"


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(script=st.dictionaries(st.sampled_from(["direct_B", "detour_B", "direct_C", "detour_C", "recovery"]),
                              st.lists(st.sampled_from(["ok", "failed", "other", "failed@C"]), max_size=8)),
       retries=st.integers(0, 2))
def test_every_option_ends_and_ends_right(tmp_path_factory, script, retries):
    r = Robot(tmp_path_factory.mktemp("r"), script, retries=retries)
    result = r.run(limit=5000)
    assert not r.executor.busy
    labels = r.mdp.labels(result.state)
    if result.status == "succeeded":
        assert "at_B" in labels
    elif result.status == "violated":
        assert "at_X" in labels
    else:
        assert result.status == "failed" and result.reason
    # no action is retried more often in a row than allowed
    run = 0
    for e in r.events:
        if e.kind == "executor.retry":
            run += 1
            assert run <= retries
        elif e.kind in ("executor.alternative", "executor.replan") or (
                e.kind == "executor.action" and e.data["attempt"] == 1):
            run = 0


def test_a_dead_end_ends_the_option_as_violated_without_replanning(tmp_path):
    """The option was solved for every state: where it has no action (the goal is out
    of reach there), that is one of its priced outcomes, not a failure."""
    r = Robot(tmp_path)
    option = plan(r.mdp, r.executor.state, AT_B, SAFE)
    dead = np.full_like(option.policy, -1)
    r.executor.start(Option(dead, option.expected_duration, option.success_probability,
                            option.outcomes, option.goal, option.constraint, option.start),
                     r.results.append)
    result = r.results[-1]
    assert result.status == "violated" and result.reason.startswith("dead end")
    assert "executor.replan" not in [k[0] for k in r.kinds()]
