"""The paper's Fig. 15: one row per robot, each executed skill a coloured bar,
dashed lines where a task iteration completed.

Drawn with Pillow on a fixed layout: matplotlib's import and text layout cost half a
second of CPU, a tenth of a whole Experiment IV run, for a chart of rectangles."""

from __future__ import annotations

import io
import math
from typing import Iterable

from PIL import Image, ImageDraw, ImageFont

from skillweave.durable import atomic_write
from skillweave.events import BEHAVIOR_FINISHED, BEHAVIOR_STARTED, Event

# Tableau's categorical palettes (matplotlib's tab10 and tab20): a colour per behaviour
TAB10 = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
         "#7f7f7f", "#bcbd22", "#17becf")
TAB20 = ("#1f77b4", "#aec7e8", "#ff7f0e", "#ffbb78", "#2ca02c", "#98df8a", "#d62728",
         "#ff9896", "#9467bd", "#c5b0d5", "#8c564b", "#c49c94", "#e377c2", "#f7b6d2",
         "#7f7f7f", "#c7c7c7", "#bcbd22", "#dbdb8d", "#17becf", "#9edae5")
WIDTH = 1320  # px; a row is ROW px high, the margins hold labels, axis, title and legend
ROW = 88
RIGHT, TOP = 20, 44
LEGEND_COLUMNS = 6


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


def tick_step(horizon: float, most: int = 10) -> float:
    """A round step (1, 2 or 5 times a power of ten) that puts at most ``most`` ticks
    on [0, horizon]."""
    raw = max(horizon, 1e-9) / most
    power = 10.0 ** math.floor(math.log10(raw))
    return next(m * power for m in (1, 2, 5, 10) if m * power >= raw)


def plot_timeline(events: list[Event], iteration_ends: list[float], path: str) -> None:
    """Write the timeline PNG atomically (rendered in memory first)."""
    bars = skill_bars(events)
    robots = sorted(bars) or ["(no robot)"]
    names = sorted({name for rows in bars.values() for _, _, name in rows})
    palette = TAB10 if len(names) <= 10 else TAB20
    colour = {name: palette[i % len(palette)] for i, name in enumerate(names)}
    horizon = max([e.time for e in events] + [1.0]) / 60.0
    legend_rows = math.ceil(len(names) / LEGEND_COLUMNS)
    bottom = 56 + 22 * legend_rows
    height = TOP + ROW * len(robots) + bottom

    image = Image.new("RGB", (WIDTH, height), "white")
    draw = ImageDraw.Draw(image)
    font, small = ImageFont.load_default(size=15), ImageFont.load_default(size=11)
    left_margin = 24 + max(draw.textlength(robot, font=font) for robot in robots)
    x0, x1, y0, y1 = left_margin, WIDTH - RIGHT, TOP, TOP + ROW * len(robots)

    def x(minutes: float) -> float:
        return x0 + (x1 - x0) * min(max(minutes / horizon, 0.0), 1.0)

    for row, robot in enumerate(robots):  # the first robot on top
        top = y0 + ROW * row + 0.15 * ROW
        for start, end, name in bars.get(robot, []):
            left = x(start / 60.0)
            right = max(x((start + max(end - start, 0.5)) / 60.0), left + 1)
            wide = right - left >= 4  # a narrower bar would be all outline
            draw.rectangle((left, top, right, top + 0.7 * ROW), fill=colour[name],
                           outline="black" if wide else None, width=1)
        middle = y0 + ROW * row + ROW / 2
        draw.line((x0 - 5, middle, x0, middle), fill="black")
        draw.text((x0 - 9, middle), robot, fill="black", font=font, anchor="rm")
    for t in iteration_ends:
        at = x(t / 60.0)
        for dash in range(int(y0), int(y1), 8):
            draw.line((at, dash, at, min(dash + 4, y1)), fill="grey", width=1)
        label = f"{int(t // 60)}:{int(t % 60):02d}"
        box = small.getbbox(label)
        text = Image.new("RGBA", (box[2] + 2, box[3] + 2), (255, 255, 255, 0))
        ImageDraw.Draw(text).text((1, 1), label, fill="grey", font=small)
        text = text.rotate(90, expand=True)
        image.paste(text, (int(at) - text.width - 1, y0 + 3), text)
    draw.rectangle((x0, y0, x1, y1), outline="black", width=1)
    step = tick_step(horizon)
    for i in range(int(horizon / step + 1e-9) + 1):
        at = x(i * step)
        draw.line((at, y1, at, y1 + 5), fill="black")
        draw.text((at, y1 + 8), f"{i * step:g}", fill="black", font=font, anchor="mt")
    draw.text(((x0 + x1) / 2, y1 + 28), "mission time [min]", fill="black", font=font, anchor="mt")
    draw.text((WIDTH / 2, TOP / 2), "Executed skills per robot; dashed lines: completed task "
              "iterations", fill="black", font=ImageFont.load_default(size=18), anchor="mm")
    column = (x1 - x0) / LEGEND_COLUMNS
    for i, name in enumerate(names):
        left = x0 + column * (i % LEGEND_COLUMNS) + column / 4
        top = y1 + 50 + 22 * (i // LEGEND_COLUMNS)
        draw.rectangle((left, top, left + 26, top + 12), fill=colour[name], outline="black")
        draw.text((left + 32, top + 6), name, fill="black", font=small, anchor="lm")
    buffer = io.BytesIO()
    image.save(buffer, format="PNG")
    atomic_write(path, buffer.getvalue())
