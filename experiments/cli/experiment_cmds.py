"""``stanceplan experiment paper|run|report``: the paper's figures and batch experiments."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .common import EXIT_INTERRUPTED, UsageError, _Parser, _positive_int


def add_experiment_parsers(sub, epilog: str) -> None:
    """The ``experiment`` subcommand's parsers."""
    experiment = sub.add_parser("experiment", help="batch experiments",
                                description="Experiments and benchmarks.", epilog=epilog)
    exp_sub = experiment.add_subparsers(dest="experiment", metavar="EXPERIMENT",
                                        parser_class=_Parser)
    exp_sub.required = True
    paper = exp_sub.add_parser("paper", help="reproduce the paper's figures and theorems",
                               description="Reproduce Figs. 5, 6, 9, 10, 12-13 and Theorems 1-2 "
                               "of Bretl & Lall (2008): PNG plots, CSV tables and report.md.")
    paper.add_argument("--out", default="results/paper", help="output folder "
                       "(default results/paper)")
    paper.add_argument("--quick", action="store_true",
                       help="fewer runs and a coarser ε range (under a minute)")
    paper.add_argument("--seed", type=int, default=2008, help="random seed (default 2008)")
    run = exp_sub.add_parser(
        "run", help="run a batch of planning tasks (resumable)",
        description="Run the grid of a batch file (TOML) into DIR/results.sqlite, one task per "
        "grid cell, each in its own process with a hard timeout; found plans go to "
        "DIR/plans/. Re-running the same command skips the tasks already stored. Format: "
        "see experiments/batch/config.py or the README.")
    run.add_argument("batch", help="batch file (TOML), e.g. experiments/batches/planning.toml")
    run.add_argument("--out", required=True, help="output folder (results store and plans)")
    run.add_argument("--workers", type=_positive_int("--workers"), default=None,
                     help="tasks at a time on this machine (default: one per core)")
    run.add_argument("--scheduler", default=None, metavar="ADDRESS",
                     help="run on a Dask distributed cluster, e.g. tcp://10.0.0.5:8786")
    again = run.add_mutually_exclusive_group()
    again.add_argument("--rerun", action="store_true",
                       help="run every task again, even those already stored")
    again.add_argument("--retry-failed", action="store_true",
                       help="run again the tasks stored as error or timeout")
    run.add_argument("--quick", action="store_true",
                     help="smoke run: the first scenario, seed and planner, every backend, "
                     "5 s per search (use another --out)")
    run.add_argument("--quiet", action="store_true", help="no progress output")
    report = exp_sub.add_parser(
        "report", help="summary tables and plots of a batch's results",
        description="Write DIR/report/: tasks.csv/.parquet, summary.csv/.md (success rate, "
        "planning-time percentiles, validity time, SOCPs per query, cache hit rate, plans "
        "failing verification, per scenario and backend), success_vs_time_limit.png, "
        "time_distribution.png and report.md.")
    report.add_argument("folder", help="the --out folder of `stanceplan experiment run`")
    report.add_argument("--out", default=None, help="report folder (default DIR/report)")
    which = report.add_mutually_exclusive_group()
    which.add_argument("--all", action="store_true",
                       help="every stored task, not only those of the latest run")
    which.add_argument("--run", type=_positive_int("--run"), default=None, metavar="ID",
                       help="the tasks of run ID (see the store's 'runs' table)")


def cmd_experiment(args: argparse.Namespace) -> int:
    """``stanceplan experiment ...``."""
    if args.experiment == "paper":
        from ..paper import run_paper

        out = Path(args.out)
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exn:
            raise UsageError(f"{out}: cannot create folder: {exn.strerror or exn}") from None
        verdicts = run_paper(out, quick=args.quick, seed=args.seed)
        print(f"report: {out / 'report.md'} ({verdicts['elapsed_s']:.1f} s)")
        return 0
    if args.experiment == "run":
        return _experiment_run(args)
    if args.experiment == "report":
        from ..batch import write_report

        result = write_report(args.folder, args.out, all_rows=args.all, run=args.run)
        print((Path(result["folder"]) / "summary.md").read_text(), end="")
        print(f"report: {Path(result['folder']) / 'report.md'} ({result['rows']} of "
              f"{result['expected']} tasks)")
        return 0
    raise UsageError(f"unknown experiment {args.experiment!r}")  # pragma: no cover


def _experiment_run(args: argparse.Namespace) -> int:
    from ..batch import BatchInterrupted, load_batch, run_batch

    config = load_batch(args.batch)
    if args.quick:
        config = config.quick()
    try:
        summary = run_batch(config, args.out, workers=args.workers, scheduler=args.scheduler,
                            rerun=args.rerun, retry_failed=args.retry_failed,
                            progress=not args.quiet)
    except BatchInterrupted as exn:
        print(f"error: {exn}", file=sys.stderr)
        return EXIT_INTERRUPTED
    print(summary.line())
    print(f"report: stanceplan experiment report {args.out}")
    return 0
