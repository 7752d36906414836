"""How often the approximations people use answer wrongly, on random CM positions.

Truth is one SOCP (8) per position. The support polygon and k-sided inscribed linearisations
are tested on the same positions: *false stable* answers accept a CM that is not in
equilibrium, *false unstable* ones reject one that is.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from equilibrium import (
    SocpPerQuery,
    Stance,
    TestSampleCache,
    linearized_region,
    points_in_convex_polygon,
    project,
    support_polygon,
)

from .fig6_approximations import DEFAULT_SIDES


def query_box(stance: Stance) -> tuple[np.ndarray, np.ndarray]:
    """A box around the contacts and the region, padded by a quarter of its size."""
    region = project(stance, 1e-3)
    pts = np.vstack([stance.positions[:, :2]] + ([region.outer] if len(region.outer) else []))
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.25 * np.maximum(hi - lo, 0.05)
    return lo - pad, hi + pad


def misclassification_rates(stance: Stance, n: int, seed: int,
                            sides=DEFAULT_SIDES) -> list[dict[str, Any]]:
    """One row per method: rate of wrong, false-stable and false-unstable answers."""
    rng = np.random.default_rng(seed)
    lo, hi = query_box(stance)
    pts = rng.uniform(lo, hi, size=(n, 2))
    truth = SocpPerQuery(stance).contains_many(pts)
    methods: list[tuple[str, Any, np.ndarray]] = [
        ("TEST-SAMPLE", "", TestSampleCache(stance).contains_many(pts)),
        ("support polygon", "", points_in_convex_polygon(pts, support_polygon(stance))),
    ]
    for k in sides:
        lin = linearized_region(stance, k)
        methods.append(("linearised", k, points_in_convex_polygon(pts, lin.inner)
                        if len(lin.inner) >= 3 else np.zeros(n, dtype=bool)))
    rows = []
    for name, k, got in methods:
        rows.append({"method": name, "sides": k, "queries": n,
                     "feasible_fraction": float(truth.mean()),
                     "misclassified_rate": float(np.mean(got != truth)),
                     "false_stable_rate": float(np.mean(got & ~truth)),
                     "false_unstable_rate": float(np.mean(~got & truth))})
    return rows
