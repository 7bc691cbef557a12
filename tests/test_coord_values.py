"""Bids priced by the team's finish time: list scheduling against brute force, and
queues of options in one auction."""

import itertools

import pytest
from hypothesis import given, settings, strategies as st

from skillweave.coordinator.auction import Bid, Context, run_auction
from skillweave.coordinator.values import makespan, schedule

durations = st.integers(1, 40).map(float)


def best_makespan(free, jobs):
    """Brute force: every assignment of jobs to robots (``jobs[j][r]``: job j on robot r)."""
    best = float("inf")
    for owners in itertools.product(range(len(free)), repeat=len(jobs)):
        finish = list(free)
        for job, r in zip(jobs, owners):
            finish[r] += job[r]
        best = min(best, max(finish))
    return best


@settings(max_examples=150, deadline=None)
@given(st.integers(1, 3), st.lists(durations, max_size=6))
def test_equal_robots_list_scheduling_is_within_grahams_bound_of_the_best(robots, jobs):
    """All free at once, every robot as fast: LPT's finish time is a real schedule (never
    below the best) and at most 4/3 - 1/(3m) of the best; with no more jobs than robots
    it is the best (each job on a robot of its own)."""
    got = makespan([0.0] * robots, jobs)
    opt = best_makespan([0.0] * robots, [(d,) * robots for d in jobs])
    assert got >= opt - 1e-9
    assert got <= (4 / 3 - 1 / (3 * robots)) * opt + 1e-9
    if len(jobs) <= robots:
        assert got == pytest.approx(max(jobs, default=0.0))


@settings(max_examples=150, deadline=None)
@given(st.lists(durations, min_size=1, max_size=3), st.data())
def test_each_robot_finishes_at_its_free_time_plus_the_jobs_it_was_given(free, data):
    """Robots free at different times, a job's duration per robot: the schedule is a
    feasible one (total work conserved, nobody before its free time), never better than
    brute force, and a lone job goes where it finishes first."""
    n = len(free)
    jobs = data.draw(st.lists(st.tuples(*[durations] * n), max_size=5))
    finish = schedule(free, jobs)
    assert all(f >= r for f, r in zip(finish, free))
    assert max(finish) >= best_makespan(free, jobs) - 1e-9
    added = [f - r for f, r in zip(finish, free)]
    # the added time on each robot is a sum of that robot's durations of some jobs
    options = [{0.0} for _ in range(n)]
    for job in jobs:
        options = [o | {x + job[r] for x in o} for r, o in enumerate(options)]
    assert all(any(abs(a - x) < 1e-6 for x in o) for a, o in zip(added, options))
    if len(jobs) == 1:
        assert max(finish) == pytest.approx(min(max([free[r] + jobs[0][r]] + free[:r] + free[r + 1:])
                                                for r in range(n)))


def test_a_queued_option_wins_where_it_ends_the_task_sooner():
    """Two jobs; x does each in 10 s, y in 40 s. Without queues y gets the second job and
    the team finishes at 40 s; with queues x takes it after its first (done at 20 s) and
    y, with nothing left to bid, gets nothing."""
    def bid(ctx, k, r):
        if ctx.progress >= 2:
            return Bid(r, k, None)
        duration = (10.0 if r == "x" else 40.0) + ctx.free.get(r, 0.0)
        finish = max(duration, *(f for o, f in ctx.free.items() if o != r), 0.0)
        return Bid(r, k, finish, next_progress=ctx.progress + 1, expected_duration=duration)

    bidders = {r: (lambda c, k, r=r: bid(c, k, r)) for r in "xy"}
    one = run_auction(bidders, Context(0))
    assert set(one.awards) == {"x", "y"} and not one.queued
    assert max(b.expected_duration for b in one.awards.values()) == 40.0
    two = run_auction(bidders, Context(0), depth=2)
    assert set(two.awards) == {"x"} and [b.expected_duration for b in two.queued["x"]] == [20.0]
    assert two.holds("x") == 2 and two.holds("y") == 0 and two.done
    assert two.context.free == {"x": 20.0}


def test_a_robot_never_holds_more_than_the_depth():
    bidders = {r: (lambda c, k, r=r: Bid(r, k, 1.0 if r == "x" else 5.0, next_progress=c.progress + 1))
               for r in "xy"}
    a = run_auction(bidders, Context(0), depth=3)
    assert a.holds("x") == 3 and a.holds("y") == 1
    assert [b.round for b in a.queued["x"]] == [2, 3] and a.awards["y"].round == 4


def test_idle_arrivals_count_drives_that_ended_with_nothing_to_do():
    """The coordination benchmark's measure on a hand-made log: a drive followed by a new
    option's drive is idle, a waypoint of the same option is not, and a drive the run's
    end cut short is no drive that ended."""
    import sys
    from pathlib import Path

    from skillweave.events import Event

    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from benchmarks.alloc.trace import idle_arrivals

    def act(t, robot, name):
        return Event(t, "executor.action", robot, "", {"action": name})

    def started(t, robot):
        return Event(t, "option.started", robot, "", {"option": "o"})

    def arrived(t, robot):
        return Event(t, "labels.changed", robot, "", {"labels": []})

    log = [started(0, "a"), act(0, "a", "goto_A1"), arrived(5, "a"), act(5, "a", "check_A1"),
           started(9, "a"), act(9, "a", "goto_home"), arrived(12, "a"), act(12, "a", "goto_A2"),
           arrived(20, "a"), started(20, "a"), act(20, "a", "goto_A3"), arrived(30, "a"),
           started(30, "a"), act(30, "a", "check_A3"),
           started(0, "b"), act(0, "b", "goto_A1")]       # still driving when the run ends
    assert idle_arrivals(log) == (4, 1)                     # goto_A2 then a new option's drive


@settings(max_examples=150, deadline=None)
@given(st.integers(1, 30), st.data())
def test_a_large_team_is_scheduled_in_numpy_to_the_same_figures(robots, data):
    """Past `VECTOR_FROM` the schedule runs on arrays: the very same finish times as the
    plain rule (same order of jobs, same ties, same sums), ties included."""
    from skillweave.coordinator import values

    free = data.draw(st.lists(st.integers(0, 5).map(float), min_size=robots, max_size=robots))
    jobs = data.draw(st.lists(st.tuples(*[st.integers(1, 6).map(float)] * robots), max_size=12))
    plain = values.VECTOR_FROM
    try:
        values.VECTOR_FROM = 10 ** 9
        expected = schedule(free, jobs)
    finally:
        values.VECTOR_FROM = plain
    assert values._schedule_array(free, jobs) == expected
