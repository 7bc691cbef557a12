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

Datagrams arrive on Zenoh's threads; they wait in a deque until the owner's ``receive``.
"""

from __future__ import annotations

import json
import threading
from collections import deque
from typing import Sequence

LOOPBACK = "tcp/127.0.0.1:7447"   # where a world listens and its robots connect by default
_BAD_CHUNK = set("/*$?#")


def key_chunk(name: str, what: str) -> str:
    """``name`` if it can be one chunk of a Zenoh key expression; else ValueError."""
    if not isinstance(name, str) or not name or _BAD_CHUNK & set(name) or name != name.strip():
        raise ValueError(f"{what} {name!r} cannot be part of a Zenoh key: it must be non-empty "
                         f"text without spaces at its ends and without any of / * $ ? #")
    return name


def config(listen: Sequence[str] = (), connect: Sequence[str] = ()):
    """A peer's Zenoh configuration: no multicast scouting, loopback unless told otherwise."""
    import zenoh

    c = zenoh.Config()
    c.insert_json5("mode", '"peer"')
    c.insert_json5("scouting/multicast/enabled", "false")
    c.insert_json5("listen/endpoints", json.dumps(list(listen) or ["tcp/127.0.0.1:0"]))
    if connect:
        c.insert_json5("connect/endpoints", json.dumps(list(connect)))
    return c


class ZenohBus:
    """A `transport.Bus` over one Zenoh session, for the team ``team``."""

    def __init__(self, team: str, listen: Sequence[str] = (), connect: Sequence[str] = ()):
        import zenoh

        self.team = key_chunk(team, "team name")
        self.prefix = f"skillweave/{team}"
        try:
            self.session = zenoh.open(config(listen, connect))
        except zenoh.ZError as e:
            raise ValueError(f"cannot open the team's Zenoh session "
                             f"(listen {list(listen)}, connect {list(connect)}): {e}") from None
        self._inbox: dict[str, deque] = {}
        self._alive: set[str] = set()
        self._lock = threading.Lock()
        self._keep: list = []          # subscribers and tokens: undeclared when dropped
        self._keep.append(self.session.liveliness().declare_subscriber(
            f"{self.prefix}/alive/*", self._on_alive, history=True))

    def _on_alive(self, sample) -> None:
        import zenoh

        name = str(sample.key_expr).rsplit("/", 1)[-1]
        with self._lock:
            if sample.kind == zenoh.SampleKind.PUT:
                self._alive.add(name)
            else:
                self._alive.discard(name)

    def alive(self) -> frozenset[str]:
        """The members whose liveliness token is present now (ours included)."""
        with self._lock:
            return frozenset(self._alive)

    def join(self, name: str) -> None:
        key_chunk(name, "member name")
        if name in self._inbox:
            raise ValueError(f"a robot named {name!r} already joined the bus")
        inbox = self._inbox[name] = deque()

        def arrived(sample, inbox=inbox, name=name):
            if str(sample.key_expr).rsplit("/", 1)[-1] != name:
                inbox.append(sample.payload.to_bytes().decode())

        for key in (f"{self.prefix}/to/{name}/*", f"{self.prefix}/all/*"):
            self._keep.append(self.session.declare_subscriber(key, arrived))
        self._keep.append(self.session.liveliness().declare_token(f"{self.prefix}/alive/{name}"))
        with self._lock:
            self._alive.add(name)

    def send(self, sender: str, to: str, text: str) -> None:
        where = f"to/{to}" if to else "all"
        self.session.put(f"{self.prefix}/{where}/{sender}", text.encode())

    def receive(self, name: str) -> list[str]:
        inbox = self._inbox[name]
        out = []
        while inbox:
            out.append(inbox.popleft())
        return out

    def close(self) -> None:
        """Leave the team: the tokens go (peers see this member lost), the session closes."""
        self._keep.clear()
        if not self.session.is_closed():
            self.session.close()

    def __enter__(self) -> "ZenohBus":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
