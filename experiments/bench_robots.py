"""Benchmark of the robots' stance kinematics (per robot, in one run).

``python -m experiments.bench_robots [--out DIR] [--quick] [--seed S]`` measures, for each
robot: time per CM evaluation, per closure residual + Jacobian, per projection onto a 3- and
a 4-contact stance manifold, the projection's success rate from random starts, and the rate at
which random manifold samples have their CM inside the stance's support region (TEST-SAMPLE).
Stances: the shipped scenarios' start stances (climber-wall, hyq-slope, talos-wall-lean, with
one contact dropped for the 3-contact case) and flat ground for anymal and solo12.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from equilibrium import TestSampleCache
from experiments.paper.table import markdown_table, write_csv
from robots import (
    StanceKinematics,
    find_start_configuration,
    flat_ground,
    load,
    load_scenario,
    project_to_manifold,
)


def _stances(name: str):
    """(terrain, contacts with 4 (or 3) limbs, a configuration on that stance)."""
    scenario = {"climber": "climber-wall", "hyq": "hyq-slope", "talos": "talos-wall-lean"}
    robot = load(name)
    if name in scenario:
        sc = load_scenario(scenario[name])
        q, _ = find_start_configuration(sc)
        return robot, sc.terrain, dict(sc.start_stance), q
    terrain = flat_ground(0, spacing=0.05)
    q = robot.q_ref.copy()
    q[2] -= min(p[2] for p in robot.limb_positions(q).values())
    H = np.array([h.position for h in terrain.holds])
    pos = robot.limb_positions(q)
    contacts = {limb: int(np.argmin(np.linalg.norm(H - pos[limb], axis=1))) for limb in pos}
    kin = StanceKinematics(robot, terrain, contacts)
    q = robot.to_q(project_to_manifold(kin, robot.to_x(q)).x)
    return robot, terrain, contacts, q


def _time(fn, n: int) -> float:
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e6


def bench_robot(name: str, samples: int, seed: int) -> dict[str, Any]:
    """One row of the table."""
    robot, terrain, contacts, q = _stances(name)
    rng = np.random.default_rng(seed)
    row: dict[str, Any] = {"robot": name, "mass_kg": robot.mass, "joints": robot.n_joints}
    row["com_us"] = _time(lambda: robot.com(q), 200)
    x = robot.to_x(q)
    limbs = sorted(contacts)
    for n in (4, 3):
        if len(limbs) < n:
            row[f"proj{n}_success"] = None
            continue
        kin = StanceKinematics(robot, terrain, {limb: contacts[limb] for limb in limbs[:n]})
        if n == 4 or "residual_jacobian_us" not in row:
            row["residual_jacobian_us"] = _time(lambda kin=kin: (kin.residual(x),
                                                                  kin.jacobian(x)), 200)
        ok, times, its = 0, [], []
        for _ in range(samples):
            x0 = x.copy()
            x0[:3] += rng.normal(0, 0.05, 3)
            x0[3:6] += rng.normal(0, 0.1, 3)
            x0[6:] = np.clip(x0[6:] + rng.normal(0, 0.3, robot.n_joints), robot.lower,
                             robot.upper)
            t0 = time.perf_counter()
            res = project_to_manifold(kin, x0)
            times.append(time.perf_counter() - t0)
            ok += res.success
            its.append(res.iterations)
        row[f"proj{n}_ms"] = statistics.median(times) * 1e3
        row[f"proj{n}_success"] = ok / samples
        row[f"proj{n}_iterations"] = float(np.mean(its))
        # Random manifold samples: how many have their CM in the support region?
        cache = TestSampleCache(kin.equilibrium_stance())
        inside = total = 0
        for _ in range(samples):
            x0 = x.copy()
            x0[:3] += rng.normal(0, 0.1, 3)
            x0[3:6] += rng.normal(0, 0.2, 3)
            x0[6:] = rng.uniform(robot.lower, robot.upper)
            res = project_to_manifold(kin, x0)
            if res.success:
                total += 1
                inside += cache.contains(kin.com(res.x)[:2])
        row[f"samples{n}_cm_in_region"] = inside / total if total else None
        row[f"samples{n}_projected"] = total / samples
    return row


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; writes robots.csv, robots.json and robots.md."""
    parser = argparse.ArgumentParser(prog="python -m experiments.bench_robots")
    parser.add_argument("--out", default="results/bench")
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    names = ["climber", "solo12"] if args.quick else ["climber", "hyq", "anymal", "solo12",
                                                      "talos"]
    samples = 10 if args.quick else 100
    rows = []
    for i, name in enumerate(names, 1):
        print(f"[{i}/{len(names)}] {name}", file=sys.stderr, flush=True)
        rows.append(bench_robot(name, samples, args.seed))
    write_csv(out / "robots.csv", rows)
    (out / "robots.json").write_text(json.dumps(rows, indent=1))
    cols = ["robot", "com_us", "residual_jacobian_us", "proj4_ms", "proj4_success",
            "proj3_ms", "proj3_success", "samples4_cm_in_region", "samples3_cm_in_region"]
    text = markdown_table(rows, cols)
    (out / "robots.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
