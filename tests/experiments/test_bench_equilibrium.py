"""The equilibrium benchmark's quick mode runs and its tables say what the issue asks."""

from __future__ import annotations

import csv

from experiments import bench_equilibrium


def test_quick_benchmark_writes_its_tables_and_test_sample_never_misclassifies(tmp_path):
    assert bench_equilibrium.main(["--quick", "--no-hpp", "--out", str(tmp_path)]) == 0
    for name in ("socp_overhead.csv", "cache_hits.csv", "queries.csv", "theorem1.csv",
                 "summary.json", "report.md"):
        assert (tmp_path / name).stat().st_size > 0
    rows = list(csv.DictReader((tmp_path / "queries.csv").open()))
    ts = [r for r in rows if r["method"].startswith("test-sample")]
    assert ts and all(int(r["misclassified"]) == 0 for r in ts)
    per_query = {(r["stance"], r["k"]): int(r["socps"]) for r in rows
                 if r["method"] == "socp-per-query"}
    for r in rows:
        if r["method"] == "test-sample" and int(r["k"]) >= 100:
            assert int(r["socps"]) < per_query[(r["stance"], r["k"])]
    for r in csv.DictReader((tmp_path / "theorem1.csv").open()):
        assert r["holds"] == "True"
