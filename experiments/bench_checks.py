"""Benchmark of the planner's collision checks: convex hulls against exact meshes, side by side.

``python -m experiments.bench_checks [--out DIR] [--quick] [--seed S] [--samples N]
[--plans SCENARIO=DIR ...] [--replay N]`` replays, per shipped scenario, configurations of
its start stance (the start configuration and ``N`` perturbations of it projected back onto
the stance manifold) and, with
``--plans``, every configuration of the plan files there (each with its own stance), through
two :class:`robots.CollisionChecker` s — the planner's (``simplified``: convex hulls,
:mod:`robots.simplified_geometry`) and one on the exact meshes — alternating per configuration
so that both see the same machine load, and through the planner's whole validity check
(:class:`planner.validity.StanceValidity` of a default :class:`planner.StancePlanner`: joint
limits, the CM against the support region with the default margin, collisions on the hulls;
``validity_us``, and ``invalid`` the configurations it rejects; ``validity_alone_us``: the
same checks in a pass of their own, as the planner runs them, with no exact-mesh check in
between to evict the caches). It reports the median time per
check of each, the checkers' ratio, and how their verdicts compare: ``unsafe`` counts
configurations the hulls accept and the meshes reject (must be 0: hulls contain meshes),
``hull_only`` the configurations only the hulls reject (the price of the simplification; 0
since a hull hit is confirmed on the exact geometries).

``--replay N`` runs only the planner's validity check over the plans (a warm-up pass, then
N passes) for an instruction count that the machine's load does not change::

    valgrind --tool=callgrind python -m experiments.bench_checks --replay 3 --plans S=DIR
    valgrind --tool=callgrind python -m experiments.bench_checks --replay 0 --plans S=DIR

(the difference of the two totals over 3 × the configurations: instructions per check).
"""

from __future__ import annotations

import argparse
import copy
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from experiments.paper.table import markdown_table, write_csv
from planner import PlannerError
from robots import (
    CollisionChecker,
    StanceKinematics,
    find_start_configuration,
    load_scenario,
    project_to_manifold,
)
from robots.collision import stance_features
from robots.scenario import available_scenarios

QUICK_SCENARIOS = ("climber-wall", "talos-walk")


def _start_stance_configurations(name: str, samples: int, seed: int):
    """(scenario, [(q, active features)]) on the start stance: the start and projected
    perturbations."""
    sc = load_scenario(name)
    robot = sc.robot()
    q0, _ = find_start_configuration(sc, seed=seed)
    kin = StanceKinematics(robot, sc.terrain, sc.start_stance)
    rng = np.random.default_rng(seed)
    x0 = robot.to_x(q0)
    features = stance_features(sc.terrain, sc.start_stance)
    contacts = dict(sc.start_stance)
    out = [(q0, features, contacts)]
    for _ in range(samples):
        x = x0.copy()
        x[:3] += rng.normal(0.0, 0.05, 3)
        x[3:6] += rng.normal(0.0, 0.1, 3)
        x[6:] = np.clip(x[6:] + rng.normal(0.0, 0.3, robot.n_joints), robot.lower,
                        robot.upper)
        res = project_to_manifold(kin, x)
        if res.success:
            out.append((robot.to_q(res.x), features, contacts))
    return sc, out


def _plan_configurations(folder: Path, terrain) -> list[tuple[np.ndarray, dict, dict]]:
    """Every configuration of the plan files in ``folder``, with its active features: the
    step's stance, and a limb free in it at the hold it stood on in the step before (lift-off)
    and the one it stands on in the step after (touch-down), as the planner checked them."""
    from planner.plan import Plan

    items: list[tuple[np.ndarray, dict, dict]] = []
    holds = np.array([h.position for h in terrain.holds])
    for path in sorted(folder.glob("*.json")):
        plan = Plan.load(path)
        theirs = np.array([h["position"] for h in plan.holds])
        if theirs.shape != holds.shape or not np.allclose(theirs, holds):
            raise ValueError(f"{path}: made on other holds than the scenario's")
        stances = [{c["limb"]: c["hold"] for c in plan.stances[step.stance]}
                   for step in plan.steps]
        for k, step in enumerate(plan.steps):
            features = stance_features(terrain, stances[k])
            for other in (stances[k - 1] if k else {}, stances[k + 1]
                          if k + 1 < len(stances) else {}):
                for limb, hold in other.items():
                    if limb not in stances[k]:
                        features.setdefault(limb, []).append(terrain.hold(hold))
            items += [(np.asarray(q, dtype=float), features, stances[k]) for q in step.path]
    return items


def _validity_checks(sc, items) -> list:
    """The planner's whole validity check for each of ``items`` [(q, active features,
    stance)]: a default :class:`planner.StancePlanner`'s (test-sample, the default margin),
    with the item's features (a swinging limb's too, as the planner checked them)."""
    from planner import StancePlanner

    planner = StancePlanner(sc)
    out = []
    for _, features, contacts in items:
        v = copy.copy(planner.validity(contacts))
        v.features = features
        out.append(v)
    return out


class _BadPlans(ValueError):
    """A ``--plans`` argument that names no folder of readable plans (its message is the
    ``error:`` line)."""


