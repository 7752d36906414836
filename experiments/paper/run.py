"""``stanceplan experiment paper``: every result of the paper, as files, with a report.

For each figure a PNG, the CSV behind it, and ``report.md`` setting each plot beside the
paper's claim with a verdict measured in this run. ``--quick`` uses fewer runs and a coarser
ε range (under a minute); the full run takes a few minutes on two cores.
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from equilibrium import RegionApproximation

from . import examples
from .fig5_iterations import iterations_vs_eps, plot_iterations
from .fig6_approximations import compare_approximations, plot_error_vs_sides, plot_fig6
from .fig9_amortisation import amortisation, plot_fig9, plot_fig10, snapshots
from .misclassification import misclassification_rates
from .plotting import closed, pyplot, save
from .table import write_csv


@dataclass(frozen=True)
class PaperSettings:
    """Sizes of the run (full or quick)."""

    eps_min: float
    tight_eps_min: float
    exact_eps: float
    project_eps: tuple[float, ...]
    runs: int
    kmax: int
    check: int
    misclass_points: int
    beyond_runs: int

    @classmethod
    def make(cls, quick: bool) -> PaperSettings:
        """The full run, or the quick one used by the test suite."""
        if quick:
            return cls(1e-5, 1e-5, 1e-5, (1e-2, 1e-3, 1e-4), 20, 1000, 1000, 2000, 10)
        return cls(1e-8, 1e-8, 1e-7, (1e-2, 1e-4, 1e-6, 1e-8), 200, 10000, 10000, 10000, 50)


def _progress(message: str) -> None:
    print(f"[paper] {message}", file=sys.stderr, flush=True)


def tight_marks(n: int, kmax: int) -> list[int]:
    """Iterations at which the tight example meets Theorem 1 with equality: n(14/9 · 2^l − 1)."""
    out: list[int] = []
    level = 0
    while True:
        exact = n * (14 / 9 * 2**level - 1)
        k = round(exact)
        if k > kmax:
            return out
        if abs(exact - k) < 1e-9:
            out.append(k)
        level += 1


def run_paper(out: Path, quick: bool = False, seed: int = 2008,
              progress: Callable[[str], None] = _progress) -> dict[str, Any]:
    """Run every experiment; returns the verdicts (also in ``out/summary.json``)."""
    cfg = PaperSettings.make(quick)
    out.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    verdicts: dict[str, Any] = {"quick": quick, "seed": seed}
    tripod = examples.paper_tripod()
    stances = {"paper_tripod": tripod, "slope_quadruped": examples.slope_quadruped(),
               "wall_climber": examples.wall_climber()}
    for name, stance in stances.items():
        stance.save(out / f"{name}.json")

    # Figs. 2 and 6 (and beyond the paper: the same for the other two stances).
    fig6: dict[str, Any] = {}
    for name, stance in stances.items():
        progress(f"Fig. 6: approximations of {name}")
        cmp = compare_approximations(stance, eps=cfg.exact_eps)
        write_csv(out / f"fig6_{name}.csv", cmp.rows)
        plot_fig6(stance, cmp, out / f"fig6_{name}.png",
                  f"Fig. 6 — {name}: exact region vs. approximations")
        plot_error_vs_sides(cmp.rows, out / f"fig6_{name}_sides.png",
                            f"{name}: linearisation error and time against pyramid sides")
        fig6[name] = cmp
    sp_row = next(r for r in fig6["paper_tripod"].rows if r["approximation"] == "support polygon")
    six = next(r for r in fig6["paper_tripod"].rows if r["sides"] == 6)
    verdicts["fig6"] = {"support_polygon_overlap_fraction": sp_row["overlap_fraction"],
                        "support_polygon_completely_wrong": sp_row["overlap_fraction"] == 0.0,
                        "six_sided_area_error": six["area_error"],
                        "six_sided_relative_error": six["relative_error"]}

    # Fig. 5: iterations against ε on the tripod.
    progress(f"Fig. 5: PROJECT down to ε = {cfg.eps_min:g}")
    rows5 = iterations_vs_eps(RegionApproximation(tripod), cfg.eps_min)
    write_csv(out / "fig5_iterations.csv", rows5)
    plot_iterations(rows5, out / "fig5_iterations.png",
                    "Fig. 5 — PROJECT on the tripod: iterations η against ε")
    verdicts["fig5"] = {"iterations": len(rows5), "bound_holds": all(r["holds"] for r in rows5),
                        "max_ratio": max(r["ratio"] for r in rows5),
                        "min_ratio": min(r["ratio"] for r in rows5)}

    # Figs. 12–13: the tight example.
    progress(f"Figs. 12-13: tight example down to ε = {cfg.tight_eps_min:g}")
    tight = examples.tight_example()
    rows13 = iterations_vs_eps(tight.approximation(), cfg.tight_eps_min)
    marks = tight_marks(tight.n, len(rows13))
    for r in rows13:
        r["equality_point"] = r["iteration"] in marks
    write_csv(out / "fig13_tight.csv", rows13)
    plot_iterations(rows13, out / "fig13_tight.png",
                    f"Fig. 13 — tight example ({tight.n} parabolic arcs): η against ε",
                    marks=marks)
    _plot_fig12(tight, out / "fig12_tight_set.png")
    at_marks = [r for r in rows13 if r["equality_point"]]
    verdicts["fig13"] = {"equality_points": [r["iteration"] for r in at_marks],
                         "ratios_at_equality_points": [r["ratio"] for r in at_marks],
                         "max_deviation": max(abs(r["ratio"] - 1) for r in at_marks),
                         "bound_holds_elsewhere": all(
                             r["ratio"] <= 1 + 1e-3 for r in rows13)}

    # Figs. 9 and 10, Theorem 2; beyond the paper for the other stances.
    fig9: dict[str, Any] = {}
    t2_rows: list[dict[str, Any]] = []
    eps_list = cfg.project_eps
    for name, stance in stances.items():
        runs = cfg.runs if name == "paper_tripod" else cfg.beyond_runs
        progress(f"Fig. 9: {name}, {runs} runs of {cfg.kmax} queries")
        res = amortisation(stance, runs, cfg.kmax, eps_list, seed, cfg.check)
        write_csv(out / f"fig9_{name}.csv", res.rows())
        write_csv(out / f"fig9_{name}_crossovers.csv", res.crossovers())
        plot_fig9(res, out / f"fig9_{name}.png",
                  f"Fig. 9 — {name}: SOCPs to answer k queries (P(first update) = "
                  f"{res.sampling.update_probability:.2f})" if res.sampling else name)
        for row in res.theorem2:
            t2_rows.append({"stance": name, **row})
        fig9[name] = {"crossovers": res.crossovers(), "misclassified": res.misclassified,
                      "checked": res.checked, "update_probability":
                      res.sampling.update_probability if res.sampling else None,
                      "project_misclassified_fraction": res.project_misclassified,
                      "final_mean_socps": float(res.socps.mean(axis=0)[-1])}
    write_csv(out / "theorem2.csv", t2_rows)
    verdicts["fig9"] = fig9
    finite = [r["ratio"] for r in t2_rows if math.isfinite(r["ratio"])]
    verdicts["theorem2"] = {"updates": len(t2_rows), "worst_ratio": max(finite, default=0.0),
                            "holds": all(r["iterations"] <= r["bound"] + 1e-9 or r["bound"] <= 0
                                         for r in t2_rows)}
    progress("Fig. 10: snapshots")
    snaps, U = snapshots(tripod, seed=seed)
    plot_fig10(snaps, U, out / "fig10_snapshots.png",
               "Fig. 10 — TEST-SAMPLE after 1, 10, 50 and 100 queries")
    write_csv(out / "fig10_snapshots.csv", [{"queries": s["k"], "socps": s["socps"],
                                             "inner_vertices": len(s["inner"])} for s in snaps])

    # Misclassification of the approximations.
    mis_rows = []
    for name, stance in stances.items():
        progress(f"misclassification: {name}, {cfg.misclass_points} CM positions")
        for row in misclassification_rates(stance, cfg.misclass_points, seed):
            mis_rows.append({"stance": name, **row})
    write_csv(out / "misclassification.csv", mis_rows)
    verdicts["misclassification"] = {
        "test_sample_errors": sum(r["misclassified_rate"] for r in mis_rows
                                  if r["method"] == "TEST-SAMPLE")}
    verdicts["elapsed_s"] = time.perf_counter() - start
    (out / "summary.json").write_text(json.dumps(verdicts, indent=1, default=str))
    from .report import write_report

    write_report(out, verdicts, fig6, mis_rows, cfg)
    progress(f"done in {verdicts['elapsed_s']:.1f} s: {out / 'report.md'}")
    return verdicts


def _plot_fig12(tight: examples.TightExample, path: Path) -> Path:
    """Fig. 12: the tight set Y (dotted) and the initial gap (shaded)."""
    approx = tight.approximation()
    inner, outer = closed(approx.inner_vertices()), closed(approx.outer_vertices())
    fine = tight.approximation()
    fine.refine_to(1e-9 * tight.radius**2, max_socps=4000)
    y = closed(fine.inner_vertices())
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 6))
    ax.fill(outer[:, 0], outer[:, 1], color="tab:red", alpha=0.25,
            label="initial gap: outer − inner")
    ax.fill(inner[:, 0], inner[:, 1], color="white")
    ax.plot(inner[:, 0], inner[:, 1], color="tab:green", lw=1.2, label="initial inner polygon")
    ax.plot(y[:, 0], y[:, 1], ":", color="k", lw=1.5, label="Y: nine parabolic arcs")
    ax.set_aspect("equal")
    ax.set_xlabel("y1")
    ax.set_ylabel("y2")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title(f"Fig. 12 — tight example (κ = {tight.curvature}, R = {tight.radius})")
    return save(fig, path)
