"""``stanceplan robots`` and ``scenario``: the robots and the planning scenarios."""

from __future__ import annotations

import argparse
import json

import numpy as np

from .common import _Parser


def add_robot_parsers(sub, epilog: str) -> None:
    """The ``robots`` and ``scenario`` subcommands' parsers."""
    robots_cmd = sub.add_parser(
        "robots", help="list the robots and their limbs, or check a robot file",
        description="List the robots robots.load() knows (the catalogue and the shipped robot "
        "files), with their limbs (end frame and contact geometry) and masses; with --check, "
        "load a robot file (TOML: urdf, srdf, package_dirs, reference, limbs; see "
        "robots/robot_file.py) and describe it.", epilog=epilog)
    robots_cmd.add_argument("--check", metavar="FILE", default=None,
                            help="a robot file to load and describe (exit 2 with one error "
                            "line naming the field if it is malformed)")
    scenario = sub.add_parser("scenario", help="inspect scenarios",
                              description="Inspect planning scenarios.", epilog=epilog)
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
    scen_sub.add_parser("generators", help="list the terrain generators and their options",
                        description="List the terrain generators a scenario's [terrain] "
                        "generator names, each with its options (terrain.options) and their "
                        "defaults.")



def _print_holds(terrain) -> None:
    """One line per hold: index, name, position, normal, friction."""
    for i, h in enumerate(terrain.holds):
        print(f"  hold {i} {h.name}: position {np.round(h.position, 3).tolist()}, normal "
              f"{np.round(h.normal, 3).tolist()}, friction {h.friction:.2f}")


def _toml(value: object) -> str:
    """A default value as a TOML literal (a tuple as an array, a bool in lower case)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, str):
        return json.dumps(value)
    return repr(value)


def _contact_words(geometry) -> str:
    """"fl_foot, point, sphere r = 0.020 m" / "left_sole_link, surface of 4 corners"."""
    if geometry.is_surface:
        return f"{geometry.frame}, surface of {len(geometry.points)} corners"
    if geometry.radius:
        return f"{geometry.frame}, point, sphere r = {geometry.radius:.3f} m"
    return f"{geometry.frame}, point"


def cmd_robots(args: argparse.Namespace) -> int:
    """``stanceplan robots``."""
    from robots import available, load

    names = [args.check] if args.check else available()
    for name in names:
        robot = load(name)
        limbs = ", ".join(f"{limb} ({_contact_words(robot.contact_geometry[limb])})"
                          for limb in robot.limbs)
        print(f"{robot.name}: {robot.spec.description}; {robot.n_joints} joints, "
              f"{robot.mass:.2f} kg; limbs: {limbs}")
    if args.check:
        robot = load(args.check)
        print(f"urdf: {robot.spec.urdf_path()}; reference posture: {_posture_words(robot)}; "
              f"collision pairs: {len(robot.collision_model.collisionPairs)}")
        srdf = robot.spec.srdf_path()
        if srdf is not None:
            foreign = _foreign_srdf_names(robot, srdf)
            if foreign:
                print(f"note: the SRDF names {len(foreign)} joints or links the URDF does not "
                      f"have ({', '.join(foreign[:8])}{' ...' if len(foreign) > 8 else ''}): "
                      "they are ignored (fine for an SRDF a robot's variants share; else "
                      "check that it is this robot's)")
    return 0


def _posture_words(robot) -> str:
    """"standing (SRDF), 2 joints set in the file, clipped into the limits at 1 joint (knee)"."""
    spec = robot.spec
    words = f"{spec.reference} (SRDF)" if spec.reference else "neutral (zeros)"
    if spec.reference_joints:
        n = len(spec.reference_joints)
        words += f", {n} joint{'s' if n != 1 else ''} set in the file"
    if robot.reference_clipped:
        n = len(robot.reference_clipped)
        words += (f", clipped into the limits at {n} joint{'s' if n != 1 else ''} "
                  f"({', '.join(robot.reference_clipped)})")
    return words


def _foreign_srdf_names(robot, srdf) -> list[str]:
    """Joint and link names the SRDF uses that the robot's model does not have."""
    import xml.etree.ElementTree as ET

    try:
        root = ET.parse(srdf).getroot()
    except (ET.ParseError, OSError):
        return []
    model = robot.model
    links = {f.name for f in model.frames}
    out: list[str] = []
    for state in root.iter("group_state"):
        for joint in state.iter("joint"):
            name = joint.get("name", "")
            if name and not model.existJointName(name) and name not in out:
                out.append(name)
    for pair in root.iter("disable_collisions"):
        for key in ("link1", "link2"):
            name = pair.get(key, "")
            if name and name not in links and name not in out:
                out.append(name)
    return out


def cmd_scenario(args: argparse.Namespace) -> int:
    """``stanceplan scenario show|list|generators``."""
    from robots import (
        GENERATORS,
        available_scenarios,
        find_start_configuration,
        generator_options,
        generator_summary,
        load_scenario,
        load_terrain,
    )
    from robots.exceptions import ScenarioError

    if args.scenario_command == "generators":
        for name in sorted(GENERATORS):
            print(f"{name}: {generator_summary(name)}")
            print("  options: " + ", ".join(f"{k} = {_toml(v)}"
                                            for k, v in generator_options(name).items()))
        return 0
    if args.scenario_command == "list":
        for name in available_scenarios():
            sc = load_scenario(name)
            print(f"{name}: {sc.description}")
        return 0
    try:
        sc = load_scenario(args.scenario)
    except ScenarioError as exn:
        # A bad start stance or goal (a hold's name mistyped, say): with --holds, the terrain's
        # holds are listed before the error, so that the right name can be picked.
        if args.holds and not (exn.field or "").startswith("terrain"):
            _print_holds(load_terrain(args.scenario))
        raise
    robot = sc.robot()
    print(f"scenario: {sc.name}" + (f" ({sc.source})" if sc.source else ""))
    if sc.description:
        print(f"  {sc.description}")
    print(f"robot: {robot.name} ({robot.mass:.2f} kg, limbs {', '.join(robot.limbs)})")
    print(f"terrain: {len(sc.terrain.holds)} holds, {len(sc.terrain.boxes)} obstacles")
    if args.holds:
        _print_holds(sc.terrain)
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
