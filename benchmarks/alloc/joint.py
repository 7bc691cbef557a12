"""The centralized optimum: value iteration on the joint model of the whole team.

The joint model is the product of every robot's skill MDP, the world's hidden
station status (as the belief the MDP's prior gives: a station unchecked in this
iteration is ready with its prior, a station whose product was taken is busy) and
the task automaton's `Monitor`, for one task iteration. Time is discrete -- every
duration is a whole number of time units (`team.RoundedTravel`) -- and concurrency
is exact: a decision state is one where at least one robot is idle; it holds each
busy robot's action and remaining time. Each idle robot starts an action or waits
for the next event; time jumps to the earliest end of an action, and the robots
whose actions end then get their outcomes one after the other (robot order), each
a letter to the monitor when the team's labels change -- exactly what
`team.Simulation` does. The cost is the elapsed time until the iteration completes.

Only the states reachable from the start are built (breadth first); value iteration
on the sparse matrix of (state, joint action) rows then minimises the expected
iteration time to a stated tolerance, and `Optimum` executes the policy in the
simulation. Supply, home and other regions' actions cannot help check-and-deliver
and are left out (`useful_actions`).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from skillweave.coordinator.automata import Monitor

from benchmarks.alloc.team import Instance, Simulation

WAIT = -1
VIOLATION = 1e6      # cost of an outcome that breaks the task (never optimal)
TOLERANCE = 1e-6     # s: value iteration stops when no value moves by more than this


def useful_actions(inst: Instance) -> frozenset[int]:
    """The actions check-and-deliver at the instance's stations can use."""
    out = set()
    for s in inst.stations:
        out.add(inst.action("navigate_to", region=s))
        out.add(inst.action("check_station", station=s))
        out.add(inst.action("load_item", item=f"p{s}", station=s))
        out.add(inst.action("unload_item", item=f"p{s}", station="F"))
    out.add(inst.action("navigate_to", region="F"))
    return frozenset(out)


DONE, VIOLATED = -1, -2   # situations that end the iteration


@dataclass(frozen=True, eq=False)
class JointModel:
    """The reachable decision states and their (state, joint action) rows.

    A decision state is ``(situation, busy)``: the situation numbers a (progress,
    robots' MDP states, stations emptied) triple; ``busy`` holds per robot None (idle)
    or (action, remaining time units).
    """

    inst: Instance
    situations: dict            # (progress, robot states, taken) -> situation number
    index: dict                 # decision state (situation, busy) -> its number
    row_state: np.ndarray       # per row: its decision state (rows sorted by state)
    row_choice: list            # per row: the joint action (an action or WAIT per robot)
    cost: np.ndarray            # per row: expected time (and violation cost) until the next state
    P: sp.csr_matrix            # rows x states: probability of the next decision state
    done: np.ndarray            # per row: probability that the iteration completes

    @property
    def n_states(self) -> int:
        return len(self.index)

    def state_of(self, progress, states: tuple, taken: frozenset, busy: tuple) -> int | None:
        situation = self.situations.get((progress, tuple(states), taken))
        return None if situation is None else self.index.get((situation, busy))


class _Progress:
    """Monitor states as hashable keys; stepping memoized (a monitor per key)."""

    def __init__(self, automaton):
        self.automaton = automaton
        self._monitors: dict = {}
        self._steps: dict = {}

    def key(self, monitor: Monitor):
        k = (monitor.state, monitor.pending)
        self._monitors.setdefault(k, monitor.copy())
        return k

    def step(self, key, letter):
        """(next key, completed, violated) after one letter."""
        memo = self._steps.get((key, letter))
        if memo is None:
            m = self._monitors[key].copy()
            before = m.iterations
            m.step(letter)
            memo = self._steps[(key, letter)] = (self.key(m), m.iterations > before, m.violated)
        return memo


