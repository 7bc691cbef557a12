"""One robot's share of the task model (paper section 6.1): its options and their values.

The task model is a Semi-MDP over the task automaton's progress states. For progress
q = (q_1..q_k) and each move (i, g, q_i') of one component, this robot's option is the
policy of its own skill MDP that reaches a state satisfying g (where the other
components may move along, but none may be left without a successor) while every
component keeps its self-loop guard until then (planned by the policy layer). Guards
are first evaluated partially against the rest of the team: a proposition true for another robot (or
through team knowledge this robot does not model) is true, one this robot cannot
make true is false, the rest is left to the planner. A component none of whose
propositions this robot has is skipped outright, so no robot plans the whole team's
model. The option's absorbing outcomes, mapped through the automaton, give its
distribution over next progress states; its bid value is its expected duration plus
the expected `ValueTable` value of those states.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from skillweave.coordinator import guards as G
from skillweave.coordinator.auction import Bid, Context, no_bid
from skillweave.coordinator.knowledge import Profile, derived, profile, transient_propositions
from skillweave.coordinator.preparation import Preparation, next_iteration
from skillweave.coordinator.values import ValueTable
from skillweave.memo import Memo
from skillweave.policy.planner import Option, solve

MEMO_LIMIT = 20_000  # entries per robot memo (options, assignments, partial guards)
SOLUTIONS_KEPT = 2_048  # solved options (every start state) kept per robot
VIOLATION_MOVES = 100  # an outcome that violates the task counts as this many extra moves
PROGRESS_EPS = 1e-6    # s: an option makes progress if it lowers the expected V by more


@dataclass(frozen=True)
class Move:
    """An option of this robot for one move of one task component."""

    option: Option
    component: int
    source: Any            # the component's state before the move
    target: Any            # the component's state after the move
    name: str              # readable: "reach <goal guard>"
    transition: str        # readable: "<pattern>: <from> -> <to>"


@dataclass(frozen=True)
class Planned(Move):
    """A move as planned, before it is valued: what `TaskModel` memoizes (valuing it
    again is cheap, planning it is not)."""

    changes: tuple         # (probability, ((component, state'), ...)) per outcome
    end: int               # the most likely absorbing MDP state
    most_likely: tuple     # the changes of that state (staying where the letter breaks)


@dataclass(frozen=True)
class Candidate(Move):
    """A move valued in one round's context."""

    value: float
    outcomes: tuple        # (probability, progress) pairs
    end: int               # the most likely absorbing MDP state
    next_progress: Any


def partial(dnf: tuple, others: frozenset, mine: frozenset) -> tuple:
    """``dnf`` with others' true propositions set true and foreign ones set false."""
    out = []
    for cube in dnf:
        kept = []
        for p, v in cube:
            if p in others:
                if not v:
                    break
            elif p in mine:
                kept.append((p, v))
            elif v:
                break
        else:
            if not kept:
                return G.TRUE_DNF
            out.append(tuple(kept))
    return G.simplify(out) if len(out) > 1 else tuple(out)


