"""Figs. 9 and 10, and Theorem 2: what TEST-SAMPLE costs over a sequence of queries.

Queries are sampled uniformly in a set U that contains the initial outer polygon and has twice
the initial gap's area, so that the first query needs an update with probability 1/2 (paper,
Section IV-C). TEST-SAMPLE's SOCP count after k queries (mean, min and max over runs) is set
beside one SOCP per query (k) and PROJECT's precomputation at several ε (a constant).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from equilibrium import (
    RegionApproximation,
    SocpPerQuery,
    Stance,
    TestSampleCache,
    points_in_convex_polygon,
    polygon_area,
    theorem2_bound,
)

from .plotting import closed, pyplot, save


@dataclass
class SamplingSet:
    """The polygon U queries are drawn from, and the first query's update probability."""

    polygon: np.ndarray
    update_probability: float

    def sample(self, rng: np.random.Generator, k: int) -> np.ndarray:
        """k points uniform in U (rejection sampling from its bounding box)."""
        lo, hi = self.polygon.min(axis=0), self.polygon.max(axis=0)
        out = np.zeros((0, 2))
        while len(out) < k:
            cand = rng.uniform(lo, hi, size=(max(2 * (k - len(out)), 64), 2))
            out = np.vstack([out, cand[points_in_convex_polygon(cand, self.polygon)]])
        return out[:k]


def sampling_set(stance: Stance) -> SamplingSet:
    """U ⊇ initial Y_outer with area(U) = 2 α0, so P(first query needs an update) = 1/2.

    U is the initial outer polygon scaled about its centroid. If the initial inner polygon is
    larger than the gap (then no such U exists), U is the outer polygon itself and the
    probability is reported as it is.
    """
    approx = RegionApproximation(stance)
    approx.initialize()
    outer = approx.outer_vertices()
    alpha0 = approx.gap()
    area_outer = polygon_area(outer)
    scale = math.sqrt(max(2.0 * alpha0 / area_outer, 1.0))
    centre = outer.mean(axis=0)
    U = centre + scale * (outer - centre)
    return SamplingSet(U, alpha0 / polygon_area(U))


def checkpoints(kmax: int, count: int = 41) -> np.ndarray:
    """Log-spaced query counts 1..kmax (unique integers)."""
    return np.unique(np.round(np.logspace(0, math.log10(kmax), count)).astype(int))


@dataclass
class AmortisationResult:
    """SOCP counts against k, PROJECT's costs, crossovers, Theorem 2 and a correctness check."""

    ks: np.ndarray
    socps: np.ndarray  # runs × len(ks)
    project_socps: dict[float, int]
    project_misclassified: dict[float, float]
    theorem2: list[dict[str, float]] = field(default_factory=list)
    misclassified: int = 0
    checked: int = 0
    sampling: SamplingSet | None = None

    def rows(self) -> list[dict[str, Any]]:
        """One row per k: TEST-SAMPLE mean/min/max, one SOCP per query, PROJECT at each ε."""
        out = []
        for i, k in enumerate(self.ks):
            col = self.socps[:, i]
            row: dict[str, Any] = {"k": int(k), "test_sample_mean": float(col.mean()),
                                   "test_sample_min": int(col.min()),
                                   "test_sample_max": int(col.max()), "socp_per_query": int(k)}
            for eps, n in self.project_socps.items():
                row[f"project_eps_{eps:g}"] = n
            out.append(row)
        return out

    def crossovers(self) -> list[dict[str, Any]]:
        """Where the curves cross: TEST-SAMPLE vs one SOCP per query and vs each PROJECT."""
        mean = self.socps.mean(axis=0)
        out = []
        below = np.flatnonzero(mean < self.ks)
        out.append({"versus": "one SOCP per query",
                    "k": int(self.ks[below[0]]) if len(below) else None,
                    "meaning": "smallest k at which TEST-SAMPLE needs fewer SOCPs"})
        for eps, n in self.project_socps.items():
            above = np.flatnonzero(mean >= n)
            out.append({"versus": f"PROJECT ε={eps:g} ({n} SOCPs)",
                        "k": int(self.ks[above[0]]) if len(above) else None,
                        "meaning": "smallest k at which precomputing needs no more SOCPs"})
            first = np.flatnonzero(self.ks >= n)
            out[-1]["k_project_beats_per_query"] = int(self.ks[first[0]]) if len(first) else None
        return out


