"""The report's side by side with the paper's Experiment IV run, and the world's pace."""

from skillweave.events import Event
from pathlib import Path

from skillweave.shell.report import PAPER_RUN, PAPER_TABLE1, REFERENCES, render, summarize
from skillweave.shell.scenario import load_scenario, validate_document
from skillweave.robots.world import PACES, World, validate_world_config
from skillweave.userfiles import load

ROOT = Path(__file__).resolve().parents[1]


def observed(t, robot, variable, value):
    return Event(t, "knowledge.observed", robot, "", {"variable": variable, "value": value})


def test_the_side_by_side_counts_what_checks_found_and_shows_the_papers_table():
    events = [observed(10, "M1", "status_A1", "b"), observed(12, "M2", "status_A2", "r"),
              observed(13, "M2", "status_A2", "l"),    # loaded: no check
              observed(14, "M1", "status_A3", "u"),    # reset: no check
              observed(15, "AS", "need", "s2"), observed(40, "AS", "need", "n"),
              Event(30, "iteration.completed", "AS", "", {"iteration": 1}),
              Event(90, "iteration.completed", "AS", "", {"iteration": 2})]
    plain = render(summarize(events))
    assert "## Next to the paper's" not in plain           # only where the scenario asks
    started = Event(0, "run.started", "", "", {"scenario": "x", "compare": "paper-experiment4"})
    text = render(summarize([started] + events))
    part = text[text.index("## Next to the paper's Experiment IV run"):]
    assert "| iterations | 2 in 1:30 (about 45 s each) | 6 in about 15 min (about 153 s each) |" in part
    assert "| product checks that found a product ready | 1 of 2 | 3 of 18 |" in part
    assert "| supply checks that found a need | 1 of 2 | 4 of 6 |" in part
    assert PAPER_TABLE1 in part
    # the paper's table agrees with its own figures: 3 ready of 18, 4 needs of 6
    rows = [line for line in PAPER_TABLE1.splitlines()[2:]]
    assert len(rows) == PAPER_RUN["iterations"]
    assert sum(r.count("product ready") for r in rows) == PAPER_RUN["products"][0]
    assert sum(r.count("need s") for r in rows) == PAPER_RUN["supplies"][0]


def test_the_paper_pace_sets_the_default_rates_and_a_station_keeps_its_own(tmp_path):
    world = World(seed=1, config={"pace": "paper", "products": {"A1": {}, "A2": {"interval": [5, 6]}},
                                  "needs": {"A1": {}}})
    try:
        assert world.stations["A1"].interval == PACES["paper"]["product_interval"]
        assert world.stations["A2"].interval == (5, 6)
        assert world.needs["A1"].interval == PACES["paper"]["need_interval"]
    finally:
        world.close()
    scenario = tmp_path / "s.yaml"
    scenario.write_text("world:\n  pace: lab\n")
    doc = load(scenario)
    assert [str(p) for p in validate_world_config(doc.data["world"], doc, ("world",))] == \
        [f"{scenario}:2:9: world.pace: expected one of: paper"]


def test_a_scenario_names_a_known_reference_run_or_is_refused(tmp_path):
    shipped = load_scenario(str(ROOT / "scenarios" / "experiment4.yaml"))
    assert shipped.compare in REFERENCES
    text = (ROOT / "scenarios" / "experiment1.yaml").read_text()
    assert load_scenario(str(ROOT / "scenarios" / "experiment1.yaml")).compare is None
    bad = tmp_path / "s.yaml"
    bad.write_text(text.replace("\ntask:", "\ncompare: paper-experiment5\ntask:", 1))
    for name in ("tasks", "behaviors"):
        if (ROOT / "scenarios" / name).exists() and not (tmp_path / name).exists():
            (tmp_path / name).symlink_to(ROOT / "scenarios" / name)
    line = 1 + text[:text.index("\ntask:")].count("\n") + 1
    problems = [str(p) for p in validate_document(load(str(bad)))]
    assert problems == [f"{bad}:{line}:10: compare: unknown reference run 'paper-experiment5' "
                        "(did you mean 'paper-experiment4'?) (known: paper-experiment4)"]
