"""The monitor without a browser: operator commands through the executor and runner API,
their events and errors, the page's messages, the server's token, `graph` and `spec --dot`."""

import json
import os
import shutil
import subprocess
import urllib.error
import urllib.request

import pytest

from skillweave.shell.cli import main
from skillweave.events import OPERATOR_COMMAND, OPERATOR_REQUEST, STATE_EXITED, STATE_FEEDBACK, Event
from skillweave.shell.monitor.control import Operator
from skillweave.shell.monitor.page import event_text, option_words, patterns
from skillweave.shell.monitor.server import Hub, MonitorServer, parse_address
from skillweave.shell.scenario import load_scenario
from skillweave.shell.simulation import Run

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENARIO = os.path.join(ROOT, "scenarios", "experiment1.yaml")


@pytest.fixture
def team():
    run = Run(load_scenario(SCENARIO), 1)
    seen: list[Event] = []
    run.events.subscribe(seen.append)
    replies: list[dict] = []
    operator = Operator({a.name: a.executor for a in run.agents}, run.events, run.clock, replies.append)
    run.team.start()
    yield run, operator, seen, replies
    run.world.close()


def _steps(run, operator, seconds):
    for _ in range(int(round(seconds / run.tick))):
        run.step()
        operator.apply()


def _commands(seen):
    return [e for e in seen if e.kind == OPERATOR_COMMAND]


def test_bad_commands_get_an_error_and_an_event_never_an_exception(team):
    run, operator, seen, replies = team
    bad = ["{not json", "[1, 2]", json.dumps({"command": "explode", "robot": "M1"}),
           json.dumps({"command": "pause"}), json.dumps({"command": "pause", "robot": "R9"}),
           json.dumps({"command": "approve", "robot": "M1", "path": "/nowhere"}),
           json.dumps({"command": "preempt", "robot": "M1", "path": "/no/such/state"}),
           json.dumps({"command": "autonomy", "robot": "M1", "level": "sometimes"}),
           json.dumps({"command": "resume", "robot": "M1"}),
           json.dumps({"command": "approve", "robot": 5, "path": "/x"})]
    for text in bad:
        operator.submit(text, "page test")
    _steps(run, operator, 0.2)
    assert [r["ok"] for r in replies] == [False] * len(bad)
    assert all(r["error"] for r in replies)
    events = _commands(seen)
    assert len(events) == len(bad)
    assert all(e.data["ok"] is False and e.data["by"] == "page test" for e in events)
    assert "R9" in replies[4]["error"] and "M1" in replies[4]["error"]   # names the robots there are


def test_pause_holds_the_robot_where_it_is_and_resume_drives_on(team):
    run, operator, seen, replies = team
    moving = None
    for _ in range(600):                # find a robot driving
        before = run.world.poses()
        _steps(run, operator, 0.1)
        moving = next((name for name, pose in run.world.poses().items() if pose != before[name]), None)
        if moving:
            break
    assert moving is not None
    operator.submit(json.dumps({"command": "pause", "robot": moving, "operator": "ana"}), "page 1")
    _steps(run, operator, 2.0)       # braking
    held = run.world.poses()[moving]
    _steps(run, operator, 10.0)
    assert run.world.poses()[moving] == held
    operator.submit(json.dumps({"command": "resume", "robot": moving}), "page 1")
    _steps(run, operator, 3.0)
    assert run.world.poses()[moving] != held
    assert [(e.data["command"], e.data["ok"], e.data["by"]) for e in _commands(seen)] == [
        ("pause", True, "ana (page 1)"), ("resume", True, "page 1")]


def test_a_transition_above_the_autonomy_waits_for_approval(team):
    """At autonomy off, arriving needs the operator; a denial drives again, an approval ends it."""
    run, operator, seen, replies = team
    operator.submit(json.dumps({"command": "autonomy", "robot": "M1", "level": "off"}), "page")
    for _ in range(1200):
        _steps(run, operator, 0.1)
        request = next((e for e in seen if e.kind == OPERATOR_REQUEST and e.source == "M1"), None)
        if request is not None:
            break
    assert request is not None and request.data["outcome"] == "arrived"
    path = request.path
    _steps(run, operator, 2.0)
    assert not [e for e in seen if e.kind == STATE_EXITED and e.path == path]   # it waits
    operator.submit(json.dumps({"command": "deny", "robot": "M1", "path": path}), "page")
    _steps(run, operator, 0.5)
    assert [e.data["outcome"] for e in seen if e.kind == STATE_EXITED and e.path == path] == ["arrived"]
    again = [e for e in seen if e.kind == OPERATOR_REQUEST and e.path == path]
    _steps(run, operator, 0.5)
    again = [e for e in seen if e.kind == OPERATOR_REQUEST and e.path == path]
    assert len(again) == 2                      # it ran again and asks again
    operator.submit(json.dumps({"command": "approve", "robot": "M1", "path": path}), "page")
    _steps(run, operator, 0.5)
    exits = [e for e in seen if e.kind == STATE_EXITED and e.source == "M1"]
    assert exits[-1].path == path.rsplit("/", 1)[0] and exits[-1].data["outcome"] == "arrived"
    assert [e.data["ok"] for e in _commands(seen)] == [True, True, True]
    assert any(e.kind == STATE_FEEDBACK and e.source == "M1" for e in seen)