def build(inst: Instance, actions: frozenset[int] | None = None,
          recheck_taken: bool = False) -> JointModel:
    """Enumerate the joint model reachable from the instance's start.

    ``recheck_taken`` False: no robot checks a station whose product was taken in this
    iteration (the check would only find it empty). With the phi1 templates as first
    shipped, loading set the status back to unknown, which released the delivery
    obligation, and such a re-check completed the pattern without any delivery; kept
    out, the optimum stays with the task's intent whatever the templates accept.
    """
    mdp, unit = inst.mdp, inst.unit
    actions = useful_actions(inst) if actions is None else actions
    checks = {inst.action("check_station", station=s): s for s in inst.stations}
    progress = _Progress(inst.automaton)
    monitor = Monitor(inst.automaton)
    monitor.step(inst.dynamics.letter(tuple(inst.starts)))
    situations: dict = {}
    triples: list = []

    def situation(triple) -> int:
        n = situations.get(triple)
        if n is None:
            n = situations[triple] = len(triples)
            triples.append(triple)
        return n

    start = (situation((progress.key(monitor), tuple(inst.starts), frozenset())),
             (None,) * len(inst.robots))
    keys, index = [start], {start: 0}
    choice_memo: dict = {}
    outcome_memo: dict = {}

    def choices(s: int, taken: frozenset) -> list[tuple[int, int]]:
        got = choice_memo.get((s, taken))
        if got is None:
            got = choice_memo[(s, taken)] = [
                (a, int(round(mdp.duration(s, a) / unit))) for a in mdp.enabled(s)
                if a in actions and not (not recheck_taken and checks.get(a) in taken)]
        return got

    def outcomes(sit: int, finishing: tuple) -> list:
        got = outcome_memo.get((sit, finishing))
        if got is None:
            got = outcome_memo[(sit, finishing)] = [
                (p, nxt if nxt in (DONE, VIOLATED) else situation(nxt))
                for p, nxt in _outcomes(inst, progress, triples[sit], finishing)]
        return got

    rows_state, rows_choice, rows_cost, rows_done = [], [], [], []
    ent_row, ent_col, ent_p = [], [], []
    k = 0
    while k < len(keys):
        sit, busy = keys[k]
        _, states, taken = triples[sit]
        idle = [i for i, b in enumerate(busy) if b is None]
        per_robot = [[(WAIT, 0)] + choices(states[i], taken) for i in idle]
        for combo in itertools.product(*per_robot):
            running = list(busy)
            choice = [WAIT] * len(busy)
            for i, (a, d) in zip(idle, combo):
                if a != WAIT:
                    running[i] = (a, d)
                    choice[i] = a
            ends = [b[1] for b in running if b is not None]
            if not ends:
                continue  # nobody acts: not a choice
            dt = min(ends)
            finishing = tuple((i, b[0]) for i, b in enumerate(running) if b is not None and b[1] == dt)
            after = tuple(None if b is None or b[1] == dt else (b[0], b[1] - dt) for b in running)
            row = len(rows_state)
            rows_state.append(k)
            rows_choice.append(tuple(choice))
            done = violated = 0.0
            for p, nxt in outcomes(sit, finishing):
                if nxt == DONE:
                    done += p
                elif nxt == VIOLATED:
                    violated += p
                else:
                    key = (nxt, after)
                    j = index.get(key)
                    if j is None:
                        j = index[key] = len(keys)
                        keys.append(key)
                    ent_row.append(row)
                    ent_col.append(j)
                    ent_p.append(p)
            rows_cost.append(dt * unit + violated * VIOLATION)
            rows_done.append(done)
        k += 1
    n, m = len(keys), len(rows_state)
    P = sp.csr_matrix((ent_p, (ent_row, ent_col)), shape=(m, n))
    P.sum_duplicates()
    return JointModel(inst, situations, index, np.array(rows_state), rows_choice,
                      np.array(rows_cost), P, np.array(rows_done))


def _outcomes(inst, progress, triple, finishing):
    """(probability, next (progress, states, taken) | DONE | VIOLATED) once the
    ``finishing`` (robot, action) pairs end, one after the other in robot order."""
    world = inst.dynamics
    branches = [(1.0, triple)]
    for i, action in finishing:
        nxt = []
        for p, t in branches:
            if t in (DONE, VIOLATED):
                nxt.append((p, t))
                continue
            prog, states, taken = t
            for q, outcome in world.outcomes(states[i], action, taken):
                s2, t2 = world.apply(states, i, action, outcome, taken)
                g, end = prog, None
                if world.letter(s2) != world.letter(states):
                    g, completed, violated = progress.step(prog, world.letter(s2))
                    end = VIOLATED if violated else DONE if completed else None
                nxt.append((p * q, end if end is not None else (g, s2, t2)))
        branches = nxt
    merged: dict = {}
    for p, t in branches:
        merged[t] = merged.get(t, 0.0) + p
    return [(p, t) for t, p in merged.items()]


def solve(model: JointModel, tolerance: float = TOLERANCE, max_sweeps: int = 100_000):
    """Value iteration: (V per state, the optimal row per state, sweeps, last change)."""
    n = model.n_states
    starts = np.flatnonzero(np.diff(np.r_[-1, model.row_state]))
    if starts.size != n:
        raise ValueError("a decision state has no choice")
    V = np.zeros(n)
    change = np.inf
    for sweep in range(1, max_sweeps + 1):
        Q = model.cost + model.P @ V
        new = np.minimum.reduceat(Q, starts)
        change = float(np.max(np.abs(new - V)))
        V = new
        if change < tolerance:
            break
    Q = model.cost + model.P @ V
    best = np.lexsort((np.arange(Q.size), Q, model.row_state))[starts]
    return V, best, sweep, change


class Optimum:
    """Executes the joint model's optimal policy in the simulation."""

    name = "optimum"

    def __init__(self, model: JointModel, best_rows: np.ndarray):
        self.model, self.best = model, best_rows

    def start(self, sim: Simulation) -> None:
        pass

    def state_of(self, sim: Simulation) -> int | None:
        unit = self.model.inst.unit
        busy = tuple(None if b is None else (b[1], int(round((b[0] - sim.time) / unit)))
                     for b in sim.busy)
        return self.model.state_of((sim.monitor.state, sim.monitor.pending), sim.states, sim.taken, busy)

    def wakeup(self, sim: Simulation) -> None:
        return None

    def decide(self, sim: Simulation, idle: list[int]) -> dict[int, int | None]:
        if not idle:
            return {}
        k = self.state_of(sim)
        if k is None:
            raise KeyError(f"the simulation left the joint model at t={sim.time}")
        choice = self.model.row_choice[self.best[k]]
        return {i: (None if choice[i] == WAIT else choice[i]) for i in idle}
