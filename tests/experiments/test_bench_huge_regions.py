"""The huge-regions benchmark's quick mode runs and its table says what issue 13 asks."""

from __future__ import annotations

import csv
import json

from experiments import bench_huge_regions


def test_quick_huge_regions_benchmark_passes_and_writes_its_table(tmp_path, capsys):
    assert bench_huge_regions.main(["--quick", "--out", str(tmp_path), "--seed", "1"]) == 0
    for name in ("stances.csv", "summary.json", "report.md"):
        assert (tmp_path / name).stat().st_size > 0
    rows = {r["stance"]: r for r in csv.DictReader((tmp_path / "stances.csv").open())}
    assert rows["slopes60_reach50"]["status"] == "ok"
    assert rows["slopes60_reach50"]["fixed_box"] == "unbounded"  # what it used to say
    assert float(rows["slopes60_reach50"]["reach_L"]) > 40
    assert int(rows["slopes60_reach50"]["beyond_old_box"]) > 0
    assert rows["chimney_one_way"]["status"] == "unbounded"
    for r in rows.values():
        assert int(r["misclassified"]) == 0 and r["ok"] == "True"
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["settings"]["quick"] is True
    assert "| stance | expected | status |" in (tmp_path / "report.md").read_text()
    capsys.readouterr()
