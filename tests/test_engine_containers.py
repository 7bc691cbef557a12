"""Containers, lifecycle, recovery rungs 1-2, preempt, pause, autonomy, the runner."""

import pytest

from engine_helpers import Script, kinds, make_runner, run_to_end
from skillweave.behaviors.containers import BehaviorError, Concurrency, Priority, StateMachine
from skillweave.behaviors.runner import Runner
from skillweave.clock import SimClock
from skillweave.events import EventBus
from skillweave.states.userdata import UserdataError
from skillweave.states.utility import OperatorInput, SetUserdata, Wait


def test_state_machine_follows_transitions_and_lifecycle_order():
    s = Script()
    sm = StateMachine(["ok", "bad"], initial="a")
    sm.add("a", s.state((2, "done")), {"done": "b", "failed": "bad"})
    sm.add("b", s.state((1, "failed")), {"done": "ok", "failed": "bad"})
    runner, clock, events = make_runner(sm)
    runner.start()
    assert run_to_end(runner, clock) == "bad"
    assert s.log == [("start", "/b/a"), ("start", "/b/b"), ("enter", "/b/a"),
                     ("execute", "/b/a"), ("execute", "/b/a"), ("exit", "/b/a"),
                     ("enter", "/b/b"), ("execute", "/b/b"), ("exit", "/b/b"),
                     ("stop", "/b/a"), ("stop", "/b/b")]
    assert kinds(events) == [
        ("behavior.started", "/b", None), ("state.entered", "/b", None),
        ("state.entered", "/b/a", None), ("state.exited", "/b/a", "done"),
        ("state.entered", "/b/b", None), ("state.exited", "/b/b", "failed"),
        ("state.exited", "/b", "bad"), ("behavior.finished", "/b", "bad")]
    assert all(e.source == "r1" for e in events)


def test_unhandled_outcome_passes_up_when_the_container_declares_it():
    s = Script()
    inner = StateMachine(["done", "failed"], initial="x", scoped=False)
    inner.add("x", s.state((1, "failed")), {"done": "done"})
    outer = StateMachine(["done", "failed"], initial="inner")
    outer.add("inner", inner, {"done": "done"})
    runner, clock, _ = make_runner(outer)
    runner.start()
    assert run_to_end(runner, clock) == "failed"


def test_undeclared_outcome_is_an_engine_error_naming_the_state():
    s = Script()
    sm = StateMachine(["done"], initial="x")
    sm.add("x", s.state((1, "boom"), outcomes=("done",)), {"done": "done"})
    runner, clock, _ = make_runner(sm)
    runner.start()
    with pytest.raises(BehaviorError, match="/b/x.*'boom'"):
        run_to_end(runner, clock)


def test_retry_then_recovery_then_pass_up_with_events():
    s = Script()
    sm = StateMachine(["done", "failed"], initial="work")
    # work fails on its first three entries, then succeeds
    work = s.state((1, "failed"), (1, "failed"), (1, "failed"), (1, "done"))
    sm.add("work", work, {"done": "done"}, retry=(2, ["failed"]), recovery="fix")
    sm.add("fix", s.state((1, "done")), {"done": "work"})
    runner, clock, events = make_runner(sm)
    runner.start()
    assert run_to_end(runner, clock) == "done"
    assert [(e.kind, e.data.get("attempt")) for e in events if e.kind in ("state.retry", "state.recovery")] == [
        ("state.retry", 1), ("state.retry", 2), ("state.recovery", None)]
    assert work.entries == 4  # 1 + 2 retries, then again after the recovery


def test_retries_exhausted_without_recovery_pass_the_outcome_up():
    s = Script()
    sm = StateMachine(["done", "failed"], initial="work")
    sm.add("work", s.state((1, "failed")), {"done": "done"}, retry=(3, ["failed"]))
    runner, clock, events = make_runner(sm)
    runner.start()
    assert run_to_end(runner, clock) == "failed"
    assert len([e for e in events if e.kind == "state.retry"]) == 3


def test_concurrency_all_condition_waits_for_every_child():
    s = Script()
    c = Concurrency(["both", "one_failed"], [("one_failed", "any", {"a": "failed", "b": "failed"}),
                                             ("both", "all", {"a": "done", "b": "done"})])
    c.add("a", s.state((3, "done")))
    c.add("b", s.state((1, "done")))
    runner, clock, events = make_runner(c)
    runner.start()
    assert run_to_end(runner, clock) == "both"
    assert s.calls("execute").count("/b/a") == 3 and s.calls("execute").count("/b/b") == 1