def test_options_in_words_and_progress_pattern_by_pattern():
    assert option_words("reach !A2_ready & at_A2", "deliver(A2, F): (idle,free) -> (met,held)") == \
        "reach: not A2 ready and at A2 — deliver(A2, F) from idle/free to met/held"
    assert option_words("reach a | !b") == "reach: a — or — not b"
    assert patterns("(deliver(A1, F):(idle,free),supplies(A1, s1):(met))") == [
        ["deliver(A1, F)", "idle,free"], ["supplies(A1, s1)", "met"]]
    assert patterns("q3") == [["task", "q3"]]
    started = Event(1.0, "option.started", "M1", "", {"option": "reach x", "transition": ""})
    assert json.loads(event_text(started)) == {**json.loads(started.to_json()), "words": "reach: x"}
    moved = Event(2.0, "progress.changed", "M1", "", {"to": "(p(A1):(met))"})
    assert json.loads(event_text(moved))["patterns"] == [["p(A1)", "met"]]
    entered = Event(3.0, "state.entered", "M1", "/a/b")
    assert event_text(entered) == entered.to_json()      # the log line itself


def test_off_the_loopback_the_page_needs_its_token():
    assert parse_address("8765") == ("127.0.0.1", 8765)
    assert parse_address("0.0.0.0:80") == ("0.0.0.0", 80)
    with pytest.raises(ValueError):
        parse_address("host:port")
    with MonitorServer(Hub(), lambda text, sender: None, port=0, token="s3cret") as server:
        base = f"http://127.0.0.1:{server.port}/"
        with pytest.raises(urllib.error.HTTPError) as refused:
            urllib.request.urlopen(base, timeout=5)
        assert refused.value.code == 403
        assert b"monitor.js" in urllib.request.urlopen(server.url, timeout=5).read()
        assert urllib.request.urlopen(base + "static/monitor.js", timeout=5).status == 200
    assert MonitorServer(Hub(), lambda t, s: None, host="127.0.0.1", port=0).token is None


