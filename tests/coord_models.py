"""Small hand-written skill MDPs and tasks for the coordinator tests."""

from __future__ import annotations

from skillweave.coordinator.taskspec import task_from_data
from skillweave.policy.mdp import Action, Duration, Effect, SkillMDP, Variable


def mobile(stations=("A1",), travel=10.0, p_ready=0.3, fail=0.0, start="home",
           check=8.0) -> SkillMDP:
    """A mobile base that checks stations, loads ready products and unloads them at F."""
    locs = ("home", *stations, "F")
    variables = (Variable("loc", locs, start),
                 Variable("carry", ("n",) + tuple(f"p{s}" for s in stations), "n"),
                 *(Variable(f"status_{s}", ("u", "b", "r"), "u", shared=True, reset="iteration")
                   for s in stations),
                 Variable("delivered", ("none",) + tuple(f"F_{s}" for s in stations), "none",
                          transient=True))
    labels = tuple((f"at_{l}", f"loc == '{l}'") for l in locs)
    for s in stations:
        labels += ((f"{s}_unknown", f"status_{s} == 'u'"), (f"{s}_ready", f"status_{s} == 'r'"),
                   (f"delivered_F_{s}", f"delivered == 'F_{s}'"))

    def effects(ok, outcome, assign):
        out = (Effect(1.0 - fail, outcome, assign),)
        return out + ((Effect(fail, "failed"),) if fail else ())

    actions = [Action(f"goto_{l}", "navigate", "t_go", (("region", l),), f"loc != '{l}'",
                      effects(1.0, "arrived", (("loc", l),)), Duration(travel)) for l in locs]
    for s in stations:
        actions.append(Action(f"check_{s}", "check", "t_check", (("station", s),),
                              f"loc == '{s}' and status_{s} == 'u'",
                              (Effect(p_ready, "ready", ((f"status_{s}", "r"),)),
                               Effect(1.0 - p_ready, "busy", ((f"status_{s}", "b"),))),
                              Duration(check)))
        actions.append(Action(f"load_{s}", "load", "t_load", (("item", f"p{s}"), ("station", s)),
                              f"loc == '{s}' and carry == 'n' and status_{s} == 'r'",
                              effects(1.0, "loaded", (("carry", f"p{s}"), (f"status_{s}", "u"))),
                              Duration(5.0)))
        actions.append(Action(f"unload_{s}", "unload", "t_unload", (("item", f"p{s}"), ("station", "F")),
                              f"loc == 'F' and carry == 'p{s}'",
                              effects(1.0, "unloaded", (("carry", "n"), ("delivered", f"F_{s}"))),
                              Duration(5.0)))
    return SkillMDP(variables, labels, tuple(actions))


def check_and_deliver(*stations):
    return task_from_data({"task": {"name": "cd", "patterns": [
        {"pattern": "check_and_deliver", "station": s, "target": "F"} for s in stations]}})
