"""Benchmark of the equilibrium core against one SOCP per query, PROJECT and hpp.

Run ``python -m experiments.bench_equilibrium [--out DIR] [--quick] [--seed S]`` (``make
bench`` installs the optional peer hpp-centroidal-dynamics first). On each stance of
``experiments/stances/`` (the stances on which the peers were measured) it measures, in one
run:

1. Clarabel overhead: median time of one SOCP (7) from Python (update, solve, read the
   solution) against the bare ``DefaultSolver.solve()`` call on the same problem.
2. Cache hits: time per TEST-SAMPLE query answered without an SOCP, scalar (``contains``) and
   batched (``contains_many`` on 10 000 points).
3. Queries: for k = 1, 10, …, 10 000 uniform random CM positions, total SOCPs, wall time and
   misclassifications (against one SOCP (8) per query) of TEST-SAMPLE, PROJECT at several ε
   then lookup in its inner polygon, and hpp-centroidal-dynamics' PP and DLP tests with 4, 8
   and 16 cone edges (when installed). Times of precomputing methods include their set-up.
4. Theorem 1: PROJECT's SOCP count against the bound for ε from 1e-1 to 1e-8 m².

Writes CSV tables, ``summary.json`` and ``report.md`` to the output folder.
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
    ExtremalPointSolver,
    PolygonLookup,
    RegionStatus,
    SocpPerQuery,
    Stance,
    TestSampleCache,
    default_box_half_width,
    project,
    theorem1_bound,
    theorem1_iterations,
)
from experiments.paper.table import write_csv

STANCE_DIR = Path(__file__).resolve().parent / "stances"
CHECKPOINTS = (1, 10, 100, 1000, 10000)
PROJECT_EPS = (1e-2, 1e-4, 1e-6)
HPP_EDGES = (4, 8, 16)
THEOREM1_EPS = tuple(10.0 ** -k for k in range(1, 9))


def log(message: str) -> None:
    """Progress on standard error."""
    print(message, file=sys.stderr, flush=True)


def sampling_box(stance: Stance) -> tuple[np.ndarray, np.ndarray]:
    """Box around the contacts and the region, padded by a quarter of its size."""
    pts = [stance.positions[:, :2]]
    region = project(stance, 1e-3)
    if len(region.outer):
        pts.append(region.outer)
    allpts = np.vstack(pts)
    lo, hi = allpts.min(axis=0), allpts.max(axis=0)
    pad = 0.25 * np.maximum(hi - lo, 0.05)
    return lo - pad, hi + pad


def bench_socp_overhead(stance: Stance, n: int) -> dict[str, float]:
    """Median µs of a wrapped SOCP (update + solve + extract) and of the bare solve()."""
    solver = ExtremalPointSolver(stance, box_half_width=default_box_half_width(stance))
    bare = solver._solver  # the Clarabel object itself
    wrapped_t, bare_t = [], []
    for i in range(n):
        a = (math.cos(0.37 * i), math.sin(0.37 * i))
        t0 = time.perf_counter()
        solver.solve(a)
        t1 = time.perf_counter()
        bare.solve()
        t2 = time.perf_counter()
        wrapped_t.append(t1 - t0)
        bare_t.append(t2 - t1)
    w, b = statistics.median(wrapped_t) * 1e6, statistics.median(bare_t) * 1e6
    return {"socp_us": w, "bare_solve_us": b, "overhead_ratio": w / b}


def bench_hits(stance: Stance, rng: np.random.Generator, box, quick: bool) -> dict[str, float]:
    """Per-query µs of cache hits, scalar and batched (10 000 points)."""
    cache = TestSampleCache(stance)
    cache.contains_many(rng.uniform(box[0], box[1], size=(20000, 2)))
    pts = rng.uniform(box[0], box[1], size=(10000, 2))
    cache.contains_many(pts)  # now every one of these is a hit
    socps = cache.socps
    as_list = pts.tolist()
    reps = 3 if quick else 7
    scalar, batched = [], []
    contains = cache.contains
    for _ in range(reps):
        t0 = time.perf_counter()
        for p in as_list:
            contains(p)
        scalar.append((time.perf_counter() - t0) / len(as_list))
        for _ in range(5):  # steady state: consecutive batches
            t0 = time.perf_counter()
            cache.contains_many(pts)
            batched.append((time.perf_counter() - t0) / len(pts))
    assert cache.socps == socps
    return {"hit_scalar_us": statistics.median(scalar) * 1e6,
            "hit_batched_us": statistics.median(batched) * 1e6}


def _checkpoint_rows(name: str, params: dict[str, Any], times: list[float],
                     socps: list[int], answers: np.ndarray, truth: np.ndarray,
                     setup_time: float = 0.0, extra: dict[str, Any] | None = None):
    rows = []
    for k, t, s in zip(CHECKPOINTS, times, socps, strict=True):
        if k > len(truth):
            break
        wrong = int(np.sum(answers[:k] != truth[:k]))
        false_stable = int(np.sum(answers[:k] & ~truth[:k]))
        total = setup_time + t
        rows.append({"method": name, **params, "k": k, "socps": s, "time_s": total,
                     "us_per_query": total / k * 1e6, "misclassified": wrong,
                     "false_stable": false_stable, **(extra or {})})
    return rows


def _timed_sequence(contains, pts: list[list[float]]) -> tuple[np.ndarray, list[float]]:
    out = np.zeros(len(pts), dtype=bool)
    times = []
    start = time.perf_counter()
    i = 0
    for k in CHECKPOINTS:
        while i < min(k, len(pts)):
            out[i] = contains(pts[i])
            i += 1
        times.append(time.perf_counter() - start)
    return out, times


def bench_queries(stance: Stance, name: str, rng: np.random.Generator, box, kmax: int,
                  repeats: int, hpp_stance: dict | None) -> list[dict[str, Any]]:
    """Rows of the k-queries table for one stance."""
    pts = rng.uniform(box[0], box[1], size=(kmax, 2))
    as_list = pts.tolist()
    rows: list[dict[str, Any]] = []

    per_query = SocpPerQuery(stance)
    socp_counts: list[int] = []

    def one(p):
        return per_query.contains(p)

    truth, times = _timed_sequence(one, as_list)
    socp_counts = [min(k, kmax) for k in CHECKPOINTS]
    rows += _checkpoint_rows("socp-per-query", {}, times, socp_counts, truth, truth)

    best: tuple[float, list[dict[str, Any]]] | None = None
    for _ in range(repeats):
        cache = TestSampleCache(stance)
        counts: list[int] = []

        def ts(p, cache=cache, counts=counts):
            return cache.contains(p)

        answers = np.zeros(kmax, dtype=bool)
        times = []
        start = time.perf_counter()
        i = 0
        for k in CHECKPOINTS:
            while i < min(k, kmax):
                answers[i] = cache.contains(as_list[i])
                i += 1
            times.append(time.perf_counter() - start)
            counts.append(cache.socps)
        ts_rows = _checkpoint_rows("test-sample", {}, times, counts, answers, truth,
                                   extra={"hits": cache.hits})
        if best is None or times[-1] < best[0]:
            best = (times[-1], ts_rows)
    assert best is not None
    rows += best[1]

    cache = TestSampleCache(stance)
    start = time.perf_counter()
    batch_answers = cache.contains_many(pts)
    batch_time = time.perf_counter() - start
    rows.append({"method": "test-sample-batched", "k": kmax, "socps": cache.socps,
                 "time_s": batch_time, "us_per_query": batch_time / kmax * 1e6,
                 "misclassified": int(np.sum(batch_answers != truth)),
                 "false_stable": int(np.sum(batch_answers & ~truth))})

    for eps in PROJECT_EPS:
        start = time.perf_counter()
        result = project(stance, eps)
        setup = time.perf_counter() - start
        lookup = PolygonLookup.from_project(result, stance)
        answers, times = _timed_sequence(lookup.contains, as_list)
        rows += _checkpoint_rows("project", {"eps": eps}, times,
                                 [result.socps] * len(CHECKPOINTS), answers, truth,
                                 setup_time=setup)
    if hpp_stance is not None:
        from experiments.peers import hpp_centroidal as hpp

        for alg in ("PP", "DLP"):
            for edges in HPP_EDGES:
                best_h: tuple[float, list[dict[str, Any]]] | None = None
                for _ in range(repeats if (alg, edges) == ("PP", 16) else 1):
                    try:
                        eq = hpp.HppEquilibrium.from_stance(hpp_stance, edges, alg)
                    except ValueError as exn:
                        log(f"  hpp {alg}/{edges}: {exn}")
                        break
                    with hpp.native_stdout_silenced():
                        answers, times = _timed_sequence(
                            lambda p, eq=eq: eq.contains(p[0], p[1]), as_list)
                    hrows = _checkpoint_rows(
                        f"hpp-{alg}", {"edges": edges}, times, [0] * len(CHECKPOINTS), answers,
                        truth, setup_time=eq.setup_seconds,
                        extra={"hpp_errors": eq.error_count, "hpp_setup_ok": eq.setup_ok})
                    total = eq.setup_seconds + times[-1]
                    if best_h is None or total < best_h[0]:
                        best_h = (total, hrows)
                if best_h is not None:
                    rows += best_h[1]
    for r in rows:
        r["stance"] = name
    return rows


def bench_theorem1(stance: Stance, name: str, eps_list) -> list[dict[str, Any]]:
    """PROJECT's iterations against Theorem 1, on one approximation refined step by step."""
    rows = []
    for eps in eps_list:
        result = project(stance, eps)
        if result.status is not RegionStatus.OK:
            break
        bound = theorem1_bound(result.eta0, result.alpha0, eps)
        rows.append({"stance": name, "eps": eps, "socps": result.socps,
                     "iterations": result.iterations, "eta0": result.eta0,
                     "alpha0": result.alpha0, "bound": bound,
                     "bound_integer": theorem1_iterations(result.eta0, result.alpha0, eps),
                     "holds": result.iterations <= theorem1_iterations(result.eta0,
                                                                        result.alpha0, eps),
                     "time_s": result.time})
    return rows


