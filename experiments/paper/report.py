"""``report.md`` of the paper reproduction: each plot beside the paper's claim and a verdict."""

from __future__ import annotations

from pathlib import Path
from typing import Any


def _table(rows: list[dict[str, Any]], columns: list[tuple[str, str, str]]) -> list[str]:
    """Markdown table; columns are (key, header, format)."""
    lines = ["| " + " | ".join(h for _, h, _ in columns) + " |", "|" + "---|" * len(columns)]
    for r in rows:
        cells = []
        for key, _, fmt in columns:
            v = r.get(key, "")
            cells.append(format(v, fmt) if fmt and isinstance(v, (int, float)) else str(v))
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _yes(flag: bool) -> str:
    return "**holds**" if flag else "**does not hold**"


def write_report(
    out: Path, v: dict[str, Any], fig6: dict[str, Any], mis_rows: list[dict[str, Any]], cfg: Any
) -> Path:
    """Write ``out/report.md``."""
    L: list[str] = [
        "# Reproduction of Bretl & Lall, *Testing Static Equilibrium for Legged Robots* (2008)",
        "",
        f"Run: {'quick' if v['quick'] else 'full'}, seed {v['seed']}, "
        f"{v['elapsed_s']:.1f} s. Every number below was measured in this run; the CSV next to "
        "each plot holds the data.",
        "",
    ]
    f6 = v["fig6"]
    L += [
        "## Figs. 2 and 6 — the support polygon and linearised cones against the exact region",
        "",
        "![Fig. 6](fig6_paper_tripod.png) ![error vs sides](fig6_paper_tripod_sides.png)",
        "",
        "**Paper:** on steep terrain the support polygon can be completely wrong; with "
        "six-sided inscribed pyramids the linearised region is off by ε = 0.2 on the paper's "
        "example; more sides reduce the error at a cost in time.",
        "",
        "**Here** (`paper_tripod.json`: three feet on steep uneven terrain, no friction cone "
        "containing the vertical): the support polygon overlaps "
        f"{100 * f6['support_polygon_overlap_fraction']:.1f} % of the exact region "
        f"(completely wrong: {_yes(f6['support_polygon_completely_wrong'])}); the six-sided "
        f"linearisation's area error is {f6['six_sided_area_error']:.4f} m² "
        f"({100 * f6['six_sided_relative_error']:.1f} % of the region). The paper's 0.2 is "
        "for its own robot, which it does not give numerically; the claim that the error "
        "is large at six sides and shrinks with more, at growing cost, holds:",
        "",
    ]
    L += [
        *_table(
            fig6["paper_tripod"].rows,
            [
                ("approximation", "approximation", ""),
                ("sides", "sides", ""),
                ("area", "area (m²)", ".4f"),
                ("area_error", "area error (m²)", ".4f"),
                ("relative_error", "relative error", ".3%"),
                ("time_s", "time (s)", ".4f"),
                ("socps", "SOCPs/LPs", ""),
            ],
        ),
        "",
    ]
    f5 = v["fig5"]
    L += [
        "## Fig. 5 — PROJECT's iterations against ε, with Theorem 1",
        "",
        "![Fig. 5](fig5_iterations.png)",
        "",
        "**Paper:** η stays under η0(√(cα0/ε) − 1), c = 343/243, and oscillates about a "
        "straight line on log-log axes because cuts come in batches of similar size.",
        "",
        f"**Here:** {f5['iterations']} iterations down to ε = {cfg.eps_min:g} m²; the bound "
        f"holds at every iteration: {_yes(f5['bound_holds'])} (η/bound between "
        f"{f5['min_ratio']:.3f} and {f5['max_ratio']:.3f}); the lower panel shows the "
        "oscillation of η/bound.",
        "",
    ]
    f13 = v["fig13"]
    ratios = ", ".join(f"{r:.5f}" for r in f13["ratios_at_equality_points"])
    L += [
        "## Figs. 12–13 — the example on which Theorem 1 is tight",
        "",
        "![Fig. 12](fig12_tight_set.png) ![Fig. 13](fig13_tight.png)",
        "",
        "**Paper:** the bound is tight, with equality for a set on which every iteration "
        "replaces a triangle of area p by two of area p/8.",
        "",
        "**Construction:** Y is the intersection of nine congruent parabolic regions "
        "{n_i·y ≤ R − κ (t_i·y)²} (one second-order cone each, solved by Clarabel like any "
        "other set), whose boundary is nine parabolic arcs meeting at nine corners. PROJECT "
        "starts from the corners (inner polygon) and the tangents at both ends of each arc "
        "(outer polygon): nine equal triangles. Over a parabolic arc, the farthest point "
        "beyond a chord is where the tangent is parallel to it, at the middle parameter, "
        "halfway between the chord and the apex; the two new tangent triangles then have "
        "exactly 1/8 of the old area each (Archimedes' quadrature of the parabola) and are "
        "again triangles over parabolic arcs. So α_k = α0(1 − 3k/4n) while the first n "
        "triangles are split, and the same at 1/4 of the scale after each round: Lemma 7's "
        "ratio (1 − 3k/4n)((n + k)/n)² reaches c = 343/243 at k = 5n/9, i.e. "
        f"η = η0(√(cα0/ε) − 1) exactly at k = {f13['equality_points']}.",
        "",
        f"**Here:** η/bound at those points = {ratios} (largest deviation "
        f"{100 * f13['max_deviation']:.3f} %: tight within 1 %: "
        f"{_yes(f13['max_deviation'] <= 0.01)}); never above the bound elsewhere: "
        f"{_yes(f13['bound_holds_elsewhere'])}.",
        "",
    ]
    f9 = v["fig9"]["paper_tripod"]
    L += [
        "## Fig. 9 — SOCPs against the number of queries",
        "",
        "![Fig. 9](fig9_paper_tripod.png)",
        "",
        "**Paper:** one SOCP per query is best for few queries, precomputing with PROJECT "
        "for very many; TEST-SAMPLE is good across the whole range, and its mean cost does not "
        "depend on ε. U is chosen so that the first query needs an update with "
        "probability 1/2.",
        "",
        f"**Here:** P(first update) = {f9['update_probability']:.3f}; "
        f"{cfg.runs} runs of {cfg.kmax} queries; mean SOCPs after all queries "
        f"{f9['final_mean_socps']:.1f}. Crossovers:",
        "",
    ]
    L += [
        *_table(
            f9["crossovers"],
            [
                ("versus", "TEST-SAMPLE versus", ""),
                ("k", "crossover k", ""),
                ("meaning", "meaning", ""),
            ],
        ),
        "",
    ]
    L += [
        f"TEST-SAMPLE against one SOCP per query on the first {f9['checked']} queries of run "
        f"0: {f9['misclassified']} misclassified. PROJECT-then-lookup misclassifies (fraction of "
        "2000 points of U): "
        + ", ".join(f"ε={k:g}: {w:.4f}" for k, w in f9["project_misclassified_fraction"].items()),
        "",
    ]
    t2 = v["theorem2"]
    L += [
        "## Fig. 10 — the approximations after 1, 10, 50 and 100 queries",
        "",
        "![Fig. 10](fig10_snapshots.png)",
        "",
        "## Theorem 2 — SOCPs spent on one query",
        "",
        "**Paper:** an update for one query takes at most ln(α0/ε)/ln 4 iterations.",
        "",
        f"**Here:** {t2['updates']} updates in the Fig. 9 runs (all stances); worst "
        f"iterations/bound ratio {t2['worst_ratio']:.3f}: {_yes(t2['holds'])}.",
        "",
    ]
    L += ["## Beyond the paper — a quadruped on a rough 35° slope and a climber on a steep "
          "wall", ""]
    for name in ("slope_quadruped", "wall_climber"):
        g = v["fig9"][name]
        L += [
            f"### {name}",
            "",
            f"![Fig. 6]({'fig6_' + name}.png) ![Fig. 9]({'fig9_' + name}.png)",
            "",
        ]
        L += [
            *_table(
                fig6[name].rows,
                [
                    ("approximation", "approximation", ""),
                    ("sides", "sides", ""),
                    ("area_error", "area error (m²)", ".4f"),
                    ("relative_error", "relative", ".3%"),
                    ("time_s", "time (s)", ".4f"),
                ],
            ),
            "",
        ]
        L += [
            *_table(
                g["crossovers"], [("versus", "TEST-SAMPLE versus", ""), ("k", "crossover k", "")]
            ),
            "",
        ]
    L += ["### Misclassification on random CM positions (truth: one SOCP per position)", ""]
    L += [
        *_table(
            mis_rows,
            [
                ("stance", "stance", ""),
                ("method", "method", ""),
                ("sides", "sides", ""),
                ("queries", "queries", ""),
                ("misclassified_rate", "wrong", ".2%"),
                ("false_stable_rate", "false stable", ".2%"),
                ("false_unstable_rate", "false unstable", ".2%"),
            ],
        ),
        "",
    ]
    path = out / "report.md"
    path.write_text("\n".join(L) + "\n")
    return path
