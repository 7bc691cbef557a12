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

import math
import operator
from dataclasses import dataclass
from typing import Any

from skillweave.coordinator import guards
from skillweave.coordinator.auction import Bid, Context, no_bid
from skillweave.coordinator.invariants import Reach
from skillweave.coordinator.knowledge import Profile, derived, profile, transient_propositions
from skillweave.coordinator.preparation import Preparation, next_iteration
from skillweave.coordinator.values import ValueTable, makespan, schedule
from skillweave.memo import Memo
from skillweave.policy.planner import Option, Solution, solve, solve_many

MEMO_LIMIT = 20_000  # entries per robot memo (options, assignments, partial guards)
SOLUTIONS_KEPT = 2_048  # solved options (every start state) kept per robot
REACHES_KEPT = 1_024   # start states whose reachable states are kept per robot
VIOLATION_MOVES = 100  # an outcome that violates the task counts as this many extra moves
PROGRESS_EPS = 1e-6    # s: an option makes progress if it lowers the expected V by more
FLOW_WEIGHT = 0.25     # of the robots' mean finish time in a bid's value, after the team's finish
_PROBABILITY = operator.itemgetter(0)   # of a (probability, changes) outcome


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
    solution: Any = None   # the option solved for every start (durations from elsewhere)


@dataclass(frozen=True)
class Candidate(Move):
    """A move valued in one round's context."""

    value: float
    outcomes: tuple        # (probability, progress) pairs
    end: int               # the most likely absorbing MDP state
    next_progress: Any
    durations: tuple = ()  # (component, seconds) of this robot's next moves from ``end``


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
                return guards.TRUE_DNF
            out.append(tuple(kept))
    return guards.simplify(out) if len(out) > 1 else tuple(out)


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
        self._partials = Memo(MEMO_LIMIT)
        self._solutions = Memo(SOLUTIONS_KEPT)
        self._reach = Memo(REACHES_KEPT)          # start -> what the robot can get to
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

    def candidates(self, context: Context, start: int, running=None,
                   busy: float = 0.0) -> list[Candidate]:
        """Every option of this robot from MDP state ``start`` in ``context``, best first.

        Options expected to bring the iteration's end closer (fewer pending moves) come
        before those that only enable others (leaving a station, say), so a robot never
        prefers a short pointless move to progress; within each group, lowest value.
        ``running``: ``(component, target, name, seconds)`` of the option the robot is
        executing, whose value is credited with ``seconds`` (those already put into its
        current behaviour, plus what switching would cost), at most its duration.
        ``busy``: the seconds before this robot can begin (see `bid`).

        What the options are depends only on this robot's components of the progress,
        the others' propositions they mention and ``start``; that part is memoized, so
        a later round or auction that changed only other components just re-values.
        """
        local = [c for c in self._local_options(context, start) if not self._revisit(c)]
        price = _Pricing(self, context, start, local, busy, running)
        ranked = sorted(((price.rank(c), c) for c in local), key=lambda x: x[0])
        return [price.candidate(c) for _, c in ranked]

    def best(self, context: Context, start: int, running=None,
             busy: float = 0.0) -> Candidate | None:
        """The first of `candidates`, ranking every option but building only the winner."""
        local = [c for c in self._local_options(context, start) if not self._revisit(c)]
        if not local:
            return None
        price = _Pricing(self, context, start, local, busy, running)
        return price.candidate(min(local, key=price.rank))

    def _revisit(self, local: Planned) -> bool:
        """A move of a component already visited this round back into acceptance (drive
        to a checked station again): it cannot shorten the iteration, so it is no option."""
        i, t = local.component, local.target
        pending = self.values.pending
        return (pending is not None and i not in pending
                and bool(self.automaton.components[i].accepting_marks(t)))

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
        robot's outcomes are read (`_imagined`). Options are planned with their
        conditions as they are where the robot can get to from ``start`` (`invariants`).
        """
        now = self.mdp.labels(start)
        reach = self._reach.get(start, lambda: Reach.of(self.mdp, start))
        comps = self.automaton.components
        marks = {j: comps[j].accepting_marks(q[j]) for j in self.relevant}
        loops = {}
        for j in self.relevant:
            # a component in an accepting state has been visited this round: it may move
            # along (a robot leaves the station it checked), it only must not break
            loop = (self._partial_alive(j, q[j], others) if marks[j]
                    else self._partial_loop(j, q[j], others))
            # a component whose self-loop the present letter breaks moves with the next
            # event anyway: it constrains nothing (as one taken by an earlier round)
            if j not in taken and guards.holds(loop, now):
                loops[j] = loop
        constraint = tuple(d for d in loops.values() if d != guards.TRUE_DNF)
        planned_constraint = reach.simplified(constraint)   # it holds in start: never false
        # at the goal the other components may stay or move along (one observation can
        # move several: knowing the need moves both check_supplies patterns), but none
        # may lose every successor
        alive = {j: self._partial_alive(j, q[j], others) for j in self.relevant if j not in taken}
        if any(d == guards.FALSE_DNF for d in alive.values()):
            return []
        moves = []
        for i in self.relevant:
            s, kept = q[i], marks[i]
            for g, t in comps[i].edges(s):
                # never a move of its own out of acceptance (leaving a checked station):
                # staying is as good for the task, and the drive is wasted
                if t == s or (kept and kept - comps[i].accepting_marks(t)):
                    continue
                goal_i = self._partial(g, others)
                if goal_i == guards.FALSE_DNF or goal_i == guards.TRUE_DNF:
                    continue
                goal = (goal_i,) + tuple(d for j, d in alive.items() if j != i and d != guards.TRUE_DNF)
                planned_goal = reach.simplified(goal)
                if not planned_goal or guards.FALSE_DNF in planned_goal:  # held, or out of reach
                    continue
                moves.append((i, s, t, goal_i, (goal, constraint, planned_goal, planned_constraint)))
        self._prepare([posed for *_, posed in moves])
        ends: dict = {}   # outcome state -> (as `_imagined`, its changes): the options share most
        staying: dict = {}   # end state -> its changes, staying where the letter breaks
        out = []
        for i, s, t, goal_i, posed in moves:
            solution = self._solution(*posed)
            option = solution.at(start)
            if option is None or option.expected_duration <= 0.0:
                continue
            outcomes: dict = {}
            for p, state in option.outcomes:
                seen = ends.get(state)
                if seen is None:
                    imagined = self._imagined(state, start, expected)
                    seen = ends[state] = (imagined, self._changes(q, others, imagined))
                outcomes[seen[1]] = outcomes.get(seen[1], 0.0) + p
            total = sum(outcomes.values()) or 1.0
            outcomes = [(p / total, c) for c, p in outcomes.items()]
            if len({p for p, _ in outcomes}) == len(outcomes):   # no ties: by probability
                outcomes.sort(key=_PROBABILITY, reverse=True)
            else:
                outcomes.sort(key=lambda x: (-x[0], repr(x[1])))
            end = ends[max(option.outcomes, key=lambda x: (x[0], -x[1]))[1]][0]
            most_likely = staying.get(end)
            if most_likely is None:
                most_likely = staying[end] = self._changes(q, others, end, keep=True)
            transition = self._transition(i, s, t)
            out.append(Planned(option, i, s, t, "reach " + guards.show(goal_i), transition,
                               tuple(outcomes), end, most_likely, solution))
        return out

    def _changes(self, q, others, state: int, keep: bool = False) -> tuple:
        """How this robot's components move when it ends in MDP ``state``: ``(j, q_j')``
        pairs; ``q_j'`` None when the letter breaks the task (``keep``: stay instead)."""
        letter = self.mdp.labels(state) | others
        comps, out = self.automaton.components, []
        for j in self.relevant:
            nxt = comps[j].successors(q[j], letter)   # it reads its own part (as in a product)
            t = nxt[0] if nxt else (q[j] if keep else None)
            if t != q[j]:
                out.append((j, t))
        return tuple(out)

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
        best = self.best(context, self.start_state(context, state), running, busy)
        if best is None:
            return no_bid(self.robot, round), None
        end_state = self._assignment(best.end)
        knowledge = {v: end_state[v] for v in self.profile.table
                     if end_state[v] != context.knowledge.get(v)}
        return Bid(self.robot, round, best.value, best.name, best.transition,
                   best.option.expected_duration + busy, best.outcomes, best.next_progress,
                   tuple(sorted(self.private(best.end))), knowledge, best.durations), best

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
        # others is often empty (no teammate holds anything yet): then so is its part in dnf
        return self._partials.get((dnf, others & guards.props(dnf) if others else others),
                                  lambda: partial(dnf, others, self.vocabulary))

    def _partial_alive(self, j: int, s, others) -> tuple:
        """Component j has some successor: the disjunction of all its guards at s."""
        return self._partial(self.automaton.components[j].alive(s), others)

    def _partial_loop(self, j: int, s, others) -> tuple:
        loop = self._loops.get((j, s))
        if loop is None:
            edges = self.automaton.components[j].edges(s)
            loop = self._loops[(j, s)] = next((g for g, t in edges if t == s), guards.FALSE_DNF)
        return self._partial(loop, others)

    def _prepare(self, posed) -> None:
        """Solve together the options of ``posed`` (the arguments of `_solution`) not
        solved yet (`solve_many`: on small models several cost about what one does alone)."""
        todo = [p for p in dict.fromkeys(posed) if p not in self._solutions]
        pairs = list(dict.fromkeys((g, c) for _, _, g, c in todo))  # each planned pair once
        planned = dict(zip(pairs, solve_many(self.mdp, pairs, self.cache)))
        for goal, constraint, planned_goal, planned_constraint in todo:
            solution = planned[planned_goal, planned_constraint]
            self._solutions.get((goal, constraint, planned_goal, planned_constraint),
                                lambda s=solution, g=goal, c=constraint: s.posed(g, c))

    def _solution(self, goal: tuple, constraint: tuple, planned_goal: tuple,
                  planned_constraint: tuple) -> Solution:
        """The option for ``goal`` and ``constraint``, planned for ``planned_goal`` and
        ``planned_constraint`` (the same wherever the robot can get to from the start,
        `invariants`): one solve per pair planned. The executor tests the conditions
        posed: they end the option if the team changes what this robot cannot."""
        return self._solutions.get(
            (goal, constraint, planned_goal, planned_constraint),
            lambda: solve(self.mdp, planned_goal, planned_constraint, self.cache).posed(goal, constraint))


