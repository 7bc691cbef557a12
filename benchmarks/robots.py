"""Mobile-base benchmark: the harmonic planner on the shipped map and on a 4x larger one,
and the simulated-to-wall time ratio of one mobile base (and one arm) run through the
behaviour engine. Baselines are measured in the same run:

- planner: one shared factorization for all goals against a fresh sparse solve of the
  Dirichlet problem per goal (the textbook way);
- larger map: the same planner on the lab map upsampled 2x2 (4x the cells);
- execution: the same loop with the robot idle (a wait state), so the ratio shows what
  driving, scanning and handovers cost on top of the engine and the world's processes.
"""

from __future__ import annotations

import statistics
import time

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

from skillweave.behaviors.library import BehaviorLibrary
from skillweave.behaviors.runner import Runner
from skillweave.clock import SimClock
from skillweave.events import EventBus
from skillweave.robots import build_components
from skillweave.robots.gridmap import GridMap
from skillweave.robots.mapfile import FactoryMap, Region
from skillweave.robots.navigation import Navigation
from skillweave.robots.world import World

DT = 0.1


def dirichlet_field(grid: GridMap, goal) -> np.ndarray:
    """Baseline: assemble and solve the goal's own Dirichlet problem (goal 0, walls 1) from scratch."""
    unknown = ~grid.blocked
    unknown[goal] = False
    n = int(unknown.sum())
    index = np.full(grid.shape, -1)
    index[unknown] = np.arange(n)
    padded = np.pad(index, 1, constant_values=-1)
    is_goal = np.zeros(grid.shape, bool)
    is_goal[goal] = True
    padded_goal = np.pad(is_goal, 1)
    r, c = np.nonzero(unknown)
    me = index[r, c]
    rhs = np.zeros(n)
    i_list, j_list = [me], [me]
    values = [np.full(n, 4.0)]
    for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1)):
        nb = padded[r + 1 + dr, c + 1 + dc]
        inner = nb >= 0
        i_list.append(me[inner])
        j_list.append(nb[inner])
        values.append(-np.ones(int(inner.sum())))
        wall = ~inner & ~padded_goal[r + 1 + dr, c + 1 + dc]
        np.add.at(rhs, me[wall], 1.0)   # a blocked neighbour holds u = 1
    laplacian = sp.csc_matrix((np.concatenate(values), (np.concatenate(i_list), np.concatenate(j_list))), (n, n))
    u = np.ones(grid.shape)
    u[unknown] = spsolve(laplacian, rhs)
    u[goal] = 0.0
    return u


def planner_figures(factory_map, label: str) -> dict:
    t = time.perf_counter()
    nav = Navigation(factory_map, 0.3)
    build = time.perf_counter() - t
    goals = {name: nav.planner.grid.cell(*r.center) for name, r in factory_map.regions.items()}
    t = time.perf_counter()
    for cell in goals.values():
        nav.planner.field(cell)
    fields = time.perf_counter() - t
    t = time.perf_counter()
    routes = [nav.route(a, b) for a in goals for b in goals if a != b]
    route_time = time.perf_counter() - t
    t = time.perf_counter()
    baseline = [dirichlet_field(nav.planner.grid, cell) for cell in goals.values()]
    base_time = time.perf_counter() - t
    # the two fields agree (u = 1 - phi) up to the baseline's rounding
    err = max(float(np.max(np.abs((1 - nav.planner.field(c)) - u)[~nav.planner.grid.blocked]))
              for c, u in zip(goals.values(), baseline))
    cells = int((~nav.planner.grid.blocked).sum())
    print(f"{label}: {nav.planner.grid.shape[1]}x{nav.planner.grid.shape[0]} cells, {cells} free; "
          f"factorize {build * 1e3:.0f} ms, {len(goals)} fields {fields * 1e3:.0f} ms, "
          f"{len(routes)} routes {route_time * 1e3:.0f} ms; baseline {len(goals)} Dirichlet solves "
          f"{base_time * 1e3:.0f} ms; baseline/ours {base_time / (build + fields):.1f}x; max |du| {err:.1e}")
    return {"cells": cells, "total": build + fields + route_time, "baseline": base_time}


def upsampled(factory_map) -> FactoryMap:
    g = factory_map.grid
    big = GridMap(np.kron(g.blocked, np.ones((2, 2), bool)), g.resolution, g.origin)
    regions = {n: Region(n, (2 * r.center[0] + g.resolution / 2, 2 * r.center[1] + g.resolution / 2),
                         tuple(2 * s for s in r.size)) for n, r in factory_map.regions.items()}
    return FactoryMap(big, regions, ())


def mission(robot: str, kind: str):
    """The skills one robot runs in a loop: a delivery round for a base, the routine for an arm."""
    if kind == "tiago_base":
        return [("navigate_to", {"region": "A3"}), ("check_station", {"station": "A3"}),
                ("load_item", {"item": "pA3", "station": "A3"}), ("navigate_to", {"region": "F"}),
                ("unload_item", {"item": "pA3", "station": "F"}), ("navigate_to", {"region": "A1"}),
                ("check_station", {"station": "A1"})]
    return [("assembly_step", {"step": s}) for s in ("pick", "place", "home")]


def execution(kind: str, name: str, config: dict, seconds: float, idle: bool) -> tuple[float, int]:
    """Wall seconds to simulate ``seconds`` of one robot, and the skills it completed."""
    clock, events = SimClock(), EventBus()
    world = World(seed=1, config={"products": {"A3": {"interval": [5, 10]}, "A1": {}}}, events=events, clock=clock)
    resources = build_components(kind, name, world, config)
    library = BehaviorLibrary()
    plan = mission(name, kind)
    roots = [library.instantiate(b, p) for b, p in plan]   # parsed before the clock starts
    from skillweave.states.utility import Wait

    done, k, runner = 0, 0, None
    t = time.perf_counter()
    while clock.now() < seconds:
        if runner is None or runner.done:
            if runner is not None:
                done += 1
            root = Wait(3600.0) if idle else roots[k % len(roots)]
            k += 1
            runner = Runner(root, clock, events, resources, robot=name, rate=1 / DT)
            runner.start()
        clock.advance(DT)
        world.step(DT)
        runner.tick()
    wall = time.perf_counter() - t
    world.close()
    return wall, done


def main() -> None:
    print(__doc__.splitlines()[0])
    world = World(seed=0)
    lab = planner_figures(world.map, "lab map")
    big = planner_figures(upsampled(world.map), "4x map ")
    print(f"4x map / lab map planner time: {big['total'] / lab['total']:.1f}x for "
          f"{big['cells'] / lab['cells']:.1f}x the free cells")
    world.close()
    seconds = 900.0
    for kind, name, config in (("tiago_base", "tiago", {"start": "A1"}),
                               ("hebi_station", "hebi", {"station": "A1"})):
        walls = []
        for _ in range(3):
            walls.append(execution(kind, name, config, seconds, idle=False))
        wall, done = min(walls)
        idle, _ = min(execution(kind, name, config, seconds, idle=True) for _ in range(3))
        print(f"{kind}: {seconds:.0f} s simulated at {1 / DT:.0f} Hz in {wall:.2f} s wall "
              f"(sim/wall {seconds / wall:.0f}x, {done} skills done); idle baseline {idle:.2f} s "
              f"(sim/wall {seconds / idle:.0f}x); working/idle {wall / idle:.2f}x; "
              f"median of runs {statistics.median(w for w, _ in walls):.2f} s")


if __name__ == "__main__":
    main()
