"""Skill MDPs too large to enumerate: states met as the team gets there, options
planned on the states they reach.

A base that checks n stations has 4^n assignments of what the team knows about them,
and the explicit MDP (`mdp.CompiledMDP`) enumerates them all: one station more
multiplies what every option costs. Yet an option reaches few of them: the shared
knowledge changes only through the robot's own actions while it runs, and most of
those end it (an observation moves the task). So `OpenMDP` numbers a state when it
is first met and computes its labels and choices once, in batches, from the
compiler's tables; and `OpenSolution` plans an option, for a start state, on its
*region* -- the states reached from there without leaving the option's constraint --
as an explicit `CompiledMDP` of tens of states, solved for every goal met under that
constraint at once (the options of one progress state share their constraint). That
is exact for every state of the region: no other state can follow them before the
option ends. A region answers for all its states, so a robot moving along its plan
needs a new one only where the team's knowledge moved it elsewhere: the cost grows
with the states the team meets, not with the world. The conditions are simplified
first on the values each variable can take from the start (`box`, `invariants.Reach`),
so an option does not carry what the robot cannot change.

Regions are not put in the policy cache: planning one costs less than a cache file.
"""

from __future__ import annotations

import copy
import hashlib
import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np
import scipy.sparse as sp

from skillweave.memo import Memo, lazy
from skillweave.policy.mdp import (Action, Choices, CompiledMDP, Labels, StateSpace, Variable, _apply,
                                   assignment, code_of)
from skillweave.policy.planner import Option, Solution, solve_stacked, solve

SOLUTIONS_KEPT = 4_096  # options (goal, constraint) an MDP keeps for the robots sharing it
CONDITIONS_KEPT = 1_024  # conditions kept compiled to label bits
STATES_KEPT = 100_000  # (constraint, state) -> region, and per option state -> solution
EXPANDED_KEPT = 200_000  # states whose labels and choices are kept (others recomputed)
EXTENT_KEPT = 100_000  # value combinations a condition is evaluated on (`OpenMDP.extent`)


@dataclass(frozen=True)
class _Met:
    """What one state says: its labels (also as a bool row and as bits, label j bit j)
    and its choices ``((action, duration, ((successor, probability), ...)), ...)``."""

    labels: frozenset
    row: np.ndarray
    bits: int
    choices: tuple


