"""The ``skillweave`` command line: validate, spec, run, monitor, graph, report, test.

User mistakes end as one line per problem and exit code 1, never a traceback.
"""

from __future__ import annotations

import argparse
import functools
import gc
import math
import os
import shutil
import signal
import subprocess
import sys
import time

from skillweave.errors import InputError

EXIT_CODES = """exit codes:
  0    done; for run and report: the task holds on the recorded trace
  1    bad input or a busy or unusable output folder (nothing runs), or a file
       that cannot be read or written (a run's log so far is kept): one line
       per problem
  2    run, report: the task is violated on the recorded trace
  3    report: the log is incomplete (interrupted, killed or still running);
       the report is written and says so
  130  run: stopped by Ctrl-C (SIGINT); the report says "interrupted at m:ss"
  143  run: stopped by SIGTERM; the report says "interrupted at m:ss"
"""
INCOMPLETE = 3
ROBOT_EXIT_CODES = """exit codes:
  0    the world ended the run
  1    bad input, or the world left before the end of the run: one line
  130  stopped by Ctrl-C (SIGINT); 143: by SIGTERM
"""


# Each command imports what it runs when it runs, so that `skillweave --help` and
# `validate` start without the simulator (pybullet, scipy), dd, matplotlib or zenoh.

def _cmd_validate(args) -> int:
    from skillweave.shell.validate import validate_paths

    # The files become trees of new containers, none in a cycle, yet every 700 of them start a
    # garbage collection that walks the others (0.15 s of a 100,000-line file's 2): none here.
    collecting = gc.isenabled()
    gc.disable()
    try:
        problems = validate_paths(args.files, behavior_dirs=args.behaviors)
    finally:
        if collecting:
            gc.enable()
    if problems:
        print("\n".join(map(str, problems)))  # in one go: a big file has tens of thousands
    else:
        print(f"{len(args.files)} file(s) valid")
    return 1 if problems else 0


def _cmd_spec(args) -> int:
    from skillweave.coordinator.taskspec import load_task

    task = load_task(args.file)
    if args.automaton:
        aut = task.automaton()
        if args.dot:
            print(aut.to_dot())  # the graph alone, so graphviz reads it
        else:
            print(aut.summary())
            print(aut.listing())
    else:
        print(task.formula)
    return 0


def _running(command):
    """A command that runs a team: a task the team cannot do, or a monitor that cannot be
    served, ends as lines and exit code 1. The errors' modules (the automata with dd, the
    monitor's server) are imported here, so ``validate`` and ``spec`` start without them."""
    @functools.wraps(command)
    def run(args) -> int:
        from skillweave.coordinator.feasibility import TaskInfeasible
        from skillweave.shell.monitor.server import MonitorUnavailable

        try:
            return command(args)
        except MonitorUnavailable as e:
            print(e)
            return 1
        except TaskInfeasible as e:
            for line in str(e).splitlines():
                print(f"{getattr(args, 'scenario', '')}: the task is infeasible: {line}")
            return 1
    return run


@_running
def _cmd_run(args) -> int:
    from skillweave.policy.cache import default_folder
    from skillweave.shell.simulation import StoppedEarly, run_scenario

    if args.monitor is not None:
        from skillweave.shell.monitor.server import parse_address

        try:
            parse_address(args.monitor)
        except ValueError as e:
            print(f"--monitor: {e}")
            return 1
    if args.realtime is not None and not args.realtime > 0:
        print(f"--realtime: expected a positive factor, got {args.realtime:g}")
        return 1
    if args.processes:
        from skillweave.shell.processes import processes_command

        return processes_command(args)
    if args.listen or args.team_key or args.loss or args.delay:
        print("--listen, --team-key, --loss and --delay go with --processes")
        return 1
    cache = None if args.no_cache else (args.cache or str(default_folder()))
    try:
        result = run_scenario(args.scenario, duration=args.duration, seed=args.seed,
                              out=args.out, watch=args.watch, progress=not args.quiet,
                              behavior_dirs=args.behaviors, monitor=args.monitor,
                              realtime=args.realtime, cache=cache)
    except StoppedEarly as e:
        print(f"{args.scenario}: stopped by {e} before the run started; {args.out} is untouched")
        return 128 + e.signum
    return print_run_result(args.scenario, result)


def print_run_result(scenario: str, result) -> int:
    """Where a run's outputs are, and its exit code (see EXIT_CODES)."""
    from skillweave.shell.report import clock_text

    if result.interrupted is not None:
        print(f"{scenario}: interrupted at {clock_text(result.simulated)} by "
              f"{signal.Signals(result.interrupted).name}; the report says so")
    print(f"report:   {result.report_path}")
    print(f"timeline: {result.timeline_path}")
    print(f"log:      {result.log_path}")
    if result.interrupted is not None:
        return 128 + result.interrupted
    return 0 if result.task_holds else 2


@_running
def _cmd_world(args) -> int:
    from skillweave.shell.processes import world_command
    from skillweave.shell.simulation import StoppedEarly

    try:
        return print_run_result(args.scenario, world_command(args))
    except StoppedEarly as e:
        print(f"{args.scenario}: stopped by {e} before the run started; {args.out} is untouched")
        return 128 + e.signum


