"""The torque benchmark's quick mode runs and writes what the report promises."""

from __future__ import annotations

import csv
import json

from experiments import bench_torques
from robots import load_scenario
from robots.torques import joint_torque_limits


def test_quick_torque_benchmark_writes_its_tables(tmp_path, capsys):
    assert bench_torques.main(["--quick", "--out", str(tmp_path), "--seed", "1"]) == 0
    for name in ("timing.csv", "rejections.csv", "summary.json", "report.md"):
        assert (tmp_path / name).stat().st_size > 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    (timing,) = summary["timing"]
    assert timing["robot"] == "climber_torque_limited" and timing["points"] == 4
    assert timing["python_us"] > 0 and timing["bare_solve_us"] > 0  # measured, not asserted
    (row,) = csv.DictReader((tmp_path / "rejections.csv").open())
    feasible, rejected = int(row["cm_feasible"]), int(row["rejected"])
    assert feasible > 0 and 0 <= rejected <= feasible and int(row["no_equilibrium"]) == 0
    robot = load_scenario(bench_torques.SCENARIO).robot()
    assert float(row["limit_Nm"]) == max(joint_torque_limits(robot).values)
    assert "update + solve from Python against the bare solve()" in (
        tmp_path / "report.md").read_text()
    capsys.readouterr()
