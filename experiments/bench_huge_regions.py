"""Benchmark: huge bounded support regions are bounded, and only unbounded ones unbounded.

Run ``python -m experiments.bench_huge_regions [--out results/bench_huge_regions] [--quick]
[--queries 2000] [--seed S]``. Each stance of a family whose bounded support regions reach 2 to
50 times the contacts' size beyond them (contacts on two opposing steep slopes at different
heights: a squeeze between them carries the CM far out, with contact forces many times the
weight) is computed with PROJECT (Fig. 3) and queried with TEST-SAMPLE (Fig. 7), and checked
against a second formulation of eq. (6) (:mod:`experiments.independent_formulation`, no
bounding box):

1. status: ``ok`` expected (before the box could grow, regions beyond the default box of 10
   length scales came out ``unbounded``, clipped; column ``fixed_box``);
2. inner ⊆ Y ⊆ outer: every outer edge's line supports Y (the independent support function in
   its normal direction is at most its offset), every inner vertex, pulled 10⁻⁶ of the region's
   size inwards, is feasible by the independent SOCP (8);
3. for the slope stances, the analytic farthest reach dz / (2 tan δ) (δ: angle of the friction
   cones' flattest edge above the horizontal) lies between the inner and outer polygons;
4. TEST-SAMPLE answers on uniform queries over the region's bounding box (most beyond the old
   box) and near the far tip, against the independent SOCP (8): misclassified answers, leaving
   out the few within 10⁻⁶ of the region's size of its boundary (where both formulations'
   round-off decides);

and one stance unbounded in exactly one direction (a "chimney" of two frictionless vertical
walls at different heights over frictional ground: the squeeze carries the CM without bound
towards −x only) must be reported ``unbounded``, with the independent formulation dual
infeasible in exactly the directions a with a_x < 0.

Writes ``summary.json``, ``stances.csv`` and ``report.md`` to the output folder.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from equilibrium import (
    Contact,
    ExtremalPointSolver,
    RegionApproximation,
    Stance,
    TestSampleCache,
    default_box_half_width,
    project,
)
from experiments.independent_formulation import PaperFeasibility, PaperSupport
from experiments.paper.table import markdown_table, write_csv

RELATIVE_TOLERANCE = 1e-6
"""Tolerance of the containment checks and width of the boundary band left out of the
misclassification count, as a fraction (dimensionless) of the region's size."""
DIRECTIONS = 64
"""Directions in which the independent formulation is asked whether the region is unbounded."""


def log(message: str) -> None:
    """Progress on standard error."""
    print(message, file=sys.stderr, flush=True)


@dataclass(frozen=True)
class HugeStance:
    """A benchmark stance, what it should be, and where its far tip is.

    Attributes:
        name: the table's name.
        stance: the contacts.
        expected: ``"ok"`` or ``"unbounded"``.
        axis: unit direction (world, horizontal) of the region's far tip.
        analytic_reach: max aᵀy over the region for a = ``axis`` (m), when known.
        unbounded_towards: for an unbounded stance, the one direction of its recession cone.
    """

    name: str
    stance: Stance
    expected: str
    axis: tuple[float, float]
    analytic_reach: float | None = None
    unbounded_towards: tuple[float, float] | None = None


def _rotate(v, yaw: float) -> tuple[float, float, float]:
    c, s = math.cos(yaw), math.sin(yaw)
    return (c * v[0] - s * v[1], s * v[0] + c * v[1], v[2])


