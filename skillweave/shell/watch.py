"""Terminal views of a running team: a progress bar, or (``--watch``) a live table of each
robot's active behaviour path, its option, the task's progress state and the last auction."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

from skillweave.events import (AUCTION_AWARD, Event, ITERATION_COMPLETED, OPTION_FAILED,
                               OPTION_FINISHED, OPTION_STARTED, PROGRESS_CHANGED, STATE_ENTERED)
from skillweave.shell.report import clock_text

if TYPE_CHECKING:
    from rich.console import Group


class TeamView:
    """Keeps what the live view shows, fed by the run's events."""

    def __init__(self):
        self.paths: dict[str, str] = {}
        self.options: dict[str, str] = {}
        self.progress = "-"
        self.iterations = 0
        self.last_auction = "-"
        self.time = 0.0

    def __call__(self, e: Event) -> None:
        self.time = e.time
        if e.kind == STATE_ENTERED and e.source:
            self.paths[e.source] = e.path
        elif e.kind == OPTION_STARTED:
            self.options[e.source] = str(e.data.get("option", ""))
        elif e.kind in (OPTION_FINISHED, OPTION_FAILED):
            self.options[e.source] = f"({e.kind.split('.')[1]}) {e.data.get('option', '')}"
        elif e.kind == PROGRESS_CHANGED:
            self.progress = str(e.data.get("to", ""))
        elif e.kind == ITERATION_COMPLETED:
            self.iterations = max(self.iterations, int(e.data.get("iteration", 0)))
        elif e.kind == AUCTION_AWARD:
            self.last_auction = (f"{clock_text(e.time)} round {e.data.get('round', '?')}: "
                                 f"{e.data.get('winner', e.source)} ← {e.data.get('option', '')}")

    def render(self) -> Group:
        from rich.console import Group  # rich only for a view shown (a quiet run never is)
        from rich.table import Table

        table = Table(title=f"t = {clock_text(self.time)}   iterations: {self.iterations}")
        table.add_column("robot")
        table.add_column("active behaviour path")
        table.add_column("option")
        for robot in sorted(set(self.paths) | set(self.options)):
            table.add_row(robot, self.paths.get(robot, ""), self.options.get(robot, ""))
        info = Table.grid(padding=(0, 1))
        info.add_row("progress state:", self.progress[:120])
        info.add_row("last auction:", self.last_auction[:120])
        return Group(table, info)


class Display:
    """A context manager the simulation loop updates with the simulated time."""

    def __init__(self, duration: float, watch: bool, enabled: bool = True, refresh_hz: float = 8.0):
        self.duration = duration
        self.watch = watch
        self.enabled = enabled
        self.view = TeamView()
        self._period = 1.0 / refresh_hz
        self._last = 0.0

    def __enter__(self) -> "Display":
        if not self.enabled:
            return self
        from rich.console import Console  # (see TeamView.render)
        from rich.live import Live
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

        self._console = Console(stderr=True)
        if self.watch:
            self._live = Live(self.view.render(), console=self._console, auto_refresh=False)
            self._live.__enter__()
        else:
            self._progress = Progress(TextColumn("simulating"), BarColumn(),
                                      TextColumn("{task.completed:.0f}/{task.total:.0f} s"),
                                      TimeElapsedColumn(), console=self._console, transient=False)
            self._progress.__enter__()
            self._task = self._progress.add_task("run", total=self.duration)
        return self

    def update(self, sim_time: float) -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if now - self._last < self._period:
            return
        self._last = now
        self._show(sim_time)

    def _show(self, sim_time: float) -> None:
        if self.watch:
            self._live.update(self.view.render(), refresh=True)
        else:
            self._progress.update(self._task, completed=sim_time)

    def __exit__(self, *exc) -> None:
        if not self.enabled:
            return
        self._show(self.duration if exc[0] is None else self.view.time)
        (self._live if self.watch else self._progress).__exit__(*exc)
