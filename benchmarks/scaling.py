"""Cost against the size of the world: one base's check-and-deliver model with more stations.

For 3, 6 and 12 stations (generated: the model of ``tests/coord_models.mobile``, a
base that checks stations, loads ready products and delivers them to F), the states
of the skill MDP, the time to compile it, and the time to solve the options a
check-and-deliver auction asks for: check a station, deliver its product (each for
every start state, on the variables it depends on). Goal (issue 10): 6 stations at
most 2x the time of 3, and 12 stations run. A model whose domains multiply past
``LIMIT`` states is not compiled (the explicit MDP is the product of every station's
status) and reported as such.
"""

from __future__ import annotations

import math
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))

from coord_models import mobile  # noqa: E402
from skillweave.policy.planner import solve  # noqa: E402

SIZES = (3, 6, 12)
LIMIT = 2_000_000  # product of the domains beyond which the model is not compiled


def options(stations):
    first = stations[0]
    check = ((((f"{first}_unknown", False), (f"at_{first}", True)),),)
    deliver = ((((f"delivered_F_{first}", True),),),)
    return {"check": (check, ((((f"{first}_unknown", True),), (("at_" + first, False),)),)),
            "deliver": (deliver, ())}


def main() -> None:
    print(f"{'stations':>8} {'states':>9} {'compile s':>10} {'check ms':>9} {'classes':>8} "
          f"{'deliver ms':>10} {'classes':>8} {'total s':>8}")
    base = None
    for n in SIZES:
        stations = tuple(f"A{i + 1}" for i in range(n))
        model = mobile(stations)
        product = math.prod(len(v.domain) for v in model.variables)
        if product > LIMIT:
            print(f"{n:>8} {'>' + format(product, '.1e'):>9}  not compiled: the explicit MDP multiplies "
                  "every station's status")
            continue
        t0 = time.perf_counter()
        mdp = model.compile()
        compiled = time.perf_counter() - t0
        row = [f"{n:>8} {mdp.n_states:>9} {compiled:>10.2f}"]
        for goal, constraint in options(stations).values():
            t = time.perf_counter()
            solution = solve(mdp, goal, constraint)
            row.append(f"{(time.perf_counter() - t) * 1e3:>9.1f} {solution.projection.size:>8}")
        total = time.perf_counter() - t0
        base = base or total
        print(" ".join(row) + f" {total:>8.2f}   {total / base:.1f}x the {SIZES[0]}-station time")


if __name__ == "__main__":
    main()
