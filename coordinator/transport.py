"""Messages between robots: a raw datagram bus and, on top of it, each robot's endpoint.

The *bus* only carries JSON text from one robot to another (or to all; an in-process
bus may take the message itself, `LocalBus.carry`) and may lose, delay, duplicate or
reorder it: `LocalBus` is the perfect in-process bus, `LossyBus` makes any bus
unreliable (tests, fault injection), and a network bus
(`zenoh_bus.ZenohBus`) needs only ``join``, ``send``, ``receive`` and, for membership,
``alive``. The *endpoint* makes the bus usable by the task layer:

- ``publish(topic, body)``: reliable broadcast in one total order. Every endpoint of
  the team (the sender included) hands the message to its subscribers in the order
  of (logical time, sender), whatever the bus did. This is Lamport's total order:
  a message is delivered once every peer is known to have moved past its logical
  time and, for a message of another sender, every live peer acknowledged it; peers
  say so in heartbeats, which also acknowledge what they received.
  Unacknowledged messages are re-sent; duplicates are dropped by id. An ordered message
  carries the sender's acknowledgements too, so a robot that answers news with news
  sends no separate heartbeat.
- ``request(to, topic, body, on_reply)`` / ``serve(topic, handler)``: request and
  reply with timeouts and retries; a server answers a repeated request with its
  cached reply, so handlers run once per request.
- membership: a peer the bus reports gone leaves the total order, a restarted one is
  let in with the team's state (see `Endpoint`).

Nothing blocks: ``poll()`` handles what arrived, ``flush()`` sends heartbeats and
re-sends; the agent calls both every tick, and both are cheap when nothing happens.
"""

from __future__ import annotations

import heapq
import json
import math
import secrets
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol, Sequence

import numpy as np

from skillweave.clock import Clock
from skillweave.memo import lazy


@dataclass(frozen=True)
class Message:
    """One datagram. ``kind``: ``data`` (ordered broadcast), ``beat``, ``request``, ``reply``,
    and for membership ``hello`` (a joiner asks in) and ``welcome`` (the team's state for it).

    Its text is made once (``text``) however often it is sent, and leaves out every
    field that holds its default."""

    kind: str
    sender: str
    id: str
    time: int
    topic: str = ""
    body: Any = None
    seq: int = 0                      # position in the sender's ordered stream (data)
    to: str = ""                      # "" = every peer
    acks: dict = field(default_factory=dict)   # beat, data: stream -> last contiguous seq received
    sync: bool = False                # beat: please answer with a beat
    reply_to: str = ""                # reply: id of the request

    @lazy
    def text(self) -> str:
        out = {"kind": self.kind, "sender": self.sender, "id": self.id, "time": self.time}
        for name, default in _DEFAULTS:
            value = getattr(self, name)
            if value != default:
                out[name] = value
        return _encode(out)

    def to_json(self) -> str:
        return self.text

    @staticmethod
    def from_json(text: str) -> "Message":
        return Message(**json.loads(text))

    @lazy
    def stream(self) -> str:
        """The sender's incarnation: what its ids start with (a restarted robot has a new one);
        made once, as every peer that receives the message asks."""
        return self.id.rpartition(":")[0]


_DEFAULTS = (("topic", ""), ("body", None), ("seq", 0), ("to", ""), ("acks", {}), ("sync", False),
             ("reply_to", ""))
_encode = json.JSONEncoder(separators=(",", ":"), check_circular=False).encode


class Bus(Protocol):
    """What an endpoint needs of a network: named members and datagrams of text.

    A bus may also say which members are alive now (``alive() -> frozenset``): an
    endpoint then notices a peer that is gone and the team goes on without it."""

    def join(self, name: str) -> None: ...

    def send(self, sender: str, to: str, text: str) -> None: ...   # to "" = all others

    def receive(self, name: str) -> list[str]: ...


