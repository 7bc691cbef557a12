"""The model-level team simulation, the greedy allocator and the runtime's agents in it."""

import dataclasses
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.alloc.auctioneer import Auction  # noqa: E402
from benchmarks.alloc.greedy import Greedy  # noqa: E402
from benchmarks.alloc.team import Deadlock, Simulation, effort, experiment1, undelivered  # noqa: E402
from alloc_models import write_sure_robot  # noqa: E402

from skillweave.coordinator.automata import Monitor  # noqa: E402


@pytest.fixture(scope="module")
def inst():
    return experiment1()


@pytest.fixture(scope="module")
def sure(tmp_path_factory):
    """Deterministic robots; every station busy."""
    path = write_sure_robot(tmp_path_factory.mktemp("robot") / "tiago_sure.yaml")
    i = experiment1(robot_file=path)
    return dataclasses.replace(i, ready={s: 0.0 for s in i.stations},
                               check_failure={s: 0.0 for s in i.stations})


def replay(inst, sim):
    """Re-run the trace's outcomes through a fresh monitor: when does it complete?"""
    world = inst.dynamics
    states, taken = tuple(inst.starts), frozenset()
    monitor = Monitor(inst.automaton)
    letter = world.letter(states)
    monitor.step(letter)
    for step in sorted(sim.trace, key=lambda s: (s.end, s.robot)):
        if step.outcome in ("", "preempted"):
            continue
        action = inst.mdp.action_index(step.action)
        states, taken = world.apply(states, step.robot, action, step.outcome, taken)
        if world.letter(states) != letter:
            letter = world.letter(states)
            monitor.step(letter)
            assert not monitor.violated
            if monitor.iterations:
                return step.end
    return None


def test_same_seed_same_run_and_every_allocator_meets_the_same_world(inst):
    a, b = Simulation(inst, Greedy(), 7), Simulation(inst, Greedy(), 7)
    assert a.run() == b.run()
    assert [dataclasses.astuple(s) for s in a.trace] == [dataclasses.astuple(s) for s in b.trace]
    worlds = {tuple(sorted(Simulation(inst, alloc, 11).hidden.items())) for alloc in (Greedy(), None)}
    assert len(worlds) == 1


@pytest.mark.parametrize("seed", range(8))
def test_iteration_completes_when_the_task_automaton_says_so(inst, seed):
    sim = Simulation(inst, Greedy(), seed)
    (done,) = sim.run()
    assert replay(inst, sim) == done
    products = {s.action[len("check_"):] for s in sim.trace if s.action.startswith("check_")
                and s.outcome == "ready"}
    delivered = {s.action[len("unload_p"):].removesuffix("_F") for s in sim.trace if s.action.startswith("unload_p")
                 and s.outcome == "unloaded" and s.end <= done}
    assert products == delivered and undelivered(sim) == 0


def test_knowledge_is_shared_and_a_taken_station_stays_busy(inst):
    world, mdp = inst.dynamics, inst.mdp
    at_a1 = mdp.with_values(mdp.index({**mdp.state(mdp.initial), "loc": "A1"}), {})
    states = (at_a1, mdp.initial)
    check = inst.action("check_station", station="A1")
    after, _ = world.apply(states, 0, check, "ready", frozenset())
    assert mdp.state(after[1])["status_A1"] == "r" and mdp.state(after[1])["loc"] == "home"
    assert {o for _, o in world.outcomes(at_a1, check, frozenset({"A1"}))} == {"busy", "failed"}
    assert {o for _, o in world.outcomes(at_a1, check, frozenset())} == {"ready", "busy", "failed"}


def test_greedy_takes_the_nearest_free_subtask(sure):
    sim = Simulation(sure, Greedy(), 0)
    sim.run()
    travel = sure.resources["base"].travel_time
    first = {s.robot: s.action for s in sim.trace if s.start == 0}
    nearest = min(sure.stations, key=lambda s: (travel("home", s), s))
    second = min((s for s in sure.stations if s != nearest), key=lambda s: (travel("home", s), s))
    assert first == {0: f"goto_{nearest}", 1: f"goto_{second}"}
    visited = [s.action for s in sim.trace if s.action.startswith("check_")]
    assert sorted(visited) == sorted(f"check_{s}" for s in sure.stations)
    drives, idle = effort(sim)
    (done,) = sim.completions
    assert drives == len(sure.stations)          # one drive per station, nothing wasted
    assert idle == pytest.approx(2 * done - sum(s.end - s.start for s in sim.trace))


def test_an_allocator_that_gives_nothing_is_a_deadlock(inst):
    class Idle:
        name = "idle"

        def start(self, sim):
            pass

        def decide(self, sim, idle):
            return {}

        def wakeup(self, sim):
            return None

    with pytest.raises(Deadlock):
        Simulation(inst, Idle(), 0).run()


