"""The world: map files and their validation, seeded processes, isolation of worlds, faults, config checks."""

from __future__ import annotations

import gc
import os
import tempfile

import numpy as np
import pybullet as pb
import pytest
from hypothesis import given, settings, strategies as st

from robots_sim import Sim
from skillweave.robots import KINDS, build_components, check_settings, component_classes, component_schema
from skillweave.robots.faults import FaultInjector
from skillweave.robots.gridmap import GridMap, occupancy, read_pgm, write_pgm
from skillweave.robots.mapfile import load_map
from skillweave.robots.mapfile import validate_map_document
from skillweave.robots.world import World, resolve_map, validate_world_config
from skillweave.userfiles import UserFileError, loads
from skillweave.shell.validate import validate_paths


def test_lab_map_has_the_papers_regions_and_scale():
    m = load_map(resolve_map("lab"))
    assert set(m.regions) == {"A1", "A2", "A3", "F", "S1", "S2", "home"}
    assert m.grid.size == pytest.approx((30.0, 20.0))
    for region in m.regions.values():
        assert m.grid.is_free(*region.center)


def test_pgm_reading_follows_map_server(tmp_path):
    grey = np.array([[0, 254, 205], [254, 254, 0]], dtype=np.uint8)  # top row first
    write_pgm(tmp_path / "m.pgm", grey)
    assert np.array_equal(read_pgm(tmp_path / "m.pgm"), grey)
    (tmp_path / "a.pgm").write_text("P2\n# comment\n3 2\n255\n0 254 205\n254 254 0\n")
    assert np.array_equal(read_pgm(tmp_path / "a.pgm"), grey)
    blocked = occupancy(grey.astype(float), 0.196, negate=False)
    # row 0 is the bottom: the image's last row; unknown (205) counts as blocked
    assert blocked.tolist() == [[False, False, True], [True, False, True]]
    assert occupancy(255.0 - grey, 0.196, negate=True).tolist() == blocked.tolist()


def test_virtual_obstacles_block_cells():
    g = GridMap(np.zeros((10, 10), bool), 1.0)
    v = g.with_polygons([[[2, 2], [5, 2], [5, 5], [2, 5]]])
    assert v.blocked[3, 3] and not v.blocked[6, 6] and not g.blocked[3, 3]
    lab = load_map(resolve_map("lab"))
    assert not lab.grid.is_free(28.0, 17.0)  # the office corner


def write_map(tmp_path, text, image=True):
    if image:
        write_pgm(tmp_path / "m.pgm", np.full((20, 30), 254, dtype=np.uint8))
    (tmp_path / "m.yaml").write_text(text)
    return str(tmp_path / "m.yaml")


def test_map_validation_reports_every_mistake_with_its_place(tmp_path):
    path = write_map(tmp_path, """\
map:
  image: missing.pgm
  resolution: -1
  origin: [0, 0]
  occupied_thresh: 0.2
  free_thresh: 0.5
  negate: 3
  colour: red
regions:
  A1: {center: [1, 1], size: [1, 0]}
  B: {centre: [1, 1], size: [1, 1]}
virtual_obstacles:
  - [[0, 0], [1, 1]]
""", image=False)
    with pytest.raises(UserFileError) as e:
        load_map(path)
    lines = str(e.value).splitlines()
    text = "\n".join(lines)
    for expected in ["m.yaml:2:10: map.image: cannot read image", "m.yaml:3:15: map.resolution:",
                     "m.yaml:4:11: map.origin: expected [x, y, yaw]", "map.free_thresh: must be below",
                     "m.yaml:7:11: map.negate: expected 0 or 1", "m.yaml:8:3: map.colour: unknown key",
                     "regions.A1.size: expected [width, height]", "regions.B.centre: unknown key",
                     "regions.B.center: expected [x, y]", "m.yaml:13:5: virtual_obstacles[0]: expected a polygon"]:
        assert expected in text, expected
    assert all(line.startswith(path + ":") for line in lines)


def test_region_on_an_obstacle_is_reported(tmp_path):
    path = write_map(tmp_path, """\
map: {image: m.pgm, resolution: 0.1, origin: [0, 0, 0], occupied_thresh: 0.65, free_thresh: 0.196, negate: 0}
regions:
  A1: {center: [1.0, 1.0], size: [1, 1]}
  A2: {center: [9.0, 1.0], size: [1, 1]}
virtual_obstacles:
  - [[0.5, 0.5], [1.5, 0.5], [1.5, 1.5]]
""")
    problems = validate_map_document(loads(open(path).read(), path))
    assert [str(p) for p in problems] == [
        f"{path}:3:16: regions.A1.center: lies on a blocked cell or outside the map",
        f"{path}:4:16: regions.A2.center: lies on a blocked cell or outside the map"]


