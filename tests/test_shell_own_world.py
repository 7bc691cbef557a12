"""A user's own world, built from nothing in a temporary folder: a new map with new
station names, the shipped ``tiago_base``, a robot file of the user's and a behaviour
folder beside the scenario. It validates and runs with the task holding."""

import json
import textwrap

import numpy as np
import pytest

from skillweave.shell.cli import main
from skillweave.policy.robotfile import load_robot
from skillweave.shell.scenario import load_scenario
from skillweave.userfiles import UserFileError

STATIONS = ("W1", "W2", "W3", "W4")


def write(path, text: str) -> str:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text).lstrip())
    return str(path)


def hall(folder) -> None:
    """A 16 m x 10 m hall (map_server YAML + PGM): walls around, a pillar in the middle,
    four workbenches W1-W4 along the south wall, the drop zone D and a dock north."""
    cells = np.full((100, 160), 254, np.uint8)  # rows from the top, 0.1 m each
    cells[:2, :] = cells[-2:, :] = cells[:, :2] = cells[:, -2:] = 0
    cells[45:55, 75:85] = 0  # the pillar, 1 m square at (8, 5)
    (folder / "hall.pgm").write_bytes(b"P5\n160 100\n255\n" + cells.tobytes())
    benches = "".join(
        f"  W{i + 1}:\n    center: [{2.5 + 3.5 * i}, 2.0]\n    size: [1.4, 1.2]\n"
        f"    scan: {{center: [{2.5 + 3.5 * i}, 1.0], size: [1.2, 0.4]}}\n    worker: [{2.5 + 3.5 * i}, 0.4]\n"
        for i in range(4))
    (folder / "hall.yaml").write_text(
        "map: {image: hall.pgm, resolution: 0.1, origin: [0.0, 0.0, 0.0], negate: 0,\n"
        "      occupied_thresh: 0.65, free_thresh: 0.196}\n"
        "regions:\n" + benches
        + "  D: {center: [8.0, 8.5], size: [1.6, 1.2]}\n  dock: {center: [2.0, 8.5], size: [1.6, 1.2]}\n")


def own_world(folder) -> str:
    hall(folder)
    write(folder / "behaviors" / "careful_navigate.yaml", """
        behavior:
          name: careful_navigate
          description: the shipped navigate_to, tried twice before giving up
          parameters: {region: {type: str}}
          outcomes: [arrived, failed]
          initial: go
          states:
            go:
              behavior: navigate_to
              parameters: {region: $region}
              transitions: {arrived: arrived, failed: again}
            again:
              behavior: navigate_to
              parameters: {region: $region}
              transitions: {arrived: arrived, failed: failed}
        """)
    write(folder / "carrier.yaml", """
        # a base that only carries: it never checks a station itself
        robot:
          kind: tiago_base
          components: {max_speed: 0.8}
          variables:
            loc: {domain: $regions, estimate: base.region}
            carry: {domain: [n, {for: {s: $stations}, value: "p{s}"}]}
            status_{s}: {for: {s: $stations}, domain: [u, b, r, l], initial: u, shared: true,
                         reset: iteration}
            delivered: {domain: [none, {for: {t: $targets, s: $stations}, value: "{t}_{s}"}],
                        transient: true}
          labels:
            at_{r}: {for: {r: loc}, when: "loc == '{r}'"}
            "{s}_unknown": {for: {s: $stations}, when: "status_{s} == 'u'"}
            "{s}_ready": {for: {s: $stations}, when: "status_{s} in ['r', 'l']"}
            delivered_{t}_{s}: {for: {t: $targets, s: $stations}, when: "delivered == '{t}_{s}'"}
          skills:
            navigate:
              behavior: careful_navigate
              preemptible: false
              actions:
                goto_{r}:
                  for: {r: loc}
                  params: {region: "{r}"}
                  precondition: "loc != '{r}'"
                  duration: {of: base.travel_time, args: {origin: loc, goal: "{r}"}}
                  effects:
                    - {p: 0.99, outcome: arrived, set: {loc: "{r}"}}
                    - {p: 0.01, outcome: failed}
            load:
              behavior: load_item
              actions:
                load_p{s}:
                  for: {s: $stations}
                  params: {item: "p{s}", station: "{s}"}
                  precondition: "loc == '{s}' and carry == 'n' and status_{s} == 'r'"
                  duration: 7
                  effects:
                    - {p: 0.98, outcome: loaded, set: {carry: "p{s}", "status_{s}": l}}
                    - {p: 0.02, outcome: failed}
            unload:
              behavior: unload_item
              actions:
                unload_p{s}_{t}:
                  for: {s: $stations, t: $targets}
                  params: {item: "p{s}", station: "{t}"}
                  precondition: "loc == '{t}' and carry == 'p{s}'"
                  duration: 7
                  effects:
                    - {p: 0.98, outcome: unloaded, set: {carry: n, delivered: "{t}_{s}", "status_{s}": u}}
                    - {p: 0.02, outcome: failed}
        """)
    patterns = "\n".join(f"    - {{pattern: check_and_deliver, station: {s}, target: D}}" for s in STATIONS)
    write(folder / "tasks" / "benches.yaml", "task:\n  name: benches\n  patterns:\n" + patterns + "\n")
    products = ", ".join(f"{s}: {{interval: [20, 60]}}" for s in STATIONS)
    return write(folder / "hall_scenario.yaml", f"""
        scenario: hall
        description: a checker and a carrier serve four workbenches of a new hall
        world:
          map: hall.yaml
          products: {{{products}}}
          handover: {{delay: [2, 4]}}
        team:
          - {{name: T1, robot: tiago_base, start: dock}}
          - {{name: C1, robot: carrier.yaml, start: D}}
        task: tasks/benches.yaml
        behaviors: behaviors
        run: {{duration: 240, seed: 3, tick: 0.2}}
        """)


