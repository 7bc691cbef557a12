"""Sequential auctions over options (paper section 6.2, after Schillinger et al. 2018).

An auction runs in rounds. In each round every robot that holds no option yet bids
its best option, planned from the auction's *context*: the progress and the robots'
end states that the options awarded in earlier rounds are expected to reach. The
lowest value wins (ties: the robot name), the context moves on by the winner's most
likely outcome, and the next round starts, until every robot holds an option or no
remaining robot has one to offer. Later rounds thus prepare future sub-tasks (and
future iterations) in parallel with the ones already given away.

`Auction` is the state of one auction as every robot replicates it: the robots feed
it the same bids in the same order (the transport's total order), so they all award
alike. `run_auction` drives it in one process, for tests and benchmarks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

from skillweave.memo import lazy


@dataclass(frozen=True)
class Context:
    """What a round plans from: progress, each robot's own labels, the team knowledge.

    ``base`` is the progress the auction started from (None: ``progress`` itself), and
    ``facts`` the team knowledge then (None: ``knowledge``). ``knowledge`` of a later
    round includes what earlier winners are *expected* to observe; a robot's plan starts
    from the facts, since that is the state it will execute from. ``free``: the seconds
    from the auction's start until each robot awarded in earlier rounds is expected to
    be free again (the others: now), and ``durations`` how long each of them then
    takes for the next move of each component (``{robot: {component: seconds}}``, as
    its bid said), which price the team's finish time.
    """

    progress: Any
    labels: Mapping[str, frozenset] = field(default_factory=dict)
    knowledge: Mapping[str, str] = field(default_factory=dict)
    base: Any = None
    facts: Mapping[str, str] | None = None
    free: Mapping[str, float] = field(default_factory=dict)
    durations: Mapping[str, Mapping[int, float]] = field(default_factory=dict)

    @lazy
    def holders(self) -> dict[str, int]:
        """How many robots hold each proposition (computed once, shared by every bidder)."""
        out: dict[str, int] = {}
        for labels in self.labels.values():
            for p in labels:
                out[p] = out.get(p, 0) + 1
        return out

    def after(self, bid: "Bid") -> "Context":
        """The context once the winner's option reached its most likely outcome."""
        labels = dict(self.labels)
        labels[bid.robot] = frozenset(bid.labels)
        base = self.progress if self.base is None else self.base
        facts = self.knowledge if self.facts is None else self.facts
        return Context(bid.next_progress, labels, {**self.knowledge, **bid.knowledge}, base, facts,
                       {**self.free, bid.robot: bid.expected_duration},
                       {**self.durations, bid.robot: dict(bid.durations)})


@dataclass(frozen=True)
class Bid:
    """A robot's offer in one round; ``value`` None: it has no option to offer.

    ``value`` estimates the time to finish the task if the option is taken:
    its expected duration plus the expected value of the progress it leads to.
    ``next_progress``, ``labels`` and ``knowledge`` describe the most likely outcome
    (the progress state, the robot's own labels and the shared variables it sets);
    ``durations`` (component, seconds) how long the robot then takes for the next move
    of each component it can work on.
    """

    robot: str
    round: int
    value: float | None
    option: str = ""
    transition: str = ""
    expected_duration: float = 0.0
    outcomes: tuple = ()              # (probability, progress) pairs
    next_progress: Any = None
    labels: tuple = ()
    knowledge: Mapping[str, str] = field(default_factory=dict)
    durations: tuple = ()

    @property
    def key(self) -> tuple:
        """The award order: lowest value first, then the robot's name."""
        return (math.inf if self.value is None else self.value, self.robot)

    def to_body(self) -> dict:
        return {"robot": self.robot, "round": self.round, "value": self.value,
                "option": self.option, "transition": self.transition,
                "expected_duration": self.expected_duration,
                "outcomes": [[p, encode(q)] for p, q in self.outcomes],
                "next_progress": encode(self.next_progress), "labels": sorted(self.labels),
                "knowledge": dict(self.knowledge), "durations": [list(x) for x in self.durations]}

    @staticmethod
    def from_body(body: Mapping) -> "Bid":
        return Bid(body["robot"], body["round"], body["value"], body["option"],
                   body["transition"], body["expected_duration"],
                   tuple((p, decode(q)) for p, q in body["outcomes"]),
                   decode(body["next_progress"]), tuple(body["labels"]),
                   dict(body["knowledge"]), tuple((int(j), float(d)) for j, d in body["durations"]))