class LocalBus:
    """A perfect in-process bus: every datagram arrives, in order, at the next ``receive``.

    Its members share one process, so an endpoint hands it its ordered messages and
    heartbeats themselves (`carry`), never encoded nor decoded, and any other text is
    decoded once for all of them (`decode`): they get the same message, which nobody
    changes (`Endpoint.publish`)."""

    MEMO = 4096   # decoded texts kept; every member polls each tick, so a few ticks' worth

    def __init__(self):
        self._inbox: dict[str, list] = {}      # texts, and messages carried as they are
        self._decoded: dict[str, Message] = {}
        self._alive: frozenset[str] = frozenset()
        self.sent = 0

    def decode(self, text: "str | Message") -> "Message":
        if isinstance(text, Message):       # carried: nothing to decode
            return text
        m = self._decoded.get(text)
        if m is None:
            if len(self._decoded) >= self.MEMO:
                self._decoded.clear()
            m = self._decoded[text] = Message.from_json(text)
        return m

    @property
    def members(self) -> list[str]:
        return sorted(self._inbox)

    def alive(self) -> frozenset[str]:
        """The members now; the same object until one joins or leaves."""
        return self._alive

    def join(self, name: str) -> None:
        if name in self._inbox:
            raise ValueError(f"a robot named {name!r} already joined the bus")
        self._inbox[name] = []
        self._alive = frozenset(self._inbox)

    def leave(self, name: str) -> None:
        """``name`` is gone, as if its process died: what was on its way to it is lost."""
        del self._inbox[name]
        self._alive = frozenset(self._inbox)

    def send(self, sender: str, to: str, text: str) -> None:
        for name in ([to] if to else self._inbox):
            if name != sender and name in self._inbox:
                self.sent += 1
                self._inbox[name].append(text)

    def carry(self, sender: str, to: str, message: "Message") -> None:
        """Send the message itself, as `send` would send its text (`decode` passes it on)."""
        self.send(sender, to, message)

    def receive(self, name: str) -> list:
        inbox = self._inbox[name]
        if not inbox:
            return inbox
        self._inbox[name] = []
        return inbox


class Faults:
    """Loss, duplication and delay of datagrams on their way in, on a clock (``now()``)."""

    def __init__(self, now: Callable[[], float], loss: float = 0.0, duplicate: float = 0.0,
                 delay: tuple[float, float] = (0.0, 0.0), seed: int = 0):
        for what, p in (("loss", loss), ("duplicate", duplicate)):
            if not 0.0 <= p < 1.0:
                raise ValueError(f"{what} must be a probability from 0 to below 1, not {p!r}")
        if not 0.0 <= delay[0] <= delay[1]:
            raise ValueError(f"delay must be (low, high) seconds with 0 <= low <= high, not {delay!r}")
        self.now = now
        self.loss, self.duplicate, self.delay = loss, duplicate, tuple(delay)
        self.rng = np.random.default_rng(seed)
        self._flight: dict[str, list[tuple[float, int, str]]] = {}
        self._n = 0
        self.lost = 0

    def filter(self, name: str, texts: list[str]) -> list[str]:
        """What of ``texts`` (just arrived for ``name``) and of the delayed ones is due now."""
        flight = self._flight.setdefault(name, [])
        now = self.now()
        for text in texts:
            copies = 2 if self.duplicate and self.rng.random() < self.duplicate else 1
            for _ in range(copies):
                if self.rng.random() < self.loss:
                    self.lost += 1
                    continue
                self._n += 1
                heapq.heappush(flight, (now + self.rng.uniform(*self.delay), self._n, text))
        out = []
        while flight and flight[0][0] <= now:
            out.append(heapq.heappop(flight)[2])
        return out


