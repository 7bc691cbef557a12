"""The simulated clock across processes: the world grants each robot its turn of a tick.

The world owns the clock. Each tick it steps the simulation, then *grants* the tick to
every live robot in team order, one after the other, and waits for each to say it is
done (serving the requests of its component clients meanwhile). That is the order in
which the in-process `Team` ticks its agents, and it makes the team's messages arrive
as they would there: every datagram a robot sends on the team bus is tagged with the
grant it was sent in, and the world tells each robot, with its grant, how many
datagrams its peers have sent it so far. The robot's `LockstepBus` waits until all of
them arrived and hands them to its endpoint in the order they were sent. So a run in
processes decides what the same run in one process decides, whatever the network's
timing. Loss and delay for tests are injected above it (a `LossyBus` on the robot's
simulated clock), so even they are drawn the same in every run.

A robot whose process is gone (``alive(name)`` turns false) is dropped from the
lockstep and its body is braked; a robot that says hello again is welcomed back at
the next tick.

Messages are JSON objects with a ``w`` key, on the world's bus name and each robot's
link name (`link_name`); see `Lockstep` and `RobotLink` for the exchange.
"""

from __future__ import annotations

import json
import time
from collections import Counter
from typing import Any, Callable, NamedTuple, Sequence

from skillweave.errors import RunError
from skillweave.events import Event, EventBus, LOG

WORLD = "world.sim"   # a dotted name: not a team member, no broadcasts, no injected faults
Wait = Callable[[str, float], bool]   # wait(name, timeout): block until name's inbox holds something
POLL = 0.05          # s of wall time between checks of a silent robot's liveliness


class Connection(NamedTuple):
    """A process's way onto the team's network: the bus, a blocking wait on its inboxes,
    its liveliness (the names present now) and how to leave."""

    bus: Any
    wait: Wait
    alive: Callable[[], frozenset]
    close: Callable[[], None]


def link_name(robot: str) -> str:
    """The bus name of a robot's link to its body in the world."""
    return f"{robot}.body"


def encode(message: dict) -> str:
    return json.dumps(message, separators=(",", ":"))


class RobotGone(RunError):
    """The robot whose turn it was left the team."""


class WorldGone(RunError):
    """The world process left before it ended the run."""


