"""Greedy allocation: each idle robot takes the nearest available sub-task.

Sub-tasks of check-and-deliver: *check* a station not yet observed in this
iteration, or *deliver* a product known to be ready. A sub-task held by another
robot is not available. Nearest means the shortest travel time from the robot's
region to the station; ties go to checks before deliveries, then to the station's
name. A robot keeps its sub-task until it is done (retrying failed actions), then
picks again; with nothing available it waits for the next event. Greedy knows the
sub-tasks of this task by name; it neither reads the automaton nor looks ahead.
"""

from __future__ import annotations

from benchmarks.alloc.team import Instance, Simulation


class Greedy:
    name = "greedy"

    def start(self, sim: Simulation) -> None:
        self.task: dict[int, tuple[str, str] | None] = {i: None for i in range(len(sim.inst.robots))}
        self.observed: set[str] = set()
        self.iteration = 0

    def wakeup(self, sim: Simulation) -> None:
        return None

    def decide(self, sim: Simulation, idle: list[int]) -> dict[int, int | None]:
        inst = sim.inst
        if len(sim.completions) != self.iteration:
            self.iteration = len(sim.completions)
            self.observed = set()
        knowledge = inst.mdp.state(sim.states[0])
        self.observed |= {s for s in inst.stations if knowledge[f"status_{s}"] != "u"}
        out = {}
        for i in idle:
            action = self._next(inst, sim.states[i], self.task[i])
            if action is None:
                self.task[i] = self._pick(inst, sim, i, knowledge)
                action = self._next(inst, sim.states[i], self.task[i])
            out[i] = action
        return out

    def _pick(self, inst: Instance, sim: Simulation, i: int, knowledge) -> tuple[str, str] | None:
        held = {t for j, t in self.task.items() if j != i and t is not None}
        options = [("check", s) for s in inst.stations if s not in self.observed]
        options += [("deliver", s) for s in inst.stations if knowledge[f"status_{s}"] == "r"]
        here = inst.region(sim.states[i])
        best = None
        for kind, s in options:
            if (kind, s) in held:
                continue
            t = 0.0 if here == s else inst.mdp.duration(sim.states[i], inst.action("navigate_to", region=s))
            key = (t, kind != "check", s)
            if best is None or key < best[0]:
                best = (key, (kind, s))
        return None if best is None else best[1]

    @staticmethod
    def _next(inst: Instance, state: int, task) -> int | None:
        """The next action of a sub-task from ``state``; None once it is done."""
        if task is None:
            return None
        kind, s = task
        values = inst.mdp.state(state)
        if kind == "check":
            if values[f"status_{s}"] != "u":
                return None
            return inst.action("check_station", station=s) if values["loc"] == s \
                else inst.action("navigate_to", region=s)
        item = f"p{s}"
        if values["carry"] == item:
            return inst.action("unload_item", item=item, station="F") if values["loc"] == "F" \
                else inst.action("navigate_to", region="F")
        if values[f"status_{s}"] != "r" or values["carry"] != "n":
            return None
        return inst.action("load_item", item=item, station=s) if values["loc"] == s \
            else inst.action("navigate_to", region=s)