class LossyBus:
    """An unreliable bus on a clock: loses, duplicates, delays and so reorders what another
    bus (by default a perfect `LocalBus`) carries, on the receiving side."""

    def __init__(self, clock: Clock, loss: float = 0.2, duplicate: float = 0.1,
                 delay: tuple[float, float] = (0.0, 0.5), seed: int = 0, bus: Bus | None = None):
        self.bus = bus if bus is not None else LocalBus()
        self.faults = Faults(clock.now, loss, duplicate, delay, seed)

    @property
    def lost(self) -> int:
        return self.faults.lost

    @property
    def sent(self) -> int:
        return getattr(self.bus, "sent", 0)

    def alive(self) -> frozenset[str]:
        alive = getattr(self.bus, "alive", None)
        return alive() if alive is not None else frozenset()

    def join(self, name: str) -> None:
        self.bus.join(name)

    def leave(self, name: str) -> None:
        self.bus.leave(name)

    def send(self, sender: str, to: str, text: str) -> None:
        self.bus.send(sender, to, text)

    def receive(self, name: str) -> list[str]:
        return self.faults.filter(name, self.bus.receive(name))


Handler = Callable[[Message], None]


@dataclass
class _Pending:
    message: Message
    on_reply: Callable[[Any], None]
    deadline: float
    tries: int


CONTROL = "~team"   # the ordered topic of membership changes (not handed to subscribers)
# what an endpoint hands an in-process bus as it is (`LocalBus.carry`): the ordered stream and
# heartbeats, whose bodies nobody changes; requests, replies and membership go as text
_CARRIED = frozenset({"data", "beat"})


