"""``stanceplan plan``, ``verify`` and ``view``: planning a scenario and checking a plan."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .common import (
    UsageError,
    _ensure_parent,
    _nonnegative_float,
    _positive_float,
    _positive_int,
    _seed,
)

PLANNER_CHOICES = ("RRTConnect+KPIECE1", "KPIECE1", "RRTConnect", "PRM", "RRT", "BKPIECE1",
                   "LBKPIECE1")
"""``planner.one_step.PLANNERS``, default first (spelled out: the parser imports no planner)."""


def add_planning_parsers(sub, epilog: str) -> None:
    """The ``plan``, ``view`` and ``verify`` subcommands' parsers."""
    from planner.search import DEFAULT_MARGIN

    plan = sub.add_parser("plan", help="plan a scenario (stance-graph search with OMPL)",
                          description="Plan a scenario: best-first search over the stance graph, "
                          "one-step motions with OMPL on each stance's constraint manifold, every "
                          "posture in exact static equilibrium (TEST-SAMPLE by default). Exits 0 "
                          "with a plan, 1 when none was found in time, 2 on bad input, 3 on an "
                          "internal or solver failure.", epilog=epilog)
    plan.add_argument("scenario", help="a shipped scenario name or a .toml/.json file")
    plan.add_argument("--time-limit", type=_positive_float("--time-limit"), default=60.0,
                      metavar="S", help="search time limit in seconds (default 60)")
    plan.add_argument("--seed", type=_seed("--seed"), default=0,
                      help="random seed, 0 to 2**32 - 1 (default 0)")
    plan.add_argument("--searches", type=_positive_int("--searches"), default=1, metavar="N",
                      help="race N independent searches on the machine's cores (forked "
                      "copies with seeds drawn from --seed; the first plan found wins; "
                      "default 1: one search)")
    plan.add_argument("--equilibrium", default="test-sample",
                      choices=("test-sample", "socp", "project", "polygon", "linear"),
                      help="equilibrium test of the validity checker (default test-sample)")
    plan.add_argument("--planner", default=PLANNER_CHOICES[0], choices=PLANNER_CHOICES,
                      help=f"OMPL planner for one-step motions (default {PLANNER_CHOICES[0]}: "
                           "RRTConnect for a third of each motion's time, then KPIECE1)")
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
    plan.add_argument("--margin", type=_nonnegative_float("--margin"), default=DEFAULT_MARGIN,
                      metavar="R", help="equilibrium margin in m: the CM stays at least R "
                      f"inside every stance's support region (default {DEFAULT_MARGIN:g})")
    plan.add_argument("--torque-limits", action="store_true",
                      help="the motors must hold every configuration: contact forces in their "
                      "friction cones with every joint torque within its limit (N·m; the "
                      "robot file's [torque_limits], else the URDF's effort limits); the plan "
                      "records the limits and verify checks them (default off)")
    plan.add_argument("--quiet", action="store_true",
                      help="no progress lines or header: only the result")


    view = sub.add_parser("view", help="show a scenario or a plan in Meshcat",
                          description="Show a scenario (its start stance) or a plan (animated) in "
                          "Meshcat: live on 127.0.0.1 until Ctrl-C, or as a static HTML page.",
                          epilog=epilog)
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
                            "violation.", epilog=epilog)
    verify.add_argument("plan", help="plan file (JSON)")
    verify.add_argument("--scenario", metavar="S",
                        help="the scenario the plan was made for (a shipped name or a file): "
                             "its robot, holds, boxes and start must be the plan's")


def cmd_plan(args: argparse.Namespace) -> int:
    """``stanceplan plan``."""
    from planner import GoalHeuristic, PlannerSettings, StancePlanner
    from robots import load_scenario

    scenario = load_scenario(args.scenario)
    settings = PlannerSettings(time_limit=args.time_limit, seed=args.seed,
                               equilibrium=args.equilibrium, planner=args.planner,
                               resolution=args.resolution, guided=not args.no_guided,
                               margin=args.margin, torque_limits=args.torque_limits,
                               searches=args.searches)
    heuristic = GoalHeuristic(scenario.goal, weight=args.heuristic_weight)
    progress = None if args.quiet else (lambda m: print(m, file=sys.stderr, flush=True))
    if args.out:
        _ensure_parent(args.out)
    if args.torque_limits:
        from robots.torques import joint_torque_limits

        limits = joint_torque_limits(scenario.robot())  # missing limits: bad input, before any work
    if progress is not None:
        progress(f"planning {scenario.name} ({scenario.robot_name}), time limit "
                 f"{args.time_limit:g} s, seed {args.seed}, equilibrium {args.equilibrium}"
                 + (f", {args.searches} searches racing" if args.searches > 1 else "")
                 + (f", torque limits {min(limits.values):g}–{max(limits.values):g} N·m"
                    if args.torque_limits else ""))
    result = StancePlanner(scenario, settings, heuristic=heuristic, progress=progress).solve()
    s = result.stats
    eq = s["equilibrium"]
    search = s["search"]
    best = s.get("best_stance_changes")
    changes = (f"{s.get('stance_changes', 0)} stance changes, " if result.found else
               "" if best is None else
               f"nearest the goal after {best} stance change{'' if best == 1 else 's'}, ")
    print(f"{'found' if result.found else 'no plan'}: {result.message}; {changes}"
          f"{search['time_total']:.1f} s; validity checks {s['validity']['checks']}, "
          f"CM queries {eq['queries']}, SOCPs {eq['socps']} ({100 * eq['socp_fraction']:.2f} %), "
          f"transitions tried {search['transitions_tried']}, failed "
          f"{search['transitions_failed']}"
          + (f"; torque SOCPs {s['validity']['torque_checks']}, rejected "
             f"{s['validity']['torque_failures']}" if args.torque_limits else ""))
    race = s.get("race")
    if race is not None and race["winner"] is not None:
        # The limb order differs between the searches only if a limb starts free.
        free = set(scenario.robot().limbs) - set(scenario.start_stance)
        order = race["strategies"][race["winner"]]["free_limbs_first"]
        print(f"race: search {race['winner']} of {race['searches']} won "
              f"(seed {race['winner_seed']}"
              + (f", free limbs {'first' if order else 'last'})" if free else ")"))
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
        from ..plan_plots import plot_cm_track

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
    from planner import Plan, scenario_world, verify_plan

    plan = Plan.load(args.plan)
    world = None
    if args.scenario:
        from robots import load_scenario

        world = scenario_world(load_scenario(args.scenario))
    report = verify_plan(plan, world)
    for line in report.lines():
        print(line)
    if report.ok:
        print("plan verified: every configuration is feasible")
        return 0
    for failure in report.failures[:20]:
        print(f"  violation: {failure}")
    print(f"plan NOT verified: {len(report.failures)} violations")
    return 1
