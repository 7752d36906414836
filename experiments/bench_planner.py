"""Planning benchmark: scenarios × seeds × equilibrium backends, every plan verified.

``python -m experiments.bench_planner [--out DIR] [--quick] [--seeds N] [--time-limit S]``
plans each scenario from N seeds with each backend (TEST-SAMPLE, one SOCP per query,
PROJECT, support polygon, linearised 6-sided), re-checks every found plan with
:func:`planner.verify_plan`, and reports per (scenario, backend): success rate, stance
changes, planning time, time in the equilibrium test and in whole validity checks, the
fraction of CM queries that needed an SOCP, and how many plans fail verification. The same
seeds are used for every backend, in one run.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from experiments.batch.task import Task, run_task
from experiments.paper.table import markdown_table, write_csv
from planner import PlannerSettings, StancePlanner
from robots import find_start_configuration, load_scenario

SCENARIOS = ("climber-wall", "hyq-slope", "talos-wall-lean")
BACKENDS = ("test-sample", "socp", "project", "polygon", "linear")


def run_one(name: str, backend: str, seed: int, time_limit: float, out: Path,
            guided: bool = True) -> dict[str, Any]:
    """Plan once in this process (the batch runner's task, :func:`experiments.batch.run_task`);
    the row of the table."""
    scenario = load_scenario(name)
    task = Task(scenario=name, scenario_data=scenario.source_data(), seed=seed,
                equilibrium=backend, planner="KPIECE1", time_limit=time_limit,
                settings={"guided": guided})
    r = run_task(task.to_dict())
    if r["status"] == "error":
        raise RuntimeError(f"{name} {backend} seed {seed}: {r['message']}\n{r['error']}")
    row: dict[str, Any] = {
        "scenario": name, "backend": backend, "guided": guided, "seed": seed,
        "found": r["status"] == "found", "transitions_tried": r["transitions_tried"],
        "time_s": r["time_s"], "stance_changes": r.get("stance_changes"),
        "validity_checks": r["validity_checks"], "validity_time_s": r["validity_time_s"],
        "equilibrium_time_s": r["equilibrium_time_s"], "cm_queries": r["cm_queries"],
        "socps": r["socps"], "socp_fraction": r["socps_per_query"], "message": r["message"]}
    if r["plan_json"] is not None:
        path = out / f"{name}_{backend}{'' if guided else '_random'}_{seed}.json"
        path.write_text(r["plan_json"])
        row.update(verified=r["verified"], not_in_equilibrium=r["not_in_equilibrium"],
                   collisions=r["collisions"], configurations=r["configurations"],
                   plan=str(path))
    return row


def validity_replay(name: str, count: int, seed: int = 0) -> list[dict[str, Any]]:
    """Whole validity checks vs their equilibrium part, TEST-SAMPLE against one SOCP per query,
    on the same ``count`` random configurations of the start stance's manifold."""
    import numpy as np

    from robots import StanceKinematics, sample_on_manifold

    scenario = load_scenario(name)
    robot = scenario.robot()
    q0, _ = find_start_configuration(scenario, seed=seed)
    kin = StanceKinematics(robot, scenario.terrain, scenario.start_stance)
    rng = np.random.default_rng(seed)
    qs: list[np.ndarray] = []
    while len(qs) < count:
        res = sample_on_manifold(kin, rng, robot.to_x(q0), base_spread=0.05,
                                 rotation_spread=0.15, attempts=1)
        if res.success:
            qs.append(robot.to_q(res.x))
    rows = []
    for backend in ("test-sample", "socp"):
        planner = StancePlanner(scenario, PlannerSettings(equilibrium=backend))
        validity = planner.validity(scenario.start_stance)
        t0 = time.perf_counter()
        valid = sum(validity.valid_q(q) for q in qs)
        elapsed = time.perf_counter() - t0
        eq = planner.backend.stats
        rows.append({"scenario": name, "backend": backend, "checks": len(qs), "valid": valid,
                     "validity_us_per_check": 1e6 * elapsed / len(qs),
                     "equilibrium_us_per_query": 1e6 * eq.time / max(1, eq.queries),
                     "socps": eq.socps})
    return rows


def summarise(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """One row per (scenario, backend)."""
    out = []
    keys = sorted({(r["scenario"], r["backend"]) for r in rows},  # one guided setting per run
                  key=lambda k: (SCENARIOS.index(k[0]) if k[0] in SCENARIOS else 99,
                                 BACKENDS.index(k[1])))
    for scen, backend in keys:
        rs = [r for r in rows if r["scenario"] == scen and r["backend"] == backend]
        found = [r for r in rs if r["found"]]
        out.append({
            "scenario": scen, "backend": backend, "runs": len(rs),
            "success_rate": len(found) / len(rs),
            "median_time_s": statistics.median(r["time_s"] for r in found) if found else None,
            "median_stance_changes": statistics.median(r["stance_changes"] for r in found)
            if found else None,
            "equilibrium_us_per_query": 1e6 * sum(r["equilibrium_time_s"] for r in rs)
            / max(1, sum(r["cm_queries"] for r in rs)),
            "socp_fraction": sum(r["socps"] for r in rs) / max(1, sum(r["cm_queries"] for r in rs)),
            "plans_failing_verify": sum(1 for r in found if not r.get("verified")),
            "postures_not_in_equilibrium": sum(r.get("not_in_equilibrium", 0) for r in found),
        })
    return out


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; writes planning.csv, planning_summary.csv/.md."""
    parser = argparse.ArgumentParser(prog="python -m experiments.bench_planner")
    parser.add_argument("--out", default="results/bench_planner")
    parser.add_argument("--quick", action="store_true", help="one seed, climber-wall, short")
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--time-limit", type=float, default=120.0)
    parser.add_argument("--scenarios", nargs="*", default=list(SCENARIOS))
    parser.add_argument("--backends", nargs="*", default=list(BACKENDS))
    parser.add_argument("--replay", type=int, default=0, metavar="N",
                        help="only time N validity checks, TEST-SAMPLE against one SOCP per "
                        "query, on each scenario's start stance")
    parser.add_argument("--no-guided", action="store_true",
                        help="sample transitions at random (to measure what guidance gives)")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.replay:
        replay = [r for name in args.scenarios for r in validity_replay(name, args.replay)]
        write_csv(out / "validity_replay.csv", replay)
        for r in replay:
            print(r)
        return 0
    seeds = range(1, 2) if args.quick else range(1, args.seeds + 1)
    scenarios = ["climber-wall"] if args.quick else args.scenarios
    backends = ["test-sample", "polygon"] if args.quick else args.backends
    limit = 30.0 if args.quick else args.time_limit
    rows = []
    total = len(scenarios) * len(backends) * len(seeds)
    for scen in scenarios:
        for seed in seeds:
            for backend in backends:
                row = run_one(scen, backend, seed, limit, out, guided=not args.no_guided)
                rows.append(row)
                print(f"[{len(rows)}/{total}] {scen} {backend} seed {seed}: "
                      f"{'found' if row['found'] else 'none'} in {row['time_s']:.1f} s, "
                      f"{row['stance_changes']} changes, verified {row.get('verified')}",
                      file=sys.stderr, flush=True)
                write_csv(out / "planning.csv", rows)
    summary = summarise(rows)
    write_csv(out / "planning_summary.csv", summary)
    text = markdown_table(summary, list(summary[0]) if summary else [])
    (out / "planning_summary.md").write_text(text)
    (out / "planning.json").write_text(json.dumps(rows, indent=1, default=str))
    print(text, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
