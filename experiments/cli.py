"""The ``stanceplan`` command line.

Subcommands (``stanceplan SUBCOMMAND --help`` for each):

* ``region STANCE.json [--eps E] [--json OUT] [--plot OUT.png]``: PROJECT (Fig. 3).
* ``test STANCE.json POINTS.csv [--method test-sample|socp|project] [--eps E]``: membership of
  CM positions, as CSV ``x,y,feasible`` on stdout, a summary on stderr.
* ``experiment paper [--out DIR] [--quick] [--seed S]``: the paper's figures and theorems.
* ``experiment run BATCH.toml --out DIR [--workers N] [--scheduler ADDRESS] [--rerun]``: a
  grid of planning tasks into a resumable results store (:mod:`experiments.batch`).
* ``experiment report DIR [--out OUT] [--all]``: its summary tables and plots.

Bad input prints one line ``error: ...`` on stderr and exits with status 2.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

EXIT_BAD_INPUT = 2


class UsageError(Exception):
    """Bad command-line input: printed as one ``error:`` line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):
        raise UsageError(f"{message} (see '{self.prog} --help')")


def _float_option(name: str, *, allow_zero: bool = False):
    """argparse type: a finite number > 0 (or ≥ 0 with ``allow_zero``)."""
    requirement = "non-negative and finite" if allow_zero else "positive and finite"

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not math.isfinite(value) or value < 0 or (value == 0 and not allow_zero):
            raise argparse.ArgumentTypeError(f"{name} must be {requirement}, got {text!r}")
        return value

    return parse


def _positive_float(name: str):
    return _float_option(name)


