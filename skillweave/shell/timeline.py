"""The paper's Fig. 15: one row per robot, each executed skill a coloured bar,
dashed lines where a task iteration completed."""

from __future__ import annotations

import io
from typing import Iterable

from skillweave.durable import atomic_write
from skillweave.events import BEHAVIOR_FINISHED, BEHAVIOR_STARTED, Event


def skill_bars(events: Iterable[Event]) -> dict[str, list[tuple[float, float, str]]]:
    """Per robot, the (start, end, behaviour) of every top-level behaviour it ran."""
    bars: dict[str, list[tuple[float, float, str]]] = {}
    open_: dict[str, tuple[float, str, str]] = {}
    end_time = 0.0
    for e in events:
        end_time = max(end_time, e.time)
        if e.kind not in (BEHAVIOR_STARTED, BEHAVIOR_FINISHED) or not e.source:
            continue
        depth = e.path.strip("/").count("/")
        if depth:  # an embedded behaviour: part of its parent's bar
            continue
        name = e.data.get("behavior") or e.path.strip("/")
        if e.kind == BEHAVIOR_STARTED:
            open_[e.source] = (e.time, name, e.path)
        elif e.source in open_:
            start, name, _ = open_.pop(e.source)
            bars.setdefault(e.source, []).append((start, e.time, name))
    for robot, (start, name, _) in open_.items():
        bars.setdefault(robot, []).append((start, end_time, name))
    return bars


def plot_timeline(events: list[Event], iteration_ends: list[float], path: str) -> None:
    """Write the timeline PNG atomically (rendered in memory first; a bare `Figure`,
    not pyplot, whose import and backend set-up cost more than the drawing)."""
    from matplotlib import colormaps  # about a second: only when a timeline is drawn
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    bars = skill_bars(events)
    robots = sorted(bars) or ["(no robot)"]
    names = sorted({name for rows in bars.values() for _, _, name in rows})
    cmap = colormaps["tab10" if len(names) <= 10 else "tab20"]
    colour = {name: cmap(i % cmap.N) for i, name in enumerate(names)}
    horizon = max([e.time for e in events] + [1.0]) / 60.0

    fig = Figure(figsize=(12, 1.0 + 0.8 * len(robots)))
    ax = fig.subplots()
    for row, robot in enumerate(reversed(robots)):
        spans: dict[str, list] = {}  # one collection per robot and behaviour
        for start, end, name in bars.get(robot, []):
            spans.setdefault(name, []).append((start / 60.0, max(end - start, 0.5) / 60.0))
        for name, xs in spans.items():
            ax.broken_barh(xs, (row - 0.35, 0.7), facecolors=colour[name], edgecolor="black",
                           linewidth=0.3)
    for i, t in enumerate(iteration_ends, 1):
        ax.axvline(t / 60.0, color="grey", linestyle="--", linewidth=1)
        ax.text(t / 60.0, len(robots) - 0.45, f"{int(t // 60)}:{int(t % 60):02d}",
                rotation=90, va="top", ha="right", fontsize=7, color="grey")
    ax.set_yticks(range(len(robots)), list(reversed(robots)))
    ax.set_xlim(0, horizon)
    ax.set_ylim(-0.6, len(robots) - 0.4)
    ax.set_xlabel("mission time [min]")
    ax.set_title("Executed skills per robot; dashed lines: completed task iterations")
    if names:
        ax.legend(handles=[Patch(facecolor=colour[n], label=n) for n in names],
                  loc="upper center", bbox_to_anchor=(0.5, -0.25 if len(robots) < 3 else -0.15),
                  ncol=min(len(names), 6), fontsize=8, frameon=False)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110)
    atomic_write(path, buffer.getvalue())
