"""What the monitor costs, and how late a page learns of a state change.

1. Overhead: Experiment IV, 900 simulated s at full speed, with the monitor serving a
   connected page against the same run without it, in this process, alternating, best
   of ``REPEAT`` each: the page once a plain WebSocket reader (the monitor's own cost),
   once headless Chromium drawing it (which also takes CPU on this 2-core machine).
   Goal (issue 12): at most 10 % more wall time.
2. Latency: a team of 50 TIAGo bases at ``--realtime 1`` with a page connected; for
   each ``state.entered`` the page measures the wall time from the event's emission (the
   hub stamps it) to its arrival in the page's script. Goal: within 200 ms.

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

from skillweave.simulation import run_scenario  # noqa: E402

REPEAT = 2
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


def overhead(driver) -> None:
    path = os.path.join(ROOT, "scenarios", "experiment4.yaml")
    configs = {"without monitor": {},
               "monitor, socket reader": {"monitor": "127.0.0.1:0", "announce": socket_reader},
               "monitor, Chromium page": {"monitor": "127.0.0.1:0", "announce": opener(driver)}}
    results: dict[str, list] = {name: [] for name in configs}
    for _ in range(REPEAT):      # alternating, so a change in the machine's load hits all alike
        for name, extra in configs.items():
            results[name].append(measured(path, extra))
    received = driver.execute_script("return window.monitorStats.received")
    base = min(r.wall for r, _, _ in results["without monitor"])
    base_cpu = min(c for _, c, _ in results["without monitor"])
    print(f"Experiment IV, 900 s at full speed, best of {REPEAT} (the page received {received} messages);")
    print("  wall time depends on the machine's load, CPU time of the run's process much less:")
    for name, runs in results.items():
        wall, cpu = min(r.wall for r, _, _ in runs), min(c for _, c, _ in runs)
        page = f"{min(p for _, _, p in runs):5.2f} s" if "Chromium" in name else "    –"
        print(f"  {name:24} wall {wall:6.2f} s (ratio {wall / base:5.3f})  process CPU {cpu:6.2f} s "
              f"(ratio {cpu / base_cpu:5.3f})  browser CPU {page}")
    print("  goal: ratio <= 1.10")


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
    driver = browser()
    try:
        overhead(driver)
        latency(driver)
    finally:
        driver.quit()


if __name__ == "__main__":
    main()
