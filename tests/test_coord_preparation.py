"""Awards that start, and the next iteration prepared (paper 6.2, Fig. 15 marker 1).

Fault-free runs of Experiment IV (the shell's own `run_scenario`) and of the
model-level Experiment I team (benchmarks/alloc) over many seeds: every awarded
option begins with an action of its robot, and the HEBI station starts its next
routine while the iteration it assembled for is still open.
"""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.alloc.auctioneer import Auction  # noqa: E402
from benchmarks.alloc.trace import early_routines, unstarted  # noqa: E402
from benchmarks.alloc.team import Simulation, experiment1  # noqa: E402

from skillweave.events import read_jsonl  # noqa: E402
from skillweave.policy.cache import PolicyCache  # noqa: E402
from skillweave.shell.simulation import run_scenario  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_experiment4_every_award_starts_and_the_station_prepares_the_next_routine(seed, tmp_path):
    result = run_scenario(str(ROOT / "scenarios" / "experiment4.yaml"), duration=150, seed=seed,
                          out=str(tmp_path), progress=False)
    events = list(read_jsonl(result.log_path))
    assert result.task_holds and result.iterations >= 1
    assert not unstarted(events)
    early = early_routines(events)
    assert early, "the station never began its next routine early"
    # preparing never moved the progress: the iteration was still open at each pick
    completed = [e.time for e in events if e.kind == "iteration.completed" and e.source == "AS"]
    assert all(not any(abs(t - c) < 1e-9 for c in completed) for t in early)


def test_no_award_fails_to_start_over_many_seeds_of_the_model_level_team():
    inst = experiment1()
    cache = PolicyCache(capacity=100_000)   # plans are pure: shared by the runs
    for seed in range(12):
        auction = Auction(inst, cache)
        Simulation(inst, auction, seed, iterations=2).run()
        assert not unstarted(auction.log), seed
