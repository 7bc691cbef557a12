"""Component clients and the world's services (skillweave.shell.bodies).

The clients are checked against the real components: a robot driven through its clients
must see what the same calls on the components give, step for step.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from skillweave.shell.bodies import Bodies, BodyLink, RemoteError
from skillweave.robots import build_components
from skillweave.robots.perception import Frame
from skillweave.robots.world import World


def linked(world, kinds):
    """Clients of robots' components in ``world`` over a JSON round trip, like the bus."""
    components = {name: build_components(kind, name, world, config) for name, (kind, config) in kinds.items()}
    bodies = Bodies(components)
    clients = {}
    for name in kinds:
        replies = {}

        def send(m, name=name, replies=replies):
            m = json.loads(json.dumps(m))
            replies[m["id"]] = json.loads(json.dumps(bodies.call(name, m["target"], m["method"],
                                                                 m["args"], m["kwargs"])))
        link = BodyLink(send, lambda n, replies=replies: replies.pop(n))
        clients[name] = (link, link.components(bodies.shape(name)))
    return bodies, components, clients


def test_a_base_driven_through_its_clients_moves_as_the_real_one():
    world = World(seed=3)
    bodies, components, clients = linked(world, {"M1": ("tiago_base", {"start": "home"})})
    link, base = clients["M1"][0], clients["M1"][1]["base"]
    real = components["M1"]["base"]
    assert base.region == "home" and base.status == "idle"
    assert base.travel_time(origin="home", goal="A1") == pytest.approx(real.travel_time("home", "A1"))
    base.goto("A1")
    assert base.status == "moving"            # the call's answer carries the change at once
    for _ in range(2000):
        world.step(0.1)
        link.apply(bodies.changes("M1"))      # what a grant carries
        if base.status != "moving":
            break
    assert base.status == real.status == "arrived" and base.region == real.region == "A1"
    assert np.allclose(base.position, real.position)


def test_errors_the_states_handle_are_raised_again_in_the_robot():
    world = World(seed=1)
    _, _, clients = linked(world, {"M1": ("tiago_base", {"start": "home"})})
    base, scanner = clients["M1"][1]["base"], clients["M1"][1]["scanner"]
    with pytest.raises(KeyError):
        base.goto("nowhere")
    with pytest.raises(ValueError, match="no scan area"):
        scanner.start("F")
    with pytest.raises(RemoteError, match="TypeError"):
        base.goto()                           # any other fault is named, and the world goes on
    assert base.status == "idle"


def test_only_what_a_robot_read_and_what_changed_is_sent():
    world = World(seed=1)
    bodies, _, clients = linked(world, {"M1": ("tiago_base", {"start": "home"})})
    base = clients["M1"][1]["base"]
    assert bodies.changes("M1") == {}         # nothing read yet
    assert base.status == "idle"
    assert bodies.changes("M1") == {}         # read, unchanged
    base.goto("F")                            # its answer carried the new status
    world.step(0.1)
    assert bodies.changes("M1") == {}         # still moving: nothing new of what it reads
    assert base.position is not None          # read once: from now on sent when it changes
    world.step(0.1)
    assert set(bodies.changes("M1")["base"]) == {"position"}


def test_a_handover_comes_back_as_a_live_value_and_a_frame_as_a_copy():
    world = World(seed=2, config={"products": {"A1": {"ready": True}},
                                  "needs": {"A2": {"initial": "s1"}}, "supplies": {"s1": "S1", "s2": "S2"}})
    bodies, _, clients = linked(world, {"M1": ("tiago_base", {"start": "A1"}),
                                        "AS": ("assembly_station", {"station": "A2"})})
    link, base = clients["M1"][0], clients["M1"][1]["base"]
    h = base.handover("load", "product", "A1")
    assert h.status == "pending"
    for _ in range(200):
        world.step(0.1)
        link.apply(bodies.changes("M1"))
        if h.status != "pending":
            break
    assert h.status == "done" and base.carrying == "product"
    camera = clients["AS"][1]["camera"]
    camera.start()
    frame = camera.frame()
    assert isinstance(frame, Frame)
    label, confidence = camera.classify(frame)
    assert isinstance(label, str) and 0.0 <= confidence <= 1.0
