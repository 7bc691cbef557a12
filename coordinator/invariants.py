"""What a robot's own actions cannot change from a state, and conditions simplified by it.

An option is planned for every start state (its cache key holds no start), so two
options whose goals and constraints differ only in what the robot can never change
from where it stands would be two plans with the same policy there. A station the base
found busy stays busy in its model (only the team's iteration reset clears it): a
guard over that station's status is a constant for every option planned from such a
state. Setting those constants in the goal and constraint, and leaving out what holds
(or cannot hold) wherever the robot can get to, makes such options one plan (paper 8.2:
the cache pays off by options that recur) and plans each on fewer variables. The plan
is exact on every state the robot can reach from the start; the executor still tests
the conditions as posed (`TaskModel`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from skillweave.coordinator import guards
from skillweave.policy.mdp import CompiledMDP

_MISSING = object()


@dataclass(frozen=True, eq=False)
class Reach:
    """The states of ``mdp`` reachable from one state (by any action, any outcome) and
    the propositions that hold alike in all of them (``fixed``: proposition -> value).
    An MDP whose states are not all enumerated (`regions.OpenMDP`) bounds them instead:
    ``states`` is per variable the values it may take (`OpenMDP.box`), and what holds
    on all of their product (or on none of it) holds on every reachable state (or on
    none) -- a superset, so the simplification stays exact, and it needs only the
    values of the variables a condition reads: an option's conditions lose what no
    station's status changes, not the product of every station's."""

    mdp: object
    states: object  # the states' bits (explicit: `CompiledMDP.cube_states`), or per variable its values (open)
    fixed: dict
    _dnfs: dict = field(default_factory=dict)  # DNF -> as it is here (None: true)

    @staticmethod
    def of(mdp, state: int) -> "Reach":
        if not isinstance(mdp, CompiledMDP):
            box = mdp.box(state)
            return Reach(mdp, box, mdp.fixed(box))
        states = mdp.state_bits(mdp.reachable(state))
        fixed = {}
        for p, held in zip(mdp.propositions, mdp.cube_states(((p, True),) for p in mdp.propositions)):
            if (held & states) in (0, states):
                fixed[p] = held & states == states
        return Reach(mdp, states, fixed)

    def simplified(self, condition: tuple) -> tuple:
        """A condition (DNFs that must all hold) as it is on these states: the fixed
        propositions set, the cubes that hold in none of them left out, the DNFs that
        hold in all of them left out, the rest once each in a canonical order (a DNF
        that holds in none is false)."""
        out = set()
        dnfs = self._dnfs
        for dnf in condition:   # a DNF's hash is not kept: each is looked up once
            got = dnfs.get(dnf, _MISSING)
            if got is _MISSING:
                got = dnfs[dnf] = self._simplified(dnf)
            out.add(got)
        out.discard(None)
        return tuple(sorted(out))

    def _simplified(self, dnf: tuple) -> tuple | None:
        dnf = assigned(dnf, self.fixed)
        if dnf == guards.TRUE_DNF:
            return None
        if not dnf:
            return dnf
        if isinstance(self.mdp, CompiledMDP):
            hits = [held & self.states for held in self.mdp.cube_states(dnf)]  # on these states
            union = 0
            for held in hits:
                union |= held
            dnf = tuple(c for c, held in zip(dnf, hits) if held)
            return None if union == self.states else dnf
        dnf = tuple(c for c in dnf if self._somewhere((c,)))
        return None if self._everywhere(dnf) else dnf

    def _somewhere(self, dnf: tuple) -> bool:
        """``dnf`` may hold somewhere on the open MDP's box (unknown: it may)."""
        found = self.mdp.extent(dnf, self.states)
        return found is None or bool(found.any())

    def _everywhere(self, dnf: tuple) -> bool:
        """``dnf`` holds everywhere on the open MDP's box (unknown: it may not)."""
        found = self.mdp.extent(dnf, self.states)
        return found is not None and bool(found.all())


def assigned(dnf: tuple, values: dict[str, bool]) -> tuple:
    """``dnf`` with the propositions of ``values`` set to them."""
    if not values:   # nothing fixed (the states from which the robot can change it all)
        return guards.simplify(dnf)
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
                return guards.TRUE_DNF
            out.append(tuple(kept))
    return guards.simplify(out)
