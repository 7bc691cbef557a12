"""The ``skillweave`` command line: validate, spec, run, monitor, graph, report.

User mistakes end as one line per problem and exit code 1, never a traceback.
"""

from __future__ import annotations

import argparse
import os
import sys

from skillweave.coordinator.feasibility import TaskInfeasible
from skillweave.monitor.server import MonitorUnavailable
from skillweave.userfiles import UserFileError


def _cmd_validate(args) -> int:
    from skillweave.validate import validate_paths

    problems = validate_paths(args.files, behavior_dirs=args.behaviors)
    for p in problems:
        print(p)
    if not problems:
        print(f"{len(args.files)} file(s) valid")
    return 1 if problems else 0


def _cmd_spec(args) -> int:
    from skillweave.coordinator.taskspec import load_task

    task = load_task(args.file)
    if args.automaton:
        aut = task.automaton()
        print(aut.to_dot() if args.dot else aut.summary())  # the graph alone, so graphviz reads it
    else:
        print(task.formula)
    return 0


def _cmd_run(args) -> int:
    from skillweave.simulation import run_scenario

    if args.monitor is not None:
        from skillweave.monitor.server import parse_address

        try:
            parse_address(args.monitor)
        except ValueError as e:
            print(f"--monitor: {e}")
            return 1
    if args.realtime is not None and not args.realtime > 0:
        print(f"--realtime: expected a positive factor, got {args.realtime:g}")
        return 1
    result = run_scenario(args.scenario, duration=args.duration, seed=args.seed,
                          out=args.out, watch=args.watch, progress=not args.quiet,
                          monitor=args.monitor, realtime=args.realtime)
    print(f"report:   {result.report_path}")
    print(f"timeline: {result.timeline_path}")
    print(f"log:      {result.log_path}")
    return 0 if result.task_holds else 2


def _cmd_monitor(args) -> int:
    import time

    from skillweave.monitor.live import serve_log
    from skillweave.monitor.server import parse_address

    if not os.path.isfile(args.log):
        print(f"{args.log}: no such mission log")
        return 1
    try:
        host, port = parse_address(args.port)
    except ValueError as e:
        print(f"--port: {e}")
        return 1
    try:
        server = serve_log(args.log, host, port, ready=lambda url: print(f"monitor:  {url}  (Ctrl-C ends it)"))
    except (ValueError, KeyError) as e:   # JSON that is not our events
        print(f"{args.log}: not a mission log ({type(e).__name__}: {e})")
        return 1
    try:
        while True:
            time.sleep(1)
    except KeyboardInterrupt:
        return 0
    finally:
        server.stop()


def _cmd_graph(args) -> int:
    from skillweave.graph import graph_of

    dot = graph_of(args.file)
    if not args.svg:
        print(dot)
        return 0
    import shutil
    import subprocess

    if shutil.which("dot") is None:
        print("--svg needs graphviz's `dot` on the PATH (apt-get install graphviz); --dot prints its input")
        return 1
    sys.stdout.write(subprocess.run(["dot", "-Tsvg"], input=dot, capture_output=True, text=True,
                                    check=True).stdout)
    return 0


def _cmd_report(args) -> int:
    from skillweave.report import report_from_log

    paths = report_from_log(args.log, out=args.out)
    for p in paths:
        print(p)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="skillweave", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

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

    p = sub.add_parser("run", help="run a scenario on the simulated clock")
    p.add_argument("scenario")
    p.add_argument("--duration", type=float, default=None, help="simulated seconds")
    p.add_argument("--seed", type=int, default=None)
    p.add_argument("--out", default="out")
    p.add_argument("--watch", action="store_true", help="live view of the team")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--monitor", metavar="[HOST:]PORT", default=None,
                   help="serve the live monitor page (127.0.0.1 unless a host is given)")
    p.add_argument("--realtime", metavar="FACTOR", type=float, nargs="?", const=1.0, default=None,
                   help="pace simulated time at FACTOR x wall time (default 1; without: full speed)")
    p.set_defaults(func=_cmd_run)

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

    p = sub.add_parser("report", help="Table 1 and the timeline from a saved mission log")
    p.add_argument("log")
    p.add_argument("--out", default=None, help="folder (default: the log's)")
    p.set_defaults(func=_cmd_report)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except UserFileError as e:
        for p in e.problems:
            print(p)
        return 1
    except BrokenPipeError:  # e.g. `skillweave spec ... --dot | head`: the reader left
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except MonitorUnavailable as e:
        print(e)
        return 1
    except TaskInfeasible as e:
        for line in str(e).splitlines():
            print(f"{getattr(args, 'scenario', '')}: infeasible task: {line}")
        return 1


if __name__ == "__main__":
    sys.exit(main())