def test_world_config_validation(tmp_path):
    scenario = tmp_path / "s.yaml"
    scenario.write_text("""\
world:
  map: lab
  products: {A1: {interval: [60, 30]}, Z: {}, F: {ready: yes please}}
  needs: {A1: {supplies: [s1, s3], initial: s2}}
  handover: {delay: [1, 2], absent: 2}
  faults: {navigation_blocked: 0.1, grasp_failed: -1, robots: {t1: {missed_detection: 0.5, flat_tyre: 1}}}
  weather: rain
""")
    from skillweave.userfiles import load

    doc = load(scenario)
    text = "\n".join(str(p) for p in validate_world_config(doc.data["world"], doc, ("world",)))
    for expected in ["s.yaml:3:29: world.products.A1.interval: expected [min, max]",
                     "s.yaml:3:40: world.products.Z: unknown station 'Z'", "world.products.F.ready: expected true or false",
                     "world.products.F: station 'F' has no scan area", "world.needs.A1.supplies[1]: unknown supply 's3'",
                     "world.needs.A1.initial: expected one of", "world.handover.absent: expected a probability",
                     "world.faults.grasp_failed: expected a probability",
                     "world.faults.robots.t1.flat_tyre: unknown key", "s.yaml:7:3: world.weather: unknown key"]:
        assert expected in text, expected
    assert validate_world_config({}, doc, ("world",)) == []
    bad_map = validate_world_config({"map": "nowhere.yaml"}, doc, ("world",))
    assert len(bad_map) == 1 and "world.map: map" in str(bad_map[0]) and "cannot read file" in str(bad_map[0])


def events_of(seed, seconds=900.0):
    sim = Sim(seed=seed, products={"A1": {"interval": [30, 90]}, "A2": {"interval": [30, 90]}},
              needs={"A1": {"interval": [20, 60]}})
    sim.advance(seconds)
    for station in ("A1", "A2"):  # take products off so the process goes on
        sim.world.take(station, "x")
    sim.advance(seconds)
    return [(round(e.time, 6), e.kind, tuple(sorted(e.data.items()))) for e in sim.log]


def test_processes_are_seeded():
    a, b, c = events_of(3), events_of(3), events_of(4)
    assert a == b and a != c
    assert any(k == "world.product_ready" for _, k, _ in a) and any(k == "world.need" for _, k, _ in a)


def test_two_worlds_in_one_process_do_not_share_anything():
    one = Sim(seed=1, products={"A1": {"ready": True}})
    two = Sim(seed=1, products={"A1": {}})
    s1 = one.add("tiago_base", "t", start="A1")["scanner"]
    s2 = two.add("tiago_base", "t", start="A1")["scanner"]
    assert one.world.physics != two.world.physics
    s1.start("A1"), s2.start("A1")
    assert s1.scan() > 0 and s2.scan() == 0
    one.robots["t"]["base"].goto("F")
    one.advance(5.0)
    assert two.robots["t"]["base"].position == two.world.regions["A1"].center
    two.world.faults.force("t", "missed_detection")
    assert not one.world.faults.should_fail("t", "missed_detection")


def test_closing_a_world_releases_its_physics():
    w = World(seed=0)
    client = w.physics
    w.close()
    assert not pb.isConnected(physicsClientId=client)


def test_fault_rates_and_forcing():
    f = FaultInjector({"grasp_failed": 0.2}, {"r2": {"grasp_failed": 0.0}}, seed=7)
    draws = [f.should_fail("r1", "grasp_failed") for _ in range(4000)]
    assert abs(np.mean(draws) - 0.2) < 4 * np.sqrt(0.2 * 0.8 / 4000)
    assert not any(f.should_fail("r2", "grasp_failed") for _ in range(100))
    assert not any(f.should_fail("r1", "navigation_blocked") for _ in range(100))
    f.force("r2", "grasp_failed", times=2)
    assert [f.should_fail("r2", "grasp_failed") for _ in range(3)] == [True, True, False]
    with pytest.raises(ValueError, match="unknown fault kind"):
        f.should_fail("r1", "flat_tyre")


