"""The monitor page in headless Chromium (selenium): it loads, robots move, active states
change, an approved transition moves the behaviour on, pause holds a robot and resume
drives it on, and the replay slider shows an earlier state.

Skipped, with one line, where no Chromium and chromedriver are installed (`.ci/run`
installs them, so CI always runs these).
"""

import os
import shutil
import tempfile
import threading
import time

import pytest

from skillweave.events import OPERATOR_COMMAND
from skillweave.shell.monitor.live import LiveMonitor, serve_log
from skillweave.shell.scenario import load_scenario
from skillweave.shell.simulation import Run

BROWSER = next((shutil.which(b) for b in ("chromium", "chromium-browser", "google-chrome") if shutil.which(b)), None)
DRIVER = shutil.which("chromedriver")
if not (BROWSER and DRIVER):
    pytest.skip("no Chromium with chromedriver found: the monitor's browser tests are skipped "
                "(apt-get install chromium chromium-driver, as .ci/run does)", allow_module_level=True)

from selenium import webdriver  # noqa: E402
from selenium.webdriver.chrome.service import Service  # noqa: E402
from selenium.webdriver.common.by import By  # noqa: E402
from selenium.webdriver.support.ui import Select, WebDriverWait  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENARIO = os.path.join(ROOT, "scenarios", "experiment1.yaml")
FACTOR = 10.0     # simulated seconds per wall second
WAIT = 30.0       # wall seconds any one thing may take before the test fails


class LiveTeam:
    """A scenario's team stepped in a thread at FACTOR x real time, with its monitor."""

    def __init__(self):
        self.run = Run(load_scenario(SCENARIO), 1)
        self.monitor = LiveMonitor(self.run)
        self.events = []
        self.run.events.subscribe(self.events.append)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True)

    def _loop(self) -> None:
        run = self.run
        run.team.start()
        started = time.perf_counter()
        while not self._stop.is_set():
            run.step()
            self.monitor.apply()
            ahead = started + run.clock.now() / FACTOR - time.perf_counter()
            if ahead > 0:
                time.sleep(ahead)

    def __enter__(self):
        self.monitor.__enter__()
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join(timeout=10)
        self.monitor.__exit__(*exc)
        self.run.world.close()


@pytest.fixture(scope="module")
def browser():
    options = webdriver.ChromeOptions()
    options.binary_location = BROWSER
    profile = tempfile.mkdtemp(prefix="chromium-")
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run",
                 f"--user-data-dir={profile}", "--window-size=1400,1200"):
        options.add_argument(flag)
    driver = webdriver.Chrome(options=options, service=Service(DRIVER))
    yield driver
    driver.quit()
    shutil.rmtree(profile, ignore_errors=True)


@pytest.fixture(scope="module")
def live(browser):
    with LiveTeam() as team:
        browser.get(team.monitor.server.url)
        yield team


def until(browser, condition, what: str):
    return WebDriverWait(browser, WAIT, poll_frequency=0.1).until(lambda d: condition(d), message=what)


def text(browser, selector: str) -> str:
    """Read in one script call: the page redraws between two selenium calls."""
    return browser.execute_script("const e = document.querySelector(arguments[0]);"
                                  "return e ? e.textContent.trim() : null", selector)


def sim_time(browser) -> int:
    minutes, seconds = text(browser, "#clock").removeprefix("t = ").split(":")
    return int(minutes) * 60 + int(seconds)


def pose(browser, robot: str):
    return browser.execute_script("const g = document.querySelector(`#map .robot[data-robot='${arguments[0]}']`);"
                                  "return g ? [g.dataset.x, g.dataset.y] : null", robot)


def left(browser, robot: str, path: str, since: float) -> bool:
    """The page has seen ``path`` of ``robot`` end with ``arrived`` after ``since``."""
    return browser.execute_script(
        "return view.log.some(m => m.kind === 'state.exited' && m.source === arguments[0] && "
        "m.path === arguments[1] && m.data.outcome === 'arrived' && m.time >= arguments[2])",
        robot, path, since)


def test_the_page_loads_with_the_map_and_every_robot(browser, live):
    until(browser, lambda d: text(d, "#connection") == "connected", "the page connects")
    names = {a.name for a in live.run.agents}
    until(browser, lambda d: {c.get_attribute("data-robot") for c in
                              d.find_elements(By.CSS_SELECTOR, ".card")} == names, "a card per robot")
    assert browser.find_elements(By.CSS_SELECTOR, "#map image")
    assert len(browser.find_elements(By.CSS_SELECTOR, "#map .region")) == len(live.run.world.regions)


