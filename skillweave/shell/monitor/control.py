"""Operator commands, as in FlexBE: autonomy, approve or deny a transition, preempt, pause,
resume. Pages submit them from the server's thread; the simulation thread applies them
between steps, through the policy executor's and behaviour runner's operator API.

Every command becomes an ``operator.command`` event (who sent it, whether it was taken,
why not); a refused or malformed one gets its error back to the page and is never raised.
"""

from __future__ import annotations

import json
import queue
from typing import Callable, Mapping

from skillweave.errors import InputError
from skillweave.events import OPERATOR_COMMAND, Event

COMMANDS = {"autonomy": ("level",), "approve": ("path",), "deny": ("path",), "preempt": (),
            "pause": (), "resume": ()}


class CommandError(InputError):
    """A command the robot cannot take, said in one sentence for the operator."""


class Operator:
    """Applies commands to ``executors`` (robot name -> PolicyExecutor); ``reply`` gets the
    answer for the page; events go to ``events`` stamped with ``clock``."""

    def __init__(self, executors: Mapping, events, clock, reply: Callable[[dict], None]):
        self.executors = dict(executors)
        self.events = events
        self.clock = clock
        self.reply = reply
        self._inbox: queue.SimpleQueue = queue.SimpleQueue()

    def submit(self, text: str, sender: str) -> None:
        """From any thread: queue one command as the page sent it."""
        self._inbox.put((text, sender))

    def apply(self) -> None:
        """In the simulation thread: apply every queued command."""
        while True:
            try:
                text, sender = self._inbox.get_nowait()
            except queue.Empty:
                return
            self.handle(text, sender)

    def handle(self, text: str, sender: str) -> dict:
        command: dict = {}
        try:
            command = _parse(text)
            self._do(command)
            answer = {"ok": True}
        except CommandError as e:
            answer = {"ok": False, "error": str(e)}
        by = str(command.get("operator") or "").strip()
        fields = {k: v for k, v in command.items() if k not in ("id", "operator")} if command \
            else {"received": text[:200]}
        self.events.emit(Event(self.clock.now(), OPERATOR_COMMAND, str(command.get("robot", "")), "",
                               {**fields, "by": f"{by} ({sender})" if by else sender, **answer}))
        self.reply({"t": "reply", "id": command.get("id"), **answer})
        return answer

    def _do(self, c: dict) -> None:
        name, robot = c["command"], c["robot"]
        executor = self.executors.get(robot)
        if executor is None:
            raise CommandError(f"no robot {robot!r} in this team (robots: {', '.join(sorted(self.executors))})")
        if name == "autonomy":
            try:
                executor.autonomy = c["level"]
            except (ValueError, TypeError) as e:
                raise CommandError(str(e)) from None
        elif name == "pause":
            if executor.paused:
                raise CommandError(f"{robot} is paused already")
            executor.pause()
        elif name == "resume":
            if not executor.paused:
                raise CommandError(f"{robot} is not paused")
            executor.resume()
        else:
            runner = executor.runner
            if runner is None:
                raise CommandError(f"{robot} runs no behaviour now")
            try:
                if name == "preempt":
                    runner.preempt(c.get("path") or None)
                elif name == "approve":
                    runner.approve(c["path"])
                else:
                    runner.deny(c["path"])
            except KeyError as e:
                raise CommandError(f"{robot}: {e.args[0]}") from None


def _parse(text: str) -> dict:
    try:
        c = json.loads(text)
    except ValueError:
        raise CommandError("malformed command: not JSON") from None
    if not isinstance(c, dict):
        raise CommandError("malformed command: expected a JSON object")
    name = c.get("command")
    if name not in COMMANDS:
        raise CommandError(f"unknown command {name!r} (known: {', '.join(COMMANDS)})")
    missing = [k for k in ("robot", *COMMANDS[name]) if k not in c]
    if missing:
        raise CommandError(f"{name}: missing {', '.join(missing)}")
    for key in ("robot", "path"):
        if key in c and c[key] is not None and not isinstance(c[key], str):
            raise CommandError(f"{name}: {key} must be text")
    return c