@_running
def _cmd_robot(args) -> int:
    from skillweave.shell.processes import robot_command

    return robot_command(args)


def _endpoint(text: str) -> str:
    from skillweave.shell.processes import endpoint_problem

    problem = endpoint_problem(text)
    if problem:
        raise argparse.ArgumentTypeError(problem)
    return text


def _between(low: float, high: float, what: str):
    """An argparse type: a number from ``low`` to below ``high``."""
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not low <= value < high:
            raise argparse.ArgumentTypeError(f"expected {what}, not {text!r}")
        return value
    return parse


_fraction = _between(0.0, 1.0, "a probability from 0 to below 1")
_seconds = _between(0.0, math.inf, "seconds >= 0")


def _team_options(p, connect: bool, listen_default: str | None = None) -> None:
    """The options of a process that joins a team over Zenoh."""
    from skillweave.coordinator import LOOPBACK

    if connect:
        p.add_argument("--connect", metavar="ENDPOINT", type=_endpoint, default=LOOPBACK,
                       help=f"the world's Zenoh endpoint (default {LOOPBACK})")
    else:
        p.add_argument("--listen", metavar="ENDPOINT", type=_endpoint, default=None,
                       help=f"Zenoh endpoint the robots connect to (default {listen_default or LOOPBACK})")
    p.add_argument("--team-key", metavar="FILE", default=None,
                   help="the team's signing key (default: $SKILLWEAVE_TEAM_KEY; without: loopback only)")


@_running
def _cmd_monitor(args) -> int:
    from skillweave.shell.monitor.live import serve_log
    from skillweave.shell.monitor.server import parse_address

    try:
        host, port = parse_address(args.port)
    except ValueError as e:
        print(f"--port: {e}")
        return 1
    server = serve_log(args.log, host, port, ready=lambda url: print(f"monitor:  {url}  (Ctrl-C ends it)"))
    try:
        while True:
            time.sleep(1)
    except KeyboardInterrupt:
        return 0
    finally:
        server.stop()


def _cmd_graph(args) -> int:
    from skillweave.shell.graph import graph_of

    dot = graph_of(args.file)
    if not args.svg:
        print(dot)
        return 0

    if shutil.which("dot") is None:
        print("--svg needs graphviz's `dot` on the PATH (apt-get install graphviz); --dot prints its input")
        return 1
    sys.stdout.write(subprocess.run(["dot", "-Tsvg"], input=dot, capture_output=True, text=True,
                                    check=True).stdout)
    return 0


def _cmd_report(args) -> int:
    from skillweave.shell.report import report_from_log

    rebuilt = report_from_log(args.log, out=args.out)
    s = rebuilt.summary
    if s.torn:
        print(f"{args.log}: {s.torn} torn line at the end skipped (a write cut short)")
    if s.incomplete():
        print(f"{args.log}: {s.incomplete()}")
    for p in rebuilt.paths:
        print(p)
    if s.incomplete():
        return INCOMPLETE
    return 0 if s.verdict.get("holds") else 2


def _checked(convert, name: str):
    """An argparse type: ``convert`` the text, then ask ``simulation.<name>`` what is wrong."""
    def parse(text: str):
        import skillweave.shell.simulation

        try:
            value = convert(text)
        except ValueError:
            value = text
        problem = getattr(skillweave.shell.simulation, name)(value)
        if problem:
            raise argparse.ArgumentTypeError(problem)
        return value
    return parse


class _Parser(argparse.ArgumentParser):
    """A mistaken argument is one line and exit code 1, like any other mistake (argparse's
    own 2 would read as "the task is violated")."""

    def error(self, message: str):
        self.exit(1, f"{self.prog}: {message}\n")


@_running
def _cmd_test(args) -> int:
    from skillweave.shell.testrun import run_paths

    return run_paths(args.paths, junit_file=args.junit, behavior_dirs=args.behaviors)


def _cache_options(p) -> None:
    g = p.add_mutually_exclusive_group()
    g.add_argument("--cache", metavar="DIR", default=None,
                   help="policy cache folder, kept across runs "
                        "(default: $XDG_CACHE_HOME/skillweave/policies, ~/.cache/...)")
    g.add_argument("--no-cache", action="store_true", help="plan everything afresh, keep nothing")


