"""Benchmark of certified equilibrium margins (TEST-SAMPLE with a disc, and margin bounds).

Run ``python -m experiments.bench_margin [--out results/bench_margin] [--queries 10000]
[--quick] [--seed S]``. On each stance of ``experiments/stances/`` (the shared benchmark
stances) it draws uniform random CM positions in a box around the support region and
measures, in one run:

1. Time per query of ``contains(y, margin=r)`` (r = 1 cm) against plain ``contains(y)``, side
   by side on fresh caches of the same stance (SOCPs included: "cold"), then again on the
   same, now refined, caches ("warm": lookups only), with their ratio (target ≤ 2). The two
   caches take the same queries in the same order, alternating every 200 queries.
2. Misclassifications of the margin answers against an independent check: a fine PROJECT
   region computed apart (its own solver; inner polygon eroded exactly: disc inside; outer
   polygon: disc not inside), and, for the "yes" answers nearest the boundary, SOCP (8) at
   the centre and at points of the disc's rim (target: zero unsafe answers).
3. For ``margin(y, accuracy)`` on a subsample: the fraction of queries whose bounds contain
   the true signed distance (target: all), the true distance being bracketed by a second
   formulation (the paper's A1, A2, t, B, u of eq. 6, built here with Clarabel directly):
   support-function SOCPs h(a) in many directions give an upper bound min_a (h(a) − aᵀy),
   the polygon of their extremal points a lower bound.

Writes ``summary.json``, ``timing.csv``, ``classification.csv``, ``bounds.csv`` and
``report.md`` to the output folder.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from equilibrium import (
    FeasibilitySolver,
    RegionStatus,
    Stance,
    TestSampleCache,
    convex_hull,
    default_box_half_width,
    project,
)
from equilibrium.margins import signed_distance
from experiments.bench_equilibrium import sampling_box
from experiments.independent_formulation import PaperSupport
from experiments.paper.table import markdown_table, write_csv

STANCE_DIR = Path(__file__).resolve().parent / "stances"
MARGIN = 0.01
"""The margin r of the benchmark (m)."""
RIM_POINTS = 32
"""Points of a disc's rim checked with SOCP (8) for a "yes" answer."""
SOCP_CHECKS = 200
""""Yes" answers (those nearest the boundary) checked with SOCPs per stance (quick: 20)."""
DIRECTIONS = 512
"""Support-function directions of the independent distance (quick: 96)."""
BOUND_QUERIES = 300
"""Queries of ``margin(y, accuracy)`` per stance (quick: 30)."""
REPEATS = 7
"""Side-by-side timing repeats (fresh caches each); the median is reported (quick: 1). The
timing is a small part of the run: more repeats cost little and steady the medians on a
shared machine."""
FINE_EPS = 1e-8
"""Area gap (m²) of the independent fine PROJECT region (quick: 1e-6), × L² below 1 m."""


def log(message: str) -> None:
    """Progress on standard error."""
    print(message, file=sys.stderr, flush=True)


def independent_brackets(stance: Stance, points: np.ndarray, directions: int) -> np.ndarray:
    """k×2 array of (lower, upper) bounds on the signed distance of each point, from
    ``directions`` support-function SOCPs of the second formulation
    (:class:`experiments.independent_formulation.PaperSupport`)."""
    oracle = PaperSupport(stance, default_box_half_width(stance))
    dirs, ext = [], []
    for k in range(directions):
        a = np.array([math.cos(2 * math.pi * k / directions),
                      math.sin(2 * math.pi * k / directions)])
        v = oracle.extremal(a)
        if v is not None and not np.isnan(v).any():  # skip empty and stalled directions
            dirs.append(a)
            ext.append(v)
    A, V = np.array(dirs), np.array(ext)
    h = np.einsum("ij,ij->i", A, V)
    gaps = h[None, :] - points @ A.T  # h(a) − aᵀy
    hmin = gaps.min(axis=1)
    upper = np.where(hmin >= 0.0, hmin, -(-gaps).max(axis=1))
    hull = convex_hull(V)
    lower = np.array([signed_distance(hull, *p) for p in points])
    return np.column_stack([lower, upper])