class Lockstep:
    """The world's side of the clock, over the bus ``bus`` (joined as `WORLD`).

    ``bodies`` answers the robots' component calls; ``welcome(robot)`` is the dict a
    robot is greeted with (its settings and body shape); ``alive(robot)`` says whether
    its process is still there (the bus's liveliness)."""

    def __init__(self, bus, wait: Wait, team: Sequence[str], bodies, events: EventBus, clock,
                 welcome: Callable[[str], dict], alive: Callable[[str], bool]):
        self.bus, self.wait, self.team, self.bodies = bus, wait, list(team), bodies
        self.events, self.clock = events, clock
        self._welcome, self.alive = welcome, alive
        self.grant = 0
        self.ready: dict[str, list[str]] = {}       # robot -> its vocabulary, once it is ready
        self.fresh: set[str] = set()                # ready, not yet started
        self.lost: set[str] = set()
        self._sent: dict[str, Counter] = {}         # robot -> datagrams it sent, by receiver
        self._expect: Counter = Counter()           # robot -> datagrams sent to it since it came
        self._since: dict[str, int] = {}           # robot -> the grant it was welcomed at
        self._incarnation: dict[str, str] = {}     # robot -> the id of its present process
        self._done: int | None = None
        self._byes: set[str] = set()
        bus.join(WORLD)

    # --- the exchange ----------------------------------------------------------------

    def _send(self, robot: str, message: dict) -> None:
        self.bus.send(WORLD, link_name(robot), encode(message))

    def _pump(self, timeout: float) -> None:
        """Handle what arrived, waiting up to ``timeout`` s for something."""
        texts = self.bus.receive(WORLD)
        if not texts and self.wait(WORLD, timeout):
            texts = self.bus.receive(WORLD)
        for text in texts:
            if text.startswith('{"w":'):
                self._handle(json.loads(text))

    def _handle(self, m: dict) -> None:
        kind, robot = m["w"], m.get("robot", "")
        if robot not in self.team:
            return
        self._log_events(m.get("events", ()))
        if kind == "hello":
            if self._incarnation.get(robot) != m["incarnation"]:   # not a repeated hello
                self._greet(robot, m["incarnation"])
        elif kind == "ready":
            self.ready[robot] = m["vocabulary"]
            self.fresh.add(robot)
        elif kind == "call":
            reply = self.bodies.call(robot, m["target"], m["method"], m["args"], m["kwargs"])
            self._send(robot, {"w": "reply", "id": m["id"], **reply})
        elif kind == "done" and m["g"] == self.grant:
            self._count(robot, m["sent"])
            self._done = m["g"]
        elif kind == "bye":
            self._byes.add(robot)

    def _greet(self, robot: str, incarnation: str) -> None:
        """A robot's process (first or again) said hello: welcome it. It joined the team
        bus before it said so; it awaits what its peers send from the next grant on."""
        self._incarnation[robot] = incarnation
        self.ready.pop(robot, None)
        self.fresh.discard(robot)
        self._sent[robot] = Counter()
        self._expect[robot] = 0
        self._since[robot] = self.grant
        self.bodies.forget_reads(robot)
        if robot in self.lost:
            self.lost.discard(robot)
            self._log("info", f"{robot} is back: it joins the lockstep at {self.clock.now():.1f} s")
        self._send(robot, {"w": "welcome", "time": self.clock.now(), "since": self.grant, "team": self.team, **self._welcome(robot)})

    def _count(self, robot: str, sent: dict) -> None:
        """What ``robot`` sent during its turn will be awaited by its receivers."""
        before = self._sent[robot]
        now = Counter(sent)
        for to, n in now.items():
            delta = n - before.get(to, 0)
            for other in ([to] if to else self.team):
                if other != robot and self._since.get(other, self.grant) < self.grant:
                    self._expect[other] += delta
        self._sent[robot] = now

    def _log_events(self, lines) -> None:
        for line in lines:
            self.events.emit(Event.from_json(line))

    def _log(self, level: str, message: str) -> None:
        self.events.emit(Event(self.clock.now(), LOG, "", "", {"level": level, "message": message}))

    # --- what the world's loop calls ------------------------------------------------

    def gather(self, stop: Callable[[], bool], waiting: Callable[[list[str]], None] | None = None) -> bool:
        """Wait until every robot of the team is ready (or ``stop()``); True if all are."""
        told: list[str] | None = None
        while not stop():
            missing = [r for r in self.team if r not in self.ready]
            if not missing:
                return True
            if waiting is not None and missing != told:
                waiting(missing)
                told = missing
            self._pump(POLL)
        return False

    @property
    def live(self) -> list[str]:
        return [r for r in self.team if r in self.ready and r not in self.lost]

    def tick(self, changes: Callable[[str], dict], start: bool = False) -> None:
        """Grant the current tick to every live robot in team order; a robot that is new
        (or back) starts instead. ``changes(robot)`` are its body's news. ``start``: only
        the new ones start (the team's start, before the first tick)."""
        self._pump(0.0)   # hellos of robots that came back
        for robot in self.live:
            phase = "start" if robot in self.fresh else "tick"
            if start and phase == "tick":
                continue
            self.fresh.discard(robot)
            try:
                self._turn(robot, phase, changes(robot))
            except RobotGone:
                self._drop(robot)

    def _turn(self, robot: str, phase: str, changes: dict) -> None:
        self.grant += 1
        self._done = None
        self._send(robot, {"w": "grant", "g": self.grant, "t": self.clock.now(), "phase": phase,
                           "expect": self._expect[robot], "changes": changes})
        incarnation = self._incarnation[robot]
        while self._done != self.grant:
            self._pump(POLL)
            if self._incarnation[robot] != incarnation:
                return                       # restarted during its turn: the new one starts when ready
            if self._done != self.grant and not self.alive(robot):
                raise RobotGone(robot)

    def _drop(self, robot: str) -> None:
        self.lost.add(robot)
        self.ready.pop(robot, None)
        self.fresh.discard(robot)
        self.bodies.stop(robot)
        self._log("warning", f"{robot} is gone: dropped from the lockstep at {self.clock.now():.1f} s")

    def finish(self, timeout: float) -> None:
        """Tell every live robot the run is over; take their last events (bounded wait)."""
        live = self.live
        for robot in live:
            self._send(robot, {"w": "end", "t": self.clock.now()})
        deadline = time.monotonic() + timeout
        while not self._byes.issuperset(live) and time.monotonic() < deadline:
            self._pump(POLL)
            live = [r for r in live if self.alive(r)]

    def abort(self, reason: str) -> None:
        """The run cannot go on (an infeasible task): every robot that said hello ends."""
        for robot in self.team:
            self._send(robot, {"w": "end", "t": self.clock.now(), "reason": reason})


