"""Figs. 5 and 13: PROJECT's iterations η against ε, with the bound of Theorem 1.

PROJECT's refinement order does not depend on ε (it always splits the largest triangle), so
one run to the smallest ε gives η(ε) for every ε: the gap α_k after each iteration k. Lemma 7
says α_k ≤ c (η0/(η0 + k))² α0, that is k ≤ η0(√(cα0/α_k) − 1), at every k.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from equilibrium import RegionApproximation, theorem1_bound

from .plotting import pyplot, save


def iterations_vs_eps(approx: RegionApproximation, eps_min: float) -> list[dict[str, Any]]:
    """Refine ``approx`` to ``eps_min``; one row per iteration k: gap α_k, bound, ratio."""
    approx.initialize()
    if approx.pair is None:
        raise ValueError("the region has no interior")
    trace: list[float] = []
    approx.refine_to(eps_min, trace=trace)
    eta0, alpha0 = approx.eta0, approx.alpha0
    rows = []
    for k, gap in enumerate(trace, 1):
        if gap <= 0:
            break
        bound = theorem1_bound(eta0, alpha0, gap)
        rows.append({"iteration": k, "gap": gap, "bound": bound, "ratio": k / bound,
                     "holds": k <= bound * (1 + 1e-9), "eta0": eta0, "alpha0": alpha0})
    return rows


def eta_of_eps(rows: list[dict[str, Any]], eps_grid: np.ndarray) -> np.ndarray:
    """η(ε) = the first k with α_k ≤ ε, for each ε of the grid (0 if α0 ≤ ε)."""
    gaps = np.array([r["gap"] for r in rows])
    alpha0 = rows[0]["alpha0"]
    out = []
    for eps in eps_grid:
        if alpha0 <= eps:
            out.append(0)
            continue
        hit = np.flatnonzero(gaps <= eps)
        out.append(int(hit[0]) + 1 if len(hit) else -1)
    return np.array(out)


def plot_iterations(rows: list[dict[str, Any]], path: Path, title: str,
                    marks: list[int] | None = None) -> Path:
    """Log-log plot of η against ε, measured and bound, and their ratio below."""
    plt = pyplot()
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(7, 7), sharex=True,
                                  gridspec_kw={"height_ratios": [3, 1.3]})
    gaps = np.array([r["gap"] for r in rows])
    ks = np.array([r["iteration"] for r in rows])
    eta0, alpha0 = rows[0]["eta0"], rows[0]["alpha0"]
    eps = np.logspace(np.log10(gaps.min()), np.log10(alpha0), 400)
    bound = [theorem1_bound(eta0, alpha0, e) for e in eps]
    ax.loglog(gaps, ks, "-", color="tab:blue", lw=1.5, label="PROJECT, measured η")
    ax.loglog(eps, bound, "--", color="tab:red", lw=1.2,
              label="Theorem 1: η0(√(cα0/ε) − 1)")
    if marks:
        m = [k for k in marks if k <= len(rows)]
        ax.loglog(gaps[np.array(m) - 1], m, "ko", ms=5, label="k = 5η0/9 · … (equality)")
    ax.set_ylabel("iterations η")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    ax.set_title(title)
    ax2.semilogx(gaps, ks / np.array([r["bound"] for r in rows]), color="tab:blue", lw=1)
    ax2.axhline(1.0, color="tab:red", ls="--", lw=1)
    ax2.set_ylabel("η / bound")
    ax2.set_xlabel("area gap ε = area(outer) − area(inner) (m²)")
    ax2.grid(alpha=0.3, which="both")
    ax.invert_xaxis()
    return save(fig, path)
