"""Table 1, the counts and the timeline are built from the mission log alone."""

from skillweave.shell.cli import main
from skillweave.events import Event, JsonlSink
from skillweave.shell.report import summarize, table1
from skillweave.shell.timeline import skill_bars


def mission():
    E = Event
    return [
        E(0.0, "run.started", "", "", {"scenario": "t"}),
        E(1.0, "auction.bid", "M1", "", {"round": 1}),
        E(1.0, "auction.bid", "M2", "", {"round": 1}),
        E(1.1, "auction.award", "M1", "", {"winner": "M2", "round": 1}),
        E(1.1, "auction.award", "M2", "", {"winner": "M2", "round": 1}),
        E(2.0, "behavior.started", "M1", "/navigate_to", {"behavior": "navigate_to"}),
        E(2.5, "state.retry", "M1", "/navigate_to/goto", {}),
        E(30.0, "behavior.finished", "M1", "/navigate_to", {"outcome": "arrived"}),
        E(31.0, "behavior.started", "M1", "/check_station", {"behavior": "check_station"}),
        E(40.0, "behavior.finished", "M1", "/check_station", {"outcome": "ready"}),
        E(40.0, "knowledge.observed", "M1", "", {"variable": "status_A1", "value": "r"}),
        E(45.0, "knowledge.observed", "M2", "", {"variable": "status_A2", "value": "b"}),
        E(50.0, "knowledge.observed", "AS", "", {"variable": "need", "value": "s2"}),
        E(60.0, "executor.replan", "M2", "", {}),
        E(90.0, "labels.changed", "M1", "", {"labels": ["at_F", "delivered_F_A1"]}),
        E(95.0, "labels.changed", "M2", "", {"labels": ["at_A1", "delivered_A1_s2"]}),
        E(96.0, "iteration.completed", "M1", "", {"iteration": 1}),
        E(96.0, "iteration.completed", "M2", "", {"iteration": 1}),
        E(100.0, "knowledge.observed", "M2", "", {"variable": "status_A1", "value": "b"}),
        E(120.0, "option.failed", "M2", "", {"reason": "x"}),
        E(130.0, "run.policies", "M1", "", {"planned": 4, "cached": 3, "bytes": 1000, "hits": 7, "misses": 4}),
    ]


def test_table1_rows_follow_iterations_and_pair_deliveries_with_checks():
    s = summarize(mission())
    assert s.iteration_ends == [96.0]  # de-duplicated across agents
    assert s.columns == ["Product at A1", "Product at A2", "Supplies"]
    first, second = s.rows
    a1 = first["Product at A1"]
    assert (a1.checker, a1.found, a1.deliverer, a1.delivered_at) == ("M1", "product ready", "M1", 90.0)
    assert first["Product at A2"].found == "station busy" and not first["Product at A2"].deliverer
    assert first["Supplies"].deliverer == "M2" and first["Supplies"].found == "need s2"
    assert second["Product at A1"].checker == "M2"
    assert s.bids == {"M1": 1, "M2": 1} and s.awards == {"M2": 1}
    assert dict(s.rungs) == {1: 1, 3: 1, 4: 1}
    text = table1(s)
    assert "C: M1 (0:40)" in text and "D: M1 (1:30)" in text and "D: M2 (1:35)" in text


def test_timeline_bars_are_the_top_level_behaviours():
    bars = skill_bars(mission())
    assert bars == {"M1": [(2.0, 30.0, "navigate_to"), (31.0, 40.0, "check_station")]}


def test_report_command_rebuilds_from_a_saved_log(tmp_path, capsys):
    log = tmp_path / "mission.jsonl"
    with JsonlSink(log) as sink:
        for e in mission():
            sink(e)
    assert main(["report", str(log)]) == 3  # the log has no verdict: incomplete
    report = (tmp_path / "report.md").read_text()
    assert "Iterations completed: **1**" in report
    assert "| M1 | 4 | 3 | 1000 | 7 | 4 |" in report
    assert (tmp_path / "timeline.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_report_of_a_missing_log_is_one_line(capsys):
    assert main(["report", "/nonexistent/mission.jsonl"]) == 1
    assert capsys.readouterr().out.strip() == "/nonexistent/mission.jsonl:1:1: (document): no such mission log"
