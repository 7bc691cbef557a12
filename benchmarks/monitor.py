"""What the monitor costs, and how late a page learns of a state change.

1. Overhead: Experiment IV, 900 simulated s at full speed, with the monitor serving a
   connected page against the same run without it, in this process, alternating,
   ``--repeat`` times (5): the page once a plain WebSocket reader (a thread of this
   process, so it also takes this process's time), once headless Chromium drawing it
   (which takes CPU on this 2-core machine). Each repetition's ratio to its own run
   without the monitor; printed: median [min, max]. Goal (issue 12): at most 10 % more
   wall time.
2. Latency: a team of 50 TIAGo bases at ``--realtime 1`` with a page connected; for
   each ``state.entered`` the page measures the wall time from its frame's stamp (when
   the frame's first message was emitted: at or before this event) to its arrival in the
   page's script. Goal: within 200 ms.

Needs Debian's chromium and chromedriver (``.ci/run`` installs them).
"""

from __future__ import annotations

import os
import shutil
import statistics
import sys
import tempfile
import time

import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from skillweave.shell.simulation import run_scenario  # noqa: E402

REPEAT = 5
TEAM = 50
LATENCY_SECONDS = 30.0


def browser():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run",
                 f"--user-data-dir={tempfile.mkdtemp(prefix='chromium-')}", "--window-size=1400,1200"):
        options.add_argument(flag)
    return webdriver.Chrome(options=options, service=Service(shutil.which("chromedriver")))


def opener(driver):
    """``announce`` for run_scenario: open the page and wait until its socket is up, so the
    page sees the run from its start (a page that connects later first gets the history)."""
    from selenium.webdriver.support.ui import WebDriverWait

    def announce(url: str) -> None:
        driver.get(url)
        WebDriverWait(driver, 60).until(lambda d: d.execute_script(
            "return document.getElementById('connection').textContent") == "connected")
    return announce


def socket_reader(url: str) -> None:
    """``announce`` for run_scenario: a page without a browser, reading every message."""
    import threading

    from websockets.sync.client import connect

    up = threading.Event()

    def read() -> None:
        with connect(url.replace("http://", "ws://").rstrip("/") + "/ws") as ws:
            up.set()
            try:
                while True:
                    ws.recv()
            except Exception:  # noqa: BLE001 -- the run ended and the server closed the socket
                pass

    threading.Thread(target=read, daemon=True).start()
    up.wait(30)


def browser_cpu() -> float:
    """CPU seconds used so far by every Chromium process (Linux /proc)."""
    total = 0.0
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                if b"chromium" not in f.read().split(b"\0")[0]:
                    continue
            with open(f"/proc/{pid}/stat", encoding="ascii") as f:
                fields = f.read().rsplit(")", 1)[1].split()
            total += (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
        except OSError:
            continue
    return total


def measured(path: str, extra: dict) -> tuple:
    """(RunResult, CPU s of this process, CPU s of the browser) of one run."""
    cpu, page = time.process_time(), browser_cpu()
    with tempfile.TemporaryDirectory() as out:
        result = run_scenario(path, duration=900, seed=1, out=out, progress=False, **extra)
    return result, time.process_time() - cpu, browser_cpu() - page


def spread(values: list[float]) -> str:
    return f"median {statistics.median(values):5.3f} [{min(values):5.3f}, {max(values):5.3f}]"


def overhead(driver, repeat: int) -> None:
    path = os.path.join(ROOT, "scenarios", "experiment4.yaml")
    configs = {"without monitor": {},
               "monitor, socket reader": {"monitor": "127.0.0.1:0", "announce": socket_reader},
               "monitor, Chromium page": {"monitor": "127.0.0.1:0", "announce": opener(driver)}}
    results: dict[str, list] = {name: [] for name in configs}
    for _ in range(repeat):      # alternating, so a change in the machine's load hits all alike
        for name, extra in configs.items():
            results[name].append(measured(path, extra))
    received = driver.execute_script("return window.monitorStats.received")
    base = results["without monitor"]
    print(f"Experiment IV, 900 s at full speed, {repeat} repetitions, each a run without the monitor and")
    print(f"one with each page, alternating (the page received {received} messages); ratios to the same")
    print("repetition's run without the monitor, median [min, max]:")
    for name, runs in results.items():
        walls = [r.wall for r, _, _ in runs]
        line = f"  {name:24} wall {statistics.median(walls):6.2f} s"
        if runs is not base:
            line += (f"  wall ratio {spread([r.wall / b.wall for (r, _, _), (b, _, _) in zip(runs, base)])}"
                     f"  CPU ratio {spread([c / bc for (_, c, _), (_, bc, _) in zip(runs, base)])}")
        if "Chromium" in name:
            line += f"  browser CPU {statistics.median(p for _, _, p in runs):5.2f} s"
        print(line)
    print("  goal: wall ratio <= 1.10")


def latency(driver) -> None:
    with open(os.path.join(ROOT, "scenarios", "experiment1.yaml"), encoding="utf-8") as f:
        scenario = yaml.safe_load(f)
    starts = ["home", "F", "A1", "A2", "A3", "S1", "S2"]
    scenario["scenario"] = f"team{TEAM}"
    scenario["team"] = [{"name": f"R{i:02d}", "robot": "tiago_base", "start": starts[i % len(starts)]}
                        for i in range(TEAM)]
    scenario["task"] = os.path.join(ROOT, "scenarios", "tasks", "phi1.yaml")
    with tempfile.TemporaryDirectory() as out:
        path = os.path.join(out, "team.yaml")
        with open(path, "w", encoding="utf-8") as f:
            yaml.safe_dump(scenario, f)
        result = run_scenario(path, duration=LATENCY_SECONDS, seed=1, out=out, progress=False,
                              monitor="127.0.0.1:0", realtime=1.0, announce=opener(driver))
        lat = sorted(driver.execute_script("return window.monitorStats.latencies"))
        cards = driver.execute_script("return document.querySelectorAll('.card').length")
    ms = [1000 * x for x in lat]
    print(f"{TEAM} robots, {LATENCY_SECONDS:g} simulated s at --realtime 1 (loop {result.loop:.1f} s wall), "
          f"{cards} robot cards on the page:")
    if ms:
        print(f"  state changes seen {len(ms)}: median {statistics.median(ms):.0f} ms, "
              f"95th percentile {ms[int(0.95 * (len(ms) - 1))]:.0f} ms, max {ms[-1]:.0f} ms   goal <= 200 ms")


def main() -> None:
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=REPEAT, help=f"repetitions of the overhead runs ({REPEAT})")
    args = parser.parse_args()
    driver = browser()
    try:
        overhead(driver, args.repeat)
        latency(driver)
    finally:
        driver.quit()


if __name__ == "__main__":
    main()
