"""Figs. 2 and 6: the exact support region against the support polygon and linearised cones.

The support polygon (convex hull of the feet) and the region with each friction cone replaced
by an inscribed k-sided pyramid (projected exactly) are compared with the exact region
(PROJECT, small ε): area errors, and the time each takes.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from equilibrium import (
    RegionStatus,
    Stance,
    linearized_region,
    polygon_area,
    project,
    support_polygon,
)
from equilibrium.polygons import convex_intersection, symmetric_difference_area

from .plotting import closed, pyplot, save

DEFAULT_SIDES = (4, 6, 8, 16, 32)


@dataclass
class ApproximationComparison:
    """The exact region and its approximations, with one row per approximation."""

    exact: np.ndarray
    exact_area: float
    exact_time: float
    support_polygon: np.ndarray
    linearized: dict[int, np.ndarray] = field(default_factory=dict)
    rows: list[dict[str, Any]] = field(default_factory=list)


def compare_approximations(stance: Stance, sides=DEFAULT_SIDES,
                           eps: float = 1e-7) -> ApproximationComparison:
    """Area errors (m²) of the support polygon and of k-sided linearisations.

    ``area_error`` is area(exact Δ approximation), the symmetric difference; for the
    linearisations (which lie inside the exact region) it equals area(exact) − area(linear).
    """
    start = time.perf_counter()
    exact = project(stance, eps)
    exact_time = time.perf_counter() - start
    if exact.status is RegionStatus.EMPTY:
        raise ValueError("the stance has an empty support region")
    Y = exact.inner
    area = exact.area_inner
    sp = support_polygon(stance)
    cmp = ApproximationComparison(Y, area, exact_time, sp)
    overlap = polygon_area(convex_intersection(sp, Y)) if len(sp) >= 3 else 0.0
    cmp.rows.append({"approximation": "exact (PROJECT)", "sides": "", "area": area,
                     "area_error": 0.0, "relative_error": 0.0, "overlap_fraction": 1.0,
                     "time_s": exact_time, "socps": exact.socps, "eps": eps})
    start = time.perf_counter()
    sp = support_polygon(stance)
    sp_time = time.perf_counter() - start
    sd = symmetric_difference_area(sp, Y) if len(sp) >= 3 else area
    cmp.rows.append({"approximation": "support polygon", "sides": "", "area": polygon_area(sp),
                     "area_error": sd, "relative_error": sd / area,
                     "overlap_fraction": overlap / area, "time_s": sp_time, "socps": 0,
                     "eps": ""})
    for k in sides:
        lin = linearized_region(stance, k)
        poly = lin.inner
        cmp.linearized[k] = poly
        err = symmetric_difference_area(poly, Y) if len(poly) >= 3 else area
        cmp.rows.append({"approximation": "linearised", "sides": k,
                         "area": lin.area_inner, "area_error": err,
                         "relative_error": err / area,
                         "overlap_fraction": (polygon_area(convex_intersection(poly, Y)) / area
                                              if len(poly) >= 3 else 0.0),
                         "time_s": lin.time, "socps": lin.socps, "eps": 0.0})
    return cmp


def plot_fig6(stance: Stance, cmp: ApproximationComparison, path: Path, title: str,
              sides: int = 6) -> Path:
    """Exact region, support polygon and the ``sides``-sided linearisation, from above."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 6))
    y = closed(cmp.exact)
    ax.fill(y[:, 0], y[:, 1], color="tab:green", alpha=0.35,
            label=f"exact support region (PROJECT), {cmp.exact_area:.3f} m²")
    ax.plot(y[:, 0], y[:, 1], color="tab:green", lw=1.5)
    sp = closed(cmp.support_polygon)
    if len(sp):
        ax.plot(sp[:, 0], sp[:, 1], "--", color="tab:gray", lw=1.5, label="support polygon")
    if sides in cmp.linearized and len(cmp.linearized[sides]):
        lin = closed(cmp.linearized[sides])
        ax.plot(lin[:, 0], lin[:, 1], ":", color="tab:orange", lw=2,
                label=f"linearised, {sides}-sided inscribed pyramids")
    pos, nrm = stance.positions, stance.normals
    ax.plot(pos[:, 0], pos[:, 1], "k^", ms=9, label="contacts (normals' horizontal part)")
    s = 0.2 * stance.length_scale
    for r, n in zip(pos, nrm, strict=True):
        ax.annotate("", xy=(r[0] + s * n[0], r[1] + s * n[1]), xytext=(r[0], r[1]),
                    arrowprops={"arrowstyle": "->", "lw": 1})
    ax.set_xlabel("CM x (m)")
    ax.set_ylabel("CM y (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    ax.set_title(title)
    return save(fig, path)


def plot_error_vs_sides(rows: list[dict[str, Any]], path: Path, title: str) -> Path:
    """Area error and computation time of the k-sided linearisation against k (log-log)."""
    lin = [r for r in rows if r["approximation"] == "linearised"]
    exact = next(r for r in rows if r["approximation"].startswith("exact"))
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5))
    k = [r["sides"] for r in lin]
    ax.loglog(k, [r["area_error"] for r in lin], "o-", color="tab:orange",
              label="area error, linearised (m²)")
    sp = next(r for r in rows if r["approximation"] == "support polygon")
    ax.axhline(sp["area_error"], color="tab:gray", ls="--",
               label=f"area error, support polygon ({sp['area_error']:.3f} m²)")
    ax.set_xlabel("pyramid sides k")
    ax.set_ylabel("area error (m²)")
    ax2 = ax.twinx()
    ax2.loglog(k, [r["time_s"] * 1e3 for r in lin], "s:", color="tab:blue",
               label="time, linearised (ms)")
    ax2.axhline(exact["time_s"] * 1e3, color="tab:green", ls=":",
                label=f"time, exact PROJECT ε={exact['eps']:g} (ms)")
    ax2.set_ylabel("time (ms)")
    lines = ax.get_legend_handles_labels()
    lines2 = ax2.get_legend_handles_labels()
    ax.legend(lines[0] + lines2[0], lines[1] + lines2[1], fontsize=8, loc="lower left")
    ax.set_title(title)
    ax.grid(alpha=0.3, which="both")
    return save(fig, path)
