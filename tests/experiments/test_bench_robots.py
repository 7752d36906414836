"""The robots benchmark's quick mode runs and reports sane numbers."""

from __future__ import annotations

import json

from experiments import bench_robots


def test_quick_robot_benchmark_projects_and_tests_equilibrium(tmp_path):
    assert bench_robots.main(["--quick", "--out", str(tmp_path)]) == 0
    rows = json.loads((tmp_path / "robots.json").read_text())
    assert {r["robot"] for r in rows} == {"climber", "solo12"}
    for r in rows:
        assert r["proj4_success"] >= 0.5 and r["com_us"] > 0
        assert 0.0 <= r["samples4_cm_in_region"] <= 1.0
