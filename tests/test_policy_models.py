"""The package's robot models behave as the paper's experiments need (closed forms)."""

import math
from pathlib import Path

import pytest

import skillweave.robots

from skillweave.policy.planner import plan
from skillweave.policy.robotfile import load_robot
from skillweave.shell.scenario import load_scenario

ROBOTS = Path(skillweave.robots.__file__).parent
# the lab's regions, stations, targets and supplies, which the shipped robot files are read for
LAB = load_scenario(Path(__file__).parents[1] / "scenarios" / "experiment4.yaml").names
HOME = {"loc": "home"}
REGIONS = {"home": (14, 3.5), "A1": (2.5, 3), "A2": (8.5, 3), "A3": (26, 3), "F": (14, 17),
           "S1": (2, 13), "S2": (2, 17.5)}


class Base:
    def travel_time(self, origin, goal):
        (a, b), (c, d) = REGIONS[origin], REGIONS[goal]
        return math.hypot(a - c, b - d) / 0.5


class Arm:
    TIMES = {("home", "pick"): 3.0, ("pick", "place"): 2.0, ("place", "home"): 3.0}

    def move_time(self, a, b):
        return self.TIMES[(a, b)]


class Gripper:
    def actuation_time(self):
        return 0.8


def cond(*cubes):
    """One DNF from cubes given as {prop: polarity}."""
    return (tuple(tuple(sorted(c.items())) for c in cubes),)


@pytest.fixture(scope="module")
def tiago():
    return load_robot(ROBOTS / "tiago_base.yaml", world=LAB).mdp.compile({"base": Base()}, HOME)


@pytest.fixture(scope="module")
def hebi():
    return load_robot(ROBOTS / "hebi_station.yaml").mdp.compile({"arm": Arm(), "gripper": Gripper()})


def test_tiago_state_space(tiago):
    # loc x carry x statuses (u, b, r, l each), plus the transient delivered values
    # right after unloading (3 products at F, 6 supplies at the stations)
    assert tiago.n_states == 7 * 6 * 64 + 64 * 3 + 64 * 6
    assert set(tiago.shared_variables) == {"status_A1", "status_A2", "status_A3"}
    home = tiago.labels(tiago.initial)
    assert home == {"at_home", "A1_unknown", "A2_unknown", "A3_unknown"}


def test_check_and_deliver_closed_form(tiago):
    option = plan(tiago, tiago.initial, cond({"delivered_F_A1": True}), ())
    base = Base()
    # reach A1, check until it is not a failure: ready with 0.3/0.98, else busy (a dead end)
    p_ready = 0.3 / 0.98
    go = lambda a, b: base.travel_time(a, b) / 0.97
    want = go("home", "A1") + 5 / 0.98 + p_ready * (7 / 0.98 + go("A1", "F") + 7 / 0.98)
    assert option.success_probability == pytest.approx(p_ready)
    assert option.expected_duration == pytest.approx(want)
    ends = {tiago.state(s)["status_A1"]: p for p, s in option.outcomes}
    assert ends == {"b": pytest.approx(1 - p_ready), "u": pytest.approx(p_ready)}  # loading resets it


def test_delivery_label_holds_only_right_after_unloading(tiago):
    s = tiago.index({"loc": "F", "carry": "pA2", "status_A1": "u", "status_A2": "u", "status_A3": "u",
                     "delivered": "none"})
    after = tiago.successor(s, tiago.action_index("unload_pA2_F"), "unloaded")
    assert "delivered_F_A2" in tiago.labels(after)
    moved = tiago.successor(after, tiago.action_index("goto_home"), "arrived")
    assert not any(p.startswith("delivered") for p in tiago.labels(moved))
    assert tiago.successor(after, tiago.action_index("goto_home"), "failed") is None


def test_supplies_to_a1(tiago):
    option = plan(tiago, tiago.initial, cond({"delivered_A1_s2": True}), ())
    assert option.success_probability == pytest.approx(1.0)
    base = Base()
    go = lambda a, b: base.travel_time(a, b) / 0.97
    assert option.expected_duration == pytest.approx(go("home", "S2") + 7 / 0.98 + go("S2", "A1") + 7 / 0.98)