class LockstepBus:
    """A robot's team bus as its endpoint sees it: datagrams tagged with the grant they
    were sent in, handed over in the order they were sent once all that were due came.

    ``inner`` is the real bus, ``wait`` blocks on its inbox; ``settle`` bounds, in wall
    seconds, the wait for datagrams that may have been lost."""

    def __init__(self, inner, name: str, wait: Wait, settle: float = 5.0):
        self.inner, self.name, self.wait, self.settle = inner, name, wait, settle
        self.since = 0            # datagrams of later grants are awaited (see `Lockstep._greet`)
        self.grant = 0
        self.expect = 0
        self.sent: Counter = Counter()
        self._seq = 0
        self._got = 0
        self._held: list[tuple[int, int, str]] = []
        inner.join(name)          # before the robot says hello to the world

    def welcome(self, since: int) -> None:
        self.since = since

    def begin(self, grant: int, expect: int) -> None:
        self.grant, self.expect, self._seq = grant, expect, 0

    def alive(self) -> frozenset:
        """The inner bus's liveliness, for the endpoint's membership."""
        alive = getattr(self.inner, "alive", None)
        return alive() if alive is not None else frozenset()

    def join(self, name: str) -> None:
        if name != self.name:
            raise ValueError(f"this bus is {self.name!r}'s, not {name!r}'s")

    def send(self, sender: str, to: str, text: str) -> None:
        self._seq += 1
        self.sent[to] += 1
        self.inner.send(sender, to, f"{self.grant}:{self._seq}|{text}")

    def receive(self, name: str) -> list[str]:
        self._take(self.inner.receive(name))
        if self._got < self.expect:
            deadline = time.monotonic() + self.settle
            while self._got < self.expect and time.monotonic() < deadline:
                if self.wait(name, min(POLL, max(0.0, deadline - time.monotonic()))):
                    self._take(self.inner.receive(name))
        if not self._held:
            return []
        self._held.sort()
        out = [text for _, _, text in self._held]
        self._held = []
        return out

    def _take(self, texts) -> None:
        for text in texts:
            tag, _, body = text.partition("|")
            grant, _, seq = tag.partition(":")
            grant = int(grant)
            self._held.append((grant, int(seq), body))
            self._got += grant > self.since


class RobotLink:
    """A robot's side of the exchange with the world, on its link name."""

    def __init__(self, bus, wait: Wait, robot: str):
        self.bus, self.wait, self.robot, self.name = bus, wait, robot, link_name(robot)
        self.outbox: list[str] = []           # events to forward, as JSON lines
        self._replies: dict[int, dict] = {}
        self._orders: list[dict] = []         # welcome, grant, end: in the order they came
        bus.join(self.name)

    def forward(self, event: Event) -> None:
        """An EventBus subscriber: the world writes the team's log."""
        self.outbox.append(event.to_json())

    def send(self, message: dict) -> None:
        events, self.outbox = self.outbox, []
        self.bus.send(self.name, WORLD, encode({**message, "robot": self.robot, "events": events}))

    def _pump(self, timeout: float) -> None:
        texts = self.bus.receive(self.name)
        if not texts and self.wait(self.name, timeout):
            texts = self.bus.receive(self.name)
        for text in texts:
            if not text.startswith('{"w":'):
                continue
            m = json.loads(text)
            if m["w"] == "reply":
                self._replies[m["id"]] = m
            else:
                self._orders.append(m)

    def reply(self, n: int, alive: Callable[[], bool] = lambda: True) -> dict:
        """Block until the world answered request ``n``."""
        while n not in self._replies:
            if not alive():
                raise WorldGone()
            self._pump(POLL)
        return self._replies.pop(n)

    def next_order(self, timeout: float) -> dict[str, Any] | None:
        """The world's next welcome, grant or end; None if none came within ``timeout``."""
        if not self._orders:
            self._pump(timeout)
        return self._orders.pop(0) if self._orders else None