class _States:
    """The states of one model met so far, with their labels and choices; shared by
    the robots of that model on one map (each an `OpenMDP` with its own initial state)."""

    def __init__(self, compiler):
        self.compiler = c = compiler
        self.codes: list[int] = []
        self.number: dict[int, int] = {}
        self.met = Memo(EXPANDED_KEPT)  # state -> _Met; a state's number stays for good
        self.names = np.array([p for p, _ in c.model.labels], dtype=object)
        self.texts = dict(c.model.labels)  # proposition -> its label's expression
        texts = [t for _, t in c.model.labels] + [a.precondition for a in c.model.actions
                                                  if a.precondition]
        self.reads = {t: frozenset(c.vars[k].name for k in c.expression_table(t)[0]) for t in texts}
        self.solutions = Memo(SOLUTIONS_KEPT)  # (goal, constraint) -> OpenSolution
        self.goals = Memo(SOLUTIONS_KEPT)  # constraint -> {goal: None}, as `solutions` met them
        self.regions = Memo(STATES_KEPT)  # (constraint, state) -> (region, where)
        self._bit = {p: 1 << j for j, (p, _) in enumerate(c.model.labels)}
        self._conditions = Memo(CONDITIONS_KEPT)
        self.constants = Memo(STATES_KEPT)  # (label, values) -> `_constant`
        self.extents = Memo(STATES_KEPT)  # (DNF, variables, values) -> `_extent`

    @lazy
    def rules(self) -> tuple[list, dict[int, list[int]]]:
        """For `OpenMDP._grown`: per action the tables that enable it (precondition,
        durations) and the (variable, value) pairs its effects set; per variable the
        actions whose tables read it."""
        c = self.compiler
        transient = [(k, c.init_idx_of(k)) for k, v in enumerate(c.vars) if v.transient]
        rules, readers = [], {k: [] for k in range(len(c.vars))}
        for a, action in enumerate(c.model.actions):
            tables = [c.duration_table(t) for t in action.duration.terms()]
            if action.precondition:
                tables.insert(0, c.expression_table(action.precondition))
            changes = dict.fromkeys(pair for e in action.effects if e.assign for pair in transient + [
                (c.pos[name], c.vars[c.pos[name]].domain.index(value)) for name, value in e.assign])
            rules.append((tables, tuple(changes)))
            for k in set().union(*(names for names, _ in tables)):
                readers[k].append(a)
        return rules, readers

    def condition(self, condition) -> tuple:
        """A Condition as bits: per DNF, its cubes as (bits that must be set, bits that
        must be clear); a cube on a proposition no label defines (false) is left out."""
        def compile_():
            out = []
            for dnf in condition:
                cubes = []
                for cube in dnf:
                    on = off = 0
                    for p, polarity in cube:
                        bit = self._bit.get(p, 0)
                        if polarity and not bit:
                            break
                        if polarity:
                            on |= bit
                        else:
                            off |= bit
                    else:
                        cubes.append((on, off))
                out.append(tuple(cubes))
            return tuple(out)
        return self._conditions.get(condition, compile_)

    def holds(self, compiled: tuple, state: int) -> bool:
        """State ``state``'s labels satisfy a condition compiled by `condition`."""
        bits = self.of(state).bits
        return all(any(bits & on == on and not bits & off for on, off in dnf) for dnf in compiled)

    def intern(self, code: int) -> int:
        """The state of a code, numbered when first met."""
        i = self.number.get(code)
        if i is None:
            i = self.number[code] = len(self.codes)
            self.codes.append(code)
        return i

    def expand(self, states) -> None:
        """Compute the labels and choices of those ``states`` not met before, at once."""
        todo = [s for s in dict.fromkeys(states) if s not in self.met]
        if not todo:
            return
        c = self.compiler
        codes = np.array([self.codes[s] for s in todo], dtype=np.int64)
        idx = c.decode(codes)
        rows = np.zeros((len(todo), len(self.names)), dtype=bool)
        for j, (_, text) in enumerate(c.model.labels):
            rows[:, j] = c.lookup(c.expression_table(text), idx)
        found: list[list] = [[] for _ in todo]
        for a, action in enumerate(c.model.actions):
            on, d = c.enabled(action, idx)
            if not on.size:
                continue
            targets = [(e.probability, (codes[on] + c.effect_delta(e, idx[on])).tolist())
                       for e in action.effects]
            for j, (k, duration) in enumerate(zip(on.tolist(), d.tolist())):
                out: dict[int, float] = {}
                for p, succ in targets:
                    t = self.intern(succ[j])
                    out[t] = out.get(t, 0.0) + p
                found[k].append((a, duration, tuple(sorted(out.items()))))
        for s, row, choices in zip(todo, rows, found):
            bits = int.from_bytes(np.packbits(row, bitorder="little").tobytes(), "little")
            met = _Met(frozenset(self.names[row].tolist()), row, bits, tuple(choices))
            self.met.get(s, lambda: met)

    def of(self, state: int) -> _Met:
        """What ``state`` says, computed if it is not kept."""
        if state not in self.met:
            self.expand((state,))
        return self.met.peek(state)