def test_concurrency_exits_children_still_running():
    s = Script()
    c = Concurrency(["failed"], [("failed", "any", {"a": "failed"})])
    c.add("a", s.state((2, "failed")))
    c.add("b", s.state((100, "done")))
    runner, clock, events = make_runner(c)
    runner.start()
    assert run_to_end(runner, clock) == "failed"
    assert ("state.exited", "/b/b", "preempted") in kinds(events)
    assert ("exit", "/b/b") in s.log


def test_concurrency_with_no_matching_condition_is_an_error():
    s = Script()
    c = Concurrency(["ok"], [("ok", "all", {"a": "done", "b": "done"})])
    c.add("a", s.state((1, "failed")))
    c.add("b", s.state((1, "done")))
    runner, clock, _ = make_runner(c)
    runner.start()
    with pytest.raises(BehaviorError, match="no condition holds"):
        run_to_end(runner, clock)


def test_priority_pauses_its_concurrent_siblings_while_it_runs():
    s = Script()
    c = Concurrency(["done"], [("done", "all", {"p": "done", "bg": "done"})])
    prio = Priority(["done"], initial="urgent", scoped=False)
    delay = StateMachine(["done"], initial="wait", scoped=False)
    delay.add("wait", s.state((2, "done")), {"done": "prio"})
    delay.add("prio", prio, {"done": "done"})
    prio.add("urgent", s.state((3, "done")), {"done": "done"})
    c.add("p", delay)
    c.add("bg", s.state((8, "done")))
    runner, clock, _ = make_runner(c)
    runner.start()
    ticks = 0
    order = []
    while not runner.done:
        runner.tick()
        clock.advance(0.1)
        ticks += 1
        order.append(tuple(sorted(p for k, p in s.log if k == "execute")))
        s.log[:] = [e for e in s.log if e[0] != "execute"]
    paused = s.calls("pause")
    assert paused == ["/b/bg"] and s.calls("resume") == ["/b/bg"]
    # while the priority ran (3 ticks), the background state was not ticked
    assert order[2:5] == [("/b/p/prio/urgent",)] * 3
    assert ticks == 11  # bg: 2 ticks before, 6 after the 3 ticks of the priority


def test_preempt_at_depth_follows_the_containers_transition():
    s = Script()
    inner = StateMachine(["done"], initial="long", scoped=False)
    inner.add("long", s.state((1000, "done")), {"done": "done"})
    sm = StateMachine(["done", "stopped"], initial="inner")
    sm.add("inner", inner, {"done": "done", "preempted": "after"})
    sm.add("after", s.state((1, "done")), {"done": "stopped"})
    runner, clock, events = make_runner(sm)
    runner.start()
    runner.tick(); clock.advance(0.1)
    runner.preempt("/b/inner/long")
    assert run_to_end(runner, clock) == "stopped"
    assert ("state.exited", "/b/inner/long", "preempted") in kinds(events)
    assert ("state.exited", "/b/inner", "preempted") in kinds(events)


def test_preempt_whole_behaviour_exits_every_active_state_innermost_first():
    s = Script()
    inner = StateMachine(["done"], initial="long", scoped=False)
    inner.add("long", s.state((1000, "done")), {"done": "done"})
    c = Concurrency(["done"], [("done", "all", {"x": "done", "y": "done"})], scoped=False)
    c.add("x", inner)
    c.add("y", s.state((1000, "done")))
    sm = StateMachine(["done"], initial="c")
    sm.add("c", c, {"done": "done"})
    runner, clock, events = make_runner(sm)
    runner.start()
    runner.tick(); clock.advance(0.1)
    assert runner.active_path() == "/b/c/x/long, /b/c/y"
    assert runner.active_paths() == ["/b", "/b/c", "/b/c/x", "/b/c/x/long", "/b/c/y"]
    assert sm["c"] is c
    runner.preempt()
    assert run_to_end(runner, clock) == "preempted"
    exits = [p for k, p, o in kinds(events, "state.exited")]
    assert exits == ["/b/c/x/long", "/b/c/x", "/b/c/y", "/b/c", "/b"]
    assert events[-1].kind == "behavior.finished" and events[-1].data["outcome"] == "preempted"


def test_pause_stops_ticking_and_resume_continues():
    s = Script()
    sm = StateMachine(["done"], initial="a")
    sm.add("a", s.state((3, "done")), {"done": "done"})
    runner, clock, _ = make_runner(sm)
    runner.start()
    runner.tick(); clock.advance(0.1)
    runner.pause()
    for _ in range(5):
        assert runner.tick() is None
        clock.advance(0.1)
    assert s.calls("execute") == ["/b/a"]
    assert s.calls("pause") == ["/b/a"]
    runner.resume()
    assert s.calls("resume") == ["/b/a"]
    assert run_to_end(runner, clock) == "done"
    assert len(s.calls("execute")) == 3


