"""The planning benchmark's validity replay runs and the exact backends agree."""

from __future__ import annotations

import csv

from experiments import bench_planner


def test_validity_replay_compares_backends_on_the_same_configurations(tmp_path):
    assert bench_planner.main(["--replay", "40", "--scenarios", "climber-wall",
                               "--out", str(tmp_path)]) == 0
    rows = list(csv.DictReader((tmp_path / "validity_replay.csv").open()))
    by = {r["backend"]: r for r in rows}
    assert by["test-sample"]["valid"] == by["socp"]["valid"]  # same answers
    assert int(by["socp"]["socps"]) >= 40 > int(by["test-sample"]["socps"])


def test_summary_counts_success_and_verification(tmp_path):
    rows = [{"scenario": "climber-wall", "backend": "polygon", "found": True, "time_s": 1.0,
             "stance_changes": 4, "equilibrium_time_s": 0.1, "cm_queries": 10, "socps": 0,
             "verified": False, "not_in_equilibrium": 3},
            {"scenario": "climber-wall", "backend": "polygon", "found": False, "time_s": 2.0,
             "stance_changes": None, "equilibrium_time_s": 0.1, "cm_queries": 10, "socps": 0}]
    (summary,) = bench_planner.summarise(rows)
    assert summary["success_rate"] == 0.5 and summary["plans_failing_verify"] == 1
    assert summary["postures_not_in_equilibrium"] == 3
