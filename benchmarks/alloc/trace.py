"""What a mission log says about the coordination: awards that never started, drives
that ended with nothing to do, and the next iteration prepared (Fig. 15 marker 1)."""

from __future__ import annotations


def unstarted(events) -> list:
    """Options that ended failed before their robot took a single action."""
    acted, out = {}, []
    for e in events:
        if e.kind == "option.started" and "option" in e.data:
            acted[e.source] = False
        elif e.kind == "executor.action":
            acted[e.source] = True
        elif e.kind == "option.finished" and "option" in e.data and e.data["status"] == "failed" \
                and not acted.get(e.source, True):
            out.append(e)
    return out


def idle_arrivals(events) -> tuple[int, int]:
    """(drives, drives that ended with no action on arrival): the robot's next action is
    a drive of a new option, or it has none. A drive followed by a drive of the same
    option passes a waypoint of its route. A drive the run's end cut short (nothing of
    its robot after it: no label change, no option, no action) is no drive that ended."""
    steps: dict[str, list] = {}
    for e in events:
        if e.kind == "executor.action":
            steps.setdefault(e.source, []).append(e.data["action"])
        elif e.kind == "option.started" and "option" in e.data:
            steps.setdefault(e.source, []).append(None)
        elif e.kind == "labels.changed":
            steps.setdefault(e.source, []).append(ARRIVED)
    drives = idle = 0
    for seq in steps.values():
        for i, action in enumerate(seq):
            if action is None or action is ARRIVED or not action.startswith("goto_"):
                continue
            rest = seq[i + 1:]
            if not rest:
                continue
            drives += 1
            j = next((k for k, a in enumerate(rest) if a is not None and a is not ARRIVED), None)
            if j is None or (rest[j].startswith("goto_") and None in rest[:j]):
                idle += 1
    return drives, idle


ARRIVED = object()   # a robot's labels changed (a drive arrived)


def early_routines(events, label: str = "assembled_A1", first: str = "pick") -> list[float]:
    """Times a robot began its routine (action ``first``) after making ``label`` true in
    this iteration and before the iteration completed (Fig. 15, marker 1)."""
    done: set = set()
    out = []
    for e in events:
        if e.kind == "iteration.completed":
            done.discard(e.source)
        elif e.kind == "labels.changed" and label in e.data["labels"]:
            done.add(e.source)
        elif e.kind == "executor.action" and e.data["action"] == first and e.source in done:
            out.append(e.time)
    return out
