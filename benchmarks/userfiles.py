"""Validating user files: 100,000-line files of every format (map, behaviour, robot,
scenario, task), a task at the pattern limit, a file at the size limit and the hostile ones
(deep, billion laughs).

Each file is validated in a fresh process (so its peak memory, VmHWM, is its own) and timed
against PyYAML's CSafeLoader loading the same text in that process (the ratio is the figure;
this machine is shared). Also timed: ``skillweave validate FILE`` as a user runs it (the
console script, start-up included), with bytecode caching as this environment has it
(PYTHONDONTWRITEBYTECODE=1: our modules compiled at every start) and with it allowed after
one warm-up run (``.pyc`` kept, as an installed package has them). Goals (issue 13): a
100,000-line file in < 2 s; any file within 1 s per MB and 200 MB. A file under 1 MB counts as
1 MB (no command answers in 1 us per byte: Python alone starts in 20 ms), so ``budget`` is
the ``skillweave validate`` time over max(1, MB) seconds: at most 1 meets the goal.
Run: .venv/bin/python benchmarks/userfiles.py [WORD ...]  (only the cases whose name has a WORD)
BEFORE=old_userfiles.py (e.g. ``git show COMMIT:skillweave/userfiles.py > /tmp/old.py``) also
validates each file with that loader in its own fresh processes, for a before/after in one run.
LOAD_ONLY=1 times and measures the loading alone.
"""

import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time

LINES = 100_000


