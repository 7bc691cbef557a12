"""``skillweave robot``: one robot of a team in a process of its own.

It holds the robot's task layer (its `Agent`), policy executor, behaviour runner and
clients of its components, whose bodies live in the world process (`skillweave.shell.bodies`).
Nothing of another robot is in it: it knows its peers by name only, through the team bus.
It runs on the world's clock: it acts when the world grants it a tick (`skillweave.shell.lockstep`),
and sends its events to the world, which writes the team's log.
"""

from __future__ import annotations

import os
import secrets
import zlib

import numpy as np

from skillweave.behaviors.library import BehaviorLibrary
from skillweave.clock import SimClock
from skillweave.coordinator.agent import Agent, TeamContext
from skillweave.coordinator.taskspec import load_task
from skillweave.coordinator.transport import LossyBus
from skillweave.events import EventBus
from skillweave.policy.cache import PolicyCache
from skillweave.policy.robotfile import load_robot
from skillweave.shell.bodies import BodyLink
from skillweave.shell.lockstep import POLL, WORLD, LockstepBus, RobotLink, WorldGone
from skillweave.shell.outfolder import Refused
from skillweave.shell.simulation import policy_stats

HELLO_EVERY = 0.5     # s of wall time between hellos until the world answers


def robot_rng(seed: int, name: str) -> np.random.Generator:
    """The robot's generator, as the in-process run draws it (``World.rng("robots/" + name)``)."""
    return np.random.default_rng([seed, zlib.crc32(("robots/" + name).encode())])


def find_member(scenario, name: str):
    """The team member ``name`` of a scenario, or Refused naming the team."""
    for member in scenario.team:
        if member.name == name:
            return member
    raise Refused([f"{scenario.file}: team: no robot named {name!r} "
                   f"(the team: {', '.join(m.name for m in scenario.team)})"])


class RobotProcess:
    """One robot, built from its scenario once the world welcomed it, then ticked by it.

    ``bus`` carries the team and the world link; ``wait`` blocks on its inboxes;
    ``faults`` (``loss``, ``delay``, ``seed``: a `LossyBus` on the simulated clock) are
    injected into the team's datagrams as they reach the agent; ``alive()``, the bus's liveliness, tells when the world is gone;
    ``events`` and ``clock``: the robot's, if its bus already reports to them."""

    def __init__(self, scenario, name: str, bus, wait, faults: dict | None = None, cache: str | None = None,
                 alive=None, settle: float = 5.0, events: EventBus | None = None,
                 clock: SimClock | None = None):
        self.scenario, self.name = scenario, name
        self.member = find_member(scenario, name)
        dirs = scenario.behavior_dirs
        self.model = load_robot(self.member.robot_file, dirs, scenario.names)
        self.link = RobotLink(bus, wait, name)
        self.lockstep = LockstepBus(bus, name, wait, settle)
        self.alive = alive
        self.cache_folder = cache
        self.agent = None
        self.events = events if events is not None else EventBus()
        self.clock = clock if clock is not None else SimClock()
        self.team_bus = self.lockstep
        if faults:
            self.team_bus = LossyBus(self.clock, faults["loss"], 0.0, (0.0, faults["delay"]),
                                     faults.get("seed", 0), bus=self.lockstep)

    def _world_alive(self) -> bool:
        return self.alive is None or WORLD in self.alive()

    def run(self, stop=lambda: False) -> str:
        """Take part in the run until the world ends it (``"ended"``), the world is gone
        (WorldGone) or ``stop()`` (``"stopped"``)."""
        welcome = self._hello(stop)
        if welcome is None:
            return "stopped"
        if welcome.get("reason"):      # an end instead of a welcome: the run is over
            return "ended"
        self._build(welcome)
        while not stop():
            order = self.link.next_order(POLL)
            if order is None:
                if not self._world_alive():
                    raise WorldGone()
                continue
            if order["w"] == "grant":
                self._turn(order)
            elif order["w"] == "end":
                self._end()
                return "ended"
        return "stopped"

    def _hello(self, stop) -> dict | None:
        """Say hello until the world answers; a robot may start before its world, but
        once the world was there and is gone, it will not answer (WorldGone)."""
        incarnation = f"{os.getpid()}-{secrets.token_hex(4)}"
        seen = False
        while not stop():
            self.link.send({"w": "hello", "incarnation": incarnation})
            for _ in range(int(HELLO_EVERY / POLL)):
                order = self.link.next_order(POLL)
                if order is not None and order["w"] in ("welcome", "end"):
                    return order
                if stop():
                    return None
                alive = self._world_alive()
                if seen and not alive:
                    raise WorldGone()
                seen = seen or (alive and self.alive is not None)
        return None

    def _build(self, welcome: dict) -> None:
        s = self.scenario
        if welcome["scenario"] != s.name or welcome["team"] != [m.name for m in s.team]:
            raise Refused([f"{s.file}: the world runs scenario {welcome['scenario']!r} with the team "
                           f"{', '.join(welcome['team'])}; this file describes {s.name!r} with "
                           f"{', '.join(m.name for m in s.team)}"])
        self.clock.set(welcome["time"])
        self.events.subscribe(self.link.forward)
        self.body = BodyLink(self.link.send, lambda n: self.link.reply(n, self._world_alive))
        resources = self.body.components(welcome["shape"])
        rejoin = welcome["time"] > 0
        self.cache = PolicyCache(folder=self.cache_folder)
        self.view = self.cache.view()
        team = TeamContext(load_task(s.task_file), self.team_bus, self.clock, self.events,
                           BehaviorLibrary(search_dirs=s.behavior_dirs), welcome["settings"])
        self.agent = Agent(self.name, self.model, resources, team, cache=self.view,
                           initial=self._initial(resources, rejoin),
                           rng=robot_rng(welcome["seed"], self.name))
        self.lockstep.welcome(welcome["since"])
        if rejoin:
            self.agent.join(welcome["team"], rejoin=True)
        else:
            self.agent.join(welcome["team"])
        self.link.send({"w": "ready", "vocabulary": sorted(self.agent.vocabulary)})

    def _initial(self, resources, rejoin: bool) -> dict | None:
        """Where the robot's model starts: at its start region, as in the in-process run;
        a robot that comes back mid-run reads what its components say (``estimate``)."""
        variables = self.model.mdp.variables
        if not rejoin:
            names = {v.name for v in variables}
            return {"loc": self.member.start} if self.member.start and "loc" in names else None
        initial = {}
        for v in variables:
            if v.estimate:
                role, attribute = v.estimate.split(".")
                value = getattr(resources[role], attribute, None)
                if value in v.domain:
                    initial[v.name] = value
        return initial or None

    def _turn(self, grant: dict) -> None:
        self.body.apply(grant["changes"])
        self.clock.set(max(self.clock.now(), grant["t"]))
        self.lockstep.begin(grant["g"], grant["expect"])
        if grant["phase"] == "start":
            self.agent.start()
        else:
            self.agent.tick()
        self.link.send({"w": "done", "g": grant["g"], "sent": dict(self.lockstep.sent)})

    def _end(self) -> None:
        policy_stats(self.cache, {self.name: self.view}, self.events, self.clock.now())
        self.link.send({"w": "bye"})
