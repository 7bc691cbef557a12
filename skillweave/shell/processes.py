"""A team in processes on Zenoh: the ``world``, ``robot`` and ``run --processes`` commands.

``run --processes`` checks everything the world and the robots will read, then starts
the world and one process per robot on loopback, forwards Ctrl-C or SIGTERM to the
world (which ends the run, writes its outputs and tells the robots to end), waits for
all of them, and exits as the world did. The in-process run stays the default.
"""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
import time
import zlib

from skillweave.clock import SimClock
from skillweave.coordinator import LOOPBACK
from skillweave.coordinator.signing import require_loopback, team_key
from skillweave.coordinator.zenoh_bus import ZenohBus, key_chunk
from skillweave.events import EventBus
from skillweave.policy.cache import default_folder
from skillweave.shell.lockstep import Connection
from skillweave.shell.outfolder import Refused
from skillweave.shell.robot_process import RobotProcess, WorldGone, find_member
from skillweave.shell.scenario import load_scenario
from skillweave.shell.simulation import StopSignals, checked
from skillweave.shell.world_process import run_world

ENDPOINT = re.compile(r"^(tcp|udp|tls|quic)/(\[[0-9a-fA-F:.]+\]|[A-Za-z0-9.-]+):(\d{1,5})$")
CHILDREN_WAIT = 15.0  # wall s the launcher waits for robots after the world ended


def endpoint_problem(text: str) -> str | None:
    """Why ``text`` is not a Zenoh endpoint such as ``tcp/127.0.0.1:7447``, or None."""
    m = ENDPOINT.match(text)
    if m is None:
        return f"expected PROTOCOL/HOST:PORT such as tcp/127.0.0.1:7447, not {text!r}"
    if int(m.group(3)) > 65535:
        return f"port {m.group(3)} is above 65535"
    return None


NOTED = "SKILLWEAVE_KEY_NOTED"  # set for the children of `run --processes`: said once is enough


def team_key_of(path: str | None, endpoints) -> bytes | None:
    """The team key (``--team-key`` or SKILLWEAVE_TEAM_KEY); without one, only loopback,
    and a line on stderr says so. ValueError with one line if either is wrong."""
    try:
        key = team_key(path)
        note = require_loopback(key, endpoints)
    except ValueError as e:
        raise Refused([str(e)]) from None
    if note and not os.environ.get(NOTED):
        print(note, file=sys.stderr)
    return key


def zenoh_connection(listen=(), connect=(), key: bytes | None = None):
    """The way onto a team's Zenoh network (``open_(team, events, clock)``), opened when
    the process is ready to use it."""
    def open_(team: str, events, clock) -> Connection:
        try:
            bus = ZenohBus(team, list(listen), list(connect), key=key, events=events, now=clock.now)
        except ValueError as e:
            raise Refused([str(e)]) from None
        return Connection(bus, bus.wait, bus.alive, bus.close)
    return open_


def world_command(args):
    """``skillweave world``: simulate the scenario for robots that connect over Zenoh;
    the run's result, which the command line prints."""
    listen = args.listen or LOOPBACK
    key = team_key_of(args.team_key, [listen])
    return run_world(args.scenario, zenoh_connection(listen=[listen], key=key),
                     duration=args.duration, seed=args.seed, out=args.out,
                     progress=not args.quiet, behavior_dirs=args.behaviors,
                     realtime=args.realtime or None)


def robot_command(args) -> int:
    """``skillweave robot``: one robot of the scenario's team, on the world's clock."""
    scenario = load_scenario(args.scenario, args.behaviors)
    find_member(scenario, args.name)
    key = team_key_of(args.team_key, [args.connect])
    # rejected datagrams go to the robot's events, which the world logs (see RobotProcess)
    events, clock = EventBus(), SimClock()
    link = zenoh_connection(connect=[args.connect], key=key)(scenario.name, events, clock)
    faults = {"loss": args.loss, "delay": args.delay, "seed": zlib.crc32(args.name.encode())} \
        if args.loss or args.delay else None
    try:
        with StopSignals() as stop:
            robot = RobotProcess(scenario, args.name, link.bus, link.wait, alive=link.alive,
                                 cache=None if args.no_cache else (args.cache or str(default_folder())),
                                 faults=faults, events=events, clock=clock)
            try:
                how = robot.run(lambda: stop.signum is not None)
            except WorldGone:
                print(f"{args.name}: the world left before the end of the run")
                return 1
            if how == "stopped":
                return 128 + stop.signum
            return 0
    finally:
        link.close()


def free_endpoint() -> str:
    """A loopback endpoint with a port nobody listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{s.getsockname()[1]}"


def processes_command(args) -> int:
    """``run --processes``: check, start the world and the robots, wait, exit as the world."""
    if args.monitor is not None or args.watch:
        raise Refused(["--processes: --monitor and --watch need the team in this process; "
                       "replay the log with `skillweave monitor LOG`"])
    scenario = checked(args.scenario, args.duration, args.seed, args.out, args.behaviors)[0]
    try:
        key_chunk(scenario.name, f"{args.scenario}: scenario:")
    except ValueError as e:
        raise Refused([str(e)]) from None
    endpoint = args.listen or free_endpoint()
    team_key_of(args.team_key, [endpoint])  # the children read it again; a mistake stops here
    python = [sys.executable, "-m", "skillweave.shell.cli"]
    shared = [*(a for d in args.behaviors for a in ("--behaviors", d)),
              *(["--team-key", args.team_key] if args.team_key else [])]
    world = [*python, "world", args.scenario, "--listen", endpoint, "--out", args.out, *shared,
             *(["--duration", repr(args.duration)] if args.duration is not None else []),
             *(["--seed", str(args.seed)] if args.seed is not None else []),
             *(["--quiet"] if args.quiet else []),
             *(["--realtime", repr(args.realtime)] if args.realtime else [])]
    cache = ["--no-cache"] if args.no_cache else (["--cache", args.cache] if args.cache else [])
    robots = [[*python, "robot", args.scenario, m.name, "--connect", endpoint, *shared, *cache,
               *(["--loss", repr(args.loss), "--delay", repr(args.delay)]
                 if args.loss or args.delay else [])]
              for m in scenario.team]
    return supervise(world, robots)


def supervise(world: list[str], robots: list[list[str]]) -> int:
    """Run the world and the robots as children; the first SIGINT or SIGTERM goes to the
    world (it ends the run properly), a second stops every child at once."""
    env = {**os.environ, NOTED: "1"}
    children: list[subprocess.Popen] = []
    received: list[int] = []

    def forward(signum, frame):
        received.append(signum)
        targets = children[:1] if len(received) == 1 else children
        for child in targets:
            if child.poll() is None:
                child.send_signal(signal.SIGTERM if len(received) > 1 else signum)

    previous = {s: signal.signal(s, forward) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        # own sessions: a terminal's Ctrl-C reaches this process only, which tells the world
        children.append(subprocess.Popen(world, env=env, start_new_session=True))
        children += [subprocess.Popen(r, env=env, start_new_session=True) for r in robots]
        code = children[0].wait()
        # a world that ran (0, 2, or a signal's code) told its robots to end; one that
        # refused to start never greeted them
        deadline = time.monotonic() + (CHILDREN_WAIT if code in (0, 2) or code >= 128 else 0.0)
        for child in children[1:]:
            try:
                child.wait(max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                child.terminate()
                child.wait()
        return code
    finally:
        for child in children:
            if child.poll() is None:
                child.kill()
                child.wait()
        for s, handler in previous.items():
            signal.signal(s, handler)