class OpenMDP:
    """A skill MDP whose states are met, not enumerated (see the module's docstring).

    The per-state interface is `CompiledMDP`'s; unlike it, `index` accepts any
    assignment of the domains (whether the robot could reach it is not known), and
    `solve` plans options (`planner.solve` hands them here).
    """

    def __init__(self, states: _States, initial_code: int):
        self._states = states
        c = states.compiler
        self.model = c.model
        self.variables: dict[str, Variable] = {v.name: v for v in c.vars}
        self._order = tuple(v.name for v in c.vars)
        self.actions: tuple[Action, ...] = c.model.actions
        self.propositions: tuple[str, ...] = tuple(p for p, _ in c.model.labels)
        self.shared_variables: tuple[str, ...] = tuple(v.name for v in c.vars if v.shared)
        self._action_index = {a.name: i for i, a in enumerate(self.actions)}
        self._expression_reads = states.reads
        self.initial = states.intern(int(initial_code))

    @staticmethod
    def of(compiler, memo: dict | None = None) -> "OpenMDP":
        """The open MDP of a compiler's model and initial state; the robots of one model
        and duration tables share its states through ``memo`` (`SkillMDP.compile`'s)."""
        key = (compiler.model, "met states", compiler.fingerprint()[1])
        if memo is None:
            states = _States(compiler)
        else:
            states = memo.get(key) or memo.setdefault(key, _States(compiler))
        return OpenMDP(states, int(compiler.init_idx @ compiler.strides))

    # -- states -----------------------------------------------------------------

    @property
    def variable_names(self) -> tuple[str, ...]:
        return self._order

    @property
    def n_states(self) -> int:
        """The states met so far."""
        return len(self._states.codes)

    def state(self, i: int) -> dict[str, str]:
        c = self._states.compiler
        return assignment(int(self._states.codes[i]), c.vars, c.strides)

    def index(self, assignment: Mapping[str, str]) -> int:
        """The state of a complete assignment; ``KeyError`` for a value outside a domain."""
        c = self._states.compiler
        return self._states.intern(code_of(assignment, c.vars, c.strides))

    with_values = CompiledMDP.with_values

    def alike(self, i: int, names) -> np.ndarray:
        """The states met so far that agree with state ``i`` on ``names``."""
        c = self._states.compiler
        idx = c.decode(np.array(self._states.codes, dtype=np.int64))
        cols = [c.pos[n] for n in names]
        return np.flatnonzero((idx[:, cols] == idx[i, cols]).all(axis=1))

    context = CompiledMDP.context
    iteration_reset = CompiledMDP.iteration_reset
    forget_triggers = CompiledMDP.forget_triggers
    action_index = CompiledMDP.action_index

    # -- labels and choices -----------------------------------------------------

    def labels(self, i: int) -> frozenset[str]:
        return self._states.of(i).labels

    def holds(self, condition, i: int) -> bool:
        """State ``i``'s labels satisfy a Condition (a tuple of DNFs that must all hold)."""
        return self._states.holds(self._states.condition(condition), i)

    def choices(self, i: int) -> tuple:
        """``((action, duration, ((successor, probability), ...)), ...)`` of state ``i``."""
        return self._states.of(i).choices

    def enabled(self, i: int) -> list[int]:
        return [a for a, _, _ in self.choices(i)]

    def duration(self, i: int, action: int) -> float:
        for a, d, _ in self.choices(i):
            if a == action:
                return d
        raise KeyError(f"action {self.actions[action].name!r} is not enabled in state {i}")

    def successor(self, i: int, action: int, outcome: str) -> int | None:
        effect = self.actions[action].effect(outcome)
        if effect is None:
            return None
        return self.index(_apply(self.variables.values(), self.state(i), effect))

    # -- options ----------------------------------------------------------------

    def solve(self, goal, constraint, blocked: frozenset = frozenset()) -> "OpenSolution":
        """The option (goal, constraint), shared by the robots of this MDP's states;
        with ``blocked`` (state, action) pairs, one of its own."""
        if blocked:
            return OpenSolution(self, goal, constraint, blocked)
        met = self._states
        met.goals.get(constraint, dict).setdefault(goal, None)
        return met.solutions.get((goal, constraint), lambda: OpenSolution(self, goal, constraint))

    def _solve_region(self, option: "OpenSolution", start: int) -> None:
        """Plan ``option`` on the region of ``start`` together with every other option
        met under its constraint (the options of one progress state share it), as one
        stacked system (`planner.solve_many`'s): on regions of tens of states a solve
        costs its library calls, not its arithmetic, and a bid asks for all of them.
        Not projected: a region holds only the states reached, and grouping them by each
        option's variables cost more than it saved (the figures are the same)."""
        met, constraint = self._states, option.constraint
        region, where = self.region(constraint, start)
        todo = {id(option._where): option}  # posed twins share their regions: planned once
        for goal in met.goals.get(constraint, dict):
            other = met.solutions.peek((goal, constraint))
            if other is not None and start not in other._where:
                todo.setdefault(id(other._where), other)
        todo = list(todo.values())
        tasks = [(o.goal, o.constraint, frozenset(), False) for o in todo]
        for o, solution in zip(todo, solve_stacked(region, tasks)):
            o._keep(solution, where)

    def region(self, constraint, start: int,
               blocked: frozenset = frozenset()) -> tuple[CompiledMDP, dict[int, int]]:
        """The explicit MDP of the states reached from ``start`` without leaving the
        constraint, with the choices of those inside it but the ``blocked`` (state,
        action) pairs; and where each state is in it. Kept per (constraint, state) for
        every state of it when nothing is blocked."""
        met = self._states
        if not blocked and (constraint, start) in met.regions:
            return met.regions.get((constraint, start), None)
        order, seen, inside = [start], {start}, []
        compiled, done = met.condition(constraint), 0
        while done < len(order):
            batch = order[done:]
            done = len(order)
            met.expand(batch)
            for s in batch:
                on = met.holds(compiled, s)
                inside.append(on)
                if on:
                    for _, _, succ in met.of(s).choices:
                        for t, _ in succ:
                            if t not in seen:
                                seen.add(t)
                                order.append(t)
        found = self._explicit(order, inside, start, blocked)
        if not blocked:
            for s in order:
                met.regions.get((constraint, s), lambda: found)
        return found

    def _explicit(self, states: list[int], inside: list[bool], start: int,
                  blocked: frozenset) -> tuple[CompiledMDP, dict[int, int]]:
        met = self._states
        order = sorted(range(len(states)), key=lambda k: met.codes[states[k]])
        region = [states[k] for k in order]
        where = {s: pos for pos, s in enumerate(region)}
        ptr, row_action, row_duration, rows, cols, probs = [0], [], [], [], [], []
        for k in order:
            s = states[k]
            if inside[k]:
                for a, d, succ in met.of(s).choices:
                    if (s, a) in blocked:
                        continue
                    for t, p in succ:
                        rows.append(len(row_action))
                        cols.append(where[t])
                        probs.append(p)
                    row_action.append(a)
                    row_duration.append(d)
            ptr.append(len(row_action))
        n, m = len(region), len(row_action)
        matrix = sp.csr_matrix((np.array(probs, dtype=float), (np.array(rows, dtype=np.int64),
                                np.array(cols, dtype=np.int64))), shape=(m, n))
        matrix.sum_duplicates()
        labels = np.array([met.of(s).row for s in region], dtype=bool).reshape(n, len(met.names))
        c = met.compiler
        space = StateSpace(tuple(c.vars), np.array([met.codes[s] for s in region], dtype=np.int64),
                           c.strides, where[start])
        choices = Choices(np.array(ptr, dtype=np.int64), np.array(row_action, dtype=np.int32),
                          np.array(row_duration, dtype=float), matrix)
        mdp = CompiledMDP(self.model, space, choices, Labels(self.propositions, labels, met.reads))
        return mdp, where

    @lazy
    def digest(self) -> str:
        """Content hash of the model and its duration tables (not the initial state)."""
        h = hashlib.sha256(b"open")
        for v in self.variables.values():
            h.update(repr((v.name, v.domain, v.initial, v.shared, v.transient)).encode())
        for a in self.actions:
            h.update(repr((a.name, a.skill, a.behavior, a.params, a.precondition, a.effects)).encode())
        h.update(repr(self.model.labels).encode())
        h.update(repr(self._states.compiler.fingerprint()[1]).encode())
        return h.hexdigest()

    # -- what the model can say ---------------------------------------------------

    def tables(self, variables) -> dict[str, dict[str, frozenset]]:
        """``{var: {value: propositions}}`` of the labels that read ``var`` alone and
        whose truth varies with it (`knowledge.tables`, from the labels' tables)."""
        c = self._states.compiler
        out = {}
        for var in variables:
            truth = {}
            for p, text in c.model.labels:
                names, table = c.expression_table(text)
                if [c.vars[k].name for k in names] == [var] and 0 < table.sum() < table.size:
                    truth[p] = table
            out[var] = {value: frozenset(p for p, t in truth.items() if t[k])
                        for k, value in enumerate(self.variables[var].domain)}
        return out

    def producible(self) -> frozenset[str]:
        """The propositions true in some state the robot may reach: each variable's
        values reachable when every action's effects count wherever its precondition
        and duration allow it for some reachable values (the team sets shared ones at
        will). This over-approximates: the values are taken as independent."""
        c = self._states.compiler
        box = self._grown([{int(c.init_idx[i])} | (set(range(int(c.sizes[i]))) if v.shared else set())
                           for i, v in enumerate(c.vars)])
        return frozenset(p for p, text in c.model.labels
                         if _possible(c.expression_table(text), box))

    def box(self, start: int) -> tuple[tuple[int, ...], ...]:
        """Per variable, the values (indices in its domain) the robot's own actions may
        give it from state ``start``, as `producible` grows them: each variable on its
        own, so every state the robot can reach from there lies in their product."""
        c = self._states.compiler
        idx = c.decode(np.array([self._states.codes[start]], dtype=np.int64))[0]
        return tuple(tuple(sorted(values)) for values in self._grown([{int(k)} for k in idx]))

    def _grown(self, reach: list[set[int]]) -> list[set[int]]:
        """``reach`` (per variable a set of values) closed under the actions that some
        of its values enable, in place: an action is tested again only when a variable
        it reads grew, and once it is enabled its effects are in for good."""
        rules, readers = self._states.rules
        todo, fired = set(range(len(rules))), set()
        while todo:
            a = todo.pop()
            tables, changes = rules[a]
            if not all(_possible(t, reach) for t in tables):
                continue
            fired.add(a)
            for k, j in changes:
                if j not in reach[k]:
                    reach[k].add(j)
                    todo.update(b for b in readers[k] if b not in fired)
        return reach

    def fixed(self, box) -> dict[str, bool]:
        """The propositions whose labels are constant on the product of ``box``
        (`box`), with their value."""
        c, met = self._states.compiler, self._states
        out = {}
        for p, text in c.model.labels:
            names, table = c.expression_table(text)
            values = tuple(box[k] for k in names)
            found = met.constants.get((text, values), lambda: _constant(table, values))
            if found is not None:
                out[p] = found
        return out

    def extent(self, dnf, box) -> np.ndarray | None:
        """Where ``dnf`` holds on the product of ``box`` (`box`), over the values of the
        variables its propositions read (a proposition no label defines is false);
        None where those values have more than `EXTENT_KEPT` combinations."""
        c, met = self._states.compiler, self._states
        tables = {p: c.expression_table(met.texts[p]) for cube in dnf for p, _ in cube if p in met.texts}
        axes = sorted(set().union(*(names for names, _ in tables.values())))
        values = tuple(box[k] for k in axes)
        return met.extents.get((dnf, tuple(axes), values), lambda: _extent(dnf, tables, axes, values))

    def __repr__(self) -> str:
        return f"OpenMDP({self.n_states} states met, {len(self.actions)} actions)"


