"""Fault-free Experiment IV (issue 10): do awards start, do drives end with work, is the
next iteration prepared?

Runs ``scenarios/experiment4.yaml`` for 900 simulated s with seeds 1-6, as
``skillweave run`` does, and prints per seed: options that failed before their robot
acted (goal: none), drives that ended with no action on arrival (goal: < 10 %), and
the times the HEBI station began its next routine while the iteration it assembled
for was still open (Fig. 15 marker 1; goal: at least once per run).
Run: ``.venv/bin/python benchmarks/coordination.py [seeds]``.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.alloc.trace import early_routines, idle_arrivals, unstarted  # noqa: E402
from skillweave.events import read_jsonl  # noqa: E402
from skillweave.shell.simulation import run_scenario  # noqa: E402

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "experiment4.yaml"


def main(seeds=range(1, 7)) -> None:
    ok = {"start": True, "arrival": True, "early": True}
    for seed in seeds:
        t = time.perf_counter()
        with tempfile.TemporaryDirectory() as out:
            result = run_scenario(str(SCENARIO), duration=900, seed=seed, out=out, progress=False)
            events = list(read_jsonl(result.log_path))
        failed = sum(e.kind == "option.finished" and "option" in e.data
                     and e.data["status"] == "failed" for e in events)
        never = len(unstarted(events))
        drives, idle = idle_arrivals(events)
        early = early_routines(events)
        ok["start"] &= never == 0
        ok["arrival"] &= idle < 0.1 * drives
        ok["early"] &= bool(early)
        print(f"seed {seed}: {result.iterations} iterations, task holds {result.task_holds}; "
              f"options failed {failed}, before acting {never}; drives {drives}, no action on "
              f"arrival {idle} ({100 * idle / max(drives, 1):.0f} %); next routine begun early "
              f"{len(early)} times; {time.perf_counter() - t:.1f} s wall")
    print("goals: no start failure " + ("met" if ok["start"] else "not met")
          + "; < 10 % idle arrivals " + ("met" if ok["arrival"] else "not met")
          + "; marker 1 in every run " + ("met" if ok["early"] else "not met"))


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 6
    main(range(1, n + 1))
