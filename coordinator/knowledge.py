"""Which of a robot's propositions are team knowledge, and what each value makes true.

A proposition such as ``A1_ready`` is a function of a shared variable (``status_A1``):
once any robot observed the station, it holds for the whole team, whoever carries
the variable in its model. Every agent therefore splits its labels into *private*
ones (its own state: ``at_A1``, carrying) that it reports itself, and *knowledge*
ones that every agent derives from the shared variables it holds in common with the
team. A robot's `Profile` says, per shared variable and value, which propositions
hold; the agents exchange profiles when the team starts, so that every agent
derives the same letter from the same knowledge.

Propositions of *transient* variables (``delivered_F_A1``: a product has just been
unloaded) belong to the letter of the event that made them true only.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from skillweave.policy.regions import OpenMDP


@dataclass(frozen=True)
class Profile:
    """``table[var][value]``: the propositions true when ``var`` has ``value``."""

    table: Mapping[str, Mapping[str, frozenset]]
    initial: Mapping[str, str]      # initial value of each shared variable
    reset: frozenset                # variables restored when a task iteration completes
    forget: Mapping[str, frozenset] = field(default_factory=dict)  # var -> props that make it stale

    @property
    def propositions(self) -> frozenset:
        return frozenset(p for values in self.table.values() for ps in values.values() for p in ps)

    def to_body(self) -> dict:
        return {"table": {v: {x: sorted(ps) for x, ps in vals.items()} for v, vals in self.table.items()},
                "initial": dict(self.initial), "reset": sorted(self.reset),
                "forget": {v: sorted(ps) for v, ps in self.forget.items()}}

    @staticmethod
    def from_body(body: Mapping) -> "Profile":
        return Profile({v: {x: frozenset(ps) for x, ps in vals.items()} for v, vals in body["table"].items()},
                       dict(body["initial"]), frozenset(body["reset"]),
                       {v: frozenset(ps) for v, ps in body.get("forget", {}).items()})


def profile(mdp) -> Profile:
    """The knowledge profile of a compiled skill MDP (see `tables`)."""
    initial = {v: mdp.variables[v].initial for v in mdp.shared_variables}
    return Profile(tables(mdp, mdp.shared_variables), initial, frozenset(mdp.iteration_reset()),
                   mdp.forget_triggers())


def transient_propositions(mdp) -> frozenset:
    """The propositions of a robot's transient variables (e.g. ``delivered_F_A1``): they
    describe the event of one skill outcome, not a lasting state."""
    transient = [v for v, var in mdp.variables.items() if var.transient]
    return frozenset(p for values in tables(mdp, transient).values() for ps in values.values() for p in ps)


def tables(mdp, variables) -> dict[str, dict[str, frozenset]]:
    """``{var: {value: propositions}}`` for the propositions that belong to one variable.

    A proposition belongs to variable v when its truth is a function of v alone and
    not constant; found from the label matrix grouped by v's value (an open MDP, which
    holds no label matrix, reads it from its labels' tables: `OpenMDP.tables`).
    """
    if isinstance(mdp, OpenMDP):
        return mdp.tables(variables)
    labels = np.asarray(mdp.label_matrix, dtype=bool)
    table: dict[str, dict[str, frozenset]] = {}
    for var in variables:
        domain = mdp.variables[var].domain
        codes = mdp.digits(var)
        function = np.ones(labels.shape[1], dtype=bool)
        truth = {}
        for k, value in enumerate(domain):
            rows = labels[codes == k]
            if not rows.shape[0]:
                continue
            every, some = rows.all(axis=0), rows.any(axis=0)
            function &= every == some
            truth[value] = every
        if not truth:
            continue
        stacked = np.array(list(truth.values()))
        varies = stacked.any(axis=0) & ~stacked.all(axis=0)
        mine = function & varies
        table[var] = {value: frozenset(p for p, on in zip(mdp.propositions, t & mine) if on)
                      for value, t in truth.items()}
    return table


def merge(profiles) -> Profile:
    """One team profile from the robots' profiles (the first one naming a variable wins)."""
    table: dict = {}
    initial: dict = {}
    reset: set = set()
    forget: dict = {}
    for p in profiles:
        for var, values in p.table.items():
            table.setdefault(var, values)
            initial.setdefault(var, p.initial[var])
        reset |= p.reset
        for var, props in p.forget.items():
            forget[var] = forget.get(var, frozenset()) | props
    return Profile(table, initial, frozenset(reset), forget)


def derived(profile: Profile, knowledge: Mapping[str, str], only=None) -> frozenset:
    """The propositions that the knowledge makes true (of the variables in ``only``)."""
    out: set = set()
    for var, value in knowledge.items():
        if only is not None and var not in only:
            continue
        out |= profile.table.get(var, {}).get(value, frozenset())
    return frozenset(out)
