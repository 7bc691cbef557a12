"""Runtime errors the FlexBE way: an exception inside a state is a ``state.error`` event
and that state's ``failed`` outcome, so rung 1 and 2 of the recovery ladder handle it;
``retry: {delay}`` waits on the clock before each attempt."""

import pytest

from engine_helpers import Script, make_runner, run_to_end
from skillweave.behaviors.containers import Concurrency, StateMachine
from skillweave.states.base import State


class Flaky(State):
    """Raises in ``execute`` (or ``on_enter``) for its first ``bad`` entries, then is done."""

    outcomes = ("done", "failed")

    def __init__(self, bad: int, where: str = "execute"):
        self.bad, self.where, self.entries = bad, where, 0

    def on_enter(self, userdata):
        self.entries += 1
        if self.where == "on_enter" and self.entries <= self.bad:
            raise RuntimeError(f"driver lost (entry {self.entries})")

    def execute(self, userdata):
        if self.where == "execute" and self.entries <= self.bad:
            raise ZeroDivisionError("division by zero")
        return "done"


class NoFailure(State):
    outcomes = ("done",)

    def execute(self, userdata):
        raise ValueError("nowhere to go")


def machine(state, retry=None, recovery=None):
    sm = StateMachine(["done", "failed"], initial="s")
    sm.add("s", state, {"done": "done", "failed": "failed"}, retry=retry, recovery=recovery)
    if recovery:
        sm.add(recovery, Flaky(0), {"done": "done", "failed": "failed"})
    return sm


@pytest.mark.parametrize("where", ["execute", "on_enter"])
def test_an_exception_is_a_state_error_and_the_failed_outcome(where):
    runner, clock, events = make_runner(machine(Flaky(5, where)))
    runner.start()
    assert run_to_end(runner, clock) == "failed"
    errors = [e for e in events if e.kind == "state.error"]
    assert [(e.path, e.data["stage"]) for e in errors] == [("/b/s", where)]
    assert errors[0].data["error"] in ("ZeroDivisionError: division by zero", "RuntimeError: driver lost (entry 1)")


@pytest.mark.parametrize("where", ["execute", "on_enter"])
def test_the_recovery_ladder_handles_it(where):
    runner, clock, events = make_runner(machine(Flaky(2, where), retry=(2, ["failed"])))
    runner.start()
    assert run_to_end(runner, clock) == "done"
    assert [e.kind for e in events if e.kind in ("state.error", "state.retry")] == [
        "state.error", "state.retry", "state.error", "state.retry"]
    runner, clock, events = make_runner(machine(Flaky(9, where), retry=(0, ["failed"]), recovery="fix"))
    runner.start()
    assert run_to_end(runner, clock) == "done"
    assert any(e.kind == "state.recovery" for e in events)


def test_a_state_without_a_failed_outcome_lets_the_error_through():
    runner, clock, _ = make_runner(machine(NoFailure()))
    runner.start()
    with pytest.raises(ValueError, match="nowhere to go"):
        run_to_end(runner, clock)


@pytest.mark.parametrize("delay", [0.0, 0.5, 2.0])
def test_retry_waits_its_delay_on_the_clock_before_each_attempt(delay):
    state = Flaky(3)
    runner, clock, events = make_runner(machine(state, retry=(3, ["failed"], delay)))
    runner.start()
    assert run_to_end(runner, clock, dt=0.1) == "done"
    entered = [e.time for e in events if e.kind == "state.entered" and e.path == "/b/s"]
    failed = [e.time for e in events if e.kind == "state.exited" and e.path == "/b/s"][:3]
    assert len(entered) == 4 and state.entries == 4
    for left, again in zip(failed, entered[1:]):
        assert again - left == pytest.approx(max(delay, 0.0), abs=0.1 + 1e-9)


def _enters_and_exits(script, path):
    return script.calls("enter").count(path), script.calls("exit").count(path)


@pytest.mark.parametrize("preempt", ["/b", "/b/s"])
def test_a_retry_waiting_for_its_delay_is_preempted_without_leaving_twice(preempt):
    s = Script()
    sm = StateMachine(["done", "failed"], initial="s")
    sm.add("s", s.state((1, "failed")), {"done": "done", "failed": "failed"}, retry=(3, ["failed"], 5.0))
    runner, clock, events = make_runner(sm)
    runner.start()
    for _ in range(3):  # the first attempt fails at once; its retry waits 5 s
        runner.tick()
        clock.advance(0.1)
    assert [e.kind for e in events if e.kind == "state.retry"] == ["state.retry"]
    runner.preempt(preempt)
    assert run_to_end(runner, clock) == "preempted"
    assert _enters_and_exits(s, "/b/s") == (1, 1)
    assert [e.data["outcome"] for e in events if e.kind == "state.exited" and e.path == "/b/s"] == ["failed"]
    clock.advance(10.0)  # the dropped wait never re-enters it
    assert _enters_and_exits(s, "/b/s") == (1, 1)


def test_a_concurrency_ending_while_a_child_waits_to_retry_leaves_that_child_once():
    s = Script()
    c = Concurrency(["ok"], [("ok", "any", {"a": "done"})])
    c.add("a", s.state((5, "done")))
    c.add("b", s.state((1, "failed")), retry=(3, ["failed"], 5.0))
    runner, clock, events = make_runner(c)
    runner.start()
    assert run_to_end(runner, clock) == "ok"
    assert _enters_and_exits(s, "/b/b") == (1, 1)
    assert _enters_and_exits(s, "/b/a") == (1, 1)