def _constant(table: np.ndarray, values: tuple) -> bool | None:
    """The value of a truth table on the product of ``values`` (per axis) if it is
    the same everywhere there, else None."""
    sub = table[np.ix_(*values)] if values else table
    return bool(sub.flat[0]) if sub.all() or not sub.any() else None


def _extent(dnf, tables: dict, axes: list[int], values: tuple) -> np.ndarray | None:
    """`OpenMDP.extent` on the product of ``values`` (per variable of ``axes``)."""
    shape = tuple(len(v) for v in values)
    if math.prod(shape) > EXTENT_KEPT:
        return None
    out = np.zeros(shape, dtype=bool)
    for cube in dnf:
        m = np.ones(shape, dtype=bool)
        for p, polarity in cube:
            if p not in tables:
                m &= not polarity
                continue
            names, table = tables[p]
            sub = table[np.ix_(*[values[axes.index(k)] for k in names])] if names else table
            m &= (sub if polarity else ~sub).reshape([len(values[axes.index(k)]) if k in names else 1
                                                      for k in axes])
        out |= m
    return out


def _possible(table, reach) -> bool:
    """A table (a label's or a precondition's truth, a duration) is true, or finite, for
    some of the values ``reach`` (per variable) allows."""
    names, values = table
    sub = values[np.ix_(*[sorted(reach[k]) for k in names])] if names else values
    return bool(np.isfinite(sub).any() if sub.dtype.kind == "f" else sub.any())