def amortisation(stance: Stance, runs: int, kmax: int, eps_list, seed: int,
                 check: int) -> AmortisationResult:
    """Run TEST-SAMPLE ``runs`` times on ``kmax`` queries uniform in U (see module doc).

    ``check`` queries of the first run are also decided with one SOCP (8) each, to count
    TEST-SAMPLE's misclassifications (there should be none).
    """
    U = sampling_set(stance)
    ks = checkpoints(kmax)
    counts = np.zeros((runs, len(ks)), dtype=int)
    theorem2 = []
    misclassified = 0
    for r in range(runs):
        rng = np.random.default_rng([seed, r])
        pts = U.sample(rng, kmax)
        cache = TestSampleCache(stance)
        answers = np.zeros(kmax, dtype=bool)
        prev = 0
        for i, k in enumerate(ks):
            answers[prev:k] = cache.contains_many(pts[prev:k])
            prev = k
            counts[r, i] = cache.socps
        for rec in cache.update_log:
            bound = theorem2_bound(rec.alpha0, cache.eps)
            theorem2.append({"run": r, "alpha0": rec.alpha0, "iterations": rec.iterations,
                             "bound": bound,
                             "ratio": rec.iterations / bound if bound > 0 else math.inf})
        if r == 0 and check:
            truth = SocpPerQuery(stance).contains_many(pts[:check])
            misclassified = int(np.sum(truth != answers[:check]))
    project_socps, project_wrong = {}, {}
    rng = np.random.default_rng([seed, 10**6])
    probe = U.sample(rng, 2000)
    inside = TestSampleCache(stance).contains_many(probe)
    # One PROJECT run to the smallest ε gives every larger ε on the way: its refinement
    # order does not depend on ε.
    approx = RegionApproximation(stance)
    for eps in sorted(eps_list, reverse=True):
        approx.refine_to(eps)
        project_socps[eps] = approx.socps
        got = points_in_convex_polygon(probe, approx.inner_vertices())
        project_wrong[eps] = float(np.mean(got != inside))
    return AmortisationResult(ks, counts, project_socps, project_wrong, theorem2,
                              misclassified, check, U)


def plot_fig9(res: AmortisationResult, path: Path, title: str) -> Path:
    """SOCPs against k on log-log axes, TEST-SAMPLE's min–max range shaded."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 5))
    ks = res.ks
    mean = res.socps.mean(axis=0)
    ax.fill_between(ks, res.socps.min(axis=0), res.socps.max(axis=0), color="tab:blue",
                    alpha=0.2, label="TEST-SAMPLE, min–max over runs")
    ax.loglog(ks, mean, "-", color="tab:blue", lw=2,
              label=f"TEST-SAMPLE, mean of {res.socps.shape[0]} runs")
    ax.loglog(ks, ks, "--", color="k", label="one SOCP (8) per query")
    styles = ["tab:red", "tab:orange", "tab:purple", "tab:brown", "tab:olive"]
    for (eps, n), colour in zip(res.project_socps.items(), styles * 3, strict=False):
        ax.loglog(ks, np.full(len(ks), n), ":", color=colour, lw=1.5,
                  label=f"PROJECT ε={eps:g} m² (precomputed)")
    ax.set_xlabel("number of queries k")
    ax.set_ylabel("number of SOCPs solved")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title(title)
    return save(fig, path)


def snapshots(stance: Stance, counts=(1, 10, 50, 100), seed: int = 0):
    """Fig. 10: the queries and (inner, outer) after each number of queries in ``counts``."""
    U = sampling_set(stance)
    rng = np.random.default_rng([seed, 10])
    pts = U.sample(rng, max(counts))
    cache = TestSampleCache(stance)
    out = []
    prev = 0
    for k in counts:
        cache.contains_many(pts[prev:k])
        prev = k
        out.append({"k": k, "inner": cache.inner.copy(), "outer": cache.outer.copy(),
                    "points": pts[:k].copy(), "socps": cache.socps})
    return out, U


def plot_fig10(snaps, U: SamplingSet, path: Path, title: str) -> Path:
    """Four panels: inner polygon, outer polygon, and the gap between them shaded."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(9, 8), sharex=True, sharey=True)
    u = closed(U.polygon)
    for ax, s in zip(axes.ravel(), snaps, strict=False):
        o, i = closed(s["outer"]), closed(s["inner"])
        ax.plot(u[:, 0], u[:, 1], color="0.7", lw=0.8, label="sampling set U")
        ax.fill(o[:, 0], o[:, 1], color="tab:red", alpha=0.3, label="gap (outer − inner)")
        ax.fill(i[:, 0], i[:, 1], color="white")
        ax.fill(i[:, 0], i[:, 1], color="tab:green", alpha=0.4, label="inner")
        ax.plot(o[:, 0], o[:, 1], color="tab:red", lw=0.8)
        ax.plot(s["points"][:, 0], s["points"][:, 1], "k.", ms=3, label="queries")
        ax.set_title(f"after {s['k']} queries ({s['socps']} SOCPs)")
        ax.set_aspect("equal", adjustable="box")
        ax.grid(alpha=0.3)
        ax.set_xlabel("CM x (m)")
        ax.set_ylabel("CM y (m)")
    axes[0, 0].legend(fontsize=7, loc="best")
    fig.suptitle(title)
    return save(fig, path)