def test_robots_move_and_active_states_change(browser, live):
    robot = live.run.agents[0].name
    until(browser, lambda d: pose(d, robot) is not None, "the robot is drawn")
    first = pose(browser, robot)
    until(browser, lambda d: pose(d, robot) != first, "the robot moves on the map")
    card = f'.card[data-robot="{robot}"] .active-state'
    until(browser, lambda d: text(d, card) not in ("", "–"), "a state is active")
    seen = {text(browser, card)}
    until(browser, lambda d: seen.add(text(d, card)) or len(seen - {"–"}) >= 2, "the active state changes")
    assert browser.find_elements(By.CSS_SELECTOR, f'.card[data-robot="{robot}"] .graph .node')


def test_approving_a_requested_transition_moves_the_behaviour_on(browser, live):
    robot = live.run.agents[0].name
    card = f'.card[data-robot="{robot}"]'
    Select(browser.find_element(By.CSS_SELECTOR, f"{card} select.autonomy")).select_by_value("off")
    request = until(browser, lambda d: d.find_elements(By.CSS_SELECTOR, f"{card} .request"),
                    "an arrival asks for approval")[0]
    path = request.get_attribute("data-path")
    assert path.endswith(("/go", "/go_again"))
    assert browser.find_elements(By.CSS_SELECTOR, f'{card} .graph .node.requesting')
    asked = sim_time(browser)
    time.sleep(1.0)
    assert not left(browser, robot, path, asked)      # it waits for the operator
    browser.find_element(By.CSS_SELECTOR, f'{card} .request[data-path="{path}"] button.approve').click()
    until(browser, lambda d: left(d, robot, path, asked), "the behaviour moves on")
    Select(browser.find_element(By.CSS_SELECTOR, f"{card} select.autonomy")).select_by_value("full")
    until(browser, lambda d: not d.find_elements(By.CSS_SELECTOR, f'{card} .request[data-path="{path}"]'),
          "the request is gone")
    commands = [(e.data["command"], e.data["by"]) for e in live.events if e.kind == OPERATOR_COMMAND and e.data["ok"]]
    assert [c for c, _ in commands][:2] == ["autonomy", "approve"]
    assert all(by.startswith("page 127.0.0.1:") for _, by in commands)


def test_pause_holds_a_robot_and_resume_drives_it_on(browser, live):
    moving = None

    def someone_moves(d):
        nonlocal moving
        before = {a.name: pose(d, a.name) for a in live.run.agents}
        time.sleep(0.3)
        moving = next((n for n, p in before.items() if p is not None and pose(d, n) != p), None)
        return moving

    until(browser, someone_moves, "a robot drives")
    card = f'.card[data-robot="{moving}"]'
    browser.find_element(By.CSS_SELECTOR, f"{card} button.pause").click()
    until(browser, lambda d: text(d, f"{card} .status") == "paused", "the card says paused")
    time.sleep(0.5)                                   # braking to a stop
    held, at = pose(browser, moving), sim_time(browser)
    until(browser, lambda d: sim_time(d) >= at + 8, "simulated time goes on")
    assert pose(browser, moving) == held
    assert browser.find_elements(By.CSS_SELECTOR, f'#map .robot.paused[data-robot="{moving}"]')
    browser.find_element(By.CSS_SELECTOR, f"{card} button.pause").click()   # now "resume"
    until(browser, lambda d: pose(d, moving) != held, "the robot drives on")
    assert text(browser, f"{card} .status") != "paused"


def test_a_bad_command_gets_an_error_on_the_page(browser, live):
    browser.execute_script('send({command: "pause", robot: "nobody"})')
    until(browser, lambda d: d.find_element(By.ID, "toast").is_displayed(), "the error is shown")
    assert "nobody" in text(browser, "#toast")
    refused = [e for e in live.events if e.kind == OPERATOR_COMMAND and e.source == "nobody"]
    assert [e.data["ok"] for e in refused] == [False]


def test_the_replay_slider_shows_an_earlier_state(browser, tmp_path):
    from skillweave.shell.simulation import run_scenario

    result = run_scenario(SCENARIO, duration=60, out=str(tmp_path), progress=False)
    server = serve_log(result.log_path, port=0, ready=lambda url: None)
    try:
        browser.get(server.url)
        until(browser, lambda d: sim_time(d) == 60, "the replay opens at the end of the log")
        robot = "M1"
        until(browser, lambda d: pose(d, robot) is not None, "the robot is drawn")
        at_end = pose(browser, robot)
        rows_at_end = len(browser.find_elements(By.CSS_SELECTOR, "#timeline rect"))
        browser.execute_script("const s = document.getElementById('slider'); s.value = 5;"
                               "s.dispatchEvent(new Event('input'));")
        until(browser, lambda d: sim_time(d) == 5, "the clock shows the slider's time")
        assert pose(browser, robot) != at_end
        assert len(browser.find_elements(By.CSS_SELECTOR, "#timeline rect")) < rows_at_end
        assert text(browser, "#mode") == "replay of a saved log"
        assert browser.find_element(By.CSS_SELECTOR, ".card button.pause").get_attribute("disabled")
    finally:
        server.stop()