def test_a_new_world_validates_and_runs_with_the_task_holding(tmp_path, capsys):
    scenario = own_world(tmp_path)
    assert main(["validate", scenario]) == 0, capsys.readouterr().out
    out = tmp_path / "out"
    assert main(["run", scenario, "--quiet", "--out", str(out)]) == 0, capsys.readouterr().out
    events = [json.loads(line) for line in (out / "mission.jsonl").read_text().splitlines()]
    verdict = next(e for e in events if e["kind"] == "run.verdict")["data"]
    assert verdict["holds"] and verdict["accepting_visits"] >= 1
    behaviours = {(e["source"], e["data"].get("behavior")) for e in events if e["kind"] == "behavior.started"}
    assert ("C1", "careful_navigate") in behaviours  # the user's behaviour, from the scenario's folder
    delivered = {e["data"]["robot"] for e in events if e["kind"] == "world.delivered"}
    assert delivered == {"T1", "C1"}  # both robot files served the task
    report = (out / "report.md").read_text()
    header = next(line for line in report.splitlines() if line.startswith("| iteration"))
    assert header == "| iteration | " + " | ".join(f"Product at {s}" for s in STATIONS) + " |"
    assert "D: C1" in report


def test_the_shipped_base_is_read_for_the_scenarios_world(tmp_path):
    scenario = load_scenario(own_world(tmp_path))
    model = load_robot(scenario.team[0].robot_file, world=scenario.names)
    loc = next(v for v in model.mdp.variables if v.name == "loc")
    assert loc.domain == ("W1", "W2", "W3", "W4", "D", "dock")
    assert {a.name for a in model.mdp.actions} >= {"check_W4", "load_pW1", "unload_pW3_D", "goto_dock"}
    assert not any("s1" in a.name for a in model.mdp.actions)  # the world has no supplies


def test_a_region_the_map_lacks_is_a_located_line(tmp_path, capsys):
    scenario = own_world(tmp_path)
    carrier = tmp_path / "carrier.yaml"
    carrier.write_text(carrier.read_text().replace("loc: {domain: $regions,", "loc: {domain: [W1, W2, W3, W4, D, A9],"))
    assert main(["validate", scenario]) == 1
    lines = capsys.readouterr().out.splitlines()
    assert lines == [f"{carrier}:6:19: robot.variables.loc.domain: loc: 'A9' is not a region of the map "
                     "(regions: W1, W2, W3, W4, D, dock)"]


def test_the_scenarios_behaviour_folder_is_needed_and_the_command_line_can_give_it(tmp_path, capsys):
    scenario = own_world(tmp_path)
    text = (tmp_path / "hall_scenario.yaml").read_text().replace("behaviors: behaviors\n", "")
    bare = write(tmp_path / "bare.yaml", text)
    assert main(["validate", bare]) == 1
    assert "unknown behaviour 'careful_navigate'" in capsys.readouterr().out
    assert main(["validate", bare, "--behaviors", str(tmp_path / "behaviors")]) == 0
    with pytest.raises(UserFileError):
        load_scenario(bare)
    assert load_scenario(bare, [str(tmp_path / "behaviors")]).behavior_dirs == (str(tmp_path / "behaviors"),)
    assert scenario


def test_an_infeasible_task_is_reported_at_its_item(tmp_path, capsys):
    scenario = own_world(tmp_path)
    task = tmp_path / "tasks" / "benches.yaml"
    task.write_text(task.read_text() + "    - {pattern: visit, locations: [at_nowhere]}\n")
    assert main(["validate", scenario]) == 1
    assert capsys.readouterr().out.splitlines() == [
        f"{task}:8:7: task.patterns[4]: infeasible for the team of {scenario}: pattern visit([at_nowhere]) "
        "needs proposition at_nowhere, which no robot of the team can make true"]


def test_component_ranges_are_checked_at_validation_in_robot_and_scenario(tmp_path, capsys):
    scenario = own_world(tmp_path)
    carrier = tmp_path / "carrier.yaml"
    carrier.write_text(carrier.read_text().replace("max_speed: 0.8", "max_speed: 0"))
    text = (tmp_path / "hall_scenario.yaml").read_text()
    (tmp_path / "hall_scenario.yaml").write_text(
        text.replace("start: dock}", "start: dock, components: {scan_dropout: 1.5}}"))
    behaviors = str(tmp_path / "behaviors")
    assert main(["validate", scenario, str(carrier), "--behaviors", behaviors]) == 1  # its line once
    assert capsys.readouterr().out.splitlines() == [
        f"{scenario}:8:75: team[0].components.scan_dropout: expected a probability, at least 0 and below 1",
        f"{carrier}:4:27: robot.components.max_speed: expected a positive number"]