# ---------------------------------------------------------------------- measurements
def _side_by_side(plain_fn, margin_fn, pts: list[list[float]],
                  chunk: int = 200) -> tuple[np.ndarray, float, float]:
    """Both caches answer the same queries in the same order, alternating every ``chunk``
    queries, so that a burst of load from other processes falls on both alike; returns the
    margin answers and each one's total time (s)."""
    answers: list[bool] = []
    t_plain = t_margin = 0.0
    for lo in range(0, len(pts), chunk):
        part = pts[lo:lo + chunk]
        start = time.perf_counter()
        for p in part:
            plain_fn(p)
        middle = time.perf_counter()
        answers.extend(margin_fn(p) for p in part)
        t_plain += middle - start
        t_margin += time.perf_counter() - middle
    return np.array(answers, dtype=bool), t_plain, t_margin


def bench_timing(stance: Stance, pts: np.ndarray, repeats: int) -> tuple[dict[str, Any],
                                                                         TestSampleCache,
                                                                         np.ndarray]:
    """Plain and margin queries side by side: cold (fresh caches) and warm (same caches)."""
    plist = pts.tolist()
    cold_plain, cold_margin, warm_plain, warm_margin = [], [], [], []
    for _ in range(repeats):
        plain, margin = TestSampleCache(stance), TestSampleCache(stance)

        def with_margin(p, c=margin):
            return c.contains(p, margin=MARGIN)

        answers, t_plain, t_margin = _side_by_side(plain.contains, with_margin, plist)
        _, w_plain, w_margin = _side_by_side(plain.contains, with_margin, plist)
        cold_plain.append(t_plain)
        cold_margin.append(t_margin)
        warm_plain.append(w_plain)
        warm_margin.append(w_margin)
    k = len(plist)
    row = {"queries": k,
           "plain_cold_us": 1e6 * statistics.median(cold_plain) / k,
           "margin_cold_us": 1e6 * statistics.median(cold_margin) / k,
           "plain_warm_us": 1e6 * statistics.median(warm_plain) / k,
           "margin_warm_us": 1e6 * statistics.median(warm_margin) / k,
           "plain_socps": plain.socps, "margin_socps": margin.socps,
           "margin_updates": margin.updates, "margin_declared": margin.declared}
    row["ratio_cold"] = row["margin_cold_us"] / row["plain_cold_us"]
    row["ratio_warm"] = row["margin_warm_us"] / row["plain_warm_us"]
    return row, margin, answers


def bench_classification(stance: Stance, pts: np.ndarray, answers: np.ndarray,
                         socp_checks: int, fine_eps: float = FINE_EPS) -> dict[str, Any]:
    """Margin answers against a fine PROJECT region and, near the boundary, SOCP (8)."""
    fine = project(stance, fine_eps * min(1.0, stance.length_scale ** 2))
    if len(fine.inner) >= 3:
        d_in = np.array([signed_distance(fine.inner, *p) for p in pts])
        d_out = np.array([signed_distance(fine.outer, *p) for p in pts])
    else:  # no interior: no disc fits
        d_in = np.full(len(pts), -math.inf)
        d_out = np.full(len(pts), -math.inf)
    truth_yes = d_in >= MARGIN
    truth_no = d_out < MARGIN
    row: dict[str, Any] = {
        "queries": len(pts), "answered_yes": int(answers.sum()),
        "unsafe": int((answers & truth_no).sum()),
        "missed": int((~answers & truth_yes).sum()),
        "undecided_by_fine_region": int((~truth_yes & ~truth_no).sum()),
    }
    # The "yes" answers nearest the boundary: the centre and the rim by SOCP (8).
    yes = np.flatnonzero(answers)
    order = yes[np.argsort(d_in[yes])][:socp_checks]
    solver = FeasibilitySolver(stance)
    angles = 2 * math.pi * np.arange(RIM_POINTS) / RIM_POINTS
    rim = MARGIN * (1 - 1e-6)
    unsafe_socp = 0
    for i in order:
        y = pts[i]
        checks = [y, *np.column_stack([y[0] + rim * np.cos(angles),
                                       y[1] + rim * np.sin(angles)])]
        if not all(solver.feasible(q) for q in checks):
            unsafe_socp += 1
    row["socp_checked"] = len(order)
    row["socp_unsafe"] = unsafe_socp
    row["misclassified"] = row["unsafe"] + row["missed"] + unsafe_socp
    return row


