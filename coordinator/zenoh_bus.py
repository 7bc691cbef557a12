"""The team's bus across processes and machines, on Zenoh (the ROS 2 middleware).

One `ZenohBus` is one Zenoh session; each member joined on it owns two subscriptions
under the team's prefix ``skillweave/<team>``: ``to/<name>/*`` for datagrams meant for
it and ``all/*`` for broadcasts (the last key chunk names the sender, so a member skips
its own). Membership is Zenoh *liveliness*: every member declares the token
``alive/<name>``; when its process dies, even by SIGKILL, its session's links drop and
every other session sees the token go within milliseconds, which `alive` reports.

Two teams on one network never see each other: every key is under its team's prefix.
Multicast scouting is off: sessions find each other through the endpoints given
(``listen`` / ``connect``; loopback by default) and Zenoh's gossip.

Every datagram is sealed with the team key (`signing.Signer`) and opened on arrival:
what fails is dropped and reported as a ``transport.rejected`` event. Members whose name
has a dot (``M1.body``, a world link) are not of the team: they get no broadcasts. Loss
and delay are injected above the bus (`transport.LossyBus`).

Datagrams arrive on Zenoh's threads; they wait in a deque until the owner's ``receive``
(``wait`` blocks until one is there).
"""

from __future__ import annotations

import json
import threading
import time
from collections import deque
from typing import Callable, Sequence

from skillweave.coordinator.signing import Rejected, Signer
from skillweave.events import TRANSPORT_REJECTED, Event, EventBus

_BAD_CHUNK = set("/*$?#")


def key_chunk(name: str, what: str) -> str:
    """``name`` if it can be one chunk of a Zenoh key expression; else ValueError."""
    if not isinstance(name, str) or not name or _BAD_CHUNK & set(name) or name != name.strip():
        raise ValueError(f"{what} {name!r} cannot be part of a Zenoh key: it must be non-empty "
                         f"text without spaces at its ends and without any of / * $ ? #")
    return name


def config(listen: Sequence[str] = (), connect: Sequence[str] = ()):
    """A peer's Zenoh configuration: no multicast scouting, loopback unless told otherwise."""
    import zenoh  # a native library (30 ms): loaded for a bus, not for key_chunk

    c = zenoh.Config()
    c.insert_json5("mode", '"peer"')
    c.insert_json5("scouting/multicast/enabled", "false")
    c.insert_json5("listen/endpoints", json.dumps(list(listen) or ["tcp/127.0.0.1:0"]))
    if connect:
        c.insert_json5("connect/endpoints", json.dumps(list(connect)))
    return c


class ZenohBus:
    """A `transport.Bus` over one Zenoh session, for the team ``team``.

    ``key``: the team key (None: unsigned, loopback only: see `signing.require_loopback`);
    ``events`` gets the ``transport.rejected`` events, timed by ``now`` (e.g. the run's
    clock)."""

    def __init__(self, team: str, listen: Sequence[str] = (), connect: Sequence[str] = (),
                 key: bytes | None = None, events: EventBus | None = None,
                 now: Callable[[], float] = lambda: 0.0):
        import zenoh  # (see config)

        self.team = key_chunk(team, "team name")
        self.signer = Signer(key)
        self.events, self.now = events, now
        self.rejected = 0
        self._arrived = threading.Condition()
        self.prefix = f"skillweave/{team}"
        try:
            self.session = zenoh.open(config(listen, connect))
        except zenoh.ZError as e:
            raise ValueError(f"cannot open the team's Zenoh session "
                             f"(listen {list(listen)}, connect {list(connect)}): {e}") from None
        self._inbox: dict[str, deque] = {}
        self._alive: frozenset[str] = frozenset()
        self._lock = threading.Lock()
        self._keep: list = []          # subscribers and tokens: undeclared when dropped
        self._keep.append(self.session.liveliness().declare_subscriber(
            f"{self.prefix}/alive/*", self._on_alive, history=True))

    def _on_alive(self, sample) -> None:
        import zenoh  # (see config)

        name = str(sample.key_expr).rsplit("/", 1)[-1]
        with self._lock:
            if sample.kind == zenoh.SampleKind.PUT:
                self._alive = self._alive | {name}
            else:
                self._alive = self._alive - {name}

    def alive(self) -> frozenset[str]:
        """The members whose liveliness token is present now (ours included); the same
        object until that changes."""
        return self._alive

    def join(self, name: str) -> None:
        key_chunk(name, "member name")
        if name in self._inbox:
            raise ValueError(f"a robot named {name!r} already joined the bus")
        inbox = self._inbox[name] = deque()

        def arrived(sample, inbox=inbox, name=name):
            sender = str(sample.key_expr).rsplit("/", 1)[-1]
            if sender != name:
                inbox.append((sender, sample.payload.to_bytes()))
                with self._arrived:
                    self._arrived.notify_all()

        keys = [f"{self.prefix}/to/{name}/*"] + ([] if "." in name else [f"{self.prefix}/all/*"])
        for key in keys:
            self._keep.append(self.session.declare_subscriber(key, arrived))
        self._keep.append(self.session.liveliness().declare_token(f"{self.prefix}/alive/{name}"))
        with self._lock:
            self._alive = self._alive | {name}

    def send(self, sender: str, to: str, text: str) -> None:
        where = f"to/{to}" if to else "all"
        self.session.put(f"{self.prefix}/{where}/{sender}",
                         self.signer.seal(sender, to, text.encode()))

    def receive(self, name: str) -> list[str]:
        """What arrived for ``name``, opened; the rejected ones are dropped and reported."""
        inbox = self._inbox[name]
        out, rejected = [], {}
        while inbox:
            sender, data = inbox.popleft()
            try:
                out.append(self.signer.open(data, name)[1].decode())
            except (Rejected, UnicodeDecodeError) as e:
                why = (e.reason, e.sender or sender) if isinstance(e, Rejected) else ("not text", sender)
                rejected[why] = rejected.get(why, 0) + 1
        if rejected:
            self._report(name, rejected)
        return out

    def wait(self, name: str, timeout: float) -> bool:
        """Block until something arrived for ``name`` (True) or ``timeout`` s passed."""
        deadline = time.monotonic() + timeout
        with self._arrived:
            while not self._inbox[name]:
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._arrived.wait(left)
        return True

    def _report(self, name: str, rejected: dict) -> None:
        self.rejected += sum(rejected.values())
        if self.events is None:
            return
        for (reason, sender), count in sorted(rejected.items()):
            self.events.emit(Event(self.now(), TRANSPORT_REJECTED, name, "",
                                   {"reason": reason, "sender": sender, "count": count}))

    def close(self) -> None:
        """Leave the team: the tokens go (peers see this member lost), the session closes."""
        self._keep.clear()
        if not self.session.is_closed():
            self.session.close()

    def __enter__(self) -> "ZenohBus":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