def test_spec_dot_is_the_graph_alone(capsys):
    assert main(["spec", os.path.join(ROOT, "scenarios", "tasks", "phi4.yaml"), "--automaton", "--dot"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("digraph") and out.rstrip().endswith("}")
    _check_with_graphviz(out)


@pytest.mark.parametrize("name", ["navigate_to", "check_station", "assembly_step"])
def test_graph_draws_a_behaviour(name, capsys):
    assert main(["graph", os.path.join(ROOT, "behaviors", name + ".yaml")]) == 0
    out = capsys.readouterr().out
    assert out.startswith("digraph behavior") and "subgraph cluster_n" in out
    _check_with_graphviz(out)


def test_graph_refuses_what_it_cannot_draw(capsys):
    assert main(["graph", SCENARIO]) == 1
    assert capsys.readouterr().out.startswith(f"{SCENARIO}:1:1:")


def _check_with_graphviz(text: str) -> None:
    if shutil.which("dot") is None:
        return  # .ci/run installs graphviz; the structure checks above still ran
    result = subprocess.run(["dot", "-Tsvg"], input=text, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert "<svg" in result.stdout


def test_the_hub_gathers_frames_and_a_late_page_gets_them_all():
    hub = Hub()
    assert len(hub) == 0 and hub.since(0) == ([], 0)
    hub.put({"t": "hello"})
    line = Event(1.0, "state.entered", "M1", "/a").to_json()
    hub.put_text(line)
    assert len(hub) == 1                         # the frame still gathering counts
    frames, cursor = hub.since(0)
    assert cursor == 1 and [m for f in frames for m in json.loads(f)["m"]] == [{"t": "hello"}, json.loads(line)]
    assert hub.since(cursor) == ([], 1)          # nothing new: no empty frame
    hub.put_text(line)
    later, cursor = hub.since(cursor)
    assert cursor == 2 and len(later) == 1 and json.loads(later[0])["w"] >= json.loads(frames[0])["w"]
    assert hub.since(0) == (frames + later, 2)   # a page that connects late: the whole story


def test_two_monitors_serve_side_by_side():
    """No global state: each server streams its own hub."""
    from websockets.sync.client import connect

    hubs = [Hub(), Hub()]
    for k, hub in enumerate(hubs):
        hub.put({"t": "hello", "mode": "live", "scenario": f"run{k}"})
    with MonitorServer(hubs[0], lambda t, s: None) as a, MonitorServer(hubs[1], lambda t, s: None) as b:
        assert a.port != b.port
        for k, server in enumerate((a, b)):
            with connect(f"ws://127.0.0.1:{server.port}/ws") as ws:
                assert json.loads(ws.recv(timeout=10))[0]["m"][0]["scenario"] == f"run{k}"


def test_run_with_monitor_streams_the_run_and_takes_commands(tmp_path):
    """``run --monitor``: a page connected before the loop sees the run and its command is logged."""
    from websockets.sync.client import connect

    import threading

    from websockets.exceptions import ConnectionClosed

    kinds, readers = [], []

    def announce(url):
        up = threading.Event()

        def read():
            with connect(url.replace("http://", "ws://").rstrip("/") + "/ws") as ws:
                ws.send(json.dumps({"command": "autonomy", "robot": "M1", "level": "high", "operator": "t"}))
                up.set()
                try:
                    while True:
                        kinds.extend(m.get("kind", m.get("t")) for frame in json.loads(ws.recv(timeout=30))
                                     for m in frame["m"])
                except (ConnectionClosed, TimeoutError):
                    pass
        readers.append(threading.Thread(target=read))
        readers[0].start()
        assert up.wait(30)

    from skillweave.events import read_jsonl
    from skillweave.shell.simulation import run_scenario

    result = run_scenario(SCENARIO, duration=5, out=str(tmp_path), progress=False,
                          monitor="127.0.0.1:0", announce=announce)
    readers[0].join(timeout=30)
    assert "run.verdict" in kinds        # the page got everything before the server stopped
    assert kinds[:2] == ["hello", "map"] and "structure" in kinds and "state.entered" in kinds
    commands = [e for e in read_jsonl(result.log_path) if e.kind == OPERATOR_COMMAND]
    assert [(e.data["command"], e.data["level"], e.data["ok"]) for e in commands] == [("autonomy", "high", True)]
    assert commands[0].data["by"].startswith("t (page 127.0.0.1:")


@pytest.mark.parametrize("argv,message", [
    (["--monitor", "here"], "--monitor: 'here' is not [HOST:]PORT"),
    (["--realtime", "0"], "--realtime: expected a positive factor, got 0"),
])
def test_run_refuses_bad_monitor_flags(argv, message, capsys, tmp_path):
    assert main(["run", SCENARIO, "--out", str(tmp_path), *argv]) == 1
    assert capsys.readouterr().out.strip() == message


def test_monitor_refuses_a_missing_or_broken_log(capsys, tmp_path):
    # a log is refused as `report` refuses it: located lines, nothing served
    missing = tmp_path / "none.jsonl"
    assert main(["monitor", str(missing)]) == 1
    assert capsys.readouterr().out.strip() == f"{missing}:1:1: (document): no such mission log"
    assert main(["monitor", SCENARIO]) == 1
    assert capsys.readouterr().out.startswith(f"{SCENARIO}:1:1: (line): not JSON")


@pytest.mark.skipif(shutil.which("dot") is None, reason="graphviz not installed")
def test_graph_svg(capsys):
    assert main(["graph", os.path.join(ROOT, "behaviors", "navigate_to.yaml"), "--svg"]) == 0
    assert "<svg" in capsys.readouterr().out


def test_a_taken_port_is_one_line(capsys, tmp_path):
    log = tmp_path / "mission.jsonl"
    log.write_text(Event(0.0, "run.started", "", "", {"scenario": "x"}).to_json() + "\n")
    with MonitorServer(Hub(), lambda t, s: None) as taken:
        assert main(["monitor", str(log), "--port", str(taken.port)]) == 1
    assert capsys.readouterr().out.strip() == \
        f"cannot serve the monitor on 127.0.0.1:{taken.port}: Address already in use"


def _replayed_structures(log_path) -> dict:
    from skillweave.shell.monitor.live import replay_hub
    from skillweave.shell.report import load_log

    frames, _ = replay_hub(load_log(str(log_path)).events, str(log_path)).since(0)
    return {m["behavior"]: m for f in frames for m in json.loads(f)["m"] if m.get("t") == "structure"}


def test_a_replay_draws_the_users_own_behaviours(tmp_path):
    """``skillweave monitor LOG`` builds graphs from the scenario's ``behaviors:`` folders
    (recorded in ``run.started``), also when the log and that folder moved together."""
    import shutil

    from test_shell_own_world import own_world

    from skillweave.shell.simulation import run_scenario

    (tmp_path / "world").mkdir()
    result = run_scenario(own_world(tmp_path / "world"), duration=120, out=str(tmp_path / "out"),
                          progress=False)  # by 120 s the careful robot has driven
    own = _replayed_structures(result.log_path)["careful_navigate"]
    assert [c["name"] for c in own["root"]["children"]] == ["go", "again"]

    moved = tmp_path / "moved"
    moved.mkdir()
    shutil.copy(result.log_path, moved / "mission.jsonl")
    shutil.move(str(tmp_path / "world" / "behaviors"), str(moved / "behaviors"))
    assert _replayed_structures(moved / "mission.jsonl")["careful_navigate"]["root"] == own["root"]

    shutil.rmtree(moved / "behaviors")   # gone: that graph is unknown, the shipped ones are still drawn
    gone = _replayed_structures(moved / "mission.jsonl")
    assert "careful_navigate" in gone["careful_navigate"]["error"] and "root" not in gone["careful_navigate"]
    assert all("root" in m for name, m in gone.items() if name != "careful_navigate")
