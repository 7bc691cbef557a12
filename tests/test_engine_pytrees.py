"""The py_trees adapter: tree status becomes an outcome, blackboard keys map to userdata."""

import py_trees
import pytest
from py_trees.common import Access, Status

from engine_helpers import make_runner, run_to_end
from skillweave.behaviors.containers import Concurrency, StateMachine
from skillweave.clock import SimClock
from skillweave.events import read_jsonl, JsonlSink
from skillweave.states.base import ParameterError
from skillweave.states.pytrees import NamedTree, PyTreeState, register_tree
from skillweave.userfiles import UserFileError


class Countdown(py_trees.behaviour.Behaviour):
    """RUNNING for ``n`` ticks (from the blackboard), then SUCCESS or FAILURE by ``fail``."""

    def __init__(self, namespace):
        super().__init__("countdown")
        self.board = self.attach_blackboard_client(namespace=namespace)
        self.board.register_key("n", access=Access.READ)
        self.board.register_key("fail", access=Access.READ)
        self.board.register_key("result", access=Access.WRITE)
        self.terminated = []

    def initialise(self):
        self.left = self.board.n

    def update(self):
        self.left -= 1
        if self.left > 0:
            return Status.RUNNING
        self.board.result = f"counted {self.board.n}"
        return Status.FAILURE if self.board.fail else Status.SUCCESS

    def terminate(self, new_status):
        self.terminated.append(new_status)


def countdown_tree(namespace):
    return py_trees.composites.Sequence("seq", memory=True, children=[Countdown(namespace)])


register_tree("test.countdown")(countdown_tree)


def machine(n_key="n"):
    sm = StateMachine(["ok", "bad"], initial="tree", input_keys=["n", "fail"], output_keys=["res"])
    sm.add("tree", NamedTree("test.countdown", inputs={"n": "n", "fail": "fail"}, outputs={"res": "result"}),
           {"succeeded": "ok", "failed": "bad"})
    return sm


@pytest.mark.parametrize("fail, outcome", [(False, "ok"), (True, "bad")])
def test_tree_status_maps_to_outcomes_and_blackboard_to_userdata(fail, outcome):
    runner, clock, events = make_runner(machine(), name="pt")
    runner.start({"n": 4, "fail": fail})
    assert run_to_end(runner, clock) == outcome
    assert runner.userdata["res"] == "counted 4"
    exited = [e for e in events if e.kind == "state.exited" and e.path == "/pt/tree"]
    assert exited[0].time == pytest.approx(0.3)  # four ticks at 10 Hz


def test_two_robots_trees_do_not_share_a_blackboard():
    clock = SimClock()
    pairs = []
    for robot, n in (("r1", 2), ("r2", 6)):
        runner, _, _ = make_runner(machine(), name="pt", robot=robot, clock=clock)
        runner.start({"n": n, "fail": False})
        pairs.append(runner)
    while not all(r.done for r in pairs):
        for r in pairs:
            r.tick()
        clock.advance(0.1)
    assert [r.userdata["res"] for r in pairs] == ["counted 2", "counted 6"]
    assert py_trees.blackboard.Blackboard.storage.keys().isdisjoint(
        {"/r1/pt/tree/n", "/r2/pt/tree/n"})  # cleaned up on stop


def test_preempting_the_adapter_stops_a_running_tree():
    trees = []

    def factory(namespace):
        trees.append(countdown_tree(namespace))
        return trees[-1]

    c = Concurrency(["done"], [("done", "any", {"short": "succeeded"})], input_keys=["n", "m", "fail"])
    c.add("short", PyTreeState(factory, inputs={"n": "n", "fail": "fail"}))
    c.add("long", PyTreeState(factory, inputs={"m": "n", "fail": "fail"}))
    runner, clock, _ = make_runner(c, name="c")
    runner.start({"n": 2, "m": 100, "fail": False})
    assert run_to_end(runner, clock) == "done"
    assert trees[1].children[0].terminated[-1] == Status.INVALID


def test_unknown_tree_is_a_parameter_error():
    with pytest.raises(ParameterError, match="unknown tree 'nope'"):
        NamedTree("nope")


def test_runner_events_survive_a_jsonl_sink(tmp_path):
    runner, clock, events = make_runner(machine(), name="pt")
    with JsonlSink(tmp_path / "log.jsonl", fsync=False) as sink:
        runner.events.subscribe(sink)
        runner.start({"n": 2, "fail": False})
        run_to_end(runner, clock)
    back = list(read_jsonl(tmp_path / "log.jsonl"))
    assert [(e.kind, e.path, e.data) for e in back] == [(e.kind, e.path, e.data) for e in events]


def test_a_behaviour_file_names_a_registered_tree(tmp_path):
    from skillweave.behaviors.library import load_behavior

    path = tmp_path / "counted.yaml"
    path.write_text(
        "behavior:\n"
        "  userdata: {n: 3, fail: false}\n"
        "  output_keys: [res]\n"
        "  outcomes: [ok, bad]\n"
        "  initial: tree\n"
        "  states:\n"
        "    tree:\n"
        "      type: pytrees.tree\n"
        "      parameters: {tree: test.countdown, inputs: {n: n, fail: fail}, outputs: {res: result}}\n"
        "      transitions: {succeeded: ok, failed: bad}\n")
    runner, clock, _ = make_runner(load_behavior(path), name="counted")
    runner.start()
    assert run_to_end(runner, clock) == "ok" and runner.userdata == {"res": "counted 3"}
    path.write_text(path.read_text().replace("test.countdown", "test.nothing"))
    with pytest.raises(UserFileError) as err:
        load_behavior(path)
    assert "behavior.states.tree.parameters.tree: unknown tree 'test.nothing'" in str(err.value)
