"""What the team's messages cost on the in-process bus, against main before issue 11.

``python benchmarks/messages.py [SECONDS]``: Experiment IV with its team grown to 2, 4
and 8 TIAGo bases (and the station), SECONDS simulated (default 300), seed 1, each run
in a fresh process by the code of ``BASELINE`` (checked out with ``git archive``) and by
this tree. For each: the wall time of the loop, the datagrams the bus carried, how
often a message was encoded and decoded, and the seconds spent doing it (timed around
the codec only). Goal (issue 11): encode once per send, decode once per receiver, send
only what a receiver needs; the codec's share of the wall time falls.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)

from simulation import checkout  # noqa: E402

BASELINE = "fa4f078"  # main before issue 11
SIZES = (2, 4, 8)

# one run in a fresh process, the codec timed where it is (a method, or the cached text)
RUN = """
import json, sys, time
from skillweave.coordinator import transport
import importlib, os, skillweave
# a baseline from before the shell moved has it in skillweave/ (the editable install would
# otherwise lend it this tree's skillweave.shell)
SHELL = "skillweave.shell" if os.path.isdir(os.path.join(os.path.dirname(skillweave.__file__), "shell")) else "skillweave"
load_scenario = importlib.import_module(SHELL + ".scenario").load_scenario
Run = importlib.import_module(SHELL + ".simulation").Run

spent = {"encode": [0, 0.0], "decode": [0, 0.0]}

def timed(what, f):
    def g(*args):
        t = time.perf_counter()
        try:
            return f(*args)
        finally:
            spent[what][0] += 1
            spent[what][1] += time.perf_counter() - t
    return g

M = transport.Message
text = M.__dict__.get("text")
if text is not None:          # this tree: made once, cached
    text.func = timed("encode", text.func)
else:
    M.to_json = timed("encode", M.to_json)
M.from_json = staticmethod(timed("decode", M.from_json))
run = Run(load_scenario(sys.argv[1]), 1)
run.team.start()
started = time.perf_counter()
for _ in range(int(round(float(sys.argv[2]) / run.tick))):
    run.step()
wall = time.perf_counter() - started
run.world.close()
print(json.dumps({"wall": wall, "sent": run.transport.sent, "iterations": run.agents[0].monitor.iterations,
                  **{k: v for k, v in spent.items()}}))
"""


def grown(n: int, folder: str) -> str:
    """Experiment IV with ``n`` bases (the station kept), without the keys the baseline
    does not know (``compare``: the report's side by side, which this benchmark skips)."""
    with open(os.path.join(ROOT, "scenarios", "experiment4.yaml")) as f:
        text = "".join(line for line in f if not line.startswith("compare:"))
    team = "team:\n" + "".join(f"  - {{name: M{i + 1}, robot: tiago_base, start: home}}\n"
                               for i in range(n)) + "  - {name: AS, robot: hebi_station}\n"
    head, _, rest = text.partition("team:\n")
    rest = rest[rest.index("task:"):].replace("task: tasks/", f"task: {ROOT}/scenarios/tasks/")
    path = os.path.join(folder, f"experiment4_{n}bases.yaml")
    with open(path, "w") as f:
        f.write(head.replace("robots/", f"{ROOT}/robots/") + team + rest)
    return path


def measure(source: str, scenario: str, seconds: float) -> dict:
    env = {**os.environ, "PYTHONPATH": source}
    done = subprocess.run([sys.executable, "-c", RUN, scenario, str(seconds)], check=True,
                          capture_output=True, text=True, env=env, cwd=source)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 300.0
    with tempfile.TemporaryDirectory() as tmp:
        old = checkout(BASELINE, os.path.join(tmp, "baseline"))
        print(f"Experiment IV grown, {seconds:.0f} simulated s, seed 1; baseline {BASELINE} vs this tree")
        print(f"{'bases':>5} {'code':>9} {'loop s':>7} {'datagrams':>10} {'encodes':>9} {'decodes':>9} "
              f"{'codec s':>8} {'codec %':>8} {'iterations':>10}")
        for n in SIZES:
            scenario = grown(n, tmp)
            rows = {}
            for label, source in (("baseline", old), ("this", ROOT)):
                r = rows[label] = measure(source, scenario, seconds)
                codec = r["encode"][1] + r["decode"][1]
                print(f"{n:>5} {label:>9} {r['wall']:7.2f} {r['sent']:>10} {r['encode'][0]:>9} "
                      f"{r['decode'][0]:>9} {codec:8.2f} {100 * codec / r['wall']:7.1f}% "
                      f"{r['iterations']:>10}")
            b, t = rows["baseline"], rows["this"]
            print(f"{'':>5} {'ratio':>9} {t['wall'] / b['wall']:7.2f} {t['sent'] / b['sent']:10.2f} "
                  f"{t['encode'][0] / b['encode'][0]:9.2f} {t['decode'][0] / b['decode'][0]:9.2f} "
                  f"{(t['encode'][1] + t['decode'][1]) / (b['encode'][1] + b['decode'][1]):8.2f}")


if __name__ == "__main__":
    main()
