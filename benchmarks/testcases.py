"""Wall time of the shipped recovery test cases (tests/recovery/*.test.yaml), per level.

For each case: the best of ``--repeat`` runs of ``run_case`` (run and check). The
baseline, in the same run, is the bare engine doing the same work for the state and
behaviour cases with scripted states only: the same machine built from the library,
the same states substituted, ticked by a ``Runner`` to its end with no event recorded
and nothing checked. The ratio is the harness's cost over the engine's (1 = free).
Validation (loading the files) is timed separately.

    .venv/bin/python benchmarks/testcases.py [--repeat N]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from skillweave.behaviors.runner import Runner
from skillweave.clock import SimClock
from skillweave.events import EventBus
from skillweave.shell.testcases import load_suite, steps_of, substitutions
from skillweave.shell.testrun import DT, Scripted, run_case

ROOT = Path(__file__).resolve().parents[1]


def best(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def bare(case) -> None:
    """The engine alone: build, substitute, tick to the end."""
    root = case.suite.library.instantiate(case.data["behavior"], case.data.get("parameters", {}))
    patterns = case.data.get("substitute", {})
    for _, (pattern, container, state) in substitutions(root, patterns)[0].items():
        container.replace(state.name, Scripted(state.outcomes, state.input_keys, state.output_keys,
                                               steps_of(patterns[pattern])))
    clock = SimClock()
    runner = Runner(root, clock, EventBus(), {}, rate=1 / DT)
    runner.start(dict(case.data.get("userdata", {})))
    while not runner.done:
        clock.advance(DT)
        runner.tick()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    files = sorted((ROOT / "tests" / "recovery").glob("*.test.yaml"))
    t = time.perf_counter()
    suites = [load_suite(f) for f in files]
    print(f"validation: {len(files)} files, {time.perf_counter() - t:.2f} s")
    by_level: dict[str, list[float]] = {}
    scripted, engine = [], []
    for suite in suites:
        for case in suite.cases:
            result = run_case(case)
            assert result.passed, result.failure_lines()
            wall = best(lambda: run_case(case), args.repeat) if case.level != "team" else result.wall
            by_level.setdefault(case.level, []).append(wall)
            if case.level == "behavior" and "kind" not in case.data:
                scripted.append(wall)
                engine.append(best(lambda: bare(case), args.repeat))
    print(f"{'level':9} {'cases':>5} {'median ms':>10} {'max ms':>8} {'total s':>8}")
    for level in ("state", "behavior", "policy", "team"):
        ms = [w * 1000 for w in by_level.get(level, [])]
        print(f"{level:9} {len(ms):5d} {statistics.median(ms):10.1f} {max(ms):8.1f} {sum(ms) / 1000:8.2f}")
    s, e = statistics.median(scripted), statistics.median(engine)
    print(f"behaviour cases with scripted states only: {len(scripted)}, median {s * 1000:.2f} ms per case, "
          f"bare engine {e * 1000:.2f} ms: ratio {s / e:.2f}")


if __name__ == "__main__":
    main()
