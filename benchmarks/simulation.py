"""Simulation speed of the paper's experiments: simulated seconds per wall second.

For each scenario, one full run (validation, set-up, 900 simulated s, report and plot)
and, in the same run as the baseline, the same world stepped for the same time with
the team idle, so the ratio shows what the team's layers cost on top of the world.
Goal (issue 7): Experiment IV's 15 simulated minutes in under 15 s.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from skillweave.scenario import load_scenario  # noqa: E402
from skillweave.simulation import Run, run_scenario  # noqa: E402

DURATION = 900.0


def idle_world(path: str, seed: int = 1) -> float:
    """Wall seconds to step the scenario's world alone (robots built, no agent ticks)."""
    with tempfile.TemporaryDirectory() as out:
        run = Run(load_scenario(path), seed, out)
        started = time.perf_counter()
        for _ in range(int(round(DURATION / run.tick))):
            run.clock.advance(run.tick)
            run.world.step(run.tick)
        elapsed = time.perf_counter() - started
        run.world.close()
    return elapsed


def main() -> None:
    print(f"{'scenario':20} {'wall s':>7} {'loop s':>7} {'sim/wall':>9} {'idle world s':>13} "
          f"{'team/idle':>10} {'iterations':>10}  holds")
    for name in ("experiment1", "experiment2", "experiment3", "experiment4", "experiment4_faults"):
        path = os.path.join(ROOT, "scenarios", name + ".yaml")
        with tempfile.TemporaryDirectory() as out:
            result = run_scenario(path, duration=DURATION, seed=1, out=out, progress=False)
        idle = idle_world(path)
        print(f"{name:20} {result.wall:7.2f} {result.loop:7.2f} {DURATION / result.wall:9.0f} "
              f"{idle:13.2f} {result.loop / idle:10.1f} {result.iterations:10d}  {result.task_holds}")
    print("goal: experiment4 under 15 s of wall time for 900 simulated s")


if __name__ == "__main__":
    main()