def opposing_slopes(name: str, slope_deg: float, reach: float, *, dz: float = 0.5,
                    half_gap: float = 0.5, half_width: float = 0.3, yaw_deg: float = 0.0,
                    right_contacts: int = 2, scale: float = 1.0,
                    mass: float = 10.0) -> HugeStance:
    """Two left contacts on a slope facing +x at x = −g, and one or two on a slope facing −x
    at x = +g, dz higher, both ``slope_deg`` steep; friction μ = tan(90° − slope − δ) with δ
    chosen so that the region's tip lies ``reach`` length scales along the axis.

    With both slopes squeezing the robot along their cones' flattest edges (δ above the
    horizontal), force F on each side, the vertical components carry the weight (2F sin δ =
    m|g|) and the couple F cos δ dz is what the CM's offset x m|g| balances: the tip is at
    x = dz / (2 tan δ) from the slopes' midpoint.
    """
    g, w, h = half_gap * scale, half_width * scale, dz * scale
    right = [(g, w, h), (g, -w, h)] if right_contacts == 2 else [(g, 0.0, h)]
    positions = [(-g, w, 0.0), (-g, -w, 0.0), *right]
    centroid = np.mean(positions, axis=0)
    length = float(max(np.linalg.norm(np.subtract(p, centroid)) for p in positions))
    tip = reach * length + float(centroid[0])
    delta = math.atan(h / (2.0 * tip))
    mu = math.tan(math.radians(90.0 - slope_deg) - delta)
    t = math.radians(slope_deg)
    yaw = math.radians(yaw_deg)
    left_n, right_n = (math.sin(t), 0.0, math.cos(t)), (-math.sin(t), 0.0, math.cos(t))
    contacts = [Contact.make(_rotate(p, yaw), _rotate(left_n if p[0] < 0 else right_n, yaw), mu)
                for p in positions]
    return HugeStance(name, Stance.make(contacts, mass), "ok",
                      (math.cos(yaw), math.sin(yaw)), h / (2.0 * math.tan(delta)))


def frictionless_chimney(name: str = "chimney_one_way") -> HugeStance:
    """Frictionless vertical walls at x = ±0.4 (the left one higher) over three frictional
    footholds: an unbounded squeeze moves the CM towards −x only; y stays within the feet."""
    contacts = [Contact.make((-0.4, 0.0, 0.9), (1, 0, 0), 0.0),
                Contact.make((0.4, 0.0, 0.5), (-1, 0, 0), 0.0),
                Contact.make((-0.2, 0.3, 0.0), (0, 0, 1), 0.5),
                Contact.make((-0.2, -0.3, 0.0), (0, 0, 1), 0.5),
                Contact.make((0.2, 0.0, 0.0), (0, 0, 1), 0.5)]
    return HugeStance(name, Stance.make(contacts, 10.0), "unbounded", (-1.0, 0.0),
                      unbounded_towards=(-1.0, 0.0))


def family(quick: bool) -> list[HugeStance]:
    """The benchmark's stances (quick: three)."""
    if quick:
        return [opposing_slopes("slopes60_reach2", 60, 2), opposing_slopes("slopes60_reach50",
                                                                           60, 50),
                frictionless_chimney()]
    out = [opposing_slopes(f"slopes60_reach{k}", 60, k) for k in (2, 5, 10, 20, 50)]
    out += [opposing_slopes(f"walls80_reach{k}", 80, k) for k in (5, 30)]
    out.append(opposing_slopes("slopes60_reach20_yaw35", 60, 20, yaw_deg=35))
    out.append(opposing_slopes("slopes60_reach15_three_contacts", 60, 15, right_contacts=1))
    out.append(opposing_slopes("slopes60_reach50_5cm_500kg", 60, 50, scale=0.05, mass=500.0))
    out.append(frictionless_chimney())
    return out


