"""PNG plots of support regions (matplotlib, imported only when a plot is drawn)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from equilibrium import ProjectResult, Stance, support_polygon


def _closed(poly: np.ndarray) -> np.ndarray:
    return np.vstack([poly, poly[:1]]) if len(poly) else poly


def plot_region(stance: Stance, result: ProjectResult, path: str | Path, *,
                title: str | None = None,
                extra: Sequence[tuple[str, np.ndarray]] = (),
                points: np.ndarray | None = None,
                feasible: np.ndarray | None = None) -> Path:
    """Draw the inner (filled) and outer (outline) regions, contacts and support polygon.

    Args:
        stance: the contacts (drawn as markers, with their normals' horizontal parts).
        result: PROJECT's result.
        path: PNG file to write.
        title: plot title (default: status, areas and SOCP count).
        extra: further labelled polygons (e.g. linearised regions), drawn as dashed outlines.
        points, feasible: optional query points and their answers, drawn as dots.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 6), dpi=120)
    inner, outer = result.inner, result.outer
    if len(inner) >= 3:
        ax.fill(inner[:, 0], inner[:, 1], color="tab:green", alpha=0.35,
                label=f"inner (area {result.area_inner:.4g} m²)")
        o = _closed(outer)
        ax.plot(o[:, 0], o[:, 1], color="tab:green", lw=1.2,
                label=f"outer (area {result.area_outer:.4g} m²)")
    elif len(inner) == 2:
        ax.plot(inner[:, 0], inner[:, 1], color="tab:green", lw=3, label="region (segment)")
    elif len(inner) == 1:
        ax.plot(inner[:, 0], inner[:, 1], "o", color="tab:green", ms=9, label="region (point)")
    sp = support_polygon(stance)
    if len(sp) >= 2:
        s = _closed(sp)
        ax.plot(s[:, 0], s[:, 1], "--", color="tab:gray", lw=1.2, label="support polygon")
    colours = ["tab:orange", "tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan"]
    for (label, poly), colour in zip(extra, colours * 4, strict=False):
        if len(poly):
            p = _closed(poly)
            ax.plot(p[:, 0], p[:, 1], ":", color=colour, lw=1.5, label=label)
    pos = stance.positions
    nrm = stance.normals
    ax.plot(pos[:, 0], pos[:, 1], "k^", ms=8, label="contacts")
    scale = 0.15 * stance.length_scale
    for r, n in zip(pos, nrm, strict=True):
        ax.annotate("", xy=(r[0] + scale * n[0], r[1] + scale * n[1]), xytext=(r[0], r[1]),
                    arrowprops={"arrowstyle": "->", "color": "k", "lw": 0.8})
    if points is not None and feasible is not None:
        ax.plot(points[feasible, 0], points[feasible, 1], ".", color="tab:blue", ms=2,
                label="feasible queries")
        ax.plot(points[~feasible, 0], points[~feasible, 1], ".", color="tab:red", ms=2,
                label="infeasible queries")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("CM x (m)")
    ax.set_ylabel("CM y (m)")
    ax.grid(True, alpha=0.3)
    ax.set_title(title or f"support region: {result.status.value}, {result.socps} SOCPs, "
                 f"gap {result.gap:.2g} m²")
    ax.legend(loc="best", fontsize=8)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
