"""``stanceplan torques`` and ``stanceplan plan --torque-limits``: the command-line contract."""

from __future__ import annotations

import re
import shutil

import pytest

from experiments.cli import main
from planner.plan_assembly import assemble_plan
from robots import find_start_configuration, load_scenario
from robots.catalog import CATALOG
from robots.scenario import SCENARIO_DIR
from robots.torques import joint_torque_limits


def run(argv, capsys):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def standing(tmp_path_factory):
    """A one-configuration plan of climber-wall-torques (made with torque limits)."""
    sc = load_scenario("climber-wall-torques")
    q, _ = find_start_configuration(sc, margin=0.01)
    robot = sc.robot()
    plan = assemble_plan(robot, sc.terrain, [], (sc.start_stance, robot.to_x(q)),
                         start=sc.start_stance, margin=0.01, resolution=0.05, stats={},
                         torque_limits=True)
    path = tmp_path_factory.mktemp("plans") / "standing.json"
    plan.save(path)
    return plan, path


def test_torques_prints_each_steps_largest_ratio_and_draws_it(standing, tmp_path, capsys):
    plan, path = standing
    png = tmp_path / "t.png"
    code, out, err = run(["torques", path, "--plot", png], capsys)
    assert code == 0, err
    lines = out.splitlines()
    assert lines[0].startswith("limits: 12 joints") and "from the plan" in lines[0]
    step = next(line for line in lines if line.startswith("step 0 "))
    ratio = float(re.search(r"max ratio ([\d.]+)", step).group(1))
    assert 0 < ratio <= 1 and "N·m" in step
    assert "0 of 1 configurations over their limits" in lines[-1]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_torques_exits_1_when_a_configuration_is_over_its_limits(standing, tmp_path, capsys):
    plan, _ = standing
    data = plan.to_dict()
    data["joint_torque_limits"] = {j: 0.1 for j in data["joint_torque_limits"]}
    weak = type(plan).from_dict(data)
    path = tmp_path / "weak.json"
    weak.save(path)
    code, out, _ = run(["torques", path], capsys)
    assert code == 1
    assert "1 over the limits" in out and "1 of 1 configurations over their limits" in out


def test_torques_on_bad_input_prints_one_error_line(tmp_path, capsys):
    code, out, err = run(["torques", tmp_path / "missing.json"], capsys)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and err.startswith("error: ")


def test_a_solver_failure_exits_3(standing, monkeypatch, capsys):
    import robots.torques as torques

    original = torques.solver_settings

    def one_iteration():
        s = original()
        s.max_iter = 1
        return s

    monkeypatch.setattr(torques, "solver_settings", one_iteration)
    code, _, err = run(["torques", standing[1]], capsys)
    assert code == 3 and err.startswith("error: solver failure: ")


def climber_copy(tmp_path, extra: str = "", effort_zero: str | None = None):
    """A scenario of climber-wall-torques whose robot is a robot file of the climber (its URDF
    copied, one joint's effort 0 if asked)."""
    data = CATALOG["climber"].data_folder()
    text = (data / "climber.urdf").read_text()
    if effort_zero:
        text = re.sub(rf'(<joint name="{effort_zero}".*?effort=")20(")', r"\g<1>0\2", text,
                      count=1, flags=re.S)
    (tmp_path / "climber.urdf").write_text(text)
    shutil.copy(data / "climber.srdf", tmp_path / "climber.srdf")
    limbs = "".join(f'[limbs.{k}]\nframe = "{k}_foot"\n' for k in ("fl", "hl", "hr", "fr"))
    (tmp_path / "mine.toml").write_text('name = "mine"\nurdf = "climber.urdf"\n'
                                        'srdf = "climber.srdf"\nreference = "standing"\n'
                                        + limbs + extra)
    scenario = tmp_path / "s.toml"
    scenario.write_text((SCENARIO_DIR / "climber-wall-torques.toml").read_text().replace(
        'robot = "climber_torque_limited"', 'robot = "mine.toml"'))
    return scenario


@pytest.mark.parametrize(("extra", "effort_zero", "expected"), [
    ("[torque_limits]\njoints = { fl_knee = -3.0 }\n", None,
     "torque_limits.joints.fl_knee: must be a positive"),
    ("[torque_limits]\nscale = 0.5\n", "hr_knee", "no limit for joint 'hr_knee'"),
    ("", "hr_knee", "joint 'hr_knee' has no effort limit"),
])
def test_plan_with_torque_limits_refuses_negative_or_missing_limits(tmp_path, capsys, extra,
                                                                    effort_zero, expected):
    scenario = climber_copy(tmp_path, extra, effort_zero)
    code, out, err = run(["plan", scenario, "--torque-limits", "--time-limit", "1"], capsys)
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and expected in lines[0], lines


def test_plan_with_torque_limits_says_what_the_torque_test_did(tmp_path, capsys):
    out_plan = tmp_path / "p.json"
    code, out, err = run(["plan", "climber-wall-torques", "--torque-limits", "--time-limit", "3",
                          "--seed", "1", "--out", out_plan], capsys)  # the header: not --quiet
    assert code in (0, 1), err
    limit = max(joint_torque_limits(load_scenario("climber-wall-torques").robot()).values)
    assert f"torque limits {limit:g}–{limit:g} N·m" in err
    assert re.search(r"torque SOCPs \d+, rejected \d+", out)


def test_plan_help_documents_the_torque_limits_option(capsys):
    with pytest.raises(SystemExit):
        main(["plan", "--help"])
    assert "--torque-limits" in capsys.readouterr().out
