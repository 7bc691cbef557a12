"""The ``skillweave`` command line: validate, spec, run, report.

User mistakes end as one line per problem and exit code 1, never a traceback.
"""

from __future__ import annotations

import argparse
import os
import sys

from skillweave.coordinator.feasibility import TaskInfeasible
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
        print(aut.summary())
        if args.dot:
            print(aut.to_dot())
    else:
        print(task.formula)
    return 0


def _cmd_run(args) -> int:
    from skillweave.policy.cache import default_folder
    from skillweave.simulation import run_scenario

    cache = None if args.no_cache else (args.cache or str(default_folder()))
    result = run_scenario(args.scenario, duration=args.duration, seed=args.seed,
                          out=args.out, watch=args.watch, progress=not args.quiet, cache=cache)
    print(f"report:   {result.report_path}")
    print(f"timeline: {result.timeline_path}")
    print(f"log:      {result.log_path}")
    return 0 if result.task_holds else 2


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
    g = p.add_mutually_exclusive_group()
    g.add_argument("--cache", metavar="DIR", default=None,
                   help="policy cache folder, kept across runs "
                        "(default: $XDG_CACHE_HOME/skillweave/policies, ~/.cache/...)")
    g.add_argument("--no-cache", action="store_true", help="plan everything afresh, keep nothing")
    p.set_defaults(func=_cmd_run)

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
    except TaskInfeasible as e:
        for line in str(e).splitlines():
            print(f"{getattr(args, 'scenario', '')}: infeasible task: {line}")
        return 1


if __name__ == "__main__":
    sys.exit(main())