def _plans(spec: str):
    """(scenario name, scenario, configurations) of a ``--plans SCENARIO=DIR`` argument."""
    name, _, folder = spec.partition("=")
    if not folder or not Path(folder).is_dir():
        raise _BadPlans(f"--plans {spec!r}: expected SCENARIO=DIR with DIR a folder")
    sc = load_scenario(name)
    try:
        items = _plan_configurations(Path(folder), sc.terrain)
    except (ValueError, PlannerError) as exn:
        raise _BadPlans(f"--plans {spec}: {exn}") from None
    return name, sc, items


def bench_configurations(label: str, sc, items) -> dict[str, Any]:
    """One row: both checkers and the planner's whole validity check over ``items``
    [(q, active features, stance)], alternating per configuration."""
    robot = sc.robot()
    hulls = CollisionChecker(robot, sc.terrain)
    exact = CollisionChecker(robot, sc.terrain, simplified=False)
    validity = _validity_checks(sc, items)
    for (q, f, _), v in zip(items, validity, strict=True):  # warm-up (allocations, caches)
        hulls.in_collision(q, f)
        exact.in_collision(q, f)
        v.valid_q(q)
    t_hull, t_exact, t_valid = [], [], []
    unsafe = hull_only = exact_rejects = invalid = 0
    for (q, f, _), v in zip(items, validity, strict=True):
        t0 = time.perf_counter()
        a = hulls.in_collision(q, f)
        t1 = time.perf_counter()
        b = exact.in_collision(q, f)
        t2 = time.perf_counter()
        valid = v.valid_q(q)
        t3 = time.perf_counter()
        t_hull.append(t1 - t0)
        t_exact.append(t2 - t1)
        t_valid.append(t3 - t2)
        exact_rejects += b
        unsafe += b and not a
        hull_only += a and not b
        invalid += not valid
    t_alone = []
    for (q, _, _), v in zip(items, validity, strict=True):
        t0 = time.perf_counter()
        v.valid_q(q)
        t_alone.append(time.perf_counter() - t0)
    hull_us = statistics.median(t_hull) * 1e6
    exact_us = statistics.median(t_exact) * 1e6
    return {"scenario": label, "robot": robot.name, "checks": len(items),
            "hull_us": hull_us, "exact_us": exact_us, "speedup": exact_us / hull_us,
            "validity_us": statistics.median(t_valid) * 1e6,
            "validity_alone_us": statistics.median(t_alone) * 1e6, "invalid": invalid,
            "exact_rejects": exact_rejects, "hull_only": hull_only, "unsafe": unsafe}


def _replay(plans: list[str], passes: int) -> int:
    """``--replay N``: the planner's whole validity check over the plans' configurations, a
    warm-up pass and N more (callgrind counts instructions, whatever the machine's load)."""
    if passes < 0 or not plans:
        print("error: --replay needs N ≥ 0 and at least one --plans SCENARIO=DIR",
              file=sys.stderr)
        return 2
    for spec in plans:
        try:
            name, sc, items = _plans(spec)
        except _BadPlans as exn:
            print(f"error: {exn}", file=sys.stderr)
            return 2
        checks = [(q, v) for (q, _, _), v in zip(items, _validity_checks(sc, items),
                                                  strict=True)]
        valid = sum(v.valid_q(q) for q, v in checks)
        for _ in range(passes):
            for q, v in checks:
                v.valid_q(q)
        print(f"{name}: {len(checks)} configurations ({valid} valid), {passes} passes after "
              "the warm-up", flush=True)
    return 0


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; writes checks.csv, checks.json and checks.md."""
    parser = argparse.ArgumentParser(prog="python -m experiments.bench_checks")
    parser.add_argument("--out", default="results/bench_checks")
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--samples", type=int, default=None,
                        help="perturbed start-stance configurations per scenario "
                             "(default 300; 30 with --quick)")
    parser.add_argument("--plans", action="append", default=[], metavar="SCENARIO=DIR",
                        help="replay the plan files in DIR, made for SCENARIO (repeatable)")
    parser.add_argument("--replay", type=int, default=None, metavar="N",
                        help="only the planner's validity check: one warm-up pass, then N "
                             "passes over the plans' configurations, nothing timed or written "
                             "(for an instruction count: run under callgrind with N and with "
                             "0, and divide the difference by N × checks)")
    args = parser.parse_args(argv)
    if args.replay is not None:
        return _replay(args.plans, args.replay)
    samples = args.samples if args.samples is not None else (30 if args.quick else 300)
    if samples < 0:
        print("error: --samples must be ≥ 0", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    names = list(QUICK_SCENARIOS) if args.quick else available_scenarios()
    rows = []
    for i, name in enumerate(names, 1):
        print(f"[{i}/{len(names)}] {name}: start stance", file=sys.stderr, flush=True)
        sc, items = _start_stance_configurations(name, samples, args.seed)
        rows.append(bench_configurations(f"{name} (start stance)", sc, items))
    for spec in args.plans:
        try:
            name, sc, items = _plans(spec)
        except _BadPlans as exn:
            print(f"error: {exn}", file=sys.stderr)
            return 2
        print(f"{spec.partition('=')[2]}: {len(items)} configurations of {name}",
              file=sys.stderr, flush=True)
        rows.append(bench_configurations(f"{name} (plans)", sc, items))
    write_csv(out / "checks.csv", rows)
    (out / "checks.json").write_text(json.dumps(rows, indent=1))
    cols = ["scenario", "robot", "checks", "hull_us", "exact_us", "speedup", "validity_us",
            "validity_alone_us", "invalid", "exact_rejects", "hull_only", "unsafe"]
    text = markdown_table(rows, cols)
    (out / "checks.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