def test_a_loaded_product_stays_owed_until_unloaded(tiago):
    s = tiago.index({"loc": "A3", "carry": "n", "status_A1": "b", "status_A2": "u", "status_A3": "r",
                     "delivered": "none"})
    loaded = tiago.successor(s, tiago.action_index("load_pA3"), "loaded")
    after = tiago.state(loaded)
    assert after["carry"] == "pA3" and after["status_A3"] == "l" and after["status_A1"] == "b"
    assert {"A3_ready", "at_A3"} <= tiago.labels(loaded) and "A3_unknown" not in tiago.labels(loaded)
    assert tiago.action_index("check_A3") not in tiago.enabled(loaded)
    at_f = tiago.index({**after, "loc": "F"})
    done = tiago.state(tiago.successor(at_f, tiago.action_index("unload_pA3_F"), "unloaded"))
    assert done["status_A3"] == "u" and done["delivered"] == "F_A3" and done["carry"] == "n"


def test_assembly_station_need_distribution():
    mdp = load_robot(ROBOTS / "assembly_station.yaml").mdp.compile()
    option = plan(mdp, mdp.initial, cond({"need_unknown": False}), ())
    assert option.expected_duration == pytest.approx(2 / 0.97)
    ends = {mdp.state(s)["need"]: p for p, s in option.outcomes}
    assert ends == {"s1": pytest.approx(0.29 / 0.97), "s2": pytest.approx(0.29 / 0.97),
                    "n": pytest.approx(0.39 / 0.97)}
    assert all("at_A1" in mdp.labels(i) for i in range(mdp.n_states))


def test_hebi_assembles_before_the_need_may_be_known(hebi):
    # paper Exp. III: [](!assembled -> need_unknown) holds on the self-loop and on the
    # edge, so the edge's guard is "need known and assembled"
    constraint = cond({"assembled_A1": True}, {"need_unknown": True})
    option = plan(hebi, hebi.initial, cond({"need_unknown": False, "assembled_A1": True}), constraint)
    assert hebi.actions[option.action(hebi.initial)].name == "pick"
    assert option.success_probability == pytest.approx(1.0)
    assert option.expected_duration == pytest.approx(3.8 / 0.95 + 2.8 / 0.98 + 3 / 0.99 + 2 / 0.97)
    # without the constraint the camera looks at once
    free = plan(hebi, hebi.initial, cond({"need_unknown": False}), ())
    assert hebi.actions[free.action(hebi.initial)].name == "check_need"


def test_hebi_prepares_the_next_part_but_assembles_once_per_iteration(hebi):
    # a known need belongs to this iteration's product: the arm may pick and place the
    # next part meanwhile (no label changes: the need stays known, the product assembled)
    # but not complete it; the team's iteration reset (assembled no, need unknown) does
    s = hebi.index({"need": "s1", "phase": "home", "assembled": "yes"})
    assert {"assembled_A1", "need_s1"} <= hebi.labels(s)
    picked = hebi.successor(s, hebi.action_index("pick"), "done")
    placed = hebi.successor(picked, hebi.action_index("place"), "done")
    assert hebi.labels(picked) == hebi.labels(placed) == hebi.labels(s)
    assert hebi.action_index("home") not in hebi.enabled(placed)
    reset = hebi.index({**hebi.state(placed), **hebi.iteration_reset()})
    assert hebi.state(reset) == {"need": "u", "phase": "placed", "assembled": "no"}
    option = plan(hebi, reset, cond({"assembled_A1": True}), ())
    assert hebi.actions[option.action(reset)].name == "home"


def test_tiago_with_the_real_navigation_planner():
    from skillweave.robots import build_components
    from skillweave.robots.world import World

    world = World(str(ROBOTS / "maps" / "lab.yaml"), 1, {})
    resources = build_components("tiago_base", "m1", world, {})
    mdp = load_robot(ROBOTS / "tiago_base.yaml", world=LAB).mdp.compile(resources, HOME)
    option = plan(mdp, mdp.initial, cond({"at_A3": True}), ())
    assert option.expected_duration == pytest.approx(resources["base"].travel_time("home", "A3") / 0.97)
    # A3 lies behind the divider: further by path than by line of sight
    assert option.expected_duration > math.dist(REGIONS["home"], REGIONS["A3"]) / 0.8