def report(out: Path, overhead, hits, queries, theorem, hpp_version: str | None,
           kmax: int) -> str:
    """Markdown summary of the run."""
    lines = ["# Equilibrium benchmark", "",
             f"hpp-centroidal-dynamics: {hpp_version or 'not installed (rows skipped)'}", "",
             "## SOCP overhead and cache hits (µs, medians)", "",
             "| stance | SOCP from Python | bare solve() | ratio | hit, scalar | hit, batched |",
             "|---|---|---|---|---|---|"]
    for name in overhead:
        o, h = overhead[name], hits[name]
        lines.append(f"| {name} | {o['socp_us']:.1f} | {o['bare_solve_us']:.1f} | "
                     f"{o['overhead_ratio']:.2f} | {h['hit_scalar_us']:.2f} | "
                     f"{h['hit_batched_us']:.3f} |")
    lines += ["", f"## k = {kmax} random queries", "",
              "| stance | method | SOCPs | µs/query | misclassified | false stable |",
              "|---|---|---|---|---|---|"]
    for r in queries:
        if r["k"] != kmax:
            continue
        label = r["method"] + (f" ε={r['eps']:g}" if "eps" in r and r.get("eps") == r.get("eps")
                               and r.get("eps") is not None else "") + (
            f" {r['edges']} edges" if r.get("edges") else "")
        lines.append(f"| {r['stance']} | {label} | {r['socps']} | {r['us_per_query']:.2f} | "
                     f"{r['misclassified']} | {r['false_stable']} |")
    lines += ["", f"## Target: TEST-SAMPLE vs hpp PP (16 edges) at k = {kmax}", "",
              "| stance | TEST-SAMPLE µs/query | hpp PP16 µs/query | ratio | TEST-SAMPLE "
              "misclassified | PP16 misclassified |", "|---|---|---|---|---|---|"]
    by = {(r["stance"], r["method"], r.get("edges")): r for r in queries if r["k"] == kmax}
    for name in overhead:
        ts = by.get((name, "test-sample", None))
        pp = by.get((name, "hpp-PP", 16))
        if ts is None:
            continue
        if pp is None:
            lines.append(f"| {name} | {ts['us_per_query']:.2f} | – | – | "
                         f"{ts['misclassified']} | – |")
        else:
            lines.append(f"| {name} | {ts['us_per_query']:.2f} | {pp['us_per_query']:.2f} | "
                         f"{ts['us_per_query'] / pp['us_per_query']:.2f} | "
                         f"{ts['misclassified']} | {pp['misclassified']} |")
    lines += ["", "## Theorem 1: PROJECT iterations against the bound", "",
              "| stance | ε (m²) | iterations | bound η0(√(cα0/ε)−1) | holds |",
              "|---|---|---|---|---|"]
    for r in theorem:
        lines.append(f"| {r['stance']} | {r['eps']:.0e} | {r['iterations']} | {r['bound']:.1f} "
                     f"| {'yes' if r['holds'] else 'NO'} |")
    text = "\n".join(lines) + "\n"
    (out / "report.md").write_text(text)
    return text


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; returns the exit status."""
    parser = argparse.ArgumentParser(prog="python -m experiments.bench_equilibrium",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default="results/bench", help="output folder")
    parser.add_argument("--quick", action="store_true", help="small run (for the test suite)")
    parser.add_argument("--seed", type=int, default=2008, help="random seed")
    parser.add_argument("--no-hpp", action="store_true", help="skip hpp-centroidal-dynamics")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    kmax = 1000 if args.quick else 10000
    repeats = 1 if args.quick else 3
    n_socp = 50 if args.quick else 400
    hpp_version = None
    if not args.no_hpp:
        try:
            from experiments.peers import hpp_centroidal

            hpp_centroidal.load()
            hpp_version = hpp_centroidal.version()
        except ImportError as exn:
            log(f"hpp-centroidal-dynamics unavailable: {exn}")
    names = sorted(p.stem for p in STANCE_DIR.glob("*.json"))
    if args.quick:
        names = names[:2]
    overhead, hits, queries, theorem = {}, {}, [], []
    for i, name in enumerate(names, 1):
        path = STANCE_DIR / f"{name}.json"
        stance = Stance.load(path)
        rng = np.random.default_rng(args.seed + i)
        box = sampling_box(stance)
        log(f"[{i}/{len(names)}] {name}: SOCP overhead")
        overhead[name] = bench_socp_overhead(stance, n_socp)
        log(f"[{i}/{len(names)}] {name}: cache hits")
        hits[name] = bench_hits(stance, rng, box, args.quick)
        log(f"[{i}/{len(names)}] {name}: {kmax} queries")
        hpp_stance = json.loads(path.read_text()) if hpp_version else None
        queries += bench_queries(stance, name, rng, box, kmax, repeats, hpp_stance)
        log(f"[{i}/{len(names)}] {name}: Theorem 1")
        theorem += bench_theorem1(stance, name, THEOREM1_EPS[:4] if args.quick
                                  else THEOREM1_EPS)
    write_csv(out / "socp_overhead.csv", [{"stance": k, **v} for k, v in overhead.items()])
    write_csv(out / "cache_hits.csv", [{"stance": k, **v} for k, v in hits.items()])
    write_csv(out / "queries.csv", queries)
    write_csv(out / "theorem1.csv", theorem)
    summary = {"seed": args.seed, "quick": args.quick, "hpp": hpp_version,
               "overhead": overhead, "hits": hits}
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    text = report(out, overhead, hits, queries, theorem, hpp_version, kmax)
    print(text)
    log(f"results in {out}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