class Endpoint:
    """One robot's connection to its team: ordered broadcast, request/reply, idempotent
    handlers, and membership.

    **Membership.** A peer the bus no longer reports alive (after it was once) is *lost*.
    The lowest-named live member then publishes, in its ordered stream, that the peer
    leaves after the first ``cut`` messages of its stream (those it holds itself), and
    relays them to whoever lacks them. Every endpoint that receives the cut delivers the
    lost peer's messages up to it, drops the rest, stops waiting for the lost peer's
    clock, and removes it where the leave falls in the total order, so delivery goes on
    and every member changes its team at the same point. This is consistent because a
    message of another sender is delivered only once every live peer acknowledged it:
    whatever any member delivered of the lost peer, every survivor holds.

    A restarted robot's endpoint is made with ``joining=True``: it says hello until the
    lowest-named member *admits* it (an ordered message too) and sends it a welcome: where
    every stream stands at that point and ``state_for()``, the team's state for it, which
    ``on_welcome(state)`` receives. ``on_member(change, name)`` (``left``, ``joined``) is
    called at the point of the total order where the membership changed."""

    def __init__(self, name: str, team: Sequence[str], bus: Bus, clock: Clock,
                 retry: float = 0.5, retries: int = 5, joining: bool = False):
        if name not in team:
            raise ValueError(f"{name!r} is not a member of the team {list(team)}")
        self.name, self.bus, self.clock = name, bus, clock
        self.team = frozenset(team)                    # who may ever be a member
        self.retry, self.retries = retry, retries
        self.on_member: Callable[[str, str], None] | None = None
        self.state_for: Callable[[], Any] | None = None
        self.on_welcome: Callable[[Any], None] | None = None
        self._subscribers: dict[str, list[Handler]] = {}
        self._servers: dict[str, Callable[[Any, str], Any]] = {}
        self._alive = getattr(bus, "alive", None)
        self._decode = getattr(bus, "decode", Message.from_json)
        self._carry = getattr(bus, "carry", None)      # an in-process bus takes messages as they are
        self._reset(joining)
        bus.join(name)

    def _reset(self, joining: bool) -> None:
        """Empty streams: the whole team (``joining`` False), or none until the welcome."""
        self.joining = joining
        self.incarnation = secrets.token_hex(4) if joining else "0"
        self.stream = f"{self.name}:{self.incarnation}"
        self.peers: list[str] = []
        self.time = 0                                  # Lamport clock
        self._n = 0                                    # ids
        self._seq = 0                                  # own ordered stream
        self._got: dict[str, dict[int, Message]] = {}
        self._contig: dict[str, int] = {}
        self._done: dict[str, int] = {}                # last delivered seq per stream
        self._claims: dict[str, list[tuple[int, int]]] = {}    # (seq, time)
        self._horizon: dict[str, int] = {}
        self._heard: dict[str, dict[str, int]] = {}    # peer -> what it acknowledged of each stream
        self._streams: dict[str, str | None] = {}      # peer -> its incarnation, once known
        self._ready: list[tuple[int, str, int]] = []   # heap of (time, sender, seq) contiguous
        self._unacked: dict[int, tuple[Message, set[str], float]] = {}
        self._beat_due = self._sync_due = False
        self._stuck_since: float | None = None
        self._delivering = False
        self._seen: set[str] = set()                   # peers the bus once reported alive
        self._watched: frozenset | None = None         # the bus's members when last looked at
        self._lost: set[str] = set()
        self._cuts: dict[str, int] = {}
        self._relay: dict[str, tuple[int, dict[int, Message]]] = {}   # what we cut: (cut, held)
        self._relay_at = -math.inf
        self._admitting: set[str] = set()
        self._welcomes: dict[str, Message] = {}
        self._hello_at = -math.inf
        self._pending: dict[str, _Pending] = {}
        self._replies: dict[str, Message] = {}
        self._add(self.name, self.stream)
        if not joining:
            for p in sorted(self.team - {self.name}):
                self._add(p, None)

    def _add(self, peer: str, stream: str | None, done: int = 0) -> None:
        self._watched = None
        self._got[peer], self._contig[peer], self._done[peer] = {}, done, done
        if peer != self.name:
            self.peers = sorted({*self.peers, peer})
            self._claims[peer], self._horizon[peer], self._heard[peer] = [], -1, {}
            self._streams[peer] = stream

    def _remove(self, peer: str) -> None:
        self._watched = None
        self.peers.remove(peer)
        for table in (self._got, self._contig, self._done, self._claims, self._horizon, self._heard,
                      self._streams, self._cuts):
            table.pop(peer, None)
        self._lost.discard(peer)
        self._seen.discard(peer)
        for pid, p in list(self._pending.items()):
            if p.message.to == peer:
                del self._pending[pid]
                p.on_reply(None)

    # ---- public API -------------------------------------------------------------

    def subscribe(self, topic: str, handler: Handler) -> Callable[[], None]:
        """Call ``handler(message)`` for every ordered message on ``topic``, in team order."""
        self._subscribers.setdefault(topic, []).append(handler)
        return lambda: self._subscribers[topic].remove(handler)

    def publish(self, topic: str, body: Any) -> Message:
        """Broadcast ``body`` reliably; it reaches every subscriber of the team (ours too).
        The body is shared, not copied: nobody may change it once published."""
        if self.joining:
            raise RuntimeError(f"{self.name} publishes before the team admitted it")
        self._seq += 1
        # it acknowledges what we hold, as a heartbeat would: none is due for it
        m = self._make("data", topic=topic, body=body, seq=self._seq,
                       acks={p: self._contig[p] for p in self.peers})
        self._beat_due = False
        self._accept(m)
        live = set(self.peers) - self._lost
        if live:
            self._unacked[m.seq] = (m, live, self.clock.now())
            self._send(m)
        self._deliver_ready()
        return m

    def serve(self, topic: str, handler: Callable[[Any, str], Any]) -> None:
        """Answer requests on ``topic`` with ``handler(body, sender)``."""
        self._servers[topic] = handler

    def request(self, to: str, topic: str, body: Any, on_reply: Callable[[Any], None],
                timeout: float | None = None) -> str:
        """Ask ``to``; ``on_reply(body)`` once the reply came, ``on_reply(None)`` after the
        retries or when ``to`` left the team."""
        m = self._make("request", topic=topic, body=body, to=to)
        self._pending[m.id] = _Pending(m, on_reply, self.clock.now() + (timeout or self.retry), 0)
        self._send(m)
        return m.id

    def poll(self) -> None:
        """Handle every datagram that arrived; deliver ordered messages that became stable."""
        texts = self.bus.receive(self.name)
        if not texts:
            return
        decode = self._decode
        for text in texts:
            try:
                m = decode(text)
            except (ValueError, TypeError):
                continue                               # not one of ours: nothing to do with it
            self._receive(m)
        self._deliver_ready()

    def flush(self) -> None:
        """Send the heartbeat if one is due; re-send what was not acknowledged or answered;
        notice lost peers."""
        now = self.clock.now()
        if self.joining:
            if now - self._hello_at >= self.retry:
                self._hello_at = now
                self._send(self._make("hello"))
            return
        if self._alive is not None:
            alive = self._alive()
            if alive is not self._watched:
                self._watch(alive)
        if self._got_undelivered():
            if self._stuck_since is None:
                self._stuck_since = now
            elif now - self._stuck_since >= self.retry:
                self._sync_due, self._stuck_since = True, now
        else:
            self._stuck_since = None
        if self._beat_due or self._sync_due:
            acks = {p: self._contig[p] for p in self.peers}
            self._send(self._make("beat", body=self._seq, acks=acks, sync=self._sync_due))
            self._beat_due = self._sync_due = False
        for seq, (m, waiting, sent_at) in list(self._unacked.items()) if self._unacked else ():
            if now - sent_at >= self.retry:
                for peer in sorted(waiting):
                    self.bus.send(self.name, peer, m.text)
                self._unacked[seq] = (m, waiting, now)
        if self._relay and now - self._relay_at >= self.retry:
            self._relay_at = now
            self._relay_cut()
        for pid, p in list(self._pending.items()) if self._pending else ():
            if now >= p.deadline:
                if p.tries >= self.retries:
                    del self._pending[pid]
                    p.on_reply(None)
                else:
                    p.tries += 1
                    p.deadline = now + self.retry * (p.tries + 1)
                    self._send(p.message)

    @property
    def idle(self) -> bool:
        """Nothing in flight: every own message acknowledged, nothing waiting for order."""
        return not (self.joining or self._unacked or self._pending or self._got_undelivered()
                    or self._beat_due)

    # ---- membership -------------------------------------------------------------

    def _leader(self) -> str:
        return min({self.name, *(p for p in self.peers if p not in self._lost)})

    def _watch(self, alive: frozenset) -> None:
        """Peers the bus once had and has no more are lost; the leader cuts them out.
        (`flush` calls it only when the bus's members or ours changed: a bus returns the
        same set till then.)"""
        self._watched = alive
        for p in self.peers:
            if p in alive:
                self._seen.add(p)
            elif p in self._seen and p not in self._lost:
                self._lose(p)
        if self._lost and self._leader() == self.name:
            for p in sorted(self._lost - self._cuts.keys()):
                k = self._contig[p]
                self._relay[p] = (k, {s: m for s, m in self._got[p].items() if s <= k})
                self.publish(CONTROL, {"leave": p, "cut": k})

    def _lose(self, peer: str) -> None:
        self._lost.add(peer)
        for seq, (m, waiting, sent_at) in list(self._unacked.items()):
            waiting.discard(peer)
            if not waiting:
                del self._unacked[seq]

    def _cut(self, peer: str, k: int) -> None:
        """``peer`` leaves after its first ``k`` messages: the rest will never be delivered."""
        if peer not in self._got or peer in self._cuts or peer == self.name:
            return
        self._cuts[peer] = k
        if peer not in self._lost:
            self._lose(peer)
        got = self._got[peer]
        for s in [s for s in got if s > k]:
            del got[s]
        self._contig[peer] = min(self._contig[peer], k)

    def _relay_cut(self) -> None:
        """Send a cut peer's messages to the live peers that did not acknowledge them
        (also after it left here: the others may not have got as far)."""
        for lost, (k, held) in list(self._relay.items()):
            behind = [q for q in self.peers if q != lost and q not in self._lost
                      and self._heard[q].get(lost, 0) < k]
            if not behind:
                del self._relay[lost]
            for q in behind:
                for s in range(self._heard[q].get(lost, 0) + 1, k + 1):
                    if s in held:
                        self.bus.send(self.name, q, held[s].text)

    def _hello(self, m: Message) -> None:
        joiner = m.sender
        welcome = self._welcomes.get(joiner)
        if welcome is not None and welcome.body["stream"] == m.stream:
            self._send(welcome)
        elif joiner in self.team and joiner not in self.peers and joiner not in self._admitting \
                and self._leader() == self.name:
            self._admitting.add(joiner)
            self.publish(CONTROL, {"admit": joiner, "stream": m.stream})

    def _change(self, m: Message) -> None:
        """A membership change, at its point of the total order."""
        body = m.body
        if "leave" in body:
            peer = body["leave"]
            if peer == self.name:                      # the team went on without us
                self._reset(joining=True)
                self._tell("left", peer)
            elif peer in self._got:
                self._remove(peer)
                self._tell("left", peer)
            return
        joiner = body["admit"]
        self._admitting.discard(joiner)
        if joiner == self.name or joiner in self._got:
            return
        self._add(joiner, body["stream"])
        now = self.clock.now()
        for seq, own in self._got[self.name].items():  # all of them come after this point
            waiting = self._unacked.setdefault(seq, (own, set(), now))[1]
            waiting.add(joiner)
            self.bus.send(self.name, joiner, own.text)
        if m.sender == self.name:
            state = self.state_for() if self.state_for is not None else None
            welcome = self._make("welcome", to=joiner, body={
                "stream": body["stream"], "time": self.time, "streams": dict(self._done),
                "cuts": dict(self._cuts), "state": state})
            self._welcomes[joiner] = welcome
            self._send(welcome)
        self._tell("joined", joiner)

    def _welcomed(self, m: Message) -> None:
        body = m.body
        if not self.joining or body["stream"] != self.stream:
            return
        self.joining = False
        for peer, done in body["streams"].items():
            if peer != self.name:
                self._add(peer, m.stream if peer == m.sender else None, done)
        for peer, k in body["cuts"].items():
            self._cut(peer, k)
        self.time = max(self.time, body["time"])
        self._sync_due = True
        if self.on_welcome is not None:
            self.on_welcome(body["state"])

    def _tell(self, change: str, name: str) -> None:
        if self.on_member is not None:
            self.on_member(change, name)

    # ---- internals --------------------------------------------------------------

    def _make(self, kind: str, **fields) -> Message:
        self.time += 1
        self._n += 1
        return Message(kind, self.name, f"{self.stream}:{self._n}", self.time, **fields)

    def _send(self, m: Message) -> None:
        if self._carry is not None and m.kind in _CARRIED:
            self._carry(self.name, m.to, m)
        else:
            self.bus.send(self.name, m.to, m.text)

    def _receive(self, m: Message) -> None:
        if m.sender == self.name:
            return
        kind = m.kind
        if self.joining:
            if kind == "welcome":
                self._welcomed(m)
            return
        if kind in ("data", "beat"):
            known = self._streams.get(m.sender, "")
            if known is None:
                self._streams[m.sender] = known = m.stream
            if known != m.stream:                      # not a member, or an earlier life of one
                return
        self.time = max(self.time, m.time)
        if kind == "data":
            self._beat_due = True                      # acknowledge, even a duplicate
            got, cut = self._got[m.sender], self._cuts.get(m.sender, math.inf)
            if self._contig[m.sender] < m.seq <= cut and m.seq not in got:
                self._accept(m)
            self._acked(m)
            self._claim(m.sender, m.seq, m.time)
        elif kind == "beat":
            self._acked(m)
            self._claim(m.sender, m.body if isinstance(m.body, int) else 0, m.time)
            if m.sync:
                self._beat_due = True
        elif kind == "request":
            reply = self._replies.get(m.id)
            if reply is None:
                handler = self._servers.get(m.topic)
                body = handler(m.body, m.sender) if handler else None
                reply = self._make("reply", topic=m.topic, body=body, to=m.sender, reply_to=m.id)
                self._replies[m.id] = reply
            self._send(reply)
        elif kind == "reply":
            p = self._pending.pop(m.reply_to, None)
            if p is not None:
                p.on_reply(m.body)
        elif kind == "hello":
            self._hello(m)

    def _acked(self, m: Message) -> None:
        """Take the acknowledgements a heartbeat or an ordered message carries."""
        heard = self._heard[m.sender]
        for stream, n in m.acks.items():
            if n > heard.get(stream, 0):
                heard[stream] = n
        upto = m.acks.get(self.name, 0)
        for seq in [s for s in self._unacked if s <= upto]:
            waiting = self._unacked[seq][1]
            waiting.discard(m.sender)
            if not waiting:
                del self._unacked[seq]

    def _accept(self, m: Message) -> None:
        got = self._got[m.sender]
        got[m.seq] = m
        while self._contig[m.sender] + 1 in got:
            self._contig[m.sender] += 1
            s = self._contig[m.sender]
            head = got[s]
            heapq.heappush(self._ready, (head.time, m.sender, s))
            if head.topic == CONTROL and "leave" in head.body:
                self._cut(head.body["leave"], head.body["cut"])

    def _claim(self, peer: str, seq: int, time: int) -> None:
        """``peer`` had sent ``seq`` ordered messages when its clock read ``time``."""
        claims = self._claims[peer]
        contig = self._contig[peer]
        if seq <= contig and not claims:               # the usual case: nothing to keep
            if time > self._horizon[peer]:
                self._horizon[peer] = time
            return
        claims.append((seq, time))
        keep = []
        for s, t in claims:
            if s <= contig:
                self._horizon[peer] = max(self._horizon[peer], t)
            else:
                keep.append((s, t))
        self._claims[peer] = keep

    def _stable(self, time: int, sender: str, seq: int) -> bool:
        """Every peer moved past the message's time (a cut peer, once we hold its messages
        up to the cut, no longer counts), and every live peer acknowledged it (unless its
        sender was cut: that is decided)."""
        for peer in self.peers:
            if peer == sender:
                continue
            cut = self._cuts.get(peer)
            if cut is not None and self._contig[peer] >= cut:
                continue
            if (self._horizon[peer], peer) <= (time, sender):
                return False
        if sender != self.name and sender not in self._cuts:
            for peer in self.peers:
                if peer != sender and peer not in self._lost and self._heard[peer].get(sender, 0) < seq:
                    return False
        return True

    def _deliver_ready(self) -> None:
        """Hand stable messages to the subscribers, one at a time: a handler that
        publishes does not get the next message before it returned."""
        if self._delivering:
            return
        self._delivering = True
        try:
            while self._ready:
                time, sender, seq = self._ready[0]
                got = self._got.get(sender)
                if got is None or seq not in got:      # cut away, or its sender left
                    heapq.heappop(self._ready)
                    continue
                if not self._stable(time, sender, seq):
                    return
                heapq.heappop(self._ready)
                m = got.pop(seq)
                self._done[sender] = seq
                if m.topic == CONTROL:
                    self._change(m)
                    if self.joining:                   # we were cut out: start again
                        return
                    continue
                for handler in list(self._subscribers.get(m.topic, ())):
                    handler(m)
        finally:
            self._delivering = False

    def _got_undelivered(self) -> bool:
        return any(self._got.values())