class TaskModel:
    """The options of one robot, for any progress state and team context."""

    def __init__(self, robot: str, automaton, mdp, values: ValueTable, cache=None,
                 team: Profile | None = None, penalty: float = 120.0):
        self.robot, self.automaton, self.mdp, self.values = robot, automaton, mdp, values
        self.cache = cache
        self.profile = profile(mdp)
        self.penalty = float(penalty)
        self.penalties: dict[tuple, float] = {}       # (component, from, to) -> seconds
        self.vocabulary = frozenset(mdp.propositions)
        self.knowledge_props = self.profile.propositions
        self.transient_props = transient_propositions(mdp)
        self.transient_initial = {v: x.initial for v, x in mdp.variables.items() if x.transient}
        self.relevant = tuple(i for i, c in enumerate(automaton.components)
                              if c.props & self.vocabulary)
        self._relevant_props = frozenset().union(
            *(automaton.components[i].props for i in self.relevant))
        self.team = team or self.profile
        self._loops: dict = {}
        self._alive: dict = {}
        self._partials = Memo(MEMO_LIMIT)
        self._solutions = Memo(SOLUTIONS_KEPT)
        self._local = Memo(MEMO_LIMIT)
        self._assignments = Memo(MEMO_LIMIT)

    # -- labels ---------------------------------------------------------------

    def private(self, state: int) -> frozenset:
        """This robot's own labels in an MDP state, without the knowledge ones."""
        return self.mdp.labels(state) - self.knowledge_props

    def others_true(self, context: Context) -> frozenset:
        """What the rest of the team makes true, as far as this robot's components care."""
        holders = context.holders
        mine = context.labels.get(self.robot, frozenset())
        out = {p for p in self._relevant_props if holders.get(p, 0) > (p in mine)}
        foreign = {v: context.knowledge[v] for v in self._foreign if v in context.knowledge}
        return frozenset(out | (derived(self.team, foreign) & self._relevant_props))

    @property
    def team(self) -> Profile:
        return self._team

    @team.setter
    def team(self, value: Profile) -> None:
        """The team's knowledge profile; its variables this robot lacks are *foreign*."""
        self._team = value
        self._foreign = frozenset(v for v, values in value.table.items()
                                  if v not in self.profile.table
                                  and any(ps & self._relevant_props for ps in values.values()))

    # -- options --------------------------------------------------------------

    def candidates(self, context: Context, start: int, running=None) -> list[Candidate]:
        """Every option of this robot from MDP state ``start`` in ``context``, best first.

        Options expected to bring the iteration's end closer (lower expected V) come
        before those that only enable others (leaving a station, say), so a robot never
        prefers a short pointless move to progress; within each group, lowest value.
        ``running``: ``(component, target, name, seconds)`` of the option the robot is
        executing, whose value is credited with ``seconds`` (those already put into its
        current behaviour, plus what switching would cost), at most its duration.

        What the options are depends only on this robot's components of the progress,
        the others' propositions they mention and ``start``; that part is memoized, so
        a later round or auction that changed only other components just re-values.
        """
        q = context.progress
        here = self.values(q)
        ranked = [(self._rank(c, q, here, running), c) for c in self._local_options(context, start)
                  if not self._revisit(c)]
        ranked.sort(key=lambda x: x[0])
        return [self._valued(c, q, running) for _, c in ranked]

    def best(self, context: Context, start: int, running=None) -> Candidate | None:
        """The first of `candidates`, ranking every option but building only the winner."""
        q = context.progress
        here = self.values(q)
        best, key = None, None
        for local in self._local_options(context, start):
            if self._revisit(local):
                continue
            k = self._rank(local, q, here, running)
            if key is None or k < key:
                best, key = local, k
        return None if best is None else self._valued(best, q, running)

    def _revisit(self, local: Planned) -> bool:
        """A move of a component already visited this round back into acceptance (drive
        to a checked station again): it cannot shorten the iteration, so it is no option."""
        i, t = local.component, local.target
        pending = self.values.pending
        return (pending is not None and i not in pending
                and bool(self.automaton.components[i].accepting_marks(t)))

    def _rank(self, local: Planned, q, here: float, running) -> tuple:
        value, expected = self._value_of(local, q, running)
        return (0 if expected < here - PROGRESS_EPS else 1, value, local.name)

    def _local_options(self, context: Context, start: int) -> list[Planned]:
        q = context.progress
        others = self.others_true(context)
        base = q if context.base is None else context.base
        taken = tuple(j for j in self.relevant if base[j] != q[j])
        expected = self._expected(context)
        key = (tuple(q[j] for j in self.relevant), others, start, taken, expected)
        return self._local.get(key, lambda: self._options(q, others, start, taken, expected))

    def _expected(self, context: Context) -> tuple:
        """``(variable, value)`` of this robot's shared variables that earlier rounds
        expect others to observe (the context's knowledge where it differs from the facts)."""
        if context.facts is None:
            return ()
        k, f = context.knowledge, context.facts
        return tuple(sorted((v, k[v]) for v in self.profile.table if v in k and k[v] != f.get(v)))

    def _imagined(self, state: int, start: int, expected: tuple) -> int:
        """An end ``state`` planned from the facts, seen in the round's context: the shared
        variables this option left alone take the values earlier rounds expect."""
        if not expected:
            return state
        now, was = self._assignment(state), self._assignment(start)
        values = {v: x for v, x in expected if now[v] == was[v]}
        try:
            return self.mdp.with_values(state, values) if values else state
        except KeyError:     # not a state of the model: the plan's own end
            return state

    def _options(self, q, others: frozenset, start: int, taken: tuple,
                 expected: tuple = ()) -> list[Planned]:
        """The options for progress q, with outcomes as changes to this robot's components.

        ``taken``: components that options awarded in earlier rounds are expected to
        move; their guards there are not this robot's to keep (it executes now, in the
        present progress, where they do not hold yet), so they leave its conditions.
        So do components whose self-loop does not hold in ``start``. ``start`` holds the
        facts; ``expected``, what earlier rounds expect others to observe, is how this
        robot's outcomes are read (`_imagined`).
        """
        now = self.mdp.labels(start)
        comps = self.automaton.components
        loops = {}
        for j in self.relevant:
            # a component in an accepting state has been visited this round: it may move
            # along (a robot leaves the station it checked), it only must not break
            loop = (self._partial_alive(j, q[j], others) if comps[j].accepting_marks(q[j])
                    else self._partial_loop(j, q[j], others))
            # a component whose self-loop the present letter breaks moves with the next
            # event anyway: it constrains nothing (as one taken by an earlier round)
            if j not in taken and G.holds(loop, now):
                loops[j] = loop
        constraint = tuple(d for d in loops.values() if d != G.TRUE_DNF)
        # at the goal the other components may stay or move along (one observation can
        # move several: knowing the need moves both check_supplies patterns), but none
        # may lose every successor
        alive = {j: self._partial_alive(j, q[j], others) for j in self.relevant if j not in taken}
        if any(d == G.FALSE_DNF for d in alive.values()):
            return []
        out = []
        for i in self.relevant:
            s = q[i]
            kept = comps[i].accepting_marks(s)
            for g, t in comps[i].edges(s):
                # never a move of its own out of acceptance (leaving a checked station):
                # staying is as good for the task, and the drive is wasted
                if t == s or kept - comps[i].accepting_marks(t):
                    continue
                goal_i = self._partial(g, others)
                if goal_i == G.FALSE_DNF or goal_i == G.TRUE_DNF:
                    continue
                goal = (goal_i,) + tuple(d for j, d in alive.items() if j != i and d != G.TRUE_DNF)
                option = self._plan(start, goal, constraint)
                if option is None or option.expected_duration <= 0.0:
                    continue
                outcomes: dict = {}
                for p, state in option.outcomes:
                    change = self._changes(q, others, self._imagined(state, start, expected))
                    outcomes[change] = outcomes.get(change, 0.0) + p
                total = sum(outcomes.values()) or 1.0
                outcomes = sorted(((p / total, c) for c, p in outcomes.items()),
                                  key=lambda x: (-x[0], repr(x[1])))
                end = self._imagined(max(option.outcomes, key=lambda x: (x[0], -x[1]))[1],
                                     start, expected)
                transition = self._transition(i, s, t)
                out.append(Planned(option, i, s, t, "reach " + G.show(goal_i), transition,
                                   tuple(outcomes), end, self._changes(q, others, end, keep=True)))
        return out

    def _changes(self, q, others, state: int, keep: bool = False) -> tuple:
        """How this robot's components move when it ends in MDP ``state``: ``(j, q_j')``
        pairs; ``q_j'`` None when the letter breaks the task (``keep``: stay instead)."""
        letter = self.mdp.labels(state) | others
        out = []
        for j in self.relevant:
            c = self.automaton.components[j]
            nxt = c.successors(q[j], letter & c.props)
            t = nxt[0] if nxt else (q[j] if keep else None)
            if t != q[j]:
                out.append((j, t))
        return tuple(out)

    def _value_of(self, local: Planned, q, running=None) -> tuple[float, float]:
        """(bid value, expected V of the next progress) of a memoized option."""
        i, s, t = local.component, local.source, local.target
        expected = 0.0
        for p, change in local.changes:
            if any(x is None for _, x in change):
                expected += p * self._violation(q)
            else:
                expected += p * self.values.moved(q, change, _moved(q, change)
                                                  if self.values.learned else None)
        duration = local.option.expected_duration
        if running is not None and running[:3] == (i, t, local.name):
            duration -= min(running[3], duration)
        return duration + expected + self.penalties.get((i, s, t), 0.0), expected

    def _valued(self, local: Planned, q, running=None) -> Candidate:
        outcomes = tuple((p, _moved(q, change)) for p, change in local.changes)
        value = self._value_of(local, q, running)[0]
        return Candidate(local.option, local.component, local.source, local.target, local.name,
                         local.transition, value, outcomes, local.end,
                         _moved(q, local.most_likely))

    def start_state(self, context: Context, state: int) -> int:
        """The MDP state to plan from: ``state`` with the shared knowledge the team has
        (not what earlier rounds expect others to observe: the robot starts from what
        is) and its transient variables back at their initial values (the event is over)."""
        facts = context.knowledge if context.facts is None else context.facts
        mine = {v: facts[v] for v in self.profile.table if v in facts}
        return self.settled(state, mine)

    def settled(self, state: int, values=None) -> int:
        """``state`` with ``values`` set and the transient variables at their initial values."""
        values = {**self.transient_initial, **(values or {})}
        current = self._assignment(state)
        if any(current[v] != x for v, x in values.items()):
            try:
                return self.mdp.with_values(state, values)
            except KeyError:     # not a state of the model: plan from where it is
                return state
        return state

    def bid(self, context: Context, round: int, state: int, running=None,
            busy: float = 0.0) -> tuple[Bid, Candidate | None]:
        """This robot's bid in one round, from its MDP ``state``: its best candidate, or
        no bid (``running`` as in `candidates`). ``busy``: the seconds until the robot
        can begin from ``state`` (the rest of an action it cannot interrupt), which the
        option's value and duration count."""
        best = self.best(context, self.start_state(context, state), running)
        if best is None:
            return no_bid(self.robot, round), None
        end_state = self._assignment(best.end)
        knowledge = {v: end_state[v] for v in self.profile.table
                     if end_state[v] != context.knowledge.get(v)}
        return Bid(self.robot, round, best.value + busy, best.name, best.transition,
                   best.option.expected_duration + busy, best.outcomes, best.next_progress,
                   tuple(sorted(self.private(best.end))), knowledge), best

    def prepare(self, context: Context, round: int, state: int) -> tuple[Bid, Candidate | None]:
        """A bid to prepare the next iteration (`preparation`), for a robot that has no
        option in this one: the next iteration's option that is quickest, of those
        whose first action keeps this robot's labels from ``state``. Its value comes
        after every option of the present iteration (the iteration's V plus its own
        duration); it changes neither the progress nor the knowledge of the round."""
        start = self.start_state(context, state)
        ahead = next_iteration(context, self.team, self.automaton)
        mine = {v: x for v, x in ahead.knowledge.items() if v in self.profile.table}
        view = lambda s: self.settled(s, mine)                      # noqa: E731
        best = None
        for local in self._local_options(ahead, view(start)):
            first = local.option.action(view(start))
            if first >= 0 and self._keeps(start, first) and (
                    best is None or local.option.expected_duration < best.option.expected_duration):
                best = local
        if best is None:
            return no_bid(self.robot, round), None
        option = Preparation.of(best.option, view, self._keeps)
        value = self.values(context.progress) + best.option.expected_duration
        q = context.progress
        cand = Candidate(option, best.component, best.source, best.target, "prepare " + best.name,
                         best.transition, value, ((1.0, q),), start, q)
        return Bid(self.robot, round, value, cand.name, cand.transition,
                   best.option.expected_duration, cand.outcomes, q,
                   tuple(sorted(self.private(start))), {}), cand

    def _keeps(self, state: int, action: int) -> bool:
        """``action`` is enabled in ``state`` and none of its outcomes changes a label."""
        if action not in self.mdp.enabled(state):
            return False
        labels = self.mdp.labels(state)
        for e in self.mdp.actions[action].effects:
            nxt = self.mdp.successor(state, action, e.outcome)
            if nxt is not None and self.mdp.labels(nxt) != labels:
                return False
        return True

    def penalize(self, candidate: Candidate) -> None:
        """Make this option less attractive after it failed (until its component moves)."""
        key = (candidate.component, candidate.source, candidate.target)
        self.penalties[key] = self.penalties.get(key, 0.0) + self.penalty

    def forgive(self, q_before, q_after) -> None:
        """A component moved: the failures on its old moves no longer count."""
        for i, (a, b) in enumerate(zip(q_before, q_after)):
            if a != b:
                for key in [k for k in self.penalties if k[0] == i and k[1] == a]:
                    del self.penalties[key]

    # -- internals ------------------------------------------------------------

    def _transition(self, i: int, s, t) -> str:
        """``<pattern>: <from> -> <to>`` in the component's state names."""
        label, comp = self.automaton.labels[i], self.automaton.components[i]
        short = [n[len(label) + 1:] if n.startswith(label + ":") else n
                 for n in (comp.state_name(s), comp.state_name(t))]
        return f"{label}: {short[0]} -> {short[1]}"

    def _assignment(self, state: int) -> dict:
        return self._assignments.get(state, lambda: self.mdp.state(state))

    def _partial(self, dnf, others) -> tuple:
        return self._partials.get((dnf, others & G.props(dnf)),
                                  lambda: partial(dnf, others, self.vocabulary))

    def _partial_alive(self, j: int, s, others) -> tuple:
        """Component j has some successor: the disjunction of all its guards at s."""
        alive = self._alive.get((j, s))
        if alive is None:
            alive = self._alive[(j, s)] = G.dnf_or(*(g for g, _ in self.automaton.components[j].edges(s)))
        return self._partial(alive, others)

    def _partial_loop(self, j: int, s, others) -> tuple:
        loop = self._loops.get((j, s))
        if loop is None:
            edges = self.automaton.components[j].edges(s)
            loop = self._loops[(j, s)] = next((g for g, t in edges if t == s), G.FALSE_DNF)
        return self._partial(loop, others)

    def _plan(self, start: int, goal: tuple, constraint: tuple) -> Option | None:
        """The option from ``start``: one solve per (goal, constraint) serves every start."""
        solution = self._solutions.get((goal, constraint),
                                       lambda: solve(self.mdp, goal, constraint, self.cache))
        return solution.at(start)

    def _violation(self, q) -> float:
        """The value of an outcome that breaks the task: far worse than any progress."""
        return self.values(q) + VIOLATION_MOVES * self.values.typical


def _moved(q, changes) -> tuple:
    if not changes:
        return q
    nq = list(q)
    for j, t in changes:
        nq[j] = t
    return tuple(nq)
