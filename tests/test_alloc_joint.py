"""The centralized optimum against independent references: a closed form, brute force
over every route plan, a linear program, exact policy evaluation, and Monte Carlo in
the event simulation."""

import dataclasses
import itertools
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
import scipy.sparse as sp
from scipy.optimize import linprog
from scipy.sparse.linalg import spsolve

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.alloc.joint import Optimum, build, solve  # noqa: E402
from benchmarks.alloc.team import experiment1, mean_iteration_time, undelivered  # noqa: E402
from alloc_models import write_sure_robot  # noqa: E402


def effect_p(inst, name, outcome):
    action = inst.mdp.actions[inst.mdp.action_index(name)]
    return sum(e.probability for e in action.effects if e.outcome == outcome)


def fixed(inst, name):
    """The (whole-second) duration of an action that does not depend on the state."""
    return inst.mdp.actions[inst.mdp.action_index(name)].duration.value


def test_one_robot_one_station_is_the_closed_form():
    inst = experiment1(stations=("A1",), robots=("tiago1",))
    V, best, sweeps, change = solve(build(inst))
    travel = inst.resources["base"].travel_time
    nav = effect_p(inst, "goto_A1", "arrived")
    ready, busy = effect_p(inst, "check_A1", "ready"), effect_p(inst, "check_A1", "busy")
    load, unload = effect_p(inst, "load_pA1", "loaded"), effect_p(inst, "unload_pA1_F", "unloaded")
    # every attempt costs the full duration; a failure leaves the state as it was
    check, loading, unloading = fixed(inst, "check_A1"), fixed(inst, "load_pA1"), fixed(inst, "unload_pA1_F")
    expected = (travel("home", "A1") / nav + check / (ready + busy)
                + ready / (ready + busy) * (loading / load + travel("A1", "F") / nav + unloading / unload))
    assert V[0] == pytest.approx(expected, abs=1e-5)
    assert change < 1e-6


@pytest.fixture(scope="module")
def sure_robot(tmp_path_factory):
    return write_sure_robot(tmp_path_factory.mktemp("robot") / "tiago_sure.yaml")


def test_deterministic_world_matches_brute_force_over_route_plans(sure_robot):
    """Every station busy, nothing fails: the optimum is the best split of the stations
    into two routes, found by trying every split and order."""
    stations = ("A1", "A2", "A3")
    inst = experiment1(stations=stations, robot_file=sure_robot)
    inst = dataclasses.replace(inst, ready={s: 0.0 for s in stations},
                               check_failure={s: 0.0 for s in stations})
    V, best, _, _ = solve(build(inst))
    travel = inst.resources["base"].travel_time

    def route(order):
        t, here = 0.0, "home"
        for s in order:
            t, here = t + travel(here, s) + fixed(inst, f"check_{s}"), s
        return t

    best_plan = min(max(route(a), route(b))
                    for mask in itertools.product((0, 1), repeat=len(stations))
                    for a in itertools.permutations([s for s, m in zip(stations, mask) if m == 0])
                    for b in itertools.permutations([s for s, m in zip(stations, mask) if m == 1]))
    assert V[0] == pytest.approx(best_plan, abs=1e-6)


@pytest.fixture(scope="module")
def one_station():
    inst = experiment1(stations=("A1",))
    model = build(inst)
    return inst, model, solve(model)


def test_value_iteration_agrees_with_a_linear_program(one_station):
    """max sum V  s.t.  V(x) <= cost(row) + P(row) V  for every row of x (HiGHS)."""
    inst, model, (V, best, _, _) = one_station
    n = model.n_states
    A = sp.csr_matrix((np.ones(len(model.row_state)), (np.arange(len(model.row_state)), model.row_state)),
                      shape=(len(model.row_state), n)) - model.P
    lp = linprog(-np.ones(n), A_ub=A, b_ub=model.cost, bounds=(0, None), method="highs")
    assert lp.status == 0
    np.testing.assert_allclose(V, lp.x, atol=1e-4)


def test_policy_value_is_exact_and_no_action_improves_it(one_station):
    inst, model, (V, best, _, _) = one_station
    n = model.n_states
    P = model.P[best]
    exact = spsolve((sp.identity(n, format="csc") - P).tocsc(), model.cost[best])
    np.testing.assert_allclose(V, exact, atol=1e-4)
    Q = model.cost + model.P @ exact
    assert np.all(Q >= exact[model.row_state] - 1e-6)


def test_policy_executed_in_the_simulation_takes_its_expected_time(one_station):
    inst, model, (V, best, _, _) = one_station
    kept = []
    times = mean_iteration_time(inst, lambda: Optimum(model, best), range(1000, 1400),
                                inspect=lambda sim: kept.append(undelivered(sim)))
    se = times.std(ddof=1) / np.sqrt(times.size)
    assert abs(times.mean() - V[0]) < 4 * se
    assert sum(kept) == 0          # every loaded product is delivered: no re-check loophole


def test_two_robots_are_never_slower_than_one():
    one = solve(build(experiment1(stations=("A1", "A2"), robots=("tiago1",))))[0][0]
    two = solve(build(experiment1(stations=("A1", "A2"))))[0][0]
    assert two < one


def test_every_row_is_a_distribution_over_next_states_and_completion(one_station):
    inst, model, _ = one_station
    total = np.asarray(model.P.sum(axis=1)).ravel() + model.done
    np.testing.assert_allclose(total, 1.0, atol=1e-9)
    assert model.done.max() > 0 and (model.cost > 0).all()


@pytest.fixture(scope="module")
def solo():
    return {s: experiment1(stations=(s,), robots=("tiago1",), start="F") for s in ("A1", "A3")}


@settings(max_examples=25, deadline=None)
@given(station=st.sampled_from(["A1", "A3"]), ready=st.floats(0.0, 1.0),
       failure=st.floats(0.0, 0.5))
def test_one_robot_closed_form_for_any_prior(solo, station, ready, failure):
    inst = dataclasses.replace(solo[station], ready={station: ready}, check_failure={station: failure})
    V = solve(build(inst))[0]
    travel = inst.resources["base"].travel_time
    nav = effect_p(inst, f"goto_{station}", "arrived")
    load = effect_p(inst, f"load_p{station}", "loaded")
    unload = effect_p(inst, f"unload_p{station}_F", "unloaded")
    expected = (travel("F", station) / nav + fixed(inst, f"check_{station}") / (1 - failure)
                + ready * (fixed(inst, f"load_p{station}") / load + travel(station, "F") / nav
                           + fixed(inst, f"unload_p{station}_F") / unload))
    assert V[0] == pytest.approx(expected, rel=1e-6, abs=1e-5)


def test_leaving_out_supply_and_home_actions_loses_nothing():
    inst = experiment1(stations=("A1", "A3"), robots=("tiago1",))
    every = frozenset(range(len(inst.mdp.actions)))
    assert solve(build(inst, actions=every))[0][0] == pytest.approx(solve(build(inst))[0][0], abs=1e-5)