def test_one_robots_faults_do_not_depend_on_anothers():
    a = FaultInjector({"navigation_blocked": 0.5}, seed=1)
    b = FaultInjector({"navigation_blocked": 0.5}, seed=1)
    for _ in range(50):
        b.should_fail("other", "navigation_blocked")
    assert ([a.should_fail("r", "navigation_blocked") for _ in range(50)]
            == [b.should_fail("r", "navigation_blocked") for _ in range(50)])


def test_component_kinds_schemas_and_classes():
    assert set(KINDS) == {"tiago_base", "assembly_station", "hebi_station", "panda_station"}
    for kind in KINDS:
        classes = component_classes(kind)
        schema = component_schema(kind)
        assert all(isinstance(t, type) for t, _ in schema.values())
        assert all(isinstance(getattr(cls, "DURATIONS"), tuple) for cls in classes.values())
    assert component_classes("tiago_base")["base"].DURATIONS == ("travel_time",)
    assert {"arm", "gripper", "camera", "station"} <= set(component_classes("hebi_station"))
    with pytest.raises(KeyError, match="unknown robot kind"):
        component_schema("forklift")


def test_build_components_for_every_kind_in_one_world():
    sim = Sim()
    t = sim.add("tiago_base", "t1", start="S1", max_speed=0.6)
    a = sim.add("assembly_station", "a2", station="A2")
    h = sim.add("hebi_station", "h1", station="A1")
    assert set(t) == {"base", "scanner"} and t["base"].region == "S1" and t["base"].max_speed == 0.6
    assert set(a) == {"station", "camera"} and a["station"].region == "A2"
    assert {"arm", "gripper", "camera", "station"} <= set(h) and h["camera"].station == "A1"
    with pytest.raises(ValueError, match="invalid component settings for tiago_base: wheels: unknown setting"):
        build_components("tiago_base", "t2", sim.world, {"wheels": 4})


def test_component_settings_are_checked_without_a_world():
    problems = dict(check_settings("tiago_base", {"max_speed": 0, "scan_rays": 1.5, "start": 3,
                                                  "scan_dropout": 1.0, "wheels": 4, "radius": True}))
    assert problems == {("max_speed",): "expected a positive number", ("scan_rays",): "expected int",
                        ("start",): "expected str", ("scan_dropout",): "expected a probability, at least 0 and below 1",
                        ("wheels",): problems[("wheels",)], ("radius",): "expected float"}
    assert problems[("wheels",)].startswith("unknown setting (known: max_acceleration")
    arm = dict(check_settings("hebi_station", {"station": "A1", "camera_noise": -0.1, "speed": 2}))
    assert set(arm) == {("camera_noise",), ("speed",)}
    assert check_settings("assembly_station", {"station": "A2", "camera_dropout": 0.2}) == []


def test_a_closed_world_never_disconnects_a_newer_one():
    old = World(seed=0)
    old.close()
    new = World(seed=0)
    del old
    gc.collect()
    assert pb.isConnected(physicsClientId=new.physics)
    new.close()


@settings(max_examples=25, deadline=None)
@given(st.integers(1, 12), st.integers(1, 12), st.integers(0, 2 ** 32 - 1), st.booleans())
def test_pgm_round_trip(width, height, seed, binary):
    grey = np.random.default_rng(seed).integers(0, 256, (height, width)).astype(np.uint8)
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "m.pgm")
        if binary:
            write_pgm(path, grey)
        else:
            with open(path, "w") as f:
                f.write(f"P2 {width} {height} 255\n" + " ".join(map(str, grey.ravel())) + "\n")
        assert np.array_equal(read_pgm(path), grey)


def test_broken_images_are_reported_not_raised(tmp_path):
    for content, message in [(b"P6\n2 2\n255\n" + bytes(12), "not a PGM image"),
                             (b"P5\n4 4\n255\n" + bytes(3), "PGM has 3 pixels, header says 4x4"),
                             (b"P5\n4", "truncated PGM header")]:
        (tmp_path / "m.pgm").write_bytes(content)
        path = write_map(tmp_path, "map: {image: m.pgm, resolution: 0.1, origin: [0, 0, 0], occupied_thresh: 0.65,"
                                   " free_thresh: 0.2, negate: 0}\nregions: {A: {center: [0.1, 0.1], size: [1, 1]}}\n",
                         image=False)
        problems = validate_paths([path])
        assert len(problems) == 1 and message in str(problems[0]) and "map.image" in str(problems[0])


def test_the_shipped_map_validates_from_the_command_line_entry():
    assert validate_paths([resolve_map("lab")]) == []