# ---------------------------------------------------------------------- checks
def _edges(poly: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Outward unit normals and offsets of a CCW polygon's non-degenerate edges."""
    e = np.roll(poly, -1, axis=0) - poly
    length = np.hypot(e[:, 0], e[:, 1])
    keep = length > 0
    n = np.column_stack([e[keep, 1], -e[keep, 0]]) / length[keep, None]
    return n, np.einsum("ij,ij->i", n, poly[keep])


def containment(case: HugeStance, inner: np.ndarray, outer: np.ndarray,
                box: float | None, size: float) -> dict[str, Any]:
    """inner ⊆ Y ⊆ outer with the independent formulation (Y ∩ box when ``box`` is given)."""
    tol = RELATIVE_TOLERANCE * size
    support = PaperSupport(case.stance, box)
    normals, offsets = _edges(outer)
    worst_out = -math.inf
    failed = 0
    for n, c in zip(normals, offsets, strict=True):
        status, v = support.extremal_status(n)
        if status not in ("solved", "almost solved") or v is None:
            failed += 1
            continue
        worst_out = max(worst_out, float(n @ v) - c)
    centre = inner.mean(axis=0)
    feas = PaperFeasibility(case.stance)
    outside_inner = 0
    for v in inner:
        d = centre - v
        pulled = v + tol * d / max(float(np.linalg.norm(d)), tol)
        outside_inner += not feas.feasible(pulled)
    row: dict[str, Any] = {"outer_edges": len(normals), "outer_violation_rel": worst_out / size,
                           "outer_unsolved": failed, "inner_vertices": len(inner),
                           "inner_infeasible": outside_inner}
    row["contained"] = bool(worst_out <= tol and failed == 0 and outside_inner == 0)
    return row


def direction(k: int) -> np.ndarray:
    """The k-th of DIRECTIONS unit directions."""
    return np.array([math.cos(2 * math.pi * k / DIRECTIONS),
                     math.sin(2 * math.pi * k / DIRECTIONS)])


def unbounded_directions(stance: Stance) -> set[int]:
    """Indices k of the directions in which the independent formulation, without a box, is
    dual infeasible: the region is unbounded there."""
    support = PaperSupport(stance, None)
    return {k for k in range(DIRECTIONS)
            if support.extremal_status(direction(k))[0] == "unbounded"}


def query_points(case: HugeStance, outer: np.ndarray, box: float, k: int,
                 rng: np.random.Generator) -> np.ndarray:
    """Uniform queries over the region's bounding box padded by 10 % (inside a box of 1.2 ×
    the clipping box for an unbounded region), and a tenth of them near the far tip."""
    c = case.stance.centroid[:2]
    lo, hi = outer.min(axis=0), outer.max(axis=0)
    if case.expected == "unbounded":
        lo, hi = np.maximum(lo, c - 1.2 * box), np.minimum(hi, c + 1.2 * box)
    pad = 0.1 * (hi - lo)
    uniform = rng.uniform(lo - pad, hi + pad, size=(k - k // 10, 2))
    axis = np.array(case.axis)
    tip = float(np.max(outer @ axis))
    side = np.array([-axis[1], axis[0]])
    width = float(np.ptp(outer @ side))
    t = tip * rng.uniform(0.9, 1.05, size=k // 10)
    s = rng.uniform(-0.6, 0.6, size=k // 10) * width + float(np.mean(outer @ side))
    near_tip = t[:, None] * axis[None, :] + s[:, None] * side[None, :]
    return np.vstack([uniform, near_tip])


def boundary_distance_bracket(support: PaperSupport, y: np.ndarray) -> tuple[float, float]:
    """(lower, upper) on the signed distance of y to Y's boundary from DIRECTIONS support
    functions of the independent formulation (upper: the supporting half-planes; lower: the
    hull of their extremal points)."""
    from equilibrium import convex_hull
    from equilibrium.margins import signed_distance

    pts, gaps = [], []
    for k in range(4 * DIRECTIONS):
        a = np.array([math.cos(2 * math.pi * k / (4 * DIRECTIONS)),
                      math.sin(2 * math.pi * k / (4 * DIRECTIONS))])
        status, v = support.extremal_status(a)
        if status in ("solved", "almost solved") and v is not None:
            pts.append(v)
            gaps.append(float(a @ v - a @ y))
    hmin = min(gaps)
    upper = hmin if hmin >= 0 else -max(-g for g in gaps)
    return signed_distance(convex_hull(np.array(pts)), float(y[0]), float(y[1])), upper


def run_case(case: HugeStance, queries: int, rng: np.random.Generator) -> dict[str, Any]:
    """Every measurement of one stance."""
    stance = case.stance
    L = stance.length_scale
    initial_box = default_box_half_width(stance)
    fixed = RegionApproximation(stance)
    fixed.solver.grow_box = False  # type: ignore[attr-defined]
    fixed_status = project(stance, approximation=fixed).status.value
    start = time.perf_counter()
    result = project(stance)
    elapsed = time.perf_counter() - start
    inner, outer = result.inner, result.outer
    c = stance.centroid[:2]
    reach = float(np.max(np.linalg.norm(inner - c, axis=1))) / L if len(inner) else 0.0
    size = float(np.max(np.ptp(outer, axis=0))) if len(outer) else L
    row: dict[str, Any] = {
        "stance": case.name, "expected": case.expected, "status": result.status.value,
        "fixed_box": fixed_status, "reach_L": reach, "initial_box_m": initial_box,
        "final_box_m": result.box_half_width, "socps": result.socps,
        "box_socps": result.box_socps, "project_s": elapsed,
    }
    bounded = case.expected == "ok"
    row.update(containment(case, inner, outer, None if bounded else result.box_half_width,
                           size))
    if case.analytic_reach is not None:
        axis = np.array(case.axis)
        tip_in, tip_out = float(np.max(inner @ axis)), float(np.max(outer @ axis))
        tol = RELATIVE_TOLERANCE * size
        row["analytic_tip_m"] = case.analytic_reach
        row["tip_bracketed"] = bool(tip_in - tol <= case.analytic_reach <= tip_out + tol)
    directions = unbounded_directions(stance)
    row["unbounded_directions"] = len(directions)
    if case.unbounded_towards is not None:
        d = np.array(case.unbounded_towards)
        row["one_way"] = directions == {k for k in range(DIRECTIONS)
                                        if float(direction(k) @ d) > 1e-9}
    # TEST-SAMPLE against the independent SOCP (8).
    cache = TestSampleCache(stance)
    pts = query_points(case, outer, result.box_half_width, queries, rng)
    feas = PaperFeasibility(stance)
    support = PaperSupport(stance, None if bounded else result.box_half_width)
    answers = [cache.contains(p) for p in pts]
    truth = [feas.feasible(p) for p in pts]
    beyond = np.max(np.abs(pts - c), axis=1) > initial_box
    mis, band = 0, 0
    clipped = 0
    for p, a, t, out_of_box in zip(pts, answers, truth, np.max(np.abs(pts - c), axis=1)
                                   > result.box_half_width, strict=True):
        if a == t:
            continue
        if not bounded and out_of_box:
            clipped += 1  # an unbounded region is clipped to its box (documented)
            continue
        lo, hi = boundary_distance_bracket(support, p)
        if min(abs(lo), abs(hi)) <= RELATIVE_TOLERANCE * size or lo <= 0.0 <= hi:
            band += 1
        else:
            mis += 1
    row.update({"queries": len(pts), "beyond_old_box": int(beyond.sum()),
                "feasible_beyond_old_box": int(np.sum(beyond & np.array(truth))),
                "misclassified": mis, "boundary_band": band, "clipped_beyond_box": clipped,
                "cache_status": cache.status.value, "cache_socps": cache.socps})
    tip = ExtremalPointSolver(stance, box_half_width=initial_box).solve(case.axis)
    row["tip_force_weights"] = (float(np.max(np.linalg.norm(tip.forces, axis=1))) / stance.weight
                                if tip.forces is not None else math.nan)
    row["ok"] = bool(row["status"] == case.expected and row["contained"]
                     and row.get("tip_bracketed", True) and row.get("one_way", True)
                     and mis == 0 and (case.expected != "ok" or not directions))
    return row


# ---------------------------------------------------------------------- report
COLUMNS = ["stance", "expected", "status", "fixed_box", "reach_L", "initial_box_m",
           "final_box_m", "tip_force_weights", "socps", "box_socps", "outer_violation_rel",
           "outer_unsolved", "inner_infeasible", "tip_bracketed", "unbounded_directions",
           "queries", "beyond_old_box", "feasible_beyond_old_box", "misclassified",
           "boundary_band", "clipped_beyond_box", "ok"]


def report(out: Path, rows: list[dict[str, Any]], meta: dict[str, Any]) -> str:
    """Markdown summary of the run."""
    bad = [r["stance"] for r in rows if not r["ok"]]
    lines = [
        "# Huge bounded support regions", "",
        f"Command: `python -m experiments.bench_huge_regions --queries {meta['queries']} "
        f"--seed {meta['seed']}{' --quick' if meta['quick'] else ''}`. Stances between two "
        "opposing steep slopes at different heights (`slopesθ_reachK`: slopes θ steep, "
        "friction set so the region's tip lies K length scales out; a yawed copy, one with "
        "three contacts, one 5 cm wide and 500 kg, whose default box is 1 m) and one "
        "unbounded in exactly one direction (`chimney_one_way`).", "",
        "status: PROJECT's; fixed_box: what a fixed default box (10 length scales, at least "
        "1 m) said (the "
        "behaviour before); reach_L: farthest inner vertex from the contacts' centroid, in "
        "length scales; box: initial and final half-widths (m); box_socps: SOCPs spent on "
        "certificates of (7) without the box; tip_force_weights: largest contact force at "
        "the far tip, in weights (for the chimney: at the clipped tip); outer_violation_rel: "
        "largest h(n) − c over "
        "the outer edges, independent support function, relative to the region's size "
        f"(≤ {RELATIVE_TOLERANCE:g}); outer_unsolved: outer edges where the independent "
        "solver gave no answer (must be 0); inner_infeasible: inner vertices (pulled "
        f"{RELATIVE_TOLERANCE:g} of the size inwards) infeasible by the independent SOCP "
        "(8); tip_bracketed: the analytic tip dz/(2 tan δ) between the inner and outer "
        f"polygons; unbounded_directions: of {DIRECTIONS}, those where the independent "
        "formulation without a box is dual infeasible (for the chimney: exactly those with "
        "a_x < 0); queries: TEST-SAMPLE answers against the independent SOCP (8), "
        "beyond_old_box: queries outside the default box, feasible_beyond_old_box: of them "
        "truly feasible; misclassified: wrong answers farther than "
        f"{RELATIVE_TOLERANCE:g} of the size from the boundary; boundary_band: wrong answers "
        "within it; clipped_beyond_box: for the unbounded stance, feasible queries beyond its "
        "clipping box answered no (the documented clipping). ok: everything as expected.", "",
        markdown_table(rows, COLUMNS),
        ("All stances pass." if not bad else f"Failing: {', '.join(bad)}."), "",
    ]
    text = "\n".join(lines)
    (out / "report.md").write_text(text)
    return text


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; returns 0 when every stance passes, 1 otherwise."""
    parser = argparse.ArgumentParser(prog="python -m experiments.bench_huge_regions",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default="results/bench_huge_regions", help="output folder")
    parser.add_argument("--queries", type=int, default=2000,
                        help="TEST-SAMPLE queries per stance (default 2000; --quick: 150)")
    parser.add_argument("--quick", action="store_true", help="three stances, few queries")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    args = parser.parse_args(argv)
    queries = min(args.queries, 150) if args.quick else args.queries
    if queries < 10:
        parser.error("--queries must be at least 10")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(args.seed)
    rows = []
    for case in family(args.quick):
        log(f"{case.name}: {queries} queries")
        rows.append(run_case(case, queries, rng))
    meta = {"queries": queries, "seed": args.seed, "quick": args.quick,
            "relative_tolerance": RELATIVE_TOLERANCE, "directions": DIRECTIONS}
    write_csv(out / "stances.csv", rows)
    (out / "summary.json").write_text(json.dumps({"settings": meta, "stances": rows},
                                                 indent=1, default=float) + "\n")
    print(report(out, rows, meta))
    return 0 if all(r["ok"] for r in rows) else 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
