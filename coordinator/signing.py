"""Signed datagrams: only holders of the team key speak for the team.

Every datagram leaving a process is sealed: a header (sender, addressee, the sender's
incarnation, a counter of its transmissions, its wall time in ms) and the payload, with
an HMAC-SHA256 over both under the team key. A receiver drops and counts what is

- ``unsigned``: no seal at all (a process without the key, or a team without one);
- ``bad signature``: the MAC does not match (forged, or changed on the way);
- ``misaddressed``: a seal for another member (a unicast captured and sent elsewhere);
- ``replayed``: a transmission already seen (same incarnation and counter), or one of
  an incarnation older than the latest seen of that sender;
- ``stale``: older than ``window`` seconds (a capture replayed later; clocks of the
  team's machines must agree to within that).

A retransmission by the endpoint is a new transmission with a new counter, so it is
not taken for a replay. The key itself is never logged or sent.
"""

from __future__ import annotations

import hashlib
import hmac
import ipaddress
import json
import os
import time
from typing import Callable, Mapping, Sequence

from skillweave.errors import RunError

ENV = "SKILLWEAVE_TEAM_KEY"
MIN_KEY = 16       # bytes
NO_KEY = ("no team key (--team-key FILE or SKILLWEAVE_TEAM_KEY): messages are not signed, "
          "so the team runs on loopback only")
_SEALED, _PLAIN = b"sw1 ", b"sw0 "
_MAC = 64          # hex digits of a SHA-256 MAC
_WINDOW = 1024     # transmissions remembered per sender, for reordered arrivals


class Rejected(RunError, ValueError):
    """A datagram that is dropped; ``reason`` says why, ``sender`` who it claims to be from."""

    def __init__(self, reason: str, sender: str = ""):
        super().__init__(reason)
        self.reason, self.sender = reason, sender


def team_key(path: str | None = None, environ: Mapping[str, str] = os.environ) -> bytes | None:
    """The team key from ``path`` (the file's bytes, without a trailing newline), else from
    ``SKILLWEAVE_TEAM_KEY``, else None. ValueError with a one-line message if unusable."""
    if path is not None:
        try:
            with open(path, "rb") as f:
                key = f.read().rstrip(b"\r\n")
        except OSError as e:
            raise ValueError(f"{path}: cannot read the team key: {e.strerror}") from None
        where = path
    elif environ.get(ENV):
        key, where = environ[ENV].encode(), ENV
    else:
        return None
    if len(key) < MIN_KEY:
        raise ValueError(f"{where}: the team key has {len(key)} bytes; it needs at least {MIN_KEY}")
    return key


def is_loopback(endpoint: str) -> bool:
    """Whether a Zenoh endpoint (``tcp/127.0.0.1:7447``, ``udp/[::1]:7447``) is on this machine."""
    address = endpoint.partition("/")[2].split("#")[0].split("?")[0]
    host = address.rpartition(":")[0].strip("[]")
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def require_loopback(key: bytes | None, endpoints: Sequence[str]) -> str | None:
    """Without a key every endpoint must be loopback (ValueError naming the first that is
    not); returns the line to tell the user then, or None when there is a key."""
    if key is not None:
        return None
    for endpoint in endpoints:
        if not is_loopback(endpoint):
            raise ValueError(f"{endpoint}: not a loopback endpoint, and there is no team key: "
                             f"give --team-key FILE or {ENV} to run a team across machines")
    return NO_KEY


class Signer:
    """Seals what one member sends and opens what it receives, under the team key (None:
    plain, loopback only; a keyed signer then rejects everything unsigned and v.v.)."""

    def __init__(self, key: bytes | None, window: float = 30.0,
                 wall: Callable[[], float] = time.time):
        self.key, self.window, self.wall = key, window, wall
        self.incarnation = time.time_ns()
        self._n = 0
        self._seen: dict[tuple, tuple[int, int, set[int]]] = {}  # (me, sender) -> (incarnation, top, counters)

    def seal(self, sender: str, to: str, payload: bytes) -> bytes:
        if self.key is None:
            return _PLAIN + payload
        self._n += 1
        header = json.dumps([sender, to, self.incarnation, self._n, int(self.wall() * 1000)],
                            separators=(",", ":")).encode()
        body = header + b"\n" + payload
        return _SEALED + hmac.new(self.key, body, hashlib.sha256).hexdigest().encode() + b" " + body

    def open(self, data: bytes, me: str) -> tuple[str, bytes]:
        """``(sender, payload)`` of a datagram for ``me``; `Rejected` if it must be dropped."""
        if self.key is None:
            if data[:4] != _PLAIN:
                raise Rejected("signed, but this member has no team key")
            return "", data[4:]
        if data[:4] != _SEALED:
            raise Rejected("unsigned")
        mac, body = data[4:4 + _MAC], data[5 + _MAC:]
        header, _, payload = body.partition(b"\n")
        try:
            sender, to, incarnation, n, ms = json.loads(header)
            sender, to, incarnation, n, ms = str(sender), str(to), int(incarnation), int(n), int(ms)
        except (ValueError, TypeError):
            sender = ""
            good = False
        else:
            good = True
        if not good or not hmac.compare_digest(
                mac, hmac.new(self.key, body, hashlib.sha256).hexdigest().encode()):
            raise Rejected("bad signature", sender)
        if to and to != me:
            raise Rejected("misaddressed", sender)
        if abs(self.wall() * 1000 - ms) > self.window * 1000:
            raise Rejected("stale", sender)
        self._fresh((me, sender), incarnation, n)
        return sender, payload

    def _fresh(self, pair: tuple, incarnation: int, n: int) -> None:
        known = self._seen.get(pair)
        if known is None or incarnation > known[0]:
            self._seen[pair] = (incarnation, n, {n})
            return
        inc, top, seen = known
        if incarnation < inc or n in seen or n <= top - _WINDOW:
            raise Rejected("replayed", pair[1])
        seen.add(n)
        if n > top:
            self._seen[pair] = (inc, n, seen)
            if len(seen) > 2 * _WINDOW:
                seen.difference_update([c for c in seen if c <= n - _WINDOW])