def no_bid(robot: str, round: int) -> Bid:
    return Bid(robot, round, None)


class Auction:
    """One sequential auction, replicated by every robot of the team.

    ``depth``: how many options one robot may be given (a queue, run one after the
    other). With more than one, a robot that holds an option bids on in later rounds,
    for an option to run once its last one is done (its bid's free time says when), and
    wins where that ends the task sooner than what the robots without an option offer;
    the auction then goes on for them. It ends when every robot holds an option, or
    when no robot without one has a bid.
    """

    def __init__(self, epoch: int, robots, context: Context, depth: int = 1):
        self.epoch = epoch
        self.robots = tuple(sorted(robots))
        self.context = context
        self.depth = max(1, int(depth))
        self.round = 1
        self.awards: dict[str, Bid] = {}          # each robot's first option
        self.queued: dict[str, list[Bid]] = {}    # the options it runs after that one
        self.bids: dict[str, Bid] = {}
        self.done = not self.robots
        self._bidders = self.robots

    @property
    def bidders(self) -> tuple[str, ...]:
        """The robots expected to bid in the current round."""
        return () if self.done else self._bidders

    def holds(self, robot: str) -> int:
        """How many options ``robot`` has been given so far."""
        return (robot in self.awards) + len(self.queued.get(robot, ()))

    def offer(self, bid: Bid) -> Bid | None:
        """Take one bid; when the round is complete, award it and return the winner.

        Bids of another round, of an assigned robot or repeated ones are ignored, so
        handling a message twice changes nothing.
        """
        if self.done or bid.round != self.round or bid.robot in self.bids \
                or bid.robot not in self._bidders:
            return None
        self.bids[bid.robot] = bid
        if len(self.bids) < len(self.bidders):
            return None
        bids, self.bids = self.bids, {}
        winner = min(bids.values(), key=lambda b: b.key)
        if winner.value is None or all(b.value is None for r, b in bids.items()
                                       if r not in self.awards):
            self.done = True
            return None
        if winner.robot in self.awards:
            self.queued.setdefault(winner.robot, []).append(winner)
        else:
            self.awards[winner.robot] = winner
        self._bidders = tuple(r for r in self._bidders if self.holds(r) < self.depth)
        self.context = self.context.after(winner)
        self.round += 1
        self.done = len(self.awards) == len(self.robots)
        return winner


Bidder = Callable[[Context, int], Bid]


def run_auction(bidders: Mapping[str, Bidder], context: Context, depth: int = 1) -> Auction:
    """All rounds of one auction in one process: ``bidders[robot](context, round)``."""
    auction = Auction(0, bidders, context, depth)
    while not auction.done:
        round_, ctx = auction.round, auction.context
        for robot in auction.bidders:
            auction.offer(bidders[robot](ctx, round_))
    return auction


def encode(q: Any) -> Any:
    """A progress state as JSON data (tuples become lists, sets sorted lists)."""
    if isinstance(q, tuple):
        return [encode(x) if isinstance(x, (tuple, set, frozenset)) else x for x in q]
    if isinstance(q, (set, frozenset)):
        return {"set": sorted(encode(x) for x in q)}
    return q


def decode(data: Any) -> Any:
    """The inverse of `encode`."""
    if isinstance(data, list):   # a progress state: mostly plain numbers, decoded in place
        return tuple([decode(x) if isinstance(x, (list, dict)) else x for x in data])
    if isinstance(data, dict) and set(data) == {"set"}:
        return frozenset(decode(x) for x in data["set"])
    return data