def _fault_options(p) -> None:
    p.add_argument("--loss", type=_fraction, default=0.0, metavar="P",
                   help="drop this fraction of the team's datagrams on arrival (testing)")
    p.add_argument("--delay", type=_seconds, default=0.0, metavar="S",
                   help="delay each team datagram by up to S simulated seconds (testing)")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="skillweave", description=__doc__.splitlines()[0], epilog=EXIT_CODES,
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("validate", help="check behaviours, robots, scenarios, task specs, maps")
    p.add_argument("files", nargs="+")
    p.add_argument("--behaviors", action="append", default=[], metavar="DIR",
                   help="extra folder of behaviours (repeatable)")
    p.set_defaults(func=_cmd_validate)

    p = sub.add_parser("spec", help="show a task spec's formula or automaton")
    p.add_argument("file")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--ltl", action="store_true", help="print the LTL formula (default)")
    g.add_argument("--automaton", action="store_true", help="print the automaton's size")
    p.add_argument("--dot", action="store_true", help="with --automaton: print its graph")
    p.set_defaults(func=_cmd_spec)

    p = sub.add_parser("run", help="run a scenario on the simulated clock", epilog=EXIT_CODES,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scenario")
    p.add_argument("--duration", type=_checked(float, "duration_problem"), default=None,
                   help="simulated seconds (> 0)")
    p.add_argument("--seed", type=_checked(int, "seed_problem"), default=None, help="0 to 2**64-1")
    p.add_argument("--out", default="out",
                   help="output folder, locked while the run writes; the previous run's outputs are removed")
    p.add_argument("--watch", action="store_true", help="live view of the team")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--behaviors", action="append", default=[], metavar="DIR",
                   help="extra folder of behaviours, after the scenario's own (repeatable)")
    p.add_argument("--monitor", metavar="[HOST:]PORT", default=None,
                   help="serve the live monitor page (127.0.0.1 unless a host is given)")
    p.add_argument("--realtime", metavar="FACTOR", type=float, nargs="?", const=1.0, default=None,
                   help="pace simulated time at FACTOR x wall time (default 1; without: full speed)")
    _cache_options(p)
    p.add_argument("--processes", action="store_true",
                   help="the world and each robot in a process of its own, on Zenoh over loopback")
    _team_options(p, connect=False, listen_default="with --processes, a free loopback port")
    _fault_options(p)
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("world", help="simulate a scenario for robots in other processes (Zenoh)",
                       epilog=EXIT_CODES, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scenario")
    p.add_argument("--duration", type=_checked(float, "duration_problem"), default=None,
                   help="simulated seconds (> 0)")
    p.add_argument("--seed", type=_checked(int, "seed_problem"), default=None, help="0 to 2**64-1")
    p.add_argument("--out", default="out", help="output folder, locked while the run writes")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--behaviors", action="append", default=[], metavar="DIR",
                   help="extra folder of behaviours, after the scenario's own (repeatable)")
    p.add_argument("--realtime", metavar="FACTOR", type=_seconds, nargs="?", const=1.0, default=None,
                   help="pace simulated time at FACTOR x wall time, at most (without: as fast as the team)")
    _team_options(p, connect=False)
    p.set_defaults(func=_cmd_world)

    p = sub.add_parser("robot", help="one robot of a scenario's team, connected to its world (Zenoh)",
                       epilog=ROBOT_EXIT_CODES, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("scenario")
    p.add_argument("name", help="the robot's name in the scenario's team")
    p.add_argument("--behaviors", action="append", default=[], metavar="DIR",
                   help="extra folder of behaviours, after the scenario's own (repeatable)")
    _team_options(p, connect=True)
    _cache_options(p)
    _fault_options(p)
    p.set_defaults(func=_cmd_robot)

    p = sub.add_parser("test", help="run recovery test cases (*.test.yaml files, or folders of them)")
    p.add_argument("paths", nargs="+", metavar="PATH")
    p.add_argument("--junit", metavar="FILE", help="also write a JUnit XML report")
    p.add_argument("--behaviors", action="append", default=[], metavar="DIR",
                   help="extra folder of behaviours (repeatable)")
    p.set_defaults(func=_cmd_test)

    p = sub.add_parser("monitor", help="replay a saved mission log in the monitor page")
    p.add_argument("log")
    p.add_argument("--port", metavar="[HOST:]PORT", default="8765")
    p.set_defaults(func=_cmd_monitor)

    p = sub.add_parser("graph", help="draw a behaviour or a task automaton (graphviz)")
    p.add_argument("file", help="a behaviour or a task spec file")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--dot", action="store_true", help="print the graph in dot (default)")
    g.add_argument("--svg", action="store_true", help="render it with graphviz's dot to SVG")
    p.set_defaults(func=_cmd_graph)

    p = sub.add_parser("report", help="Table 1 and the timeline from a saved mission log",
                       epilog=EXIT_CODES, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("log")
    p.add_argument("--out", default=None, help="folder (default: the log's)")
    p.set_defaults(func=_cmd_report)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # --help, or a mistaken argument (one line already printed)
        return e.code
    try:
        return args.func(args)
    except InputError as e:  # a user file's problems, a busy output folder, a taken port...
        if str(e):
            print(e)  # one line per problem
        return 1
    except KeyboardInterrupt:  # a second Ctrl-C, or one outside a run's loop
        print(f"{parser.prog}: interrupted; a run's log is kept as far as it was written")
        return 128 + signal.SIGINT
    except BrokenPipeError:  # e.g. `skillweave spec ... --dot | head`: the reader left
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as e:  # a write that failed (disk full, permissions, a folder in the way)
        print(f"{e.filename}: {e.strerror}" if e.filename else f"{parser.prog}: {e}")
        return 1


if __name__ == "__main__":
    sys.exit(main())