def bench_bounds(stance: Stance, cache: TestSampleCache, pts: np.ndarray,
                 directions: int) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """margin(y) bounds against the independent bracket."""
    start = time.perf_counter()
    socps = cache.socps
    bounds = [cache.margin(p) for p in pts]
    elapsed = time.perf_counter() - start
    ind = independent_brackets(stance, pts, directions)
    tol = 1e-7 * stance.length_scale
    rows = []
    ok = 0
    for p, b, (lo, hi) in zip(pts, bounds, ind, strict=True):
        contains = b.lower <= hi + tol and lo - tol <= b.upper
        ok += contains
        rows.append({"x": float(p[0]), "y": float(p[1]), "lower": b.lower, "upper": b.upper,
                     "converged": b.converged, "independent_lower": float(lo),
                     "independent_upper": float(hi), "bracketed": bool(contains)})
    finite = [r for r in rows if math.isfinite(r["lower"])]
    widths = [r["upper"] - r["lower"] for r in finite]
    ind_widths = [r["independent_upper"] - r["independent_lower"] for r in finite]
    summary = {"queries": len(pts), "bracketed": ok, "fraction": ok / len(pts),
               "converged": sum(b.converged for b in bounds),
               "median_width_m": statistics.median(widths) if widths else 0.0,
               "median_independent_width_m": statistics.median(ind_widths) if ind_widths
               else 0.0,
               "us_per_query": 1e6 * elapsed / len(pts), "socps": cache.socps - socps}
    return summary, rows


