"""Benchmark of the torque-limited equilibrium test (robots/torques.py) on a climbing wall.

Run ``python -m experiments.bench_torques [--out results/bench_torques] [--quick] [--seed S]
[--plan PLAN.json ...] [--time-limit S]``. On the scenario ``climber-wall-torques`` (the
climber with 6 N·m motors on the 80° ledge wall of ``climber-wall``) it measures:

1. **Time per configuration**: the stance's SOCP updated and solved from Python
   (:meth:`robots.torques.TorqueEquilibrium.solve`: Jacobians, gravity, ``solver.update``,
   ``solve()``, read-out) against the bare ``solver.solve()`` call on the same data, side by
   side at each configuration (target ratio ≤ 2). The same for TALOS on its two soles
   (``talos-walk``'s start stance: 8 corner contacts, 32 joints).
2. **Rejections**: configurations sampled on stance manifolds (near the configurations of a
   plan made *without* torque limits, in each of its stances; ``--quick``: near the start, in
   the start stance), kept when the planner's validity test without torques accepts them
   (joint limits, CM 1 cm inside the support region, collisions): the fraction of these
   CM-feasible configurations the torque limits reject, and the distribution of the torque
   they need (the smallest achievable largest |τ_j|, N·m). Plans given with ``--plan`` (or
   planned here, ``--time-limit`` s, seed ``--seed``, without and with torque limits) are
   checked the same way, configuration by configuration.

Planning success and time with and without torque limits (same seeds, one task at a time) is
the batch ``experiments/batches/torques.toml``. Writes ``summary.json``, ``timing.csv``,
``rejections.csv`` and ``report.md`` to the output folder.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from experiments.paper.table import markdown_table, write_csv

SCENARIO = "climber-wall-torques"
"""The benchmark's scenario."""
MARGIN = 0.01
"""Equilibrium margin (m) of the CM-feasibility filter (the planner's default)."""
SAMPLES_PER_STANCE = 80
"""Configurations drawn on each stance manifold (quick: 40)."""
TIMING_CONFIGURATIONS = 200
"""Configurations timed per robot (quick: 30)."""
TIMING_ROUNDS = 5
"""Times each configuration is timed (both calls, interleaved; quick: 2)."""


def _scenario_start(name: str, seed: int):
    from robots import find_start_configuration, load_scenario

    sc = load_scenario(name)
    q, _ = find_start_configuration(sc, seed=seed, margin=MARGIN)
    return sc, q


def _validity(sc, contacts: dict[str, int]):
    from planner.equilibrium_backends import make_backend
    from planner.validity import StanceValidity, ValidityStats
    from robots import CollisionChecker, StanceKinematics

    robot = sc.robot()
    kin = StanceKinematics(robot, sc.terrain, contacts)
    checker = CollisionChecker(robot, sc.terrain)
    return kin, StanceValidity(robot, sc.terrain, contacts, kin.equilibrium_stance(),
                               make_backend("test-sample"), checker, ValidityStats(), MARGIN)


def sample_configurations(sc, seeds: dict[tuple, list[np.ndarray]], per_stance: int,
                          rng: np.random.Generator) -> list[tuple[dict[str, int], np.ndarray]]:
    """CM-feasible configurations near the given ones: per stance (a key of ``seeds``, sorted
    (limb, hold) pairs), ``per_stance`` draws on its manifold near a random seed configuration,
    kept if the validity test without torques accepts them."""
    from robots import sample_on_manifold

    robot = sc.robot()
    out = []
    for key, qs in seeds.items():
        contacts = dict(key)
        kin, validity = _validity(sc, contacts)
        for _ in range(per_stance):
            x0 = robot.to_x(qs[int(rng.integers(len(qs)))])
            res = sample_on_manifold(kin, rng, x0, base_spread=0.03, rotation_spread=0.1,
                                     attempts=3)
            if res.success and validity(res.x):
                out.append((contacts, robot.to_q(res.x)))
    return out