def big_map(n: int) -> str:
    """A map with n/4 regions, each a block mapping of flow lists of numbers."""
    out = ["map: {image: x.pgm, resolution: 0.1}", "regions:"]
    for i in range(n // 4):
        out += [f"  R{i}:", f"    center: [{i % 30}.{i % 7}, 3.0]", "    size: [1.0, 1.0]", f"    worker: [{i}.5, 1.0]"]
    return "\n".join(out) + "\n"


def long_task(n: int) -> str:
    """A task of n/4 patterns at as many stations, each a block mapping."""
    out = ["task:", "  name: long", "  description: many deliveries", "  patterns:"]
    for i in range(n // 4):
        out += ["    - pattern: check_and_deliver", f"      station: W{i}", f"      target: T{i % 3}",
                f"      # delivery {i}"]
    return "\n".join(out) + "\n"


def big_robot(n: int) -> str:
    """A robot with one skill of n/8 actions, each a block mapping with flow mappings."""
    out = ["robot:", "  kind: tiago_base", "  description: many regions", "  variables:",
           "    loc: {domain: $regions, estimate: base.region}", "  skills:", "    navigate:",
           "      behavior: navigate_to", "      actions:"]
    for i in range(n // 8):
        out += [f"        goto_R{i}:", f"          params: {{region: R{i}}}",
                f"          precondition: \"loc != 'R{i}'\"", "          duration: 5.0", "          effects:",
                f"            - {{p: 0.97, outcome: arrived, set: {{loc: R{i}}}}}",
                "            - {p: 0.03, outcome: failed}", f"          # to R{i}"]
    return "\n".join(out) + "\n"


def big_scenario(n: int) -> str:
    """A scenario whose world has n/2 stations' products, each a flow mapping with a row."""
    out = ["scenario: many", "description: many stations", "world:", "  map: lab", "  products:"]
    for i in range(n // 2):
        out += [f"    W{i}: {{interval: [{90 + i % 7}, 240]}}", f"    # station {i}"]
    out += ["team:", "  - {name: M1, robot: tiago_base, start: home}", "task: t.yaml"]
    return "\n".join(out) + "\n"


def big_behavior(n: int) -> str:
    """A behaviour with a chain of n/5 states (deep keys, quoted strings, parameters)."""
    k = n // 5
    out = ["behavior:", "  name: long_chain", "  outcomes: [done]", "  initial: s0", "  states:"]
    for i in range(k):
        nxt = f"s{i + 1}" if i + 1 < k else "done"
        out += [f"    s{i}:", "      type: utility.wait", f"      parameters: {{duration: {i % 9}.25}}",
                f"      transitions: {{done: {nxt}}}", f'      # "state {i}"']
    return "\n".join(out) + "\n"


def laughs() -> str:
    rows = ['a: &a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for i in range(8):
        rows.append(f"{chr(98 + i)}: &{chr(98 + i)} [" + ", ".join([f"*{chr(97 + i)}"] * 9) + "]")
    return "\n".join(rows) + "\n"


def one(path: str, before: str = "") -> dict:
    """Validate one file in this process (with the loader in file ``before`` if given); the C
    loader afterwards (its memory is not ours)."""
    import importlib.util

    import yaml

    if before:  # userfiles imports nothing of ours, so an older one stands in for it whole
        spec = importlib.util.spec_from_file_location("skillweave.userfiles", before)
        sys.modules["skillweave.userfiles"] = module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)

    from skillweave.userfiles import UserFileError, load as load_file, loads
    from skillweave.shell.validate import validate_paths

    imports = _peak_mb()
    t = time.perf_counter()
    if os.environ.get("LOAD_ONLY"):
        try:
            load_file(path)
            problems = []
        except UserFileError as e:
            problems = e.problems
    else:
        problems = validate_paths([path])
    ours = time.perf_counter() - t
    peak = _peak_mb()
    with open(path, encoding="utf-8") as f:
        text = f.read()
    t = time.perf_counter()
    try:
        loads(text, path)
    except UserFileError:
        pass
    load = time.perf_counter() - t
    t = time.perf_counter()
    try:
        yaml.load(text, Loader=yaml.CSafeLoader)
        c_loader = time.perf_counter() - t
    except (yaml.YAMLError, RecursionError) as e:
        c_loader = f"fails ({type(e).__name__})"
    return {"validate_s": ours, "load_s": load, "peak_mb": peak, "imports_mb": imports, "csafeloader_s": c_loader, "problems": len(problems),
            "first": str(problems[0]).split(": ", 1)[1][:70] if problems else ""}


def _peak_mb() -> float:
    """This process's peak resident memory: VmHWM, which starts afresh at exec (ru_maxrss
    keeps the parent's, and the parent holds every case's text)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


TIMEOUT = 300  # seconds a case may take before it is reported as over


def measure(path: str, runs: int, before: str = "") -> tuple[dict | None, tuple[float, float]]:
    """Best of ``runs`` fresh processes, and the best wall times of ``skillweave validate``
    as this environment runs it and with ``.pyc`` files (not timed for a single run)."""
    best = None
    for _ in range(runs):
        try:
            out = subprocess.run([sys.executable, __file__, "--one", path, before], capture_output=True,
                                 text=True, check=True, timeout=TIMEOUT)
        except subprocess.TimeoutExpired:
            return None, (float("nan"), float("nan"))
        r = json.loads(out.stdout)
        if best is None or r["validate_s"] < best["validate_s"]:
            best = r
    timed = runs if runs > 1 and not before else 0
    script = shutil.which("skillweave", path=os.path.dirname(sys.executable)) or ""
    command = [script] if script else [sys.executable, "-m", "skillweave.shell.cli"]
    as_is = min((_wall(command + ["validate", path], os.environ) for _ in range(timed)), default=float("nan"))
    cached = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    if timed:
        _wall(command + ["validate", path], cached)  # writes the .pyc files
    with_pyc = min((_wall(command + ["validate", path], cached) for _ in range(timed)), default=float("nan"))
    return best, (as_is, with_pyc)


def _wall(cmd, env) -> float:
    t = time.perf_counter()
    subprocess.run(cmd, capture_output=True, env=env)
    return time.perf_counter() - t


def main() -> None:
    runs = int(os.environ.get("RUNS", "3"))
    print(f"load average {' '.join(f'{x:.1f}' for x in os.getloadavg())}; best of {runs} fresh processes "
          f"each (16 MB: 1)")
    with tempfile.TemporaryDirectory() as tmp:
        cases = [("100,000 lines: map, 25,000 regions", big_map(LINES), runs),
                 ("100,000 lines: behaviour, 20,000 states", big_behavior(LINES), runs),
                 ("100,000 lines: robot, 12,500 actions", big_robot(LINES), runs),
                 ("100,000 lines: scenario, 50,000 stations", big_scenario(LINES), runs),
                 ("100,000 lines: task, 25,000 patterns", long_task(LINES), runs),
                 # every pattern compiled and the conjunction checked (taskspec.MAX_PATTERNS)
                 ("at the pattern limit: task, 1,000 patterns", long_task(4000), runs),
                 ("just below the 16 MB limit: map", big_map(int(LINES * 7.8)), 1),
                 ("20,000 levels deep", "a: " + "[" * 20000 + "]" * 20000 + "\n", runs),
                 ("billion laughs (9 levels)", laughs(), runs)]
        only = sys.argv[1:]
        for name, text, n in cases:
            if only and not any(word in name for word in only):
                continue
            path = os.path.join(tmp, "f.yaml")
            with open(path, "w", encoding="utf-8") as f:
                f.write(text)
            mb = len(text.encode()) / 2**20
            for label, before in [("", "")] + ([(" BEFORE", os.path.abspath(os.environ["BEFORE"]))]
                                               if os.environ.get("BEFORE") else []):
                r, (cli, cli_pyc) = measure(path, n, before)
                if r is None:
                    print(f"{name}{label} ({mb:.2f} MB): over {TIMEOUT} s", flush=True)
                    continue
                base = r["csafeloader_s"]
                ratio = f"ours/C {r['validate_s'] / base:.2f}" if isinstance(base, float) else ""
                base = f"{base:.2f} s" if isinstance(base, float) else base
                print(f"{name}{label} ({mb:.2f} MB): validate {r['validate_s']:.3f} s ({r['validate_s'] / mb:.2f} s/MB, "
                      f"loading {r['load_s']:.3f} s), peak {r['peak_mb']:.0f} MB "
                      f"({r['peak_mb'] - r['imports_mb']:.0f} above the imports); `skillweave validate` {cli:.2f} s "
                      f"({cli_pyc:.2f} s with .pyc; budget {cli / max(1.0, mb):.2f}); "
                      f"CSafeLoader load {base} {ratio}; {r['problems']} problems: {r['first']}", flush=True)


if __name__ == "__main__":
    if sys.argv[1:2] == ["--one"]:
        print(json.dumps(one(sys.argv[2], sys.argv[3] if len(sys.argv) > 3 else "")))
    else:
        main()
