"""A team in threads of one process on a thread-safe in-process bus: the world and robot
processes' logic without processes (fast, and a robot can be "killed" at a chosen tick)."""

from __future__ import annotations

import threading

from skillweave.coordinator.transport import LocalBus
from skillweave.lockstep import Connection


class ThreadBus(LocalBus):
    """`LocalBus` shared by threads: a lock around it, a blocking ``wait``, and ``leave``
    for a member whose thread died."""

    def __init__(self):
        super().__init__()
        self._cv = threading.Condition()

    def join(self, name):
        with self._cv:
            super().join(name)

    def leave(self, name):
        with self._cv:
            super().leave(name)

    def send(self, sender, to, text):
        with self._cv:
            super().send(sender, to, text)
            self._cv.notify_all()

    def receive(self, name):
        with self._cv:
            return super().receive(name) if name in self._inbox else []

    def alive(self):
        with self._cv:
            return super().alive()

    def wait(self, name, timeout):
        with self._cv:
            return self._cv.wait_for(lambda: bool(self._inbox.get(name)), timeout)

    def connection(self, *_):
        return Connection(self, self.wait, self.alive, lambda: None)