class _Pricing:
    """The values of one robot's options in one round: the team's expected finish time.

    For each outcome of an option, the work left is list-scheduled (`schedule`) over
    the team, every robot free when the round's context says (the options awarded in
    earlier rounds), this one once its option is done. The work is one job per pending
    component: for a component still where the round found it, its next move as this
    robot planned it -- from where the option ends, for this robot, and from where it
    stands now, for the others (a robot knows only its own skills) -- plus the typical
    duration per further move to acceptance; for a component the outcome moved, the
    typical duration per move. Jobs are stretched by what the team learned about that
    progress (`ValueTable.scale`). The value is the finish time plus `FLOW_WEIGHT` of
    the robots' mean finish: of two allocations that end together, the one that frees
    robots earlier (and so absorbs a surprise better) wins. So a far station that
    would end the iteration last goes to a robot early, and a robot whose work would
    finish after another's does not take it.
    """

    def __init__(self, model: TaskModel, context: Context, start: int, local: list, busy: float,
                 running):
        self.model, self.q, self.busy, self.running = model, context.progress, busy, running
        shared = model.mdp.shared_variables
        self.shared = {v: x for v, x in model._assignment(start).items() if v in shared}
        others = [r for r in context.labels if r != model.robot]
        self.others = [float(context.free.get(r, 0.0)) for r in others]
        self.reach = [context.durations.get(r, {}) for r in others]
        self.nexts = [c for c in local if c.source == self.q[c.component]]
        own: dict[int, float] = {}
        for c in self.nexts:
            own[c.component] = min(c.option.expected_duration, own.get(c.component, math.inf))
        self.own = own
        self._memo: dict = {}

    def rank(self, local: Planned) -> tuple:
        """(0 if the option lowers the pending moves, else 1; value; name)."""
        values, q = self.model.values, self.q
        here = values.prior(q)
        expected = sum(p * (VIOLATION_MOVES * values.typical if any(x is None for _, x in c)
                            else values.moved(q, c, None)) for p, c in local.changes)
        return (0 if expected < here - PROGRESS_EPS else 1, self.value(local), local.name)

    def value(self, local: Planned) -> float:
        model, i, t = self.model, local.component, local.target
        duration = local.option.expected_duration
        run = self.running
        if run is not None and run[:3] == (i, t, local.name):
            duration -= min(run[3], duration)
        mine = self._after(local)
        free = self.busy + duration
        total = sum(p * self._finish(change, free, mine) for p, change in local.changes)
        return total + model.penalties.get((i, local.source, t), 0.0)

    def _after(self, local: Planned) -> tuple:
        """``(component, seconds)``: this robot's next moves from where ``local`` ends."""
        key = ("after", local.end, local.component)
        got = self._memo.get(key)
        if got is None:
            # where the option ends, with the knowledge as it is now: the plans of this
            # round hold there (the option's own observations would void them)
            end = self.model.settled(local.end, self.shared)
            best: dict[int, float] = {}
            for c in self.nexts:
                if c.component != local.component and c.solution is not None:
                    d = float(c.solution.duration[end])
                    if d < best.get(c.component, math.inf):
                        best[c.component] = d
            got = self._memo[key] = tuple(sorted(best.items()))
        return got

    def _finish(self, change: tuple, free: float, mine: tuple) -> float:
        key = (change, free, mine)
        got = self._memo.get(key)
        if got is None:
            got = self._memo[key] = self._schedule(change, free, dict(mine))
        return got

    def _schedule(self, change: tuple, free: float, mine: dict) -> float:
        values, q, typical = self.model.values, self.q, self.model.values.typical
        if any(x is None for _, x in change):   # the task would break: worse than any progress
            return free + values(q) + VIOLATION_MOVES * typical
        nq = _moved(q, change)
        jobs = []
        for j, s in enumerate(nq):
            w = values.work(j, s)
            if w <= 0.0:
                continue
            if s == q[j]:      # its next move as each robot said it would take it
                rest = w - typical
                job = [r[j] + rest if j in r else w for r in self.reach]
                job.append(mine.get(j, self.own.get(j, typical)) + rest)
            else:
                job = [w] * (len(self.reach) + 1)
            jobs.append(job)
        if values.learned and jobs:
            k = values.scale(nq, makespan([0.0] * len(jobs[0]), [min(d) for d in jobs]))
            jobs = [[d * k for d in job] for job in jobs]
        finish = schedule(self.others + [free], jobs)
        return max(finish) + FLOW_WEIGHT * sum(finish) / len(finish)

    def candidate(self, local: Planned) -> Candidate:
        q = self.q
        outcomes = tuple((p, _moved(q, change)) for p, change in local.changes)
        return Candidate(local.option, local.component, local.source, local.target, local.name,
                         local.transition, self.value(local), outcomes, local.end,
                         _moved(q, local.most_likely), self._after(local))


def _moved(q, changes) -> tuple:
    if not changes:
        return q
    nq = list(q)
    for j, t in changes:
        nq[j] = t
    return tuple(nq)
