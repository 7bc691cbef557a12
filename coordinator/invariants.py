"""The propositions a robot's own actions cannot change from a state, and conditions
simplified by them.

An option is planned for every start state (its cache key holds no start), so two
options whose goals and constraints differ only in what the robot can never change
from where it stands would be two plans with the same policy there. A station the base
found busy stays busy in its model (only the team's iteration reset clears it): a
guard over that station's status is a constant for every option planned from such a
state. Setting those constants in the goal and constraint makes such options one plan
(paper 8.2: the cache pays off by options that recur). The plan is exact on every state
the robot can reach from the start, as no such state changes those propositions; the
executor still tests the conditions as posed (`TaskModel`).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse.csgraph import breadth_first_order

from skillweave.coordinator import guards as G
from skillweave.policy.mdp import CompiledMDP


def fixed(mdp, state: int) -> dict[str, bool]:
    """``{proposition: value}`` of the propositions that hold alike in every state of
    ``mdp`` reachable from ``state`` (by any action, any outcome); none for an MDP
    whose states are not all enumerated (its successors are not known ahead)."""
    if not isinstance(mdp, CompiledMDP):
        return {}
    reached = breadth_first_order(mdp.graph, int(state), directed=True, return_predecessors=False)
    labels = np.asarray(mdp.label_matrix[reached], dtype=bool)
    true, false = labels.all(axis=0), ~labels.any(axis=0)
    return {p: bool(true[j]) for j, p in enumerate(mdp.propositions) if true[j] or false[j]}


def assigned(dnf: tuple, values: dict[str, bool]) -> tuple:
    """``dnf`` with the propositions of ``values`` set to them."""
    out = []
    for cube in dnf:
        kept = []
        for p, v in cube:
            if p not in values:
                kept.append((p, v))
            elif values[p] != v:
                break
        else:
            if not kept:
                return G.TRUE_DNF
            out.append(tuple(kept))
    return G.simplify(out)


def simplified(condition: tuple, values: dict[str, bool]) -> tuple:
    """A condition (DNFs that must all hold) with ``values`` set: each DNF simplified,
    the true ones left out, each of the rest once, in a canonical order (``condition``
    itself if there is nothing to set)."""
    if not values:
        return condition
    out = {assigned(dnf, values) for dnf in condition}
    out.discard(G.TRUE_DNF)
    return tuple(sorted(out))
