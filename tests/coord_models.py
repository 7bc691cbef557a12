"""Small hand-written skill MDPs, test behaviours and tasks for the coordinator tests."""

from __future__ import annotations

import os
from dataclasses import dataclass

from skillweave.coordinator.taskspec import task_from_data
from skillweave.policy.mdp import Action, Duration, Effect, SkillMDP, Variable
from skillweave.states.base import State, register

BEHAVIORS = os.path.join(os.path.dirname(__file__), "coord_behaviors")


@register("coordtest.chance")
class Chance(State):
    """After ``duration`` s: ``failed`` with probability ``fail``, else ``first`` with ``p``."""

    outcomes = ("first", "second", "failed")

    def __init__(self, duration: float, p: float = 1.0, fail: float = 0.0):
        self.duration, self.p, self.fail = float(duration), float(p), float(fail)
        self._until = 0.0

    def on_enter(self, userdata) -> None:
        self._until = self.context.clock.now() + self.duration

    def execute(self, userdata):
        if self.context.clock.now() < self._until - 1e-9:
            return None
        u = self.context.rng.random()
        if u < self.fail:
            return "failed"
        return "first" if u < self.fail + (1.0 - self.fail) * self.p else "second"


@dataclass(frozen=True)
class Robot:
    """What an Agent needs of a robot file: its skill MDP."""

    mdp: SkillMDP
    kind: str = "tiago_base"


def mobile(stations=("A1",), travel=10.0, p_ready=0.3, fail=0.0, start="home",
           check=8.0, real_fail=None, interruptible=True) -> SkillMDP:
    """A mobile base that checks stations, loads ready products and unloads them at F.

    ``fail`` is what the model expects of navigation, ``real_fail`` what its behaviour
    does (default: the same); ``interruptible`` False: a drive, once begun, ends."""
    real_fail = fail if real_fail is None else real_fail
    locs = ("home", *stations, "F")
    variables = (Variable("loc", locs, start),
                 Variable("carry", ("n",) + tuple(f"p{s}" for s in stations), "n"),
                 *(Variable(f"status_{s}", ("u", "b", "r", "l"), "u", shared=True, reset="iteration")
                   for s in stations),
                 Variable("delivered", ("none",) + tuple(f"F_{s}" for s in stations), "none",
                          transient=True))
    labels = tuple((f"at_{l}", f"loc == '{l}'") for l in locs)
    for s in stations:
        labels += ((f"{s}_unknown", f"status_{s} == 'u'"), (f"{s}_ready", f"status_{s} in ['r', 'l']"),
                   (f"delivered_F_{s}", f"delivered == 'F_{s}'"))

    def ok(outcome, assign, p_fail=0.0):
        return (Effect(1.0 - p_fail, outcome, assign),) + ((Effect(p_fail, "failed"),) if p_fail else ())

    actions = [Action(f"goto_{l}", "navigate", "t_go",
                      (("region", l), ("duration", travel), ("fail", real_fail)),
                      f"loc != '{l}'", ok("arrived", (("loc", l),), fail), Duration(travel),
                      preemptible=interruptible)
               for l in locs]
    for s in stations:
        actions.append(Action(f"check_{s}", "check", "t_check",
                              (("station", s), ("duration", check), ("p", p_ready)),
                              f"loc == '{s}' and status_{s} == 'u'",
                              (Effect(p_ready, "ready", ((f"status_{s}", "r"),)),
                               Effect(1.0 - p_ready, "busy", ((f"status_{s}", "b"),))),
                              Duration(check)))
        actions.append(Action(f"load_{s}", "load", "t_load",
                              (("item", f"p{s}"), ("station", s), ("duration", 5.0)),
                              f"loc == '{s}' and carry == 'n' and status_{s} == 'r'",
                              ok("loaded", (("carry", f"p{s}"), (f"status_{s}", "l"))),
                              Duration(5.0)))
        actions.append(Action(f"unload_{s}", "unload", "t_unload",
                              (("item", f"p{s}"), ("station", "F"), ("duration", 5.0)),
                              f"loc == 'F' and carry == 'p{s}'",
                              ok("unloaded", (("carry", "n"), ("delivered", f"F_{s}"), (f"status_{s}", "u"))),
                              Duration(5.0)))
    return SkillMDP(variables, labels, tuple(actions))


def check_and_deliver(*stations):
    return task_from_data({"task": {"name": "cd", "patterns": [
        {"pattern": "check_and_deliver", "station": s, "target": "F"} for s in stations]}})


def station(p_need=0.5, check=3.0, supplies=("s1",)) -> SkillMDP:
    """An assembly station at A1 whose camera learns the worker's need for supplies."""
    variables = (Variable("need", ("u", "n") + tuple(supplies), "u", shared=True, reset="iteration"),)
    labels = (("at_A1", "true"), ("need_unknown", "need == 'u'")) + tuple(
        (f"need_{k}", f"need == '{k}'") for k in supplies)
    effects = tuple(Effect(p_need / len(supplies), "ready", (("need", k),)) for k in supplies)
    actions = (Action("check_need", "check_need", "t_check",
                      (("station", "A1"), ("duration", check), ("p", p_need)),
                      "need == 'u'", effects + (Effect(1.0 - p_need, "busy", (("need", "n"),)),),
                      Duration(check)),)
    return SkillMDP(variables, labels, actions)


def supplier(travel=6.0) -> SkillMDP:
    """A mobile base that fetches supplies s1 from S1 and unloads them at A1."""
    locs = ("home", "S1", "A1")
    variables = (Variable("loc", locs, "home"), Variable("carry", ("n", "s1"), "n"),
                 Variable("delivered", ("none", "A1_s1"), "none", transient=True))
    labels = tuple((f"at_{l}", f"loc == '{l}'") for l in locs) + \
        (("delivered_A1_s1", "delivered == 'A1_s1'"),)
    actions = tuple(Action(f"goto_{l}", "navigate", "t_go", (("region", l), ("duration", travel)),
                           f"loc != '{l}'", (Effect(1.0, "arrived", (("loc", l),)),), Duration(travel))
                    for l in locs) + (
        Action("load_s1", "load", "t_load", (("item", "s1"), ("station", "S1"), ("duration", 4.0)),
               "loc == 'S1' and carry == 'n'", (Effect(1.0, "loaded", (("carry", "s1"),)),),
               Duration(4.0)),
        Action("unload_s1", "unload", "t_unload", (("item", "s1"), ("station", "A1"), ("duration", 4.0)),
               "loc == 'A1' and carry == 's1'",
               (Effect(1.0, "unloaded", (("carry", "n"), ("delivered", "A1_s1"))),), Duration(4.0)))
    return SkillMDP(variables, labels, actions)


def check_supplies(*supplies):
    return task_from_data({"task": {"name": "cs", "patterns": [
        {"pattern": "check_supplies", "station": "A1", "supply": k} for k in supplies or ("s1",)]}})
