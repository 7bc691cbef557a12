"""The monitor of a running team (``skillweave run --monitor``) and of a saved log
(``skillweave monitor LOG``): both fill a Hub the server streams to pages."""

from __future__ import annotations

import json
import os

from skillweave.behaviors.containers import structure
from skillweave.behaviors.library import BehaviorLibrary
from skillweave.events import BEHAVIOR_STARTED, EXECUTOR_ACTION, RUN_STARTED, Event
from skillweave.robots.mapfile import load_map
from skillweave.shell.monitor.control import Operator
from skillweave.shell.monitor.page import Structures, event_text, map_message
from skillweave.shell.monitor.server import Hub, MonitorServer
from skillweave.shell.report import load_log


class LiveMonitor:
    """Streams a ``simulation.Run``'s events to pages and applies their commands.

    The run's loop calls ``apply()`` between steps, so commands change the run only
    in its own thread and at a step boundary.
    """

    def __init__(self, run, host: str = "127.0.0.1", port: int = 0, token: str | None = None):
        self.hub = Hub()
        self.structures = Structures(structure)
        self.executors = {a.name: a.executor for a in run.agents}
        self.operator = Operator(self.executors, run.events, run.clock, self.hub.put)
        self.hub.put({"t": "hello", "mode": "live", "scenario": run.scenario.name,
                      "robots": [a.name for a in run.agents]})
        self.hub.put(map_message(run.world.map))
        self._unsubscribe = run.events.subscribe(self._on_event)
        self.server = MonitorServer(self.hub, self.operator.submit, host, port, token)

    def _on_event(self, e: Event) -> None:
        if e.kind == BEHAVIOR_STARTED and e.source in self.executors:  # drawn from the running root
            s = self.structures.message(e.data.get("behavior", ""), lambda: self.executors[e.source].runner.root)
            if s is not None:
                self.hub.put(s)
        self.hub.put_text(event_text(e))

    def apply(self) -> None:
        self.operator.apply()

    def start(self) -> "LiveMonitor":
        self.server.start()
        return self

    def close(self) -> None:
        self._unsubscribe()
        self.server.stop()

    def __enter__(self) -> "LiveMonitor":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()


def replay_hub(events: list[Event], log_path: str) -> Hub:
    """A Hub holding a saved log for the replay page (its slider folds the events up to a time)."""
    hub = Hub()
    started = next((e for e in events if e.kind == RUN_STARTED), None)
    robots = sorted({e.source for e in events if e.source and e.source != "world"})
    hub.put({"t": "hello", "mode": "replay", "robots": robots, "log": os.path.abspath(log_path),
             "scenario": started.data.get("scenario", "") if started else ""})
    recorded = started.data if started else {}
    map_file = _map_file(recorded.get("map"), log_path)
    if map_file:
        hub.put(map_message(load_map(map_file)))
    folders = [f for f in (_found(d, log_path) for d in recorded.get("behaviors") or []) if f]
    library, structures = BehaviorLibrary(search_dirs=folders), Structures(structure)
    for e in events:
        if e.kind == EXECUTOR_ACTION:  # a fresh root of what the robot started
            name, params = str(e.data.get("behavior", "")), e.data.get("params") or {}
            s = structures.message(name, lambda: library.instantiate(name, params))
            if s is not None:
                hub.put(s)
        hub.put_text(event_text(e))
    hub.put({"t": "end"})
    return hub


def _found(recorded: str, log_path: str) -> str | None:
    """A file or folder the run used: where it was, else one of its name beside the log."""
    beside = os.path.join(os.path.dirname(os.path.abspath(log_path)), os.path.basename(recorded))
    return next((p for p in (recorded, beside) if os.path.exists(p)), None)


def _map_file(recorded: str | None, log_path: str) -> str | None:
    """The map the run used: where it was, else beside the log, else a shipped map of its name."""
    from skillweave.robots.worldfile import resolve_map

    if not recorded:
        return None
    shipped = resolve_map(os.path.splitext(os.path.basename(recorded))[0])
    return _found(recorded, log_path) or (shipped if os.path.isfile(shipped) else None)


def serve_log(log_path: str, host: str = "127.0.0.1", port: int = 8765, token: str | None = None,
              ready=print) -> MonitorServer:
    """Start serving a replay of ``log_path``; ``ready(url)`` is told where."""
    hub = replay_hub(load_log(log_path).events, log_path)

    def refuse(text: str, sender: str) -> None:
        try:
            sent = json.loads(text)
        except ValueError:
            sent = None
        hub.put({"t": "reply", "id": sent.get("id") if isinstance(sent, dict) else None, "ok": False,
                 "error": "this is a replay of a saved log: there is no robot to command"})

    server = MonitorServer(hub, refuse, host, port, token).start()
    ready(server.url)
    return server
