"""The report's side by side with the paper's Experiment IV run, and the world's pace."""

from skillweave.events import Event
from skillweave.report import PAPER_RUN, PAPER_TABLE1, render, summarize
from skillweave.robots.world import PACES, World, validate_world_config
from skillweave.userfiles import load


def observed(t, robot, variable, value):
    return Event(t, "knowledge.observed", robot, "", {"variable": variable, "value": value})


def test_the_side_by_side_counts_what_checks_found_and_shows_the_papers_table():
    events = [observed(10, "M1", "status_A1", "b"), observed(12, "M2", "status_A2", "r"),
              observed(13, "M2", "status_A2", "l"),    # loaded: no check
              observed(14, "M1", "status_A3", "u"),    # reset: no check
              observed(15, "AS", "need", "s2"), observed(40, "AS", "need", "n"),
              Event(30, "iteration.completed", "AS", "", {"iteration": 1}),
              Event(90, "iteration.completed", "AS", "", {"iteration": 2})]
    text = render(summarize(events))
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
