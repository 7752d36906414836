"""The paper reproduction's quick run: every claim checked from the CSV files it writes."""

from __future__ import annotations

import json
import math

import pytest

from equilibrium import PROJECT_BOUND_CONSTANT, project, support_polygon, theorem1_bound
from equilibrium.polygons import convex_intersection, polygon_area
from experiments.cli import main
from experiments.paper import paper_tripod, tight_example
from experiments.paper.table import read_csv


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    assert main(["experiment", "paper", "--quick", "--out", str(out), "--seed", "7"]) == 0
    return out


def test_every_figure_has_a_plot_and_a_table(paper_run):
    for stem in ("fig5_iterations", "fig13_tight", "fig9_paper_tripod", "fig10_snapshots",
                 "fig6_paper_tripod", "fig6_slope_quadruped", "fig6_wall_climber",
                 "fig9_slope_quadruped", "fig9_wall_climber"):
        assert (paper_run / f"{stem}.png").read_bytes()[:4] == b"\x89PNG"
        assert (paper_run / f"{stem}.csv").stat().st_size > 0
    report = (paper_run / "report.md").read_text()
    assert "does not hold" not in report
    for fig in ("Fig. 5", "Fig. 6", "Fig. 9", "Fig. 10", "Figs. 12–13", "Theorem 2"):
        assert fig in report


def test_theorem_1_holds_at_every_iteration_of_fig_5(paper_run):
    rows = read_csv(paper_run / "fig5_iterations.csv")
    assert len(rows) > 100
    for r in rows:
        k, gap = int(r["iteration"]), float(r["gap"])
        assert k <= theorem1_bound(int(r["eta0"]), float(r["alpha0"]), gap) * (1 + 1e-9)


def test_the_tight_example_meets_theorem_1_within_one_percent(paper_run):
    rows = read_csv(paper_run / "fig13_tight.csv")
    marks = [r for r in rows if r["equality_point"] == "True"]
    assert len(marks) >= 4
    for r in marks:
        assert float(r["ratio"]) == pytest.approx(1.0, abs=0.01)
    assert all(float(r["ratio"]) <= 1.001 for r in rows)


def test_tight_example_splits_each_triangle_into_two_eighths():
    approx = tight_example().approximation()
    p = approx.pair.area[0]
    assert approx.pair.area == pytest.approx([p] * 9, rel=1e-9)
    new = approx.refine_edge(0)
    assert [approx.pair.area[j] for j in new] == pytest.approx([p / 8, p / 8], rel=1e-4)
    assert theorem1_bound(9, 9 * p, 9 * p * (1 - 15 / 36)) == pytest.approx(5.0)
    assert pytest.approx(343 / 243) == PROJECT_BOUND_CONSTANT


def test_fig_9_has_crossovers_and_test_sample_never_misclassifies(paper_run):
    summary = json.loads((paper_run / "summary.json").read_text())
    for name, res in summary["fig9"].items():
        assert res["misclassified"] == 0 and res["checked"] > 0, name
    tripod = summary["fig9"]["paper_tripod"]
    assert tripod["update_probability"] == pytest.approx(0.5, abs=1e-6)
    cross = read_csv(paper_run / "fig9_paper_tripod_crossovers.csv")
    per_query = next(c for c in cross if c["versus"] == "one SOCP per query")
    assert per_query["k"] and 1 < int(per_query["k"]) < 100
    assert any(c["k"] for c in cross if c["versus"].startswith("PROJECT"))
    rows = read_csv(paper_run / "fig9_paper_tripod.csv")
    assert float(rows[-1]["test_sample_mean"]) < 0.1 * int(rows[-1]["k"])


def test_theorem_2_holds_for_every_update(paper_run):
    rows = read_csv(paper_run / "theorem2.csv")
    assert rows
    for r in rows:
        bound = float(r["bound"])
        assert int(r["iterations"]) <= math.ceil(bound - 1e-12)


def test_approximations_are_wrong_where_the_paper_says(paper_run):
    rows = read_csv(paper_run / "misclassification.csv")
    ts = [r for r in rows if r["method"] == "TEST-SAMPLE"]
    assert all(float(r["misclassified_rate"]) == 0.0 for r in ts)
    tripod_sp = next(r for r in rows if r["stance"] == "paper_tripod"
                     and r["method"] == "support polygon")
    assert float(tripod_sp["misclassified_rate"]) > 0.1
    lin = [r for r in rows if r["stance"] == "paper_tripod" and r["method"] == "linearised"]
    rates = [float(r["misclassified_rate"]) for r in lin]
    assert rates[0] > rates[-1]  # 4 sides worse than 32
    assert all(float(r["false_stable_rate"]) == 0.0 for r in lin)  # inscribed: conservative


def test_the_paper_tripods_support_polygon_misses_its_region_entirely():
    stance = paper_tripod()
    region = project(stance, 1e-6)
    assert polygon_area(convex_intersection(support_polygon(stance), region.inner)) == 0.0