class OpenSolution:
    """One option on an `OpenMDP`, solved on the region of each state asked about.

    ``policy``, ``success`` and ``duration`` are read per state (``solution.success[s]``)
    as a `planner.Solution`'s arrays; a state outside the regions solved so far gets its
    own. ``blocked`` (state, action) pairs count for every state that agrees with the
    blocked one on what the action reads and writes (as the executor blocks them).
    """

    def __init__(self, mdp: OpenMDP, goal, constraint, blocked: frozenset = frozenset()):
        self.mdp, self.goal, self.constraint = mdp, goal, constraint
        self.asked = (goal, constraint)  # the conditions its options carry (`posed`)
        self.blocked = blocked
        self.digest = mdp.digest
        self._where = Memo(STATES_KEPT)  # state -> (its region's Solution, position there)
        self._options = Memo(STATES_KEPT)  # start -> Option | None
        self._blocked = {(a, tuple((n, mdp.state(s)[n]) for n in mdp.context(a))) for s, a in blocked}
        self.policy = _PerState(lambda s: int(self._figure(s, "class_policy")))
        self.success = _PerState(lambda s: float(self._figure(s, "class_success")))
        self.duration = _PerState(lambda s: float(self._figure(s, "class_duration")))

    def posed(self, goal, constraint) -> "OpenSolution":
        """`Solution.posed`: the same figures (planned on the same regions), its options
        carrying the conditions asked for (the executor tests them)."""
        if (goal, constraint) == self.asked:
            return self
        twin = copy.copy(self)
        twin.asked, twin._options = (goal, constraint), Memo(STATES_KEPT)
        return twin

    def _solved(self, state: int) -> tuple[Solution, int]:
        """The solution on a region holding ``state``, and its position there."""
        if state not in self._where:
            if self.blocked:
                region, where = self.mdp.region(self.constraint, state, self._blocked_in(state))
                self._keep(solve(region, self.goal, self.constraint), where)
            else:
                self.mdp._solve_region(self, state)
        return self._where.peek(state)

    def _keep(self, solution: Solution, where: dict[int, int]) -> None:
        """``solution`` on a region (``where``: its states' positions) answers for them."""
        for s, pos in where.items():  # a state in two regions keeps its first: both exact
            self._where.get(s, lambda: (solution, pos))

    def _blocked_in(self, start: int) -> frozenset:
        """The blocked pairs among the states of ``start``'s region."""
        if not self._blocked:
            return frozenset()
        region, where = self.mdp.region(self.constraint, start)
        out = set()
        for s in where:
            values = self.mdp.state(s)
            out.update((s, a) for a, pairs in self._blocked if all(values[n] == v for n, v in pairs))
        return frozenset(out)

    def _figure(self, state: int, field: str):
        solution, pos = self._solved(int(state))
        return getattr(solution, field)[solution.projection.index[pos]]

    def can_start(self, state: int) -> bool:
        return self.success[state] > 0.0

    def at(self, start: int) -> Option | None:
        """The option from ``start``; ``None`` if it cannot start there."""
        return self._options.get(int(start), lambda: self._option(int(start)))

    def _option(self, start: int) -> Option | None:
        solution, pos = self._solved(start)
        option = solution.at(pos)
        if option is None:
            return None
        codes = solution.mdp._codes
        met = self.mdp._states
        outcomes = sorted(((p, met.intern(int(codes[s]))) for p, s in option.outcomes),
                          key=lambda x: x[1])
        return Option(self.policy, option.expected_duration, option.success_probability, outcomes,
                      *self.asked, start, self.digest)


class _PerState:
    """Per-state figures of an `OpenSolution`, read as ``view[state]``."""

    def __init__(self, figure):
        self._figure = figure

    def __getitem__(self, state):
        return self._figure(int(state))

