"""The margins benchmark's quick mode runs and its tables say what the issue asks."""

from __future__ import annotations

import csv
import json

from experiments import bench_margin


def test_quick_margin_benchmark_writes_its_tables_and_never_misclassifies(tmp_path, capsys):
    assert bench_margin.main(["--quick", "--out", str(tmp_path), "--seed", "1"]) == 0
    for name in ("timing.csv", "classification.csv", "bounds.csv", "summary.json",
                 "report.md"):
        assert (tmp_path / name).stat().st_size > 0
    for row in csv.DictReader((tmp_path / "classification.csv").open()):
        assert int(row["misclassified"]) == 0 and int(row["unsafe"]) == 0
    for row in csv.DictReader((tmp_path / "bounds.csv").open()):
        assert row["bracketed"] == "True"
    summary = json.loads((tmp_path / "summary.json").read_text())
    for stance in summary["stances"].values():
        timing = stance["timing"]
        assert timing["queries"] == summary["settings"]["queries"]
        assert timing["ratio_cold"] > 0 and timing["ratio_warm"] > 0  # measured, not asserted
    assert "contains(y, margin=r) against contains(y)" in (tmp_path / "report.md").read_text()
    capsys.readouterr()
