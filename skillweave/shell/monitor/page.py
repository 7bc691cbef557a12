"""What the page is sent: events made readable (options in words, the task's progress
pattern by pattern), behaviour structures once per behaviour, and the map."""

from __future__ import annotations

import json
import re
from typing import Callable

import numpy as np

from skillweave.events import AUCTION_AWARD, AUCTION_BID, OPTION_STARTED, PROGRESS_CHANGED, Event

_PATTERN = re.compile(r"([A-Za-z_][\w]*\([^()]*\)):\(([^()]*)\)")
_TRANSITION = re.compile(r"^(.*?):\s*\(([^()]*)\)\s*->\s*\(([^()]*)\)$")


def literal_words(literal: str) -> str:
    negated = literal.startswith("!")
    text = literal.lstrip("!").replace("_", " ")
    return f"not {text}" if negated else text


def option_words(option: str, transition: str = "") -> str:
    """``reach !A2_ready & at_A2`` for ``p(A2): (idle) -> (met)`` in words:
    ``reach: not A2 ready and at A2 — p(A2) from idle to met``."""
    goal = option[len("reach "):] if option.startswith("reach ") else option
    alternatives = [" and ".join(literal_words(x.strip()) for x in part.split("&"))
                    for part in goal.split("|")]
    text = "reach: " + " — or — ".join(a for a in alternatives if a)
    m = _TRANSITION.match(transition.strip())
    if m:
        name, before, after = m.groups()
        text += f" — {name} from {before.replace(',', '/')} to {after.replace(',', '/')}"
    return text


def patterns(progress: str) -> list[list[str]]:
    """``(p(A1):(idle,free),q(A1, s1):(met))`` -> ``[["p(A1)", "idle,free"], ["q(A1, s1)", "met"]]``;
    one entry for a progress state that is not such a product."""
    found = [[name, state] for name, state in _PATTERN.findall(progress)]
    return found or [["task", progress]]


def event_text(e: Event) -> str:
    """An event as the page reads it: its log line, with the readable fields it needs added."""
    line = e.to_json()
    if e.kind in (OPTION_STARTED, AUCTION_BID, AUCTION_AWARD):
        extra = {"words": option_words(str(e.data.get("option", "")), str(e.data.get("transition", "")))}
    elif e.kind == PROGRESS_CHANGED:
        extra = {"patterns": patterns(str(e.data.get("to", "")))}
    else:
        return line
    return line[:-1] + "," + json.dumps(extra, separators=(",", ":"))[1:]


class Structures:
    """Each behaviour's structure, sent once per behaviour (as FlexBE does): ``message`` gets
    its name and how to get a root of it (the running one live, a fresh one in a replay)."""

    def __init__(self, describe: Callable):
        self.describe = describe
        self.sent: set[str] = set()

    def message(self, name: str, root: Callable[[], object]) -> dict | None:
        if not name or name in self.sent:
            return None
        self.sent.add(name)
        try:
            node = self.describe(root())
        except Exception as exc:  # noqa: BLE001 -- a user's behaviour the page can do without
            return {"t": "structure", "behavior": name, "error": str(exc)}
        return {"t": "structure", "behavior": name, "root": {**node, "name": name}}


def map_message(factory_map, columns: int = 240) -> dict:
    """The map for the page: its blocked cells (at most ``columns`` wide) and its regions."""
    grid = factory_map.grid
    rows, cols = grid.shape
    step = max(1, -(-cols // columns))
    padded = np.zeros((-(-rows // step) * step, -(-cols // step) * step), bool)
    padded[:rows, :cols] = grid.blocked
    coarse = padded.reshape(padded.shape[0] // step, step, padded.shape[1] // step, step).any(axis=(1, 3))
    cells = ["".join("1" if v else "0" for v in row) for row in coarse]  # row 0 at the bottom
    width, height = grid.size
    return {"t": "map", "origin": list(grid.origin), "width": width, "height": height,
            "cell": grid.resolution * step, "rows": cells,
            "regions": [{"name": r.name, "center": list(r.center), "size": list(r.size)}
                        for r in factory_map.regions.values()]}