def test_the_runtime_agents_complete_iterations_in_the_model_world():
    small = experiment1(stations=("A1", "A2"))
    cache = None
    for seed in range(3):
        auction = Auction(small, cache)
        cache = auction.cache
        sim = Simulation(small, auction, seed, horizon=3600.0)
        (done,) = sim.run()
        assert replay(small, sim) == done
        assert auction.auctions >= 1
    again = Auction(small, cache)
    repeat = Simulation(small, again, 2, horizon=3600.0)
    assert repeat.run() == [done]


def test_a_stopped_base_drives_on_from_where_it_stopped(inst):
    """The runtime stops an option mid-drive: the MDP keeps the region, the base keeps
    its place, and the next drive is planned from there."""
    goto_a3 = inst.action("navigate_to", region="A3")
    full = inst.resources["base"].travel_time("home", "A3")

    class StopOnce:
        name = "stop-once"

        def start(self, sim):
            self.calls = 0

        def decide(self, sim, idle):
            self.calls += 1
            if self.calls == 1:
                return {0: goto_a3}
            if sim.time == 10.0 and sim.busy[0] is not None:
                sim.preempt(0)
                return {0: goto_a3}
            return {}

        def wakeup(self, sim):
            return 10.0 if sim.time < 10.0 else None

    sim = Simulation(dataclasses.replace(inst, robots=("tiago1",), starts=inst.starts[:1]), StopOnce(), 0)
    with pytest.raises(Deadlock):   # nothing left to do after the second drive
        sim.run()
    first, second = sim.trace[0], sim.trace[1]
    assert (first.outcome, first.end) == ("preempted", 10.0)
    assert inst.region(sim.states[0]) == ("A3" if second.outcome == "arrived" else "home")
    assert full - 10.0 <= second.end - second.start <= full - 10.0 + 4.0   # starts again from rest


def test_the_auction_is_within_ten_percent_of_the_exact_optimum_on_one_station():
    """Against the joint model's optimum (value iteration, exact for this simulation) on
    the same seeds: checking and delivering at one station, two bases."""
    import numpy as np

    from benchmarks.alloc.joint import Optimum, build, solve
    from benchmarks.alloc.team import mean_iteration_time
    from skillweave.policy.cache import PolicyCache

    inst = experiment1(stations=("A1",))
    model = build(inst)
    best = solve(model)[1]
    seeds = range(12)
    optimum = mean_iteration_time(inst, lambda: Optimum(model, best), seeds)
    cache = PolicyCache(capacity=10_000)
    auction = mean_iteration_time(inst, lambda: Auction(inst, cache), seeds)
    assert np.isfinite(auction).all()
    assert auction.mean() <= 1.10 * optimum.mean()


def test_a_delivery_counts_in_the_letter_of_its_report_only(tmp_path):
    """The agents drop a transient proposition ("just delivered") after the letter it was
    reported in; the world must too. Robot 0 delivers A1's product (iteration 1) and then
    waits; robot 1, already at A1, checks it in iteration 2 and finds a new product ready:
    robot 0's old delivery must not complete iteration 2 -- only robot 1's own does."""
    inst = experiment1(stations=("A1",), robot_file=write_sure_robot(tmp_path / "sure.yaml"))
    inst = dataclasses.replace(inst, ready={"A1": 1.0}, check_failure={"A1": 0.0})
    act = {name: inst.action(b, **p) for name, (b, p) in {
        "goto_A1": ("navigate_to", {"region": "A1"}), "goto_F": ("navigate_to", {"region": "F"}),
        "check": ("check_station", {"station": "A1"}),
        "load": ("load_item", {"item": "pA1", "station": "A1"}),
        "unload": ("unload_item", {"item": "pA1", "station": "F"})}.items()}
    deliver = ["goto_A1", "check", "load", "goto_F", "unload"]

    class Script:
        name = "script"

        def start(self, sim):
            self.todo = {0: list(deliver), 1: ["goto_A1"] + deliver[1:]}

        def decide(self, sim, idle):
            out = {}
            for i in idle:
                if i == 1 and self.todo[1][:1] == ["check"] and not sim.completions:
                    continue   # robot 1 checks only in the second iteration
                if self.todo[i]:
                    out[i] = act[self.todo[i].pop(0)]
            return out

        def wakeup(self, sim):
            return None

    sim = Simulation(inst, Script(), 0, iterations=2)
    first, second = sim.run()
    unloads = [s for s in sim.trace if s.action == "unload_pA1_F"]
    assert [s.robot for s in unloads] == [0, 1] and [s.outcome for s in unloads] == ["unloaded"] * 2
    assert (first, second) == (unloads[0].end, unloads[1].end)