def time_configurations(sc, contacts: dict[str, int], qs: list[np.ndarray],
                        rounds: int) -> dict[str, Any]:
    """Median µs per configuration of ``solve(q)`` and of the bare ``solver.solve()`` right
    after it (same data), interleaved."""
    from robots.torques import TorqueEquilibrium

    problem = TorqueEquilibrium(sc.robot(), sc.terrain, contacts)
    problem.solve(qs[0])  # builds the solver
    assert problem.solver is not None
    full, bare = [], []
    for _ in range(rounds):
        for q in qs:
            t0 = time.perf_counter()
            problem.solve(q)
            t1 = time.perf_counter()
            problem.solver.solve()
            t2 = time.perf_counter()
            full.append(t1 - t0)
            bare.append(t2 - t1)
    f, b = float(np.median(full)) * 1e6, float(np.median(bare)) * 1e6
    return {"robot": sc.robot().name, "scenario": sc.name, "points": problem.points,
            "joints": len(problem.limits.joints), "configurations": len(qs), "rounds": rounds,
            "python_us": round(f, 1), "bare_solve_us": round(b, 1), "ratio": round(f / b, 3)}


def _near(sc, q0: np.ndarray, contacts: dict[str, int], count: int,
          rng: np.random.Generator) -> list[np.ndarray]:
    """``count`` configurations on the stance manifold near q0 (timing inputs; any validity)."""
    from robots import StanceKinematics, sample_on_manifold

    robot = sc.robot()
    kin = StanceKinematics(robot, sc.terrain, contacts)
    out = [q0]
    while len(out) < count:
        res = sample_on_manifold(kin, rng, robot.to_x(q0), base_spread=0.02,
                                 rotation_spread=0.05, attempts=3)
        if res.success:
            out.append(robot.to_q(res.x))
    return out


def check_plan(plan, sc) -> dict[str, Any]:
    """Every configuration of a plan against the scenario robot's torque limits."""
    from experiments.cli.torque_cmds import plan_torques
    from robots.torques import joint_torque_limits

    steps, _ = plan_torques(plan, joint_torque_limits(sc.robot()))
    ratios = np.array([r for s in steps for r in s.ratios])
    return {"configurations": len(ratios), "over_limits": int(np.sum(ratios > 1.0)),
            "fraction_over": round(float(np.mean(ratios > 1.0)), 4),
            "largest_ratio": round(float(np.max(ratios)), 4),
            "torque_limits": bool(plan.torque_limits)}


def rejections(sc, configurations) -> dict[str, Any]:
    """Fraction of CM-feasible configurations over the limits, and the torque they need."""
    from robots.torques import TorqueEquilibrium, TorqueStatus

    problems: dict[tuple, TorqueEquilibrium] = {}
    ratios, statuses = [], []
    for contacts, q in configurations:
        key = tuple(sorted(contacts.items()))
        if key not in problems:
            problems[key] = TorqueEquilibrium(sc.robot(), sc.terrain, contacts)
        r = problems[key].solve(q)
        ratios.append(r.ratio)
        statuses.append(r.status)
    limit = max(next(iter(problems.values())).limits.values) if problems else float("nan")
    need = np.array(ratios) * limit
    pct = np.percentile(need, [10, 50, 90, 100]) if len(need) else [np.nan] * 4
    return {"stances": len(problems), "cm_feasible": len(ratios),
            "rejected": sum(s is TorqueStatus.INFEASIBLE for s in statuses),
            "no_equilibrium": sum(s is TorqueStatus.NO_EQUILIBRIUM for s in statuses),
            "fraction_rejected": round(float(np.mean([s is not TorqueStatus.OK
                                                      for s in statuses])), 4)
            if statuses else None,
            "limit_Nm": limit, "need_p10_Nm": round(float(pct[0]), 3),
            "need_p50_Nm": round(float(pct[1]), 3), "need_p90_Nm": round(float(pct[2]), 3),
            "need_max_Nm": round(float(pct[3]), 3)}


