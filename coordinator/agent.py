"""Each robot's task layer, and the team that wires the robots together for the shell.

An `Agent` is a replicated state machine over its team's ordered messages: every
agent applies the same *reports* (to its `Replica`: progress, knowledge, values) and
the same *bids* in the same total order (the transport's), so all agents award the
same auctions, without a leader.

- A report that changes progress or knowledge, or ends an option, starts a new
  auction (a new *epoch*); every agent bids in the rounds in which it holds no
  option yet, from the state its robot's committed action is expected to reach.
- When the auction is complete, each agent starts its award in its policy executor;
  it keeps its running option when the award is the same option (same component,
  target state and goal), and stops it when the new allocation took it away.
  Robots never wait for each other to finish.
- An option that fails (the top rung of the recovery ladder) is reported; its robot
  penalizes that option in its later bids, so another robot may take over.
- When a task iteration completes, every agent resets the shared variables that
  reset per iteration to their initial values.
- A robot that is lost (its process died) leaves the team at one point of the total
  order: every agent drops its labels from the team's letter and starts a new auction
  without it, so its option goes to another robot. A restarted robot joins with
  ``rejoin=True``: it takes the team's state (progress, knowledge, learned values) from
  the welcome, reports its own labels, and the auction that follows includes it.

Before any of it, the team checks that the task is feasible (`feasibility.check`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, fields
from typing import Any, Mapping, Sequence

from skillweave.clock import Clock
from skillweave.coordinator import feasibility
from skillweave.coordinator.auction import Auction, Bid, encode, no_bid
from skillweave.coordinator.automata import Monitor
from skillweave.coordinator.knowledge import Profile, merge
from skillweave.coordinator.preparation import Preparation
from skillweave.coordinator.replica import Replica
from skillweave.coordinator.task_model import Candidate, TaskModel
from skillweave.coordinator.values import ValueTable
from skillweave.coordinator.transport import Bus, Endpoint, Message
from skillweave.events import (AUCTION_AWARD, AUCTION_BID, Event, EventBus, KNOWLEDGE_OBSERVED,
                               LABELS_CHANGED, LOG, OPTION_FAILED, OPTION_FINISHED,
                               OPTION_STARTED, TEAM_MEMBER_JOINED, TEAM_MEMBER_LOST)
from skillweave.policy.executor import ExecutorSettings, PolicyExecutor
from skillweave.policy.regions import OpenMDP
from skillweave.userfiles import unknown_key

TOPIC = "team"
PROFILE = "profile"


@dataclass(frozen=True)
class Settings:
    """Task-layer settings, given to an Agent as a mapping (e.g. from a scenario file)."""

    typical_duration: float = 30.0    # s per component move, for the initial values
    learning_rate: float = 0.3        # of the temporal-difference update
    failure_penalty: float = 120.0    # s added to an option's value per failure
    retry: float = 0.5                # s before a message is re-sent
    retries: int = 8                  # of a request before giving up
    executor_retries: int = 2         # retries of a failed action in the executor
    switch_cost: float = 10.0         # s a robot saves by keeping its running option
    queue: int = 2                    # options one robot may be given in one auction

    @staticmethod
    def problems(value: Mapping) -> list[tuple[str, str]]:
        """``(key, message)`` for every mistake in a settings mapping (for validators)."""
        if not isinstance(value, Mapping):
            return [("", "expected a mapping of coordination settings")]
        known = {f.name: f.type for f in fields(Settings)}
        out = []
        for key, v in value.items():
            if key not in known:
                out.append((key, unknown_key(key, sorted(known), noun="setting")))
            elif isinstance(v, bool) or not isinstance(v, (int, float)) or v < 0 \
                    or (known[key] == "int" and not isinstance(v, int)):
                out.append((key, f"expected a non-negative {'whole number' if known[key] == 'int' else 'number'}"))
        return out

    @staticmethod
    def of(value: "Settings | Mapping | None") -> "Settings":
        """Settings from a mapping; a mistake raises ValueError naming the key."""
        if isinstance(value, Settings):
            return value
        value = dict(value or {})
        bad = Settings.problems(value)
        if bad:
            raise ValueError("; ".join(f"{k}: {m}" if k else m for k, m in bad))
        return Settings(**value)


@dataclass(frozen=True, eq=False)
class TeamContext:
    """What the agents of one team share: the task, the team's bus (``transport``), the
    clock, the event bus, the behaviour library, the task-layer settings (a Settings or
    a mapping) and ``compiled``, a memo of MDPs the members share (`SkillMDP.compile`)."""

    task: Any
    transport: Bus
    clock: Clock
    events: EventBus
    library: Any
    settings: "Settings | Mapping | None" = None
    compiled: dict | None = None


class Agent:
    """One robot's task layer. Call `tick` every simulation step."""

    def __init__(self, name: str, robot_model, resources: Mapping[str, Any], context: TeamContext,
                 cache=None, initial: Mapping | None = None, rng=None):
        clock, events = context.clock, context.events
        self.name, self.clock, self.events, self.bus = name, clock, events, context.transport
        self.settings = s = Settings.of(context.settings)
        self.mdp = robot_model.mdp.compile(resources, initial, context.compiled,
                                           open_mdp=OpenMDP.of)
        self.automaton = context.task.automaton()
        self.values = ValueTable(self.automaton, s.typical_duration, s.learning_rate)
        self.model = TaskModel(name, self.automaton, self.mdp, self.values, cache,
                               penalty=s.failure_penalty)
        self.executor = PolicyExecutor(self.mdp, context.library, resources, clock, events, name,
                                       ExecutorSettings(retries=s.executor_retries), rng=rng, cache=cache)
        self.executor.on_state(self._on_state)
        self.profile = self.model.profile
        self.replica = Replica(self.automaton, self.values, self.profile,
                               frozenset(self.model.transient_props), self._emit, self._observe,
                               self.model.forgive)
        self.endpoint: Endpoint | None = None
        self._team: tuple[str, ...] = ()
        self.profiles: dict[str, Profile] = {name: self.profile}
        self.epoch = 0
        self.auction: Auction | None = None
        self.running: Candidate | None = None
        self._queue: list[Candidate] = []   # awarded to run after the running option
        self._durations: dict[str, dict] = {}   # robot -> its last award's next-move durations
        self._offered: dict[int, Candidate | None] = {}
        self._started_at = 0.0
        self._last_outcome = 0.0          # when the running behaviour began
        self._started_progress = None
        self._started_iteration = 0
        self._started_pending: frozenset | None = None
        self._backlog: list[Message] = []
        self._report: dict | None = None
        self._shared = {v: self.mdp.state(self.executor.state)[v] for v in self.profile.table}
        self._own_labels = self.mdp.labels(self.executor.state)
        self._private_sent: list[str] = []
        self._stopping = False
        self._next: Any = _KEEP

    # -- wiring ---------------------------------------------------------------

    @property
    def team(self) -> tuple[str, ...]:
        """The live members, sorted; the values' finish-time estimate spreads work over them."""
        return self._team

    @team.setter
    def team(self, names) -> None:
        self._team = tuple(names)
        self.values.robots = max(1, len(self._team))

    @property
    def vocabulary(self) -> frozenset:
        """The propositions this robot can make true in some state of its model."""
        return self.mdp.producible()

    def join(self, team: Sequence[str], rejoin: bool = False) -> None:
        """Connect to the team's bus (called by `Team`); ``rejoin``: the team runs already,
        this robot (restarted) asks to be let in and takes the team's state."""
        self.team = () if rejoin else tuple(sorted(team))
        ep = self.endpoint = Endpoint(self.name, sorted(team), self.bus, self.clock,
                                      retry=self.settings.retry, retries=self.settings.retries,
                                      joining=rejoin)
        ep.subscribe(TOPIC, self._deliver)
        ep.serve(PROFILE, lambda body, sender: {
            "profile": self.profile.to_body(), "transient": sorted(self.model.transient_props)})
        ep.on_member = lambda change, name: self._deliver((change, name))
        ep.state_for = self._state
        ep.on_welcome = self._welcome

    def start(self) -> None:
        """Ask every peer for its knowledge profile and report the initial labels (a
        rejoining robot does so once the team's welcome came)."""
        if self.endpoint.joining:
            return
        for peer in self.endpoint.peers:
            self._ask_profile(peer)
        self._report_labels()

    def _report_labels(self) -> None:
        self._private_sent = sorted(self.model.private(self.executor.state))
        self._report = {"labels": self._private_sent, "observed": {}}
        self._flush_report()

    def _ask_profile(self, peer: str) -> None:
        def got(body, peer=peer):
            if body is None:  # no answer after the retries: keep asking, while it is a member
                if peer in self.team:
                    self._ask_profile(peer)
                return
            self.profiles[peer] = Profile.from_body(body["profile"])
            self.replica.transients |= frozenset(body["transient"])
            self._on_ready()
        self.endpoint.request(peer, PROFILE, {}, got)

    def _on_ready(self) -> None:
        if self.ready:
            self._merge_profiles()
            for v, x in self.model.team.initial.items():
                self.replica.knowledge.setdefault(v, x)
            self._drain()

    def _merge_profiles(self) -> None:
        """The team's knowledge profile: of every robot ever in it (what a lost robot
        knew of the world stays knowledge), the same in every agent."""
        self.model.team = self.replica.team = merge(self.profiles[r] for r in sorted(self.profiles))

    @property
    def ready(self) -> bool:
        return bool(self.team) and all(r in self.profiles for r in self.team)

    # -- membership -----------------------------------------------------------

    def _member(self, change: str, name: str) -> None:
        """A robot left or joined, at the same point of the total order for every agent."""
        if change == "left" and name == self.name:    # the team went on without us
            self._emit(LOG, level="error", message="the team lost this robot; it asks to rejoin")
            self.team, self.auction, self._next = (), None, None
            if self.running is not None and not self._stopping:
                self._stopping = True
                self.executor.stop()
        elif change == "left" and name in self.team:
            self.team = tuple(r for r in self.team if r != name)
            self.replica.leave(name)
            self._emit(TEAM_MEMBER_LOST, member=name)
            self._new_auction()          # its option goes to whoever bids best for it
        elif change == "joined" and name not in self.team:
            self.team = tuple(sorted((*self.team, name)))
            self.replica.join(name)      # its labels come with its first report
            self._emit(TEAM_MEMBER_JOINED, member=name)

    def _state(self) -> dict:
        """What a joining robot needs of this one's replica, at the point it is admitted."""
        return {"team": list(self.team), "epoch": self.epoch, "replica": self.replica.snapshot(),
                "profiles": {r: p.to_body() for r, p in self.profiles.items()},
                "transient": sorted(self.replica.transients)}

    def _welcome(self, state: dict) -> None:
        """The team let this robot in: take its state, then report where this robot is."""
        self.team = tuple(sorted({*state["team"], self.name}))
        self.epoch, self.auction = state["epoch"], None
        self.profiles = {r: Profile.from_body(b) for r, b in state["profiles"].items()}
        self.profiles[self.name] = self.profile
        self.replica.transients |= frozenset(state["transient"])
        self._merge_profiles()
        self.replica.restore(state["replica"])
        self.replica.join(self.name)
        self._emit(TEAM_MEMBER_JOINED, member=self.name)
        self._observe(self.replica.knowledge)
        self._report_labels()

    # -- the tick -------------------------------------------------------------

    def tick(self) -> None:
        """Handle messages, tick the executor, send what is due. Cheap when idle."""
        ep = self.endpoint
        ep.poll()
        self.executor.tick()
        if self._report is not None and not ep.joining:   # joining: the welcome's state first
            self._flush_report()
        ep.flush()

    @property
    def monitor(self) -> Monitor:
        return self.replica.monitor

    @property
    def progress(self):
        return self.monitor.state

    @property
    def letter(self) -> frozenset:
        """The team's propositions as this agent knows them (`Replica.letter`)."""
        return self.replica.letter

    # -- own execution --------------------------------------------------------

    def _on_state(self, state: int) -> None:
        self._last_outcome = self.clock.now()
        labels = self.mdp.labels(state)
        assignment = self.mdp.state(state)
        observed = {v: assignment[v] for v in self._shared if assignment[v] != self._shared[v]}
        for v, x in observed.items():
            self._shared[v] = x
            self._emit(KNOWLEDGE_OBSERVED, variable=v, value=x)
        if labels != self._own_labels:
            self._own_labels = labels
            self._emit(LABELS_CHANGED, labels=sorted(labels))
        private = sorted(self.model.private(state))
        if observed or private != self._private_sent:
            report = self._report or {"observed": {}}
            report["labels"] = self._private_sent = private
            report["observed"] = {**report["observed"], **observed}
            self._report = report

    def _on_done(self, result) -> None:
        cand, self.running = self.running, None
        stopping, self._stopping = self._stopping, False
        duration = self.clock.now() - self._started_at
        self._emit(OPTION_FINISHED, option=cand.name, status=result.status, duration=duration)
        if result.status == "failed":   # "violated" is an outcome: progress went elsewhere
            self._emit(OPTION_FAILED, option=cand.name, reason=result.reason)
            self.model.penalize(cand)
        if not (stopping and result.status == "stopped"):   # a stop we asked for is no news
            report = self._report or {"observed": {}}
            report["ended"] = {"option": cand.name, "status": result.status, "duration": duration,
                               "from": encode(self._started_progress),
                               "pending": None if self._started_pending is None
                               else sorted(self._started_pending),
                               "iteration": self._started_iteration,
                               "prepared": isinstance(cand.option, Preparation)}
            self._report = report
        if stopping:
            self._start_next()
        elif result.status == "succeeded" and self._queue:
            self._follow_queue()

    def _follow_queue(self) -> None:
        """Start the option awarded to run next, if it can act where the robot is (the
        auction this end starts may still replace it); else wait for that auction."""
        cand, self._queue = self._queue[0], self._queue[1:]
        if cand.option.action(self.model.settled(self.executor.state)) >= 0:
            self._next = cand
            self._start_next()
        else:
            self._queue = []

    def _flush_report(self) -> None:
        report, self._report = self._report, None
        self.endpoint.publish(TOPIC, {"type": "report", **report})

    # -- the replicated state machine ----------------------------------------

    def _deliver(self, m: "Message | tuple[str, str]") -> None:
        self._backlog.append(m)
        if self.ready:
            self._drain()

    def _drain(self) -> None:
        while self._backlog:
            m = self._backlog.pop(0)
            if isinstance(m, tuple):
                self._member(*m)
                self._on_ready()         # a lost robot may have been the one not heard yet
            elif m.body["type"] == "report":
                self._apply_report(m.sender, m.body)
            elif m.body["type"] == "bid":
                self._apply_bid(m.body)

    def _apply_report(self, robot: str, body: dict) -> None:
        if self.replica.apply(robot, body, len(self.team)):
            self._new_auction()

    def _observe(self, values: Mapping[str, str]) -> None:
        mine = {v: x for v, x in values.items() if v in self._shared}
        if not mine:
            return
        self._shared.update(mine)
        current = self.mdp.state(self.executor.state)
        if any(current[v] != x for v, x in mine.items()):
            self.executor.observe(mine)

    def _new_auction(self) -> None:
        self.epoch += 1
        self._offered = {}
        self._queue = []
        # what each robot said its next moves take after its last award: the first
        # rounds price the team's work with it (robots awarded now overwrite it)
        self.auction = Auction(self.epoch, self.team, self.replica.context(dict(self._durations)),
                               self.settings.queue)
        self._bid()

    def committed(self) -> tuple[int, float]:
        """The MDP state this robot can next decide in, and the seconds until then.

        Inside an action it cannot interrupt (a drive) that is the state the action is
        expected to reach, once its remaining time is over: a new option starts only
        there, so that is where it must be planned from. Otherwise the present state."""
        ex = self.executor
        state, name = ex.state, ex.action
        if name is None:
            return state, 0.0
        index = self.mdp.action_index(name)
        action = self.mdp.actions[index]
        effects = [e for e in action.effects if e.assign]
        if action.preemptible or not effects:
            return state, 0.0
        try:
            duration = self.mdp.duration(state, index)
        except KeyError:          # the team's news disabled it meanwhile: it still ends
            duration = 0.0
        likely = max(effects, key=lambda e: e.probability)
        remaining = max(0.0, duration - (self.clock.now() - self._last_outcome))
        return self.mdp.successor(state, index, likely.outcome), remaining

    def _bid(self) -> None:
        a = self.auction
        if self.name not in a.bidders:
            return
        if a.holds(self.name):           # a queued option: from where the last one ends
            bid, cand = self._queued_bid(a)
        else:
            state, busy = self.committed()
            run = self.running
            # the running option is credited with what switching would cost, and, from the
            # present state, with the seconds already put into its running behaviour
            done = 0.0 if busy or run is None else self.clock.now() - self._last_outcome
            running = None if run is None else (run.component, run.target, run.name,
                                                done + self.settings.switch_cost)
            bid, cand = self.model.bid(a.context, a.round, state, running, busy)
            if cand is None:                 # nothing in this iteration: prepare the next
                bid, cand = self.model.prepare(a.context, a.round, state)
        self._offered[a.round] = cand
        if cand is not None:
            self._emit(AUCTION_BID, round=a.round, option=bid.option, transition=bid.transition,
                       expected_duration=bid.expected_duration, value=bid.value)
        self.endpoint.publish(TOPIC, {"type": "bid", "epoch": a.epoch, **bid.to_body()})

    def _queued_bid(self, a: Auction) -> tuple[Bid, Candidate | None]:
        """A bid for an option to run after this robot's last award in ``a``: planned
        from where that one is expected to end, free once it is done. Never after a
        preparation (it ends wherever its actions stop keeping the labels)."""
        last = max([a.awards[self.name], *a.queued.get(self.name, ())], key=lambda b: b.round)
        cand = self._offered.get(last.round)
        if cand is None or isinstance(cand.option, Preparation):
            return no_bid(self.name, a.round), None
        # it starts from the knowledge the earlier rounds expect (its own last option's too)
        ahead = dataclasses.replace(a.context, facts=None)
        return self.model.bid(ahead, a.round, cand.end, None, last.expected_duration)

    def _apply_bid(self, body: dict) -> None:
        a = self.auction
        if a is None or body["epoch"] != a.epoch:
            return
        winner = a.offer(Bid.from_body(body))
        if winner is not None:
            self._durations[winner.robot] = dict(winner.durations)
        if winner is not None and winner.robot == self.name:
            self._emit(AUCTION_AWARD, round=winner.round, winner=winner.robot,
                       option=winner.option, transition=winner.transition, value=winner.value)
        if a.done:
            self._take(a)
        elif winner is not None:
            self._bid()

    def _take(self, a: Auction) -> None:
        """Follow the allocation: keep, replace or stop the running option."""
        award = a.awards.get(self.name)
        cand = self._offered.get(award.round) if award else None
        self._queue = [self._offered[b.round] for b in a.queued.get(self.name, ())]
        run = self.running
        if run is not None and cand is not None and not self._stopping and \
                (run.component, run.target, run.name) == (cand.component, cand.target, cand.name):
            self._next = _KEEP
            return
        self._next = cand                # (if a stop is under way: start it again after)
        if run is not None and not self._stopping:
            self._stopping = True
            self.executor.stop()         # ends now or once the behaviour was preempted
        self._start_next()

    def _start_next(self) -> None:
        cand, self._next = self._next, _KEEP
        if cand is _KEEP:
            return
        if self.executor.busy:          # still stopping: start once it has
            self._next = cand
            return
        if cand is None:
            return
        # the last outcome's event is over: its transient variables (what was just
        # unloaded) must not make the new option's goal hold before it did anything
        self.executor.state = self.model.settled(self.executor.state)
        self.running = cand
        self._started_at = self._last_outcome = self.clock.now()
        self._started_progress = self.monitor.state
        self._started_iteration = self.monitor.iterations
        self._started_pending = self.values.pending
        self._emit(OPTION_STARTED, option=cand.name, transition=cand.transition)
        self.executor.start(cand.option, self._on_done, partial=isinstance(cand.option, Preparation))

    def _emit(self, kind: str, **data) -> None:
        self.events.emit(Event(self.clock.now(), kind, self.name, "", data))


_KEEP = object()  # no change of option pending


class Team:
    """The agents of one run on one bus: checks feasibility, starts and ticks them."""

    def __init__(self, agents: Sequence[Agent], transport: Bus):
        names = [a.name for a in agents]
        if len(set(names)) != len(names):
            raise ValueError(f"robot names must be unique: {names}")
        self.agents = list(agents)
        self.transport = transport
        for a in self.agents:
            a.join(names)

    def start(self) -> None:
        """Raise `feasibility.TaskInfeasible` before anything runs; else start every agent."""
        producible = frozenset().union(*(a.vocabulary for a in self.agents))
        feasibility.check(self.agents[0].automaton, producible)
        for a in self.agents:
            a.start()

    def tick(self) -> None:
        for a in self.agents:
            a.tick()
