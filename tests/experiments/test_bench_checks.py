"""The collision-check benchmark's quick mode runs, and the hulls are never unsafe."""

from __future__ import annotations

import json
import re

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


def test_replay_mode_runs_the_validity_check_over_a_plan(tmp_path, capsys):
    from planner import PlannerSettings, plan_scenario
    from robots import load_scenario

    result = plan_scenario(load_scenario("talos-wall-lean"),
                           PlannerSettings(seed=1, time_limit=60))
    assert result.found
    plans = tmp_path / "plans"
    plans.mkdir()
    result.plan.save(plans / "plan.json")
    assert bench_checks.main(["--replay", "1", "--plans", f"talos-wall-lean={plans}"]) == 0
    line = capsys.readouterr().out.strip().splitlines()[-1]
    match = re.match(r"talos-wall-lean: (\d+) configurations \((\d+) valid\)", line)
    assert match, line
    assert int(match[1]) >= len(result.plan.configurations()) > 0
    assert match[1] == match[2]  # a verified plan's configurations all pass the check
    assert bench_checks.main(["--replay", "1"]) == 2  # no plans: one error line
    assert capsys.readouterr().err.strip().startswith("error: ")