def report(out: Path, timing: list[dict], rej: dict, plans: list[dict],
           meta: dict[str, Any]) -> str:
    """report.md."""
    text = "\n".join([
        "# Torque-limited equilibrium: benchmark", "",
        f"Command: `{meta['command']}` ({meta['date']}; scenario `{SCENARIO}`, seed "
        f"{meta['seed']}{', quick' if meta['quick'] else ''}).", "",
        "## Time per configuration: update + solve from Python against the bare solve()", "",
        "Each configuration: `TorqueEquilibrium.solve(q)` (Jacobians and gravity with "
        "Pinocchio, `solver.update(A=..., b=...)`, `solve()`, read-out) then the bare "
        "`solver.solve()` on the same data, interleaved; medians (target ratio ≤ 2).", "",
        markdown_table(timing, ["robot", "points", "joints", "configurations", "rounds",
                                "python_us", "bare_solve_us", "ratio"]),
        "## CM-feasible configurations the torque limits reject", "",
        f"Configurations sampled on the stance manifolds ({meta['sampling']}), kept when the "
        "validity test without torques accepts them (joint limits, CM 1 cm inside the "
        "support region, collisions); `need` is the smallest achievable largest |τ_j| (N·m).",
        "", markdown_table([rej], ["stances", "cm_feasible", "rejected", "no_equilibrium",
                                   "fraction_rejected", "limit_Nm", "need_p10_Nm",
                                   "need_p50_Nm", "need_p90_Nm", "need_max_Nm"]),
        "## Plans, configuration by configuration", "",
        markdown_table(plans, ["plan", "torque_limits", "configurations", "over_limits",
                               "fraction_over", "largest_ratio"]) if plans else
        "(no plans in this run)\n", ""])
    (out / "report.md").write_text(text)
    return text


def main(argv: list[str] | None = None) -> int:
    """Entry point."""
    parser = argparse.ArgumentParser(prog="python -m experiments.bench_torques",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default="results/bench_torques", help="output folder")
    parser.add_argument("--quick", action="store_true",
                        help="few configurations, start stance only, no planning (seconds)")
    parser.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    parser.add_argument("--plan", action="append", default=[], metavar="PLAN.json",
                        help="plans of the scenario to check (default: plan it here, "
                        "without and with torque limits; none with --quick)")
    parser.add_argument("--time-limit", type=float, default=150.0,
                        help="search time limit (s) of the plans made here (default 150)")
    args = parser.parse_args(argv)
    from planner import Plan, PlannerSettings, plan_scenario

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(args.seed)
    n_time = 30 if args.quick else TIMING_CONFIGURATIONS
    rounds = 2 if args.quick else TIMING_ROUNDS
    sc, q0 = _scenario_start(SCENARIO, args.seed)
    timing = [time_configurations(sc, sc.start_stance,
                                  _near(sc, q0, sc.start_stance, n_time, rng), rounds)]
    if not args.quick:
        talos, tq = _scenario_start("talos-walk", args.seed)
        timing.append(time_configurations(talos, talos.start_stance,
                                          _near(talos, tq, talos.start_stance, n_time, rng),
                                          rounds))
    plans: list[tuple[str, Plan]] = [(p, Plan.load(p)) for p in args.plan]
    if not args.quick and not plans:
        for torque in (False, True):
            result = plan_scenario(sc, PlannerSettings(time_limit=args.time_limit,
                                                       seed=args.seed, torque_limits=torque))
            if result.plan is not None:
                name = f"plan_seed{args.seed}_{'torques' if torque else 'free'}.json"
                result.plan.save(out / name)
                plans.append((str(out / name), result.plan))
            print(f"planned with torque_limits={torque}: {result.message}", file=sys.stderr)
    seeds: dict[tuple, list[np.ndarray]] = {}
    free = [p for _, p in plans if not p.torque_limits]
    if args.quick or not free:
        seeds[tuple(sorted(sc.start_stance.items()))] = [q0]
        sampling = "the start stance, near the start configuration"
    else:
        for step in free[0].steps:
            key = tuple(sorted((c["limb"], c["hold"]) for c in free[0].stances[step.stance]))
            seeds.setdefault(key, []).extend(step.path)
        sampling = (f"the {len(seeds)} stances of a plan made without torque limits, near its "
                    "configurations")
    per = 40 if args.quick else SAMPLES_PER_STANCE
    rej = rejections(sc, sample_configurations(sc, seeds, per, rng))
    plan_rows = [{"plan": Path(p).name, **check_plan(plan, sc)} for p, plan in plans]
    given = list(argv) if argv is not None else sys.argv[1:]
    meta = {"command": " ".join(["python -m experiments.bench_torques", *given]),
            "date": time.strftime("%Y-%m-%d"), "seed": args.seed, "quick": args.quick,
            "sampling": sampling, "samples_per_stance": per}
    write_csv(out / "timing.csv", timing)
    write_csv(out / "rejections.csv", [rej])
    (out / "summary.json").write_text(json.dumps({"settings": meta, "timing": timing,
                                                  "rejections": rej, "plans": plan_rows},
                                                 indent=1))
    print(report(out, timing, rej, plan_rows, meta))
    return 0


if __name__ == "__main__":
    sys.exit(main())
