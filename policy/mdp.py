"""Skill MDPs: a robot's factored model, compiled to an explicit sparse MDP.

A robot engineer writes state variables with finite domains, labels (propositions as
expressions over the variables) and actions grouped by skill (precondition, effects per
behaviour outcome, duration). ``SkillMDP.compile`` enumerates the states reachable
from the initial assignment -- closed under any change of the shared knowledge
variables, which the team may overwrite at any time -- and builds one sparse matrix with
a row per enabled (state, action) pair, which is what the planner iterates on.

Expressions are evaluated once per assignment of the few variables they mention (a
lookup table), never once per state, so compiling 10^5 states stays vectorized.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import breadth_first_order

from skillweave.memo import Memo, lazy
from skillweave.policy.model import Action, Duration, Effect, Variable
from skillweave.states.expressions import compile_expression

MIN_DURATION = 1e-3  # s; durations below this are raised to it so every step costs time
# product of the domains up to which `SkillMDP.compile` enumerates every state: an
# explicit MDP solves an option once for all its states, and the policy cache keeps the
# solutions across runs. Beyond, enumerating costs more than it saves (two bases, four
# stations: 51,200 assignments, a cold 300 s run 15 s against 4 s), so states are met as
# the team gets there and each option is planned on the states it reaches
# (`regions.OpenMDP`): one station more must not multiply what every option costs
EXPLICIT_LIMIT = 50_000
NUMPY_EDGES = 8192  # `CompiledMDP.reaching` searches graphs up to this many edges in numpy


@dataclass(frozen=True)
class SkillMDP:
    """The factored model of one robot, as written in its robot file."""

    variables: tuple[Variable, ...]
    labels: tuple[tuple[str, str], ...]  # (proposition, expression)
    actions: tuple[Action, ...]

    def compile(self, resources: Mapping[str, Any] | None = None,
                initial: Mapping[str, str] | None = None, memo: dict | None = None,
                explicit: bool | None = None, open_mdp=None) -> "CompiledMDP":
        """Enumerate the reachable states and build the sparse transition rows.

        ``resources`` are the robot's components, used by duration functions;
        ``initial`` overrides variables' initial values (e.g. a robot's start region).
        ``memo`` (a dict the caller keeps, e.g. a team's) gives back the MDP compiled
        before for the same model, initial state and duration tables: the members of
        one robot file on one map share one MDP instead of compiling it each. A member
        that starts elsewhere shares it too (`starting_at`: the same arrays and
        memos) where the two starts reach each other, so the same states are reachable.
        ``open_mdp(compiler, memo)`` builds the MDP instead where it is not enumerated
        (``explicit`` False; by default beyond `EXPLICIT_LIMIT` assignments): it is
        `regions.OpenMDP.of`, passed in by the caller because an open MDP plans with the
        planner, which stands above this module. Without it every state is enumerated.
        """
        compiler = _Compiler(self, resources or {}, dict(initial or {}))
        if open_mdp is None:
            explicit = True
        elif explicit is None:
            explicit = compiler.product <= EXPLICIT_LIMIT
        build = (lambda: compiler.run(memo)) if explicit else lambda: open_mdp(compiler, memo)
        if memo is None:
            return build()
        key = (self, compiler.fingerprint(), explicit)
        if key not in memo:
            memo[key] = (explicit and self._alike(memo, key[1][1], compiler.start_code())) or build()
        return memo[key]

    def _alike(self, memo: dict, durations: tuple, start: int) -> "CompiledMDP | None":
        """An MDP of ``memo`` compiled for this model and ``durations``, from ``start``."""
        for key, mdp in memo.items():  # an open MDP's entries hold its states, not an MDP
            if isinstance(mdp, CompiledMDP) and key[0] == self and key[1][1] == durations:
                found = mdp.starting_at(start)
                if found is not None:
                    return found
        return None


def spans(lo: np.ndarray, counts: np.ndarray, ends: np.ndarray | None = None) -> np.ndarray:
    """``lo[k], lo[k] + 1, ..., lo[k] + counts[k] - 1`` for every k, one after another:
    the positions of some rows' entries in a CSR array, gathered without a loop.
    ``ends``: ``counts``' cumulative sum, where the caller has it."""
    ends = counts.cumsum() if ends is None else ends  # (the methods: numpy's functions wrap them in Python)
    return np.arange(int(ends[-1]) if ends.size else 0) + (lo - (ends - counts)).repeat(counts)


def scipy_index(*sizes: int):
    """scipy's own index type for arrays and shapes of these sizes: it scans and converts
    any other on every matrix made."""
    return np.int32 if max(sizes) < 2 ** 31 else np.int64


def assignment(code: int, variables, strides) -> dict[str, str]:
    """The values of a mixed-radix state ``code`` (digit weights ``strides``)."""
    return {v.name: v.domain[(code // int(stride)) % len(v.domain)]
            for v, stride in zip(variables, strides)}


def code_of(values: Mapping[str, str], variables, strides) -> int:
    """The mixed-radix code of a complete assignment; ``KeyError`` for a variable
    missing or a value outside its domain."""
    code = 0
    for v, stride in zip(variables, strides):
        if v.name not in values:
            raise KeyError(f"assignment lacks variable {v.name!r}")
        try:
            code += v.domain.index(values[v.name]) * int(stride)
        except ValueError:
            raise KeyError(f"{values[v.name]!r} is not in the domain of {v.name!r}") from None
    return code


@dataclass(frozen=True, eq=False)
class StateSpace:
    """The reachable states: sorted mixed-radix ``codes`` over ``variables`` (digit
    weights ``strides``), ``initial`` the index of the initial state."""

    variables: tuple
    codes: np.ndarray
    strides: np.ndarray
    initial: int


@dataclass(frozen=True, eq=False)
class Choices:
    """One row per enabled (state, action), sorted by state: ``ptr[s]:ptr[s+1]`` are the
    rows of state s; ``action`` and ``duration`` per row; ``matrix`` rows x successor
    states, the probabilities."""

    ptr: np.ndarray
    action: np.ndarray
    duration: np.ndarray
    matrix: sp.csr_matrix


@dataclass(frozen=True, eq=False)
class Labels:
    """``names`` the propositions, ``matrix`` states x propositions (bool); ``reads``:
    expression text (labels, preconditions) -> the variable names it reads."""

    names: tuple
    matrix: np.ndarray
    reads: Mapping[str, frozenset[str]]


class CompiledMDP:
    """An explicit MDP over the reachable states of a ``SkillMDP``.

    Transitions are held as *choices*: one row per enabled (state, action), sorted by
    state, in the sparse matrix ``choice_matrix`` (rows: choices, columns: successor
    states); ``choice_ptr[s]:choice_ptr[s+1]`` are the rows of state s.
    """

    def __init__(self, model: SkillMDP, states: StateSpace, choices: Choices, labels: Labels):
        variables, label_names = states.variables, labels.names
        self.model = model
        self.variables: dict[str, Variable] = {v.name: v for v in variables}
        self._order = tuple(v.name for v in variables)
        self._codes = states.codes
        self._strides = states.strides
        self.choice_ptr = choices.ptr
        self.choice_action = choices.action
        self.choice_duration = choices.duration
        self.choice_matrix = choices.matrix
        self.propositions: tuple[str, ...] = label_names
        self.label_matrix = labels.matrix  # n_states x n_propositions, bool
        self.initial = states.initial
        self._expression_reads = dict(labels.reads)  # expression text (labels, preconditions) -> names
        self.actions: tuple[Action, ...] = model.actions
        self._action_index = {a.name: i for i, a in enumerate(self.actions)}
        self._prop_index = {p: j for j, p in enumerate(label_names)}
        self._masks = Memo(1024)  # Condition -> state mask
        self._projections = Memo(64)  # variable names -> Projection
        self._closures = Memo(256)  # variables labels read -> `depends`
        self._acting = Memo(1024)  # (goal, constraint) -> `acting`
        self.shared_variables: tuple[str, ...] = tuple(v.name for v in variables if v.shared)

    def starting_at(self, code: int) -> "CompiledMDP | None":
        """This MDP from the state of mixed-radix ``code``, sharing its arrays and memos,
        if that state is one of it and this one's initial state is reachable from it
        (then both reach the same states); None otherwise."""
        pos = int(np.searchsorted(self._codes, code))
        if pos >= self._codes.size or self._codes[pos] != code:
            return None
        if pos != self.initial and self.initial not in breadth_first_order(
                self.graph, pos, return_predecessors=False):
            return None
        other = copy.copy(self)
        other.initial = pos
        return other

    # -- states -----------------------------------------------------------------

    @property
    def n_states(self) -> int:
        return int(self._codes.size)

    @property
    def variable_names(self) -> tuple[str, ...]:
        """The variables in the order of the state codes."""
        return self._order

    @property
    def n_choices(self) -> int:
        return int(self.choice_action.size)

    def state(self, i: int) -> dict[str, str]:
        """The assignment of state ``i``."""
        return assignment(int(self._codes[i]), self.variables.values(), self._strides)

    def digits(self, name: str) -> np.ndarray:
        """Per state, the domain index of variable ``name``."""
        j = self._order.index(name)
        return (self._codes // int(self._strides[j])) % len(self.variables[name].domain)

    @lazy
    def states(self) -> list[dict[str, str]]:
        return [self.state(i) for i in range(self.n_states)]

    def index(self, assignment: Mapping[str, str]) -> int:
        """The state of a complete assignment; ``KeyError`` if it is not reachable."""
        code = code_of(assignment, self.variables.values(), self._strides)
        pos = int(np.searchsorted(self._codes, code))
        if pos >= self._codes.size or self._codes[pos] != code:
            raise KeyError(f"state {dict(assignment)} is not reachable in this MDP")
        return pos

    def with_values(self, i: int, values: Mapping[str, str]) -> int:
        """State ``i`` with some variables overwritten (e.g. shared knowledge)."""
        assignment = self.state(i)
        for name, value in values.items():
            if name not in self.variables:
                raise KeyError(f"unknown variable {name!r}")
            assignment[name] = value
        return self.index(assignment)

    def alike(self, i: int, names) -> np.ndarray:
        """The states that agree with state ``i`` on the variables ``names``."""
        mask = np.ones(self.n_states, dtype=bool)
        for name in names:
            digits = self.digits(name)
            mask &= digits == digits[i]
        return np.flatnonzero(mask)

    def context(self, action: int) -> tuple[str, ...]:
        """The variables an action reads or writes (precondition, duration, effects):
        the situation that a failure of the action tells something about."""
        a = self.actions[action]
        names = set(self._expression_reads[a.precondition]) if a.precondition else set()
        names |= {v for term in a.duration.terms() for _, v in term.args if v in self.variables}
        names |= {v for e in a.effects for v, _ in e.assign}
        return tuple(n for n in self._order if n in names)

    def iteration_reset(self) -> dict[str, str]:
        """The shared values the team restores when a task iteration completes."""
        return {v.name: v.initial for v in self.variables.values() if v.reset == "iteration"}

    def forget_triggers(self) -> dict[str, frozenset[str]]:
        """Per shared variable, the propositions whose truth makes the team's value stale
        (a delivery of supplies answers the need the team knew of)."""
        return {v.name: frozenset(v.forget_on) for v in self.variables.values() if v.forget_on}

    # -- labels -----------------------------------------------------------------

    def labels(self, i: int) -> frozenset[str]:
        return frozenset(p for p, on in zip(self.propositions, self.label_matrix[i]) if on)

    def holds(self, condition, i: int) -> bool:
        """State ``i``'s labels satisfy a Condition."""
        return bool(self.mask(condition)[i])

    def producible(self) -> frozenset[str]:
        """The propositions true in some state."""
        return frozenset(p for p, on in zip(self.propositions, self.label_matrix.any(axis=0)) if on)

    def mask(self, condition) -> np.ndarray:
        """States whose labels satisfy a Condition (a tuple of DNFs that must all hold)."""
        return self._masks.get(condition, lambda: self._condition_mask(condition))

    def _condition_mask(self, condition) -> np.ndarray:
        out = self._holding[1]
        for dnf in condition:  # an empty DNF is false, an empty condition true
            held = 0
            for states in self.cube_states(dnf):
                held |= states
            out &= held
        return _frozen(self.as_mask(out))

    def cube_states(self, cubes) -> list[int]:
        """Per cube, the states where it holds as the bits of an integer (state i: bit
        i): a few integer operations per literal, where numpy would cost calls."""
        holding, every = self._holding
        out = []
        for cube in cubes:
            states = every
            for prop, polarity in cube:  # a proposition this MDP never makes true: 0
                held = holding.get(prop, 0)
                states &= held if polarity else every ^ held
            out.append(states)
        return out

    @lazy
    def _holding(self) -> tuple[dict[str, int], int]:
        """Per proposition the states where it holds, and all states, as `cube_states`'
        integers."""
        rows = np.packbits(self.label_matrix.T, axis=1, bitorder="little")
        return ({p: int.from_bytes(row.tobytes(), "little") for p, row in zip(self.propositions, rows)},
                (1 << self.n_states) - 1)

    def state_bits(self, states: np.ndarray) -> int:
        """The states of an index array as `cube_states`' integer."""
        mask = np.zeros(self.n_states, dtype=bool)
        mask[states] = True
        return int.from_bytes(np.packbits(mask, bitorder="little").tobytes(), "little")

    def as_mask(self, bits: int) -> np.ndarray:
        """`cube_states`' integer as a mask (bool per state)."""
        n = self.n_states
        return np.unpackbits(np.frombuffer(bits.to_bytes((n + 7) // 8, "little"), dtype=np.uint8),
                             count=n, bitorder="little").view(bool)

    # -- actions ----------------------------------------------------------------

    def action_index(self, name: str) -> int:
        return self._action_index[name]

    def enabled(self, i: int) -> list[int]:
        """The actions enabled in state ``i``."""
        return [int(a) for a in self.choice_action[self.choice_ptr[i]:self.choice_ptr[i + 1]]]

    def choice(self, i: int, action: int) -> int:
        """The row of (state, action); ``KeyError`` if the action is not enabled."""
        lo, hi = self.choice_ptr[i:i + 2].tolist()
        try:  # a list's index: a few actions per state, where searchsorted's call costs more
            return lo + self.choice_action[lo:hi].tolist().index(action)
        except ValueError:
            raise KeyError(f"action {self.actions[action].name!r} is not enabled in state {i}") from None

    def duration(self, i: int, action: int) -> float:
        return float(self.choice_duration[self.choice(i, action)])

    def successor(self, i: int, action: int, outcome: str) -> int | None:
        """The state after ``action`` ended with ``outcome``; ``None`` for a failure."""
        effect = self.actions[action].effect(outcome)
        if effect is None:
            return None
        return self.index(_apply(self.variables.values(), self.state(i), effect))

    @lazy
    def P(self) -> tuple[sp.csr_matrix, ...]:
        """Per action, the n x n transition matrix (rows of states where it is disabled are 0)."""
        states = np.repeat(np.arange(self.n_states), np.diff(self.choice_ptr))
        out = []
        for a in range(len(self.actions)):
            rows = np.flatnonzero(self.choice_action == a)
            sub = self.choice_matrix[rows].tocoo()
            out.append(sp.csr_matrix((sub.data, (states[rows][sub.row], sub.col)),
                                     shape=(self.n_states, self.n_states)))
        return tuple(out)

    @lazy
    def durations(self) -> tuple[np.ndarray, ...]:
        """Per action, the duration in each state (0 where it is disabled)."""
        states = np.repeat(np.arange(self.n_states), np.diff(self.choice_ptr))
        out = []
        for a in range(len(self.actions)):
            rows = np.flatnonzero(self.choice_action == a)
            d = np.zeros(self.n_states)
            d[states[rows]] = self.choice_duration[rows]
            out.append(d)
        return tuple(out)

    @lazy
    def graph(self) -> sp.csr_matrix:
        """State adjacency (s -> s' if some enabled action may lead there), as 0/1 floats
        (csgraph searches and products take floats: none converts it): a state's row
        holds the entries of its choices' rows (they are consecutive), a successor met
        by several choices once."""
        M = self.choice_matrix
        g = sp.csr_matrix((np.ones(M.nnz), M.indices.copy(), M.indptr[self.choice_ptr]),
                          shape=(self.n_states, self.n_states))
        g.sum_duplicates()
        g.data[:] = 1.0
        return g

    @lazy
    def _edges(self) -> tuple[np.ndarray, np.ndarray]:
        """`graph`'s edges as (source, target) arrays of intp (numpy gathers by other
        integers convert them first), for searches in plain numpy (on small models a
        scipy product costs its call, not its arithmetic). Read off the choices' rows
        (a state's are consecutive), so a successor met by several choices comes once
        per choice: a search only asks whether an edge exists, and `graph` (scipy's
        constructor and its merge of duplicates) is not built for it."""
        M = self.choice_matrix
        return (np.repeat(np.arange(self.n_states), np.diff(M.indptr[self.choice_ptr])),
                M.indices.astype(np.intp))

    @lazy
    def _small(self) -> bool:
        """Searched in plain numpy: the choices' entries (`_edges`) are few."""
        return int(self.choice_matrix.indptr[-1]) <= NUMPY_EDGES

    def reachable(self, state: int) -> np.ndarray:
        """The states reachable from ``state`` (by any action, any outcome), as indices:
        on small models by levels over `_edges`, else breadth first on `graph`."""
        if not self._small:
            return breadth_first_order(self.graph, int(state), directed=True, return_predecessors=False)
        start = np.zeros(self.n_states, dtype=bool)
        start[state] = True
        return (self._levels(start, ~start, forward=True) | start).nonzero()[0]

    def acting(self, goal, constraint) -> np.ndarray:
        """The states an option acts in: `reaching` the goal's states through the
        constraint's, remembered per pair of conditions (a cache lookup needs it)."""
        return self._acting.get((goal, constraint), lambda: _frozen(
            self.reaching(self.mask(goal), self.mask(constraint))))

    def acting_many(self, pairs) -> list[np.ndarray]:
        """`acting` for several ``(goal, constraint)`` pairs. On a small model those not
        known yet are searched at once, on as many copies of the graph side by side: a
        search there costs the calls of its steps, which each pair would pay again."""
        pairs = list(pairs)
        todo = [p for p in dict.fromkeys(pairs) if p not in self._acting]
        if len(todo) > 1 and self._small:
            n = self.n_states
            target = np.concatenate([self.mask(g) for g, _ in todo])
            through = np.concatenate([self.mask(c) for _, c in todo])
            found = self._levels(target, through & ~target, len(todo))
            for k, pair in enumerate(todo):
                self._acting.get(pair, lambda k=k: _frozen(found[k * n:(k + 1) * n]))
        return [self.acting(g, c) for g, c in pairs]

    def reaching(self, target: np.ndarray, through: np.ndarray) -> np.ndarray:
        """The states of ``through`` with a path inside ``through`` to a ``target`` state
        (where an option's reach probability is positive), by backward search: each
        step one product of the adjacency with the last step's states (on small models
        `_levels`)."""
        left = through & ~target
        if self._small:
            return self._levels(target, left)
        found = np.zeros(self.n_states, dtype=bool)
        step = target
        while True:
            step = (self.graph @ step.astype(float) > 0.0) & left
            if not step.any():
                return found
            left &= ~step
            found |= step

    def _levels(self, target: np.ndarray, left: np.ndarray, copies: int = 1,
                forward: bool = False) -> np.ndarray:
        """`reaching` over `_edges` in plain numpy (``forward``: the states of ``left``
        reached from ``target``'s instead), those out of ``left`` only: each step gathers
        the far ends of the edges at the last step's states by indexing alone, no call.
        ``copies``: the masks hold that many searches one after another, each on its
        own copy of the graph."""
        far, near = self._edges[::-1] if forward else self._edges
        if copies > 1:
            shift = np.arange(0, copies * self.n_states, self.n_states, dtype=far.dtype)[:, None]
            far, near = (far + shift).ravel(), (near + shift).ravel()
        keep = left[far]
        far, near = far[keep], near[keep]
        step, start = target.copy(), left.copy()
        while True:
            new = far[step[near]]
            new = new[left[new]]
            if not new.size:
                return start ^ left  # those found (``left`` only loses states)
            left[new] = False
            step[:] = False
            step[new] = True

    @lazy
    def digest(self) -> str:
        """Content hash of everything planning depends on."""
        parts = [repr((v.name, v.domain, v.initial, v.shared, v.transient)).encode()
                 for v in self.variables.values()]
        parts += [repr((a.name, a.skill, a.behavior, a.params)).encode() for a in self.actions]
        parts.append(repr(self.propositions).encode())
        # not the initial state: options are planned for every state, so two robots of
        # one model that start apart share them
        parts += [arr.tobytes() for arr in (
            self._codes, self.choice_ptr, self.choice_action, self.choice_duration,
            self.choice_matrix.indptr, self.choice_matrix.indices, self.choice_matrix.data,
            np.packbits(self.label_matrix))]
        return hashlib.sha256(b"".join(parts)).hexdigest()  # as updating by each part

    # -- projections ------------------------------------------------------------

    @lazy
    def _reads(self) -> tuple[frozenset[str], ...]:
        """Per action, the variables its precondition and duration read."""
        return tuple((self._expression_reads[a.precondition] if a.precondition
                      else frozenset())
                     | {v for _, v in _arguments(a.duration) if v in self.variables}
                     for a in self.actions)

    @lazy
    def _writes(self) -> tuple[frozenset[str], ...]:
        """Per action, the variables its effects assign (transient resets aside)."""
        return tuple(frozenset(v for e in a.effects for v, _ in e.assign) for a in self.actions)

    @lazy
    def _label_reads(self) -> dict[str, frozenset[str]]:
        return {p: self._expression_reads[text] for p, text in self.model.labels}

    def depends(self, propositions) -> tuple[tuple[str, ...], np.ndarray]:
        """The variables an option over ``propositions`` depends on, and which actions
        it can use (per action, bool).

        Closed under the actions that assign one of the variables: their preconditions
        and durations are read too. The other actions change none of these variables
        but by resetting transient ones, which `planner` checks is harmless; a
        transient variable read by a usable action makes every variable count.
        """
        names = frozenset().union(*(self._label_reads.get(p, frozenset()) for p in propositions))
        return self._closures.get(names, lambda: self._closure(names))

    @lazy
    def _bits(self) -> tuple[dict[str, int], tuple[int, ...], tuple[int, ...], int]:
        """Variables as bits (name -> bit, in state-code order), each action's reads and
        writes and the transient variables as masks: `_closure` grows a set of
        variables by integer operations, not one set and array per round."""
        bit = {n: 1 << j for j, n in enumerate(self._order)}
        masks = lambda sets: tuple([sum(map(bit.__getitem__, names)) for names in sets])
        return (bit, masks(self._reads), masks(self._writes),
                sum(b for n, b in bit.items() if self.variables[n].transient))

    def _closure(self, names: frozenset) -> tuple[tuple[str, ...], np.ndarray]:
        bit, reads, writes, transient = self._bits
        have = sum(map(bit.__getitem__, names))
        while True:
            grown = have
            for r, w in zip(reads, writes):
                if w & have:
                    grown |= r
            if grown == have:
                break
            have = grown
        usable = [(w & have) != 0 for w in writes]
        if any(r & have & transient for r, u in zip(reads, usable) if u):
            have, usable = (1 << len(self._order)) - 1, [True] * len(writes)
        mask = np.array(usable, dtype=bool)
        mask.flags.writeable = False
        return tuple([n for n, b in bit.items() if b & have]), mask

    def projection(self, names) -> "Projection":
        """The MDP's states grouped by their values of the variables ``names``."""
        return self._projections.get(tuple(names), lambda: self._project(tuple(names)))

    @lazy
    def _row_sizes(self) -> np.ndarray:
        """Entries per row of ``choice_matrix``."""
        return np.diff(self.choice_matrix.indptr)

    def _subcodes(self, names: tuple[str, ...], sizes: tuple[int, ...]) -> np.ndarray:
        """Per state, the mixed-radix code of its values of ``names`` (the first varies
        slowest): names next to each other in the state codes are one digit of those,
        got by one division and one remainder (none after the first variable)."""
        out, weight, k = None, 1, len(names)
        at = [self._order.index(name) for name in names]
        while k:  # the runs from the last name back
            lo = k - 1
            while lo and at[lo - 1] == at[lo] - 1:
                lo -= 1
            run = math.prod(sizes[lo:k])
            part = self._codes // int(self._strides[at[k - 1]])
            if at[lo]:
                part %= run
            if weight > 1:
                part *= weight
            out = part if out is None else out + part
            weight, k = weight * run, lo
        return np.zeros(self.n_states, dtype=np.int64) if out is None else out

    def _project(self, names: tuple[str, ...]) -> "Projection":
        sizes = tuple(len(self.variables[name].domain) for name in names)
        strides = tuple(math.prod(sizes[j + 1:]) for j in range(len(sizes)))
        if names == self._order:  # the codes are the states': each its own class
            n = self.n_states
            codes = self._codes.copy()
            return Projection(names, np.arange(n), np.arange(n), codes, strides, sizes,
                              self.choice_matrix, np.arange(n).repeat(self.choice_ptr[1:] - self.choice_ptr[:-1]),
                              self.choice_action.astype(np.int64), self.choice_duration.copy(),
                              self._resets(names, codes, strides))
        classes, first, index = _classes(self._subcodes(names, sizes), math.prod(sizes))
        # the choices of each class are those of its representative, to classes
        lo = self.choice_ptr[first]
        counts = self.choice_ptr[first + 1] - lo
        rows = spans(lo, counts)
        if rows.size == self.n_choices and first.size == self.n_states:  # every variable
            matrix = self.choice_matrix
        else:
            # the rows' entries gathered in numpy (scipy's row indexing costs more here)
            M = self.choice_matrix
            size = self._row_sizes[rows]
            ends = size.cumsum()
            at = spans(M.indptr[rows], size, ends)
            kind = scipy_index(rows.size, first.size, at.size)
            ptr = np.zeros(rows.size + 1, dtype=kind)
            ptr[1:] = ends
            matrix = sp.csr_matrix((M.data[at], index[M.indices[at]].astype(kind), ptr),
                                   shape=(rows.size, first.size))
            matrix.sum_duplicates()
        return Projection(names, index, first, classes, strides, sizes, matrix,
                          np.arange(first.size).repeat(counts),
                          self.choice_action[rows].astype(np.int64), self.choice_duration[rows],
                          self._resets(names, classes, strides))

    def _resets(self, names, codes: np.ndarray, strides) -> "tuple[np.ndarray, np.ndarray] | None":
        """`Projection.reset` of the classes of ``codes`` (sorted): None without a
        transient variable among ``names``."""
        reset = None
        for name, stride in zip(names, strides):
            v = self.variables[name]
            if v.transient:
                shift = (v.domain.index(v.initial) - codes // stride % len(v.domain)) * stride
                reset = codes + shift if reset is None else reset + shift
        if reset is None:
            return None
        to = np.minimum(codes.searchsorted(reset), codes.size - 1)  # past the end: no such class
        return to, codes[to] != reset

    def __repr__(self) -> str:
        return (f"CompiledMDP({self.n_states} states, {len(self.actions)} actions, "
                f"{self.n_choices} choices, {len(self.propositions)} propositions)")


@dataclass(frozen=True, eq=False)
class Projection:
    """States of a `CompiledMDP` grouped by the values of some of its variables.

    ``index[s]`` is the class of MDP state s, ``representative[c]`` one state of class
    c, ``codes[c]`` its values as a mixed-radix code (``strides``, ``sizes`` per name).
    The choices of a class are its representative's (``matrix`` rows over classes,
    sorted by class, with ``row_state``, ``row_action``, ``row_duration``); where the
    variables are all that an option depends on, every state of a class acts alike.
    ``reset``: where some of the variables are transient, per class the class of its
    values with those at their initial ones (what an action that assigns none of the
    variables leaves) and whether there is no such class (then the first array holds
    any class): `planner` asks of every option whether that reset is harmless.
    """

    names: tuple[str, ...]
    index: np.ndarray
    representative: np.ndarray
    codes: np.ndarray
    strides: tuple[int, ...]
    sizes: tuple[int, ...]
    matrix: sp.csr_matrix
    row_state: np.ndarray
    row_action: np.ndarray
    row_duration: np.ndarray
    reset: "tuple[np.ndarray, np.ndarray] | None" = None

    @property
    def size(self) -> int:
        return int(self.codes.size)

    def digit(self, name: str) -> np.ndarray:
        """Per class, the domain index of variable ``name``."""
        j = self.names.index(name)
        return (self.codes // self.strides[j]) % self.sizes[j]


def _arguments(duration: Duration) -> tuple:
    """The arguments of a duration's terms (`Duration.terms`, without making them)."""
    out = duration.args
    for term in duration.plus:
        out += _arguments(term)
    return out


def _apply(variables, assignment: dict, effect: Effect) -> dict:
    out = dict(assignment)
    for v in variables:
        if v.transient:
            out[v.name] = v.initial
    out.update(effect.assign)
    return out


# `_classes` numbers the codes by a table of every possible code up to this many (a
# sort beyond): small models' projections cost their calls, not their arithmetic
TABLE_CODES = 1 << 16


def _classes(codes: np.ndarray, bound: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`np.unique`'s distinct ``codes`` (all below ``bound``), first position of each
    and each code's rank among them, as int64."""
    if bound > TABLE_CODES or bound > 8 * codes.size + 1024:
        classes, first, index = np.unique(codes, return_index=True, return_inverse=True)
        return classes, first.astype(np.int64), index.astype(np.int64).ravel()
    first = np.full(bound, codes.size, dtype=np.int64)
    np.minimum.at(first, codes, np.arange(codes.size))
    classes = np.flatnonzero(first < codes.size)
    rank = np.empty(bound, dtype=np.int64)
    rank[classes] = np.arange(classes.size)
    return classes, first[classes], rank[codes]


def _frozen(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


class _Compiler:
    """Vectorized reachability and row construction over mixed-radix state codes."""

    def __init__(self, model: SkillMDP, resources, initial):
        self.model = model
        self.resources = resources
        self.vars = list(model.variables)
        self.pos = {v.name: i for i, v in enumerate(self.vars)}
        self.sizes = np.array([len(v.domain) for v in self.vars], dtype=np.int64)
        self.product = math.prod(int(s) for s in self.sizes)
        if self.product >= 2 ** 62:
            raise ValueError("the product of the variables' domains is too large to encode")
        # the first variable varies slowest, so sorted codes are sorted assignments
        self.strides = np.ones(len(self.vars), dtype=np.int64)
        for i in range(len(self.vars) - 2, -1, -1):
            self.strides[i] = self.strides[i + 1] * self.sizes[i + 1]
        for name, value in initial.items():
            if name not in self.pos:
                raise KeyError(f"initial value for unknown variable {name!r}")
            if value not in self.vars[self.pos[name]].domain:
                raise KeyError(f"{value!r} is not in the domain of {name!r}")
        self.init_idx = np.array([v.domain.index(initial.get(v.name, v.initial)) for v in self.vars],
                                 dtype=np.int64)
        self.tables: dict = {}  # expression text or Duration -> (variables, table)

    # -- tables of expressions and durations over the variables they mention ----

    def _table(self, names: list[int], fn) -> np.ndarray:
        shape = [int(self.sizes[i]) for i in names]
        values = [fn({self.vars[i].name: self.vars[i].domain[k] for i, k in zip(names, combo)})
                  for combo in itertools.product(*(range(s) for s in shape))]
        return np.array(values).reshape(shape) if names else np.array(values[0])

    def expression_table(self, text: str) -> tuple[list[int], np.ndarray]:
        if text not in self.tables:
            expr = compile_expression(text)
            names = sorted(self.pos[n] for n in expr.names)
            self.tables[text] = (names, self._table(names, lambda vals: bool(expr.evaluate(vals))))
        return self.tables[text]

    def duration_table(self, d: Duration) -> tuple[list[int], np.ndarray]:
        if d not in self.tables:
            self.tables[d] = self._duration_table(d)
        return self.tables[d]

    def _duration_table(self, d: Duration) -> tuple[list[int], np.ndarray]:
        if d.function is None:
            return [], np.array(max(float(d.value), MIN_DURATION))
        role, method = d.function.split(".", 1)
        if role not in self.resources:
            raise KeyError(f"duration {d.function}: the robot has no component {role!r}")
        fn = getattr(self.resources[role], method)
        names = sorted({self.pos[v] for _, v in d.args if v in self.pos})

        def call(vals):
            kwargs = {k: vals[v] if v in self.pos else v for k, v in d.args}
            try:
                t = float(fn(**kwargs))
            except ValueError:  # e.g. the navigation planner's Unreachable: no such move
                return math.inf
            return t if math.isfinite(t) else math.inf

        table = self._table(names, call)
        return names, np.where(np.isfinite(table), np.maximum(table, MIN_DURATION), np.inf)

    def start_code(self) -> int:
        """The initial state's mixed-radix code."""
        return int(self.init_idx @ self.strides)

    def fingerprint(self) -> tuple:
        """The initial state and every duration table: with the model, all that the
        compiled MDP depends on."""
        terms = dict.fromkeys(t for a in self.model.actions for t in a.duration.terms())
        return (tuple(self.init_idx.tolist()),
                tuple((tuple(names), table.tobytes())
                      for names, table in map(self.duration_table, terms)))

    @staticmethod
    def lookup(table: tuple[list[int], np.ndarray], idx: np.ndarray) -> np.ndarray:
        names, values = table
        if not names:
            return np.full(idx.shape[0], values[()])
        return values[tuple(idx[:, i] for i in names)]

    # -- reachability -----------------------------------------------------------

    def decode(self, codes: np.ndarray) -> np.ndarray:
        return (codes[:, None] // self.strides[None, :]) % self.sizes[None, :]

    def enabled_durations(self, action: Action, idx: np.ndarray) -> np.ndarray:
        """Duration of ``action`` per row of ``idx``; inf where it is not enabled."""
        d = sum(self.lookup(self.duration_table(t), idx).astype(float) for t in action.duration.terms())
        if action.precondition is not None:
            d = np.where(self.lookup(self.expression_table(action.precondition), idx), d, np.inf)
        return d

    def enabled(self, action: Action, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The rows of ``idx`` where ``action`` is enabled, and its durations there: the
        precondition first, so an action enabled nowhere costs one lookup."""
        if action.precondition is None:
            on = np.arange(idx.shape[0])
        else:
            on = np.flatnonzero(self.lookup(self.expression_table(action.precondition), idx))
        if not on.size:
            return on, np.zeros(0)
        sub = idx[on]
        d = sum(self.lookup(self.duration_table(t), sub).astype(float) for t in action.duration.terms())
        keep = np.isfinite(d)
        return on[keep], d[keep]

    def effect_delta(self, effect: Effect, idx: np.ndarray) -> np.ndarray:
        """Code change that ``effect`` causes per row of ``idx``."""
        if not effect.assign:
            return np.zeros(idx.shape[0], dtype=np.int64)
        target = idx.copy()
        for i, v in enumerate(self.vars):
            if v.transient:
                target[:, i] = self.init_idx_of(i)
        for name, value in effect.assign:
            i = self.pos[name]
            target[:, i] = self.vars[i].domain.index(value)
        return (target - idx) @ self.strides

    def init_idx_of(self, i: int) -> int:
        return self.vars[i].domain.index(self.vars[i].initial)

    def successors(self, codes: np.ndarray) -> np.ndarray:
        idx = self.decode(codes)
        out = []
        for action in self.model.actions:
            on = np.isfinite(self.enabled_durations(action, idx))
            if on.any():
                for effect in action.effects:
                    out.append(codes[on] + self.effect_delta(effect, idx[on]))
        return np.unique(np.concatenate(out)) if out else np.empty(0, dtype=np.int64)

    def reachable(self, memo: dict | None = None) -> np.ndarray:
        """The codes of the states reachable from the initial one, sorted. They depend on
        the durations only through where they are finite: ``memo`` (`SkillMDP.compile`'s)
        keeps them for a model and start whose durations are finite everywhere, so that
        one compiled with stand-in durations (the scenario's feasibility check) and then
        with the robot's own shares them."""
        if memo is None or not self._finite():
            return self._reachable()
        key = ("reachable states", self.model, self.start_code())
        if key not in memo:
            memo[key] = _frozen(self._reachable())
        return memo[key]

    def _finite(self) -> bool:
        """Whether every duration of every action is finite in every state."""
        terms = dict.fromkeys(t for a in self.model.actions for t in a.duration.terms())
        return all(np.isfinite(self.duration_table(t)[1]).all() for t in terms)

    def _reachable(self) -> np.ndarray:
        shared = [i for i, v in enumerate(self.vars) if v.shared]
        shared_mask = np.zeros(len(self.vars), dtype=bool)
        shared_mask[shared] = True
        combos = np.zeros(1, dtype=np.int64)
        for i in shared:
            combos = (combos[:, None] + np.arange(self.sizes[i])[None, :] * self.strides[i]).ravel()
        start = int(self.init_idx @ self.strides)
        visited = np.array([start], dtype=np.int64)
        frontier = visited
        while True:
            while frontier.size:
                nxt = self.successors(frontier)
                frontier = np.setdiff1d(nxt, visited, assume_unique=True)
                visited = np.union1d(visited, frontier)
            # the team may overwrite shared knowledge in any state
            private = np.unique(visited - (self.decode(visited)[:, shared_mask] @ self.strides[shared_mask]))
            closed = np.unique((private[:, None] + combos[None, :]).ravel())
            frontier = np.setdiff1d(closed, visited, assume_unique=True)
            if not frontier.size:
                return visited
            visited = np.union1d(visited, frontier)

    # -- rows -------------------------------------------------------------------

    def run(self, memo: dict | None = None) -> CompiledMDP:
        codes = self.reachable(memo)
        n = codes.size
        idx = self.decode(codes)
        rows_state, rows_action, rows_duration = [], [], []
        ent_row, ent_col, ent_p = [], [], []
        m = 0
        for a, action in enumerate(self.model.actions):
            d = self.enabled_durations(action, idx)
            on = np.flatnonzero(np.isfinite(d))
            if not on.size:
                continue
            rows = m + np.arange(on.size)
            m += on.size
            rows_state.append(on)
            rows_action.append(np.full(on.size, a, dtype=np.int32))
            rows_duration.append(d[on])
            for effect in action.effects:
                succ = np.searchsorted(codes, codes[on] + self.effect_delta(effect, idx[on]))
                ent_row.append(rows)
                ent_col.append(succ)
                ent_p.append(np.full(on.size, effect.probability))
        cat = (lambda parts, dt: np.concatenate(parts).astype(dt) if parts else np.empty(0, dt))
        rs, ra, rd = cat(rows_state, np.int64), cat(rows_action, np.int32), cat(rows_duration, float)
        matrix = sp.csr_matrix((cat(ent_p, float), (cat(ent_row, np.int64), cat(ent_col, np.int64))),
                               shape=(m, n))
        order = np.lexsort((ra, rs))  # by state, then action
        matrix = matrix[order]
        matrix.sum_duplicates()
        ptr = np.zeros(n + 1, dtype=np.int64)
        np.add.at(ptr, rs + 1, 1)
        ptr = np.cumsum(ptr)
        names = tuple(p for p, _ in self.model.labels)
        labels = np.zeros((n, len(names)), dtype=bool)
        for j, (_, text) in enumerate(self.model.labels):
            labels[:, j] = self.lookup(self.expression_table(text), idx)
        initial = int(np.searchsorted(codes, int(self.init_idx @ self.strides)))
        reads = {text: frozenset(self.vars[i].name for i in used)  # every label and precondition
                 for text, (used, _) in self.tables.items() if isinstance(text, str)}
        return CompiledMDP(self.model, StateSpace(tuple(self.vars), codes, self.strides, initial),
                           Choices(ptr, ra[order], rd[order], matrix), Labels(names, labels, reads))