def _nonnegative_float(name: str):
    return _float_option(name, allow_zero=True)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of every subcommand."""
    from equilibrium.tolerances import (
        DEFAULT_BOX_FACTOR,
        DEFAULT_PROJECT_RELATIVE_EPS,
        DEFAULT_TEST_EPS,
    )

    parser = _Parser(prog="stanceplan", description="Motion planning for legged and climbing "
                     "robots under exact static-equilibrium constraints.")
    parser.add_argument("--version", action="version", version=_version())
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    region = sub.add_parser("region", help="compute a stance's support region (PROJECT)",
                            description="Compute the support region of a stance with PROJECT "
                            "(Bretl & Lall 2008, Fig. 3) and write it as JSON.")
    region.add_argument("stance", help="stance file (JSON)")
    region.add_argument("--eps", type=_positive_float("--eps"), default=None,
                        help="area gap area(outer) - area(inner) to reach, m² (default "
                        f"{DEFAULT_PROJECT_RELATIVE_EPS:g} × the initial outer area)")
    region.add_argument("--json", metavar="OUT.json", help="write the region here "
                        "(default: standard output)")
    region.add_argument("--plot", metavar="OUT.png", help="also draw the region as a PNG")
    region.add_argument("--box", type=_positive_float("--box"), default=None, metavar="B",
                        help="half-width (m) of the bounding box for unbounded regions "
                        f"(default {DEFAULT_BOX_FACTOR:g} × the contacts' spread, at least 1 m)")
    region.add_argument("--linearized", type=int, default=None, metavar="K",
                        help="also compute the region with K-sided inscribed friction "
                        "pyramids (drawn in the plot, stored under 'linearized')")

    test = sub.add_parser("test", help="test CM positions for static equilibrium",
                          description="Read CM positions (CSV with header x,y, metres) and "
                          "print x,y,feasible (1 or 0) in input order.")
    test.add_argument("stance", help="stance file (JSON)")
    test.add_argument("points", help="CSV file with header x,y ('-' for standard input)")
    test.add_argument("--method", choices=("test-sample", "socp", "project"),
                      default="test-sample", help="TEST-SAMPLE cache (default), one SOCP (8) "
                      "per query, or PROJECT once then lookup in its inner polygon")
    test.add_argument("--eps", type=_positive_float("--eps"), default=None,
                      help=f"ε in m²: TEST-SAMPLE's (default {DEFAULT_TEST_EPS:g}, scaled by "
                      "the stance's size² below 1 m) or PROJECT's area gap (default "
                      f"{DEFAULT_PROJECT_RELATIVE_EPS:g} × the initial outer area)")
    test.add_argument("--box", type=_positive_float("--box"), default=None, metavar="B",
                      help="bounding box half-width (m) for unbounded regions")
    sub.add_parser("robots", help="list the robots and their limbs",
                   description="List the robots robots.load() knows, with their limbs "
                   "(end-effector frames used as point contacts) and masses.")
    scenario = sub.add_parser("scenario", help="inspect scenarios",
                              description="Inspect planning scenarios.")
    scen_sub = scenario.add_subparsers(dest="scenario_command", metavar="ACTION",
                                       parser_class=_Parser)
    scen_sub.required = True
    show = scen_sub.add_parser("show", help="print a scenario and check its start stance",
                               description="Print a scenario's robot, holds and start stance, "
                               "and check that the start stance has a feasible configuration "
                               "(closure, joint limits, no collision, CM in the support region).")
    show.add_argument("scenario", help="a shipped scenario name or a .toml/.json file")
    show.add_argument("--holds", action="store_true", help="list every hold")
    scen_sub.add_parser("list", help="list the shipped scenarios")

    plan = sub.add_parser("plan", help="plan a scenario (stance-graph search with OMPL)",
                          description="Plan a scenario: best-first search over the stance graph, "
                          "one-step motions with OMPL on each stance's constraint manifold, every "
                          "posture in exact static equilibrium (TEST-SAMPLE by default). Exits 0 "
                          "with a plan, 1 when none was found in time, 2 on bad input.")
    plan.add_argument("scenario", help="a shipped scenario name or a .toml/.json file")
    plan.add_argument("--time-limit", type=_positive_float("--time-limit"), default=60.0,
                      metavar="S", help="search time limit in seconds (default 60)")
    plan.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    plan.add_argument("--equilibrium", default="test-sample",
                      choices=("test-sample", "socp", "project", "polygon", "linear"),
                      help="equilibrium test of the validity checker (default test-sample)")
    plan.add_argument("--planner", default="KPIECE1",
                      choices=("KPIECE1", "RRTConnect", "PRM", "RRT", "BKPIECE1", "LBKPIECE1"),
                      help="OMPL planner for one-step motions (default KPIECE1)")
    plan.add_argument("--resolution", type=_positive_float("--resolution"), default=0.05,
                      help="largest step between path configurations, m or rad (default 0.05)")
    plan.add_argument("--heuristic-weight", type=_nonnegative_float("--heuristic-weight"),
                      default=4.0, help="w in f = stance changes + w·h (default 4)")
    plan.add_argument("--no-guided", action="store_true",
                      help="sample transitions at random instead of at CM targets inside the "
                      "support region")
    plan.add_argument("--out", metavar="plan.json", help="write the plan here")
    plan.add_argument("--plot", metavar="OUT.png",
                      help="draw the CM track over each stance's support region")
    plan.add_argument("--html", metavar="OUT.html",
                      help="write the plan's animation as a self-contained Meshcat page")
    plan.add_argument("--quiet", action="store_true", help="no progress lines")

    view = sub.add_parser("view", help="show a scenario or a plan in Meshcat",
                          description="Show a scenario (its start stance) or a plan (animated) in "
                          "Meshcat: live on 127.0.0.1 until Ctrl-C, or as a static HTML page.")
    view.add_argument("target", help="a scenario name or file, or a plan .json")
    view.add_argument("--port", type=int, default=0, help="port of the live viewer (default: "
                      "a free one)")
    view.add_argument("--open", action="store_true", help="open the viewer in a browser")
    view.add_argument("--html", metavar="OUT.html", help="write a self-contained page instead "
                      "of serving")
    view.add_argument("--speed", type=_positive_float("--speed"), default=1.0,
                      help="plan animation speed, configurations per frame (default 1)")
    view.add_argument("--light", action="store_true",
                      help="draw the robot as a stick figure instead of inlining its meshes "
                      "(much smaller pages for mesh robots such as talos)")

    verify = sub.add_parser("verify", help="re-check a plan independently",
                            description="Re-check every configuration of a plan with Pinocchio "
                            "and a fresh SOCP (8) per configuration: contacts, joint limits, "
                            "collisions, static equilibrium, continuity. Exits 1 on any "
                            "violation.")
    verify.add_argument("plan", help="plan file (JSON)")

    experiment = sub.add_parser("experiment", help="batch experiments",
                                description="Experiments and benchmarks.")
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
    return parser


def _positive_int(name: str):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be an integer, got {text!r}") from None
        if value < 1:
            raise argparse.ArgumentTypeError(f"{name} must be at least 1, got {text!r}")
        return value

    return parse


def _version() -> str:
    try:
        from importlib.metadata import version

        return f"stanceplan {version('stanceplan')}"
    except Exception:  # pragma: no cover - not installed
        return "stanceplan (not installed)"


def read_points(path: str) -> np.ndarray:
    """Read a CSV of CM positions with header ``x,y``; errors name the line."""
    if path == "-":
        lines = sys.stdin.read().splitlines()
        name = "<stdin>"
    else:
        try:
            lines = Path(path).read_text().splitlines()
        except OSError as exn:
            raise UsageError(f"{path}: cannot read: {exn.strerror or exn}") from None
        except UnicodeDecodeError:
            raise UsageError(f"{path}: not a text file") from None
        name = path
    rows = list(csv.reader(lines))
    numbered = [(i + 1, r) for i, r in enumerate(rows) if any(c.strip() for c in r)]
    if not numbered:
        raise UsageError(f"{name}: empty file: expected a header 'x,y'")
    header_line, header = numbered[0]
    header = [h.strip().lower() for h in header]
    if "x" not in header or "y" not in header:
        raise UsageError(f"{name}:{header_line}: expected a header 'x,y', got "
                         f"{','.join(header)!r}")
    ix, iy = header.index("x"), header.index("y")
    out = []
    for line, row in numbered[1:]:
        if len(row) != len(header):
            raise UsageError(f"{name}:{line}: expected {len(header)} fields, got {len(row)}")
        try:
            x, y = float(row[ix]), float(row[iy])
        except ValueError:
            raise UsageError(f"{name}:{line}: not a number in {','.join(row)!r}") from None
        if not (math.isfinite(x) and math.isfinite(y)):
            raise UsageError(f"{name}:{line}: non-finite value in {','.join(row)!r}")
        out.append((x, y))
    return np.array(out, dtype=float).reshape(-1, 2)


def cmd_region(args: argparse.Namespace) -> int:
    """``stanceplan region``."""
    from equilibrium import Stance, linearized_region, project

    stance = Stance.load(args.stance)
    result = project(stance, args.eps, box_half_width=args.box)
    doc = result.to_json_dict()
    extra = []
    if args.linearized is not None:
        if args.linearized < 3:
            raise UsageError(f"--linearized must be at least 3, got {args.linearized}")
        lin = linearized_region(stance, args.linearized, box_half_width=args.box)
        doc["linearized"] = {"sides": args.linearized, "status": lin.status.value,
                             "polygon": lin.inner.tolist(), "area": lin.area_inner}
        extra.append((f"linearised, {args.linearized}-sided pyramids", lin.inner))
    text = json.dumps(doc, indent=1)
    summary = (f"region: {result.status.value}, {len(result.inner)} inner vertices, "
               f"area inner {result.area_inner:.6g} m², outer {result.area_outer:.6g} m², "
               f"{result.socps} SOCPs, {result.time:.3f} s")
    if args.json:
        _write(args.json, text + "\n")
        print(summary)
    else:
        print(text)
        print(summary, file=sys.stderr)
    if args.plot:
        from .plots import plot_region

        _ensure_parent(args.plot)
        plot_region(stance, result, args.plot, extra=extra)
        print(f"plot: {args.plot}", file=sys.stderr if not args.json else sys.stdout)
    return 0


def cmd_test(args: argparse.Namespace) -> int:
    """``stanceplan test``."""
    from equilibrium import PolygonLookup, SocpPerQuery, Stance, TestSampleCache, project

    stance = Stance.load(args.stance)
    points = read_points(args.points)
    start = time.perf_counter()
    if args.method == "test-sample":
        tester = TestSampleCache(stance, args.eps, box_half_width=args.box)
        answers = np.array([tester.contains(p) for p in points], dtype=bool)
        socps = tester.socps
    elif args.method == "socp":
        per_query = SocpPerQuery(stance)
        answers = per_query.contains_many(points)
        socps = per_query.socps
    else:
        result = project(stance, args.eps, box_half_width=args.box)
        answers = PolygonLookup.from_project(result, stance).contains_many(points)
        socps = result.socps
    elapsed = time.perf_counter() - start
    out = ["x,y,feasible"]
    out.extend(f"{x!r},{y!r},{int(f)}" for (x, y), f in zip(points.tolist(), answers,
                                                            strict=True))
    sys.stdout.write("\n".join(out) + "\n")
    print(f"queries={len(points)} socps={socps} feasible={int(answers.sum())} "
          f"time={elapsed:.4f}s method={args.method}", file=sys.stderr)
    return 0


def _ensure_parent(path: str) -> None:
    parent = Path(path).parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exn:
        raise UsageError(f"{path}: cannot create folder: {exn.strerror or exn}") from None


def _write(path: str, text: str) -> None:
    _ensure_parent(path)
    try:
        Path(path).write_text(text)
    except OSError as exn:
        raise UsageError(f"{path}: cannot write: {exn.strerror or exn}") from None


def cmd_experiment(args: argparse.Namespace) -> int:
    """``stanceplan experiment ...``."""
    if args.experiment == "paper":
        from .paper import run_paper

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
        from .batch import write_report

        result = write_report(args.folder, args.out, all_rows=args.all, run=args.run)
        print((Path(result["folder"]) / "summary.md").read_text(), end="")
        print(f"report: {Path(result['folder']) / 'report.md'} ({result['rows']} of "
              f"{result['expected']} tasks)")
        return 0
    raise UsageError(f"unknown experiment {args.experiment!r}")  # pragma: no cover


def cmd_robots(args: argparse.Namespace) -> int:
    """``stanceplan robots``."""
    from robots import CATALOG, load

    for name in sorted(CATALOG):
        robot = load(name)
        limbs = ", ".join(f"{limb} ({frame})" for limb, frame in robot.limbs.items())
        print(f"{name}: {CATALOG[name].description}; {robot.n_joints} joints, "
              f"{robot.mass:.2f} kg; limbs: {limbs}")
    return 0


def cmd_scenario(args: argparse.Namespace) -> int:
    """``stanceplan scenario show|list``."""
    from robots import available_scenarios, find_start_configuration, load_scenario

    if args.scenario_command == "list":
        for name in available_scenarios():
            sc = load_scenario(name)
            print(f"{name}: {sc.description}")
        return 0
    sc = load_scenario(args.scenario)
    robot = sc.robot()
    print(f"scenario: {sc.name}" + (f" ({sc.source})" if sc.source else ""))
    if sc.description:
        print(f"  {sc.description}")
    print(f"robot: {robot.name} ({robot.mass:.2f} kg, limbs {', '.join(robot.limbs)})")
    print(f"terrain: {len(sc.terrain.holds)} holds, {len(sc.terrain.boxes)} obstacles")
    if args.holds:
        for i, h in enumerate(sc.terrain.holds):
            print(f"  hold {i} {h.name}: position {np.round(h.position, 3).tolist()}, normal "
                  f"{np.round(h.normal, 3).tolist()}, friction {h.friction:.2f}")
    print("start stance:")
    for limb, hold in sc.start_stance.items():
        h = sc.terrain.holds[hold]
        print(f"  {limb} on hold {hold} {h.name}: {np.round(h.position, 3).tolist()}, "
              f"μ = {h.friction:.2f}")
    goal = sc.goal
    if goal.kind == "hold":
        print(f"goal: {goal.limb} on hold {goal.hold}")
    else:
        print(f"goal: CM in [{list(goal.cm_min)}, {list(goal.cm_max)}]")
    q, report = find_start_configuration(sc)
    print(f"start configuration: feasible (contact error {report.closure_error:.1e} m, "
          f"CM {np.round(report.cm, 3).tolist()} in the support region, no collision)")
    print("q = " + json.dumps(np.round(q, 6).tolist()))
    return 0


def cmd_plan(args: argparse.Namespace) -> int:
    """``stanceplan plan``."""
    from planner import GoalHeuristic, PlannerSettings, StancePlanner
    from robots import load_scenario

    scenario = load_scenario(args.scenario)
    settings = PlannerSettings(time_limit=args.time_limit, seed=args.seed,
                               equilibrium=args.equilibrium, planner=args.planner,
                               resolution=args.resolution, guided=not args.no_guided)
    heuristic = GoalHeuristic(scenario.goal, weight=args.heuristic_weight)
    progress = None if args.quiet else (lambda m: print(m, file=sys.stderr, flush=True))
    if args.out:
        _ensure_parent(args.out)
    print(f"planning {scenario.name} ({scenario.robot_name}), time limit {args.time_limit:g} s, "
          f"seed {args.seed}, equilibrium {args.equilibrium}", file=sys.stderr)
    result = StancePlanner(scenario, settings, heuristic=heuristic, progress=progress).solve()
    s = result.stats
    eq = s["equilibrium"]
    search = s["search"]
    print(f"{'found' if result.found else 'no plan'}: {result.message}; "
          f"{s.get('stance_changes', s.get('best_stance_changes', 0))} stance changes, "
          f"{search['time_total']:.1f} s; validity checks {s['validity']['checks']}, "
          f"CM queries {eq['queries']}, SOCPs {eq['socps']} ({100 * eq['socp_fraction']:.2f} %), "
          f"transitions tried {search['transitions_tried']}, failed "
          f"{search['transitions_failed']}")
    if result.plan is not None and args.out:
        result.plan.save(args.out)
        print(f"plan: {args.out}")
    if result.plan is not None and args.html:
        from planner.view import Viewer

        _ensure_parent(args.html)
        viewer = Viewer(scenario)
        viewer.animate(result.plan)
        viewer.save_html(args.html)
        print(f"html: {args.html}")
    if result.plan is not None and args.plot:
        from .plan_plots import plot_cm_track

        _ensure_parent(args.plot)
        plot_cm_track(result.plan, args.plot)
        print(f"plot: {args.plot}")
    return 0 if result.found else 1


def cmd_view(args: argparse.Namespace) -> int:
    """``stanceplan view``."""
    from planner import Plan
    from planner.view import Viewer, scenario_from_plan
    from robots import find_start_configuration, load_scenario

    target = Path(args.target)
    plan = None
    if target.suffix.lower() == ".json" and target.exists():
        try:
            doc = json.loads(target.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError, OSError) as exn:
            raise UsageError(f"{target}: cannot read: {exn}") from None
        if isinstance(doc, dict) and "steps" in doc:
            plan = Plan.load(target)
    scenario = scenario_from_plan(plan) if plan is not None else load_scenario(args.target)
    if not 0 <= args.port <= 65535:
        raise UsageError(f"--port must be in 0..65535, got {args.port}")
    viewer = Viewer(scenario, serve=args.html is None, port=args.port, light=args.light)
    try:
        if plan is not None:
            frames = viewer.animate(plan, speed=args.speed)
            what = f"plan: {len(plan.steps)} steps, {frames} frames"
        else:
            q, _ = find_start_configuration(scenario)
            viewer.show(q, scenario.start_stance)
            what = f"scenario {scenario.name}: start stance"
        if args.html:
            _ensure_parent(args.html)
            viewer.save_html(args.html)
            print(f"html: {args.html} ({what})")
            return 0
        print(f"viewer: {viewer.url} ({what}); Ctrl-C to stop", flush=True)
        if args.open:
            import webbrowser

            webbrowser.open(viewer.url)
        import time as _time

        while True:
            _time.sleep(3600)
    except KeyboardInterrupt:
        print("stopped", file=sys.stderr)
        return 0
    finally:
        viewer.close()


def cmd_verify(args: argparse.Namespace) -> int:
    """``stanceplan verify``."""
    from planner import Plan, verify_plan

    plan = Plan.load(args.plan)
    report = verify_plan(plan)
    for line in report.lines():
        print(line)
    if report.ok:
        print("plan verified: every configuration is feasible")
        return 0
    for failure in report.failures[:20]:
        print(f"  violation: {failure}")
    print(f"plan NOT verified: {len(report.failures)} violations")
    return 1


def _experiment_run(args: argparse.Namespace) -> int:
    from .batch import BatchInterrupted, load_batch, run_batch

    config = load_batch(args.batch)
    if args.quick:
        config = config.quick()
    try:
        summary = run_batch(config, args.out, workers=args.workers, scheduler=args.scheduler,
                            rerun=args.rerun, retry_failed=args.retry_failed,
                            progress=not args.quiet)
    except BatchInterrupted as exn:
        print(f"error: {exn}", file=sys.stderr)
        return 130
    print(summary.line())
    print(f"report: stanceplan experiment report {args.out}")
    return 0


COMMANDS = {"region": cmd_region, "test": cmd_test, "experiment": cmd_experiment,
            "robots": cmd_robots, "scenario": cmd_scenario, "verify": cmd_verify,
            "plan": cmd_plan, "view": cmd_view}


def _is_robot_error(exn: BaseException) -> bool:
    from planner.exceptions import PlannerError
    from robots.exceptions import RobotError

    return isinstance(exn, (RobotError, PlannerError))


def _is_batch_error(exn: BaseException) -> bool:
    from .batch.errors import BatchError, StoreError

    return isinstance(exn, (BatchError, StoreError))


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``stanceplan`` console script; returns the exit status."""
    try:
        return _main(argv)
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    except Exception as exn:  # a bug: still one line, unless debugging
        if os.environ.get("STANCEPLAN_DEBUG"):
            raise
        print(f"error: internal error ({type(exn).__name__}: {exn}); set STANCEPLAN_DEBUG=1 "
              "for a traceback", file=sys.stderr)
        return 1


def _main(argv: Sequence[str] | None) -> int:
    from equilibrium import EquilibriumError

    try:
        args = build_parser().parse_args(argv)
        return COMMANDS[args.command](args)
    except UsageError as exn:
        print(f"error: {exn}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except EquilibriumError as exn:
        print(f"error: {exn}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception as exn:
        if _is_robot_error(exn) or _is_batch_error(exn):
            print(f"error: {exn}", file=sys.stderr)
            return EXIT_BAD_INPUT
        raise


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