def test_autonomy_transition_waits_for_operator_approval():
    s = Script()
    sm = StateMachine(["done"], initial="a")
    sm.add("a", s.state((1, "done")), {"done": "b"}, autonomy={"done": "high"})
    sm.add("b", s.state((1, "done")), {"done": "done"})
    runner, clock, events = make_runner(sm)
    runner.autonomy = "low"
    runner.start()
    for _ in range(5):
        runner.tick(); clock.advance(0.1)
    assert not runner.done and runner.active_path() == "/b/a"
    assert s.calls("execute") == ["/b/a"]  # the state is not ticked again while it waits
    [approval] = runner.pending_approvals()
    assert (approval.path, approval.outcome, approval.target, approval.required) == ("/b/a", "done", "b", 2)
    requests = [e for e in events if e.kind == "operator.request"]
    assert len(requests) == 1 and requests[0].path == "/b/a"
    runner.approve("/b/a")
    assert run_to_end(runner, clock) == "done"
    assert runner.pending_approvals() == []


def test_raising_autonomy_releases_a_waiting_transition():
    s = Script()
    sm = StateMachine(["done"], initial="a")
    sm.add("a", s.state((1, "done")), {"done": "done"}, autonomy={"done": "full"})
    runner, clock, _ = make_runner(sm)
    runner.autonomy = 2
    runner.start()
    runner.tick(); clock.advance(0.1)
    assert not runner.done
    runner.autonomy = "full"
    assert run_to_end(runner, clock) == "done"
    with pytest.raises(KeyError):
        runner.approve("/b/a")


def test_operator_input_is_given_through_the_runner():
    sm = StateMachine(["done"], initial="ask", output_keys=["answer"])
    sm.add("ask", OperatorInput("which?", "answer", choices=["left", "right"]), {"received": "done"})
    runner, clock, events = make_runner(sm)
    runner.start()
    runner.tick(); clock.advance(0.1)
    [request] = runner.pending_inputs()
    assert request.path == "/b/ask" and request.choices == ("left", "right")
    with pytest.raises(ValueError):
        runner.give_input("/b/ask", "up")
    runner.give_input("/b/ask", "left")
    assert run_to_end(runner, clock) == "done"
    assert runner.userdata == {"answer": "left"}


def test_runner_ticks_at_its_rate_on_the_clock():
    s = Script()
    sm = StateMachine(["done"], initial="a")
    sm.add("a", s.state((1000, "done")), {"done": "done"})
    runner, clock, _ = make_runner(sm, rate=2.0)
    runner.start()
    for _ in range(40):  # 4 s of clock in 0.1 s steps at 2 Hz
        runner.tick()
        clock.advance(0.1)
    assert len(s.calls("execute")) == 8


def test_wait_state_measures_clock_time():
    sm = StateMachine(["done"], initial="w")
    sm.add("w", Wait(1.5), {"done": "done"})
    runner, clock, events = make_runner(sm)
    runner.start()
    run_to_end(runner, clock)
    exited = [e for e in events if e.kind == "state.exited" and e.path == "/b/w"][0]
    assert exited.time == pytest.approx(1.5, abs=0.11)


def test_two_runners_in_one_process_share_nothing_but_the_clock():
    clock = SimClock()
    runners, logs = [], []
    for name, dur in (("r1", 0.5), ("r2", 1.0)):
        sm = StateMachine(["done"], initial="w", output_keys=["who"])
        sm.add("set", SetUserdata({"who": name}), {"done": "done"})
        sm.add("w", Wait(dur), {"done": "set"})
        sm.name = "same"
        bus = EventBus()
        log = []
        bus.subscribe(log.append)
        r = Runner(sm, clock, bus, {"base": name}, robot=name)
        r.autonomy = "full" if name == "r1" else "off"
        r.start()
        runners.append(r)
        logs.append(log)
    while not all(r.done for r in runners):
        for r in runners:
            r.tick()
        clock.advance(0.1)
    assert [r.userdata for r in runners] == [{"who": "r1"}, {"who": "r2"}]
    assert {e.source for e in logs[0]} == {"r1"} and {e.source for e in logs[1]} == {"r2"}
    finished = [[e.time for e in log if e.kind == "behavior.finished"][0] for log in logs]
    assert finished[0] < finished[1]
    assert runners[0].autonomy == 3 and runners[1].autonomy == 0


def test_userdata_is_enforced_per_state_with_remapping():
    s = Script()
    sm = StateMachine(["done"], initial="w", input_keys=["goal"], output_keys=["pose"])
    sm.add("w", s.state((1, "done"), inputs=["target"], outputs=["where"], write={"where": 7}),
           {"done": "done"}, remap={"target": "goal", "where": "pose"})
    runner, clock, _ = make_runner(sm)
    runner.start({"goal": "A1", "other": 1})
    run_to_end(runner, clock)
    assert runner.userdata == {"goal": "A1", "other": 1, "pose": 7}