# ---------------------------------------------------------------------- report
def report(out: Path, stances: dict[str, dict[str, Any]], args: dict[str, Any]) -> str:
    """Markdown summary of the run."""
    timing = [{"stance": n, **s["timing"]} for n, s in stances.items()]
    cls = [{"stance": n, **s["classification"]} for n, s in stances.items()]
    bnd = [{"stance": n, **s["bounds"]} for n, s in stances.items()]
    worst_cold = max((r["ratio_cold"] for r in timing), default=math.nan)
    worst_warm = max((r["ratio_warm"] for r in timing), default=math.nan)
    mis = sum(r["misclassified"] for r in cls)
    frac = min((r["fraction"] for r in bnd), default=math.nan)
    lines = [
        "# Certified margins benchmark", "",
        f"Command: `python -m experiments.bench_margin --queries {args['queries']} --seed "
        f"{args['seed']}{' --quick' if args['quick'] else ''}`; r = {MARGIN:g} m; uniform "
        "queries in a box around each region (the equilibrium benchmark's box).", "",
        "## Time per query: contains(y, margin=r) against contains(y), side by side", "",
        "Cold: fresh caches (SOCPs included); warm: the same queries again on the refined "
        "caches; the two caches alternate every 200 queries. Medians of "
        f"{args['repeats']} runs. Target: ratio ≤ 2.", "",
        markdown_table(timing, ["stance", "queries", "plain_cold_us", "margin_cold_us",
                                "ratio_cold", "plain_warm_us", "margin_warm_us",
                                "ratio_warm", "plain_socps", "margin_socps"]),
        f"Largest ratio: cold {worst_cold:.2f}, warm {worst_warm:.2f} "
        f"({'meets' if max(worst_cold, worst_warm) <= 2 else 'misses'} the target ≤ 2).", "",
        "## Misclassifications of the margin answers", "",
        "unsafe: answered yes, but the disc leaves the fine PROJECT outer polygon; missed: "
        "answered no, but the disc is inside the fine inner polygon; socp_unsafe: among the "
        "yes answers nearest the boundary, an infeasible centre or rim point by SOCP (8). "
        "Target: zero.", "",
        markdown_table(cls, ["stance", "queries", "answered_yes", "unsafe", "missed",
                             "undecided_by_fine_region", "socp_checked", "socp_unsafe"]),
        f"Total misclassified: {mis}.", "",
        "## margin(y, accuracy): bounds against an independent distance", "",
        "bracketed: the bounds overlap the independent bracket of the true signed distance "
        "(second formulation, support functions in "
        f"{args['directions']} directions). Target: all.", "",
        markdown_table(bnd, ["stance", "queries", "bracketed", "fraction", "converged",
                             "median_width_m", "median_independent_width_m", "us_per_query",
                             "socps"]),
        f"Smallest fraction bracketed: {frac:.3f}.", "",
    ]
    text = "\n".join(lines)
    (out / "report.md").write_text(text)
    return text


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; returns 0."""
    parser = argparse.ArgumentParser(prog="python -m experiments.bench_margin",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default="results/bench_margin", help="output folder")
    parser.add_argument("--queries", type=int, default=10_000,
                        help="random queries per stance (default 10000; --quick: 300)")
    parser.add_argument("--quick", action="store_true", help="a few queries (seconds)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    args = parser.parse_args(argv)
    quick = args.quick
    queries = min(args.queries, 300) if quick else args.queries
    if queries < 1:
        parser.error("--queries must be at least 1")
    repeats = 1 if quick else REPEATS
    directions = 96 if quick else DIRECTIONS
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(args.seed)
    results: dict[str, dict[str, Any]] = {}
    all_bounds: list[dict[str, Any]] = []
    names = sorted(p.stem for p in STANCE_DIR.glob("*.json"))
    if quick:
        names = [n for n in names if n in ("tripod_steep", "quadruped_incline")]
    for name in names:
        stance = Stance.load(STANCE_DIR / f"{name}.json")
        lo, hi = sampling_box(stance)
        pts = rng.uniform(lo, hi, size=(queries, 2))
        log(f"{name}: timing {queries} queries × {repeats}")
        timing, cache, answers = bench_timing(stance, pts, repeats)
        log(f"{name}: classification")
        classification = bench_classification(stance, pts, answers,
                                              20 if quick else SOCP_CHECKS,
                                              1e-6 if quick else FINE_EPS)
        log(f"{name}: margin bounds")
        sub = pts[rng.choice(len(pts), size=min(len(pts), 30 if quick else BOUND_QUERIES),
                             replace=False)]
        if cache.status is RegionStatus.EMPTY:
            bounds = {"queries": len(sub), "bracketed": len(sub), "fraction": 1.0,
                      "converged": len(sub), "median_width_m": 0.0,
                      "median_independent_width_m": 0.0, "us_per_query": 0.0, "socps": 0}
            rows = [{"x": float(p[0]), "y": float(p[1]), "lower": -math.inf,
                     "upper": -math.inf, "bracketed": True} for p in sub]
            for p in sub:
                assert cache.margin(p).upper == -math.inf
        else:
            bounds, rows = bench_bounds(stance, cache, sub, directions)
        all_bounds.extend({"stance": name, **r} for r in rows)
        results[name] = {"status": cache.status.value, "timing": timing,
                         "classification": classification, "bounds": bounds}
    write_csv(out / "timing.csv", [{"stance": n, **r["timing"]} for n, r in results.items()])
    write_csv(out / "classification.csv", [{"stance": n, **r["classification"]}
                                           for n, r in results.items()])
    write_csv(out / "bounds.csv", all_bounds)
    meta = {"queries": queries, "seed": args.seed, "quick": quick, "repeats": repeats,
            "directions": directions, "margin_m": MARGIN}
    (out / "summary.json").write_text(json.dumps({"settings": meta, "stances": results},
                                                 indent=1, default=float) + "\n")
    text = report(out, results, meta)
    print(text)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
