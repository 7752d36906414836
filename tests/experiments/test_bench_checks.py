"""The collision-check benchmark's quick mode runs, and the hulls are never unsafe."""

from __future__ import annotations

import json

from experiments import bench_checks


def test_quick_check_benchmark_compares_hulls_with_meshes(tmp_path):
    assert bench_checks.main(["--quick", "--out", str(tmp_path)]) == 0
    rows = json.loads((tmp_path / "checks.json").read_text())
    assert {r["scenario"].split()[0] for r in rows} == set(bench_checks.QUICK_SCENARIOS)
    for r in rows:
        assert r["checks"] > 1 and r["hull_us"] > 0 and r["exact_us"] > 0
        assert r["unsafe"] == 0  # hulls contain the meshes
        assert r["hull_only"] == 0  # a hull hit the meshes do not confirm is set aside
        assert r["validity_us"] > 0 and 0 <= r["invalid"] <= r["checks"]


def test_bad_plans_argument_is_one_error_line(tmp_path, capsys):
    assert bench_checks.main(["--quick", "--samples", "0", "--out", str(tmp_path),
                              "--plans", "talos-walk"]) == 2
    assert capsys.readouterr().err.strip().splitlines()[-1].startswith("error: ")