def test_writing_an_input_only_key_names_state_and_key():
    s = Script()
    sm = StateMachine(["done"], initial="w", input_keys=["goal"])
    sm.add("w", s.state((1, "done"), inputs=["goal"], write={"goal": 1}), {"done": "done"})
    runner, clock, _ = make_runner(sm)
    runner.start({"goal": "A1"})
    with pytest.raises(UserdataError, match=r"/b/w: userdata key 'goal': cannot be written: an input-only key"):
        run_to_end(runner, clock)


def test_missing_behaviour_input_is_reported_at_start():
    sm = StateMachine(["done"], initial="w", input_keys=["goal"])
    sm.add("w", Wait(0), {"done": "done"})
    runner, clock, _ = make_runner(sm)
    with pytest.raises(UserdataError, match="/b: userdata key 'goal'"):
        runner.start({})


def test_preempting_a_state_that_waits_for_approval_withdraws_the_request():
    s = Script()
    sm = StateMachine(["done"], initial="a")
    sm.add("a", s.state((1, "done")), {"done": "done", "preempted": "b"}, autonomy={"done": "full"})
    sm.add("b", s.state((1, "done")), {"done": "done"})
    runner, clock, _ = make_runner(sm)
    runner.autonomy = "off"
    runner.start()
    runner.tick(); clock.advance(0.1)
    assert len(runner.pending_approvals()) == 1
    runner.preempt("/b/a")
    assert run_to_end(runner, clock) == "done"
    assert runner.pending_approvals() == [] and s.calls("enter") == ["/b/a", "/b/b"]


def test_retry_inside_a_concurrency_re_enters_only_that_child():
    s = Script()
    c = Concurrency(["done"], [("done", "all", {"flaky": "done", "steady": "done"})])
    c.add("flaky", s.state((1, "failed"), (1, "done")), retry=(1, ["failed"]))
    c.add("steady", s.state((3, "done")))
    runner, clock, events = make_runner(c)
    runner.start()
    assert run_to_end(runner, clock) == "done"
    assert s.calls("enter") == ["/b/flaky", "/b/steady", "/b/flaky"]
    assert [e.path for e in events if e.kind == "state.retry"] == ["/b/flaky"]


def test_ticks_of_a_waiting_state_emit_nothing():
    sm = StateMachine(["done"], initial="w")
    sm.add("w", Wait(100.0), {"done": "done"})
    runner, clock, events = make_runner(sm)
    runner.start()
    runner.tick(); clock.advance(0.1)
    before = len(events)
    for _ in range(500):
        runner.tick()
        clock.advance(0.1)
    assert len(events) == before


def test_pausing_while_a_priority_holds_a_branch_pauses_and_resumes_it_once():
    s = Script()
    c = Concurrency(["done"], [("done", "all", {"p": "done", "bg": "done"})])
    prio = Priority(["done"], initial="urgent", scoped=False)
    prio.add("urgent", s.state((4, "done")), {"done": "done"})
    c.add("p", prio)
    c.add("bg", s.state((3, "done")))
    runner, clock, _ = make_runner(c)
    runner.start()
    runner.tick(); clock.advance(0.1)
    runner.pause()
    runner.resume()
    assert run_to_end(runner, clock) == "done"
    assert s.calls("pause") == ["/b/bg", "/b/p/urgent"]
    assert s.calls("resume") == ["/b/p/urgent", "/b/bg"]
    assert s.calls("execute").count("/b/bg") == 3


def test_run_sleeps_on_a_wall_clock_between_ticks():
    import time

    from skillweave.clock import WallClock

    sm = StateMachine(["done"], initial="w")
    sm.add("w", Wait(0.05), {"done": "done"})
    sm.name = "b"
    runner = Runner(sm, WallClock(), EventBus(), {}, rate=100.0)
    t0 = time.monotonic()
    assert runner.run_until_done() == "done"
    assert 0.04 <= time.monotonic() - t0 < 1.0


def test_run_on_a_simulated_clock_moves_it_and_times_out_by_preempting():
    s = Script()
    sm = StateMachine(["done"], initial="a")
    sm.add("a", s.state((1000, "done")), {"done": "done"})
    runner, clock, events = make_runner(sm, rate=10.0)
    assert runner.run_until_done(timeout=2.0) is None
    assert runner.outcome == "preempted" and 1.9 <= clock.now() <= 2.1
    assert events[-1].kind == "behavior.finished"


def test_a_machine_wired_to_a_missing_state_is_refused_at_start():
    sm = StateMachine(["done"], initial="a")
    sm.add("a", Wait(0), {"done": "nowhere"})
    runner, clock, _ = make_runner(sm)
    with pytest.raises(BehaviorError, match="/b/a: 'nowhere' is neither a state"):
        runner.start()
