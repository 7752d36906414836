"""The command line's margins (``test --margin``, ``margin``, ``plan --margin``) and its exit
codes: 2 bad input, 3 internal or solver failure, 141 broken pipe."""

from __future__ import annotations

import math
import subprocess
import sys
import typing
from pathlib import Path

import numpy as np
import pytest

import experiments.cli as cli
from equilibrium import SolverError, Stance, TestSampleCache
from experiments.cli import main

STANCES = Path(__file__).resolve().parents[2] / "experiments" / "stances"
TRIPOD = STANCES / "tripod_steep.json"


def run(argv, capsys):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def write_points(tmp_path: Path, pts: np.ndarray, name: str = "p.csv") -> Path:
    path = tmp_path / name
    path.write_text("x,y\n" + "\n".join(f"{x!r},{y!r}" for x, y in pts.tolist()) + "\n")
    return path


@pytest.fixture
def points(tmp_path):
    rng = np.random.default_rng(3)
    pts = rng.uniform([-0.3, -0.4], [1.5, 0.5], size=(200, 2))
    return pts, write_points(tmp_path, pts)


def test_test_with_a_margin_prints_the_certified_disc_answers(points, capsys):
    pts, csv = points
    code, out, err = run(["test", TRIPOD, csv, "--margin", "0.02"], capsys)
    assert code == 0, err
    lines = out.strip().splitlines()
    assert lines[0] == "x,y,feasible" and len(lines) == len(pts) + 1
    got = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    assert np.array_equal(got[:, :2], pts)
    cache = TestSampleCache(Stance.load(TRIPOD))
    assert got[:, 2].astype(bool).tolist() == [cache.contains(p, margin=0.02) for p in pts]
    plain = run(["test", TRIPOD, csv], capsys)[1].strip().splitlines()
    # A disc inside the region has its centre inside: margin answers imply plain ones.
    assert all(p.endswith(",1") for p, m in zip(plain[1:], lines[1:], strict=True)
               if m.endswith(",1"))
    assert err.count("\n") == 1 and "margin=0.02" in err


@pytest.mark.parametrize("method", ["socp", "project"])
def test_test_with_a_margin_works_with_every_method(points, capsys, method):
    pts, csv = points
    code, out, err = run(["test", TRIPOD, csv, "--margin", "0.02", "--method", method], capsys)
    assert code == 0, err
    assert len(out.strip().splitlines()) == len(pts) + 1


def test_margin_prints_bounds_in_input_order_with_a_summary(points, capsys):
    pts, csv = points
    code, out, err = run(["margin", TRIPOD, csv, "--accuracy", "1e-3"], capsys)
    assert code == 0, err
    lines = out.strip().splitlines()
    assert lines[0] == "x,y,lower,upper" and len(lines) == len(pts) + 1
    got = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    assert np.array_equal(got[:, :2], pts)
    assert np.all(got[:, 2] <= got[:, 3]) and np.all(got[:, 3] - got[:, 2] <= 1e-3)
    cache = TestSampleCache(Stance.load(TRIPOD))
    for (x, y, lo, hi) in got[::20]:
        b = cache.margin((x, y), 1e-3)
        assert max(lo, b.lower) <= min(hi, b.upper) + 1e-9
    assert err.count("\n") == 1 and "queries=200" in err and "socps=" in err


def test_margin_of_an_empty_region_is_minus_infinity(tmp_path, capsys):
    csv = write_points(tmp_path, np.array([[0.0, 0.0]]))
    code, out, _err = run(["margin", STANCES / "quadruped_incline.json", csv], capsys)
    assert code == 0
    x, y, lo, hi = out.strip().splitlines()[1].split(",")
    assert float(lo) == float(hi) == -math.inf


@pytest.mark.parametrize("argv", [
    ["test", TRIPOD, "{csv}", "--margin", "-0.01"],
    ["test", TRIPOD, "{csv}", "--margin", "nan"],
    ["test", TRIPOD, "{csv}", "--margin", "wide"],
    ["margin", TRIPOD, "{csv}", "--accuracy", "-1"],
    ["margin", TRIPOD, "{csv}", "--accuracy", "0"],
    ["margin", TRIPOD, "{csv}", "--accuracy", "inf"],
    ["margin", TRIPOD, "{csv}", "--eps", "0"],
    ["margin", TRIPOD, "/nonexistent.csv"],
    ["margin", "/nonexistent.json", "{csv}"],
    ["margin", TRIPOD],
    ["plan", "climber-wall", "--margin", "-0.01"],
])
def test_bad_margin_input_gives_one_error_line_and_exit_2(points, capsys, argv):
    _pts, csv = points
    code, _out, err = run([str(a).replace("{csv}", str(csv)) for a in argv], capsys)
    assert code == 2 and err.startswith("error: ") and err.count("\n") == 1


def test_bad_csv_rows_for_margin_name_their_line(tmp_path, capsys):
    csv = tmp_path / "bad.csv"
    csv.write_text("x,y\n0.1,0.2\n0.3,abc\n")
    code, _out, err = run(["margin", TRIPOD, csv], capsys)
    assert code == 2 and ":3:" in err and err.count("\n") == 1


def test_a_solver_failure_exits_3_with_one_line(points, capsys, monkeypatch):
    _pts, csv = points

    def broken(self, point, margin=0.0):
        raise SolverError("Clarabel could not solve (8): NumericalError", status="NumericalError")

    monkeypatch.setattr(TestSampleCache, "contains", broken)
    code, out, err = run(["test", TRIPOD, csv], capsys)
    assert code == 3 and out == ""
    assert err.startswith("error: solver failure: ") and err.count("\n") == 1
    assert "NumericalError" in err and "Traceback" not in err


def test_an_internal_error_exits_3_and_a_traceback_only_when_debugging(points, capsys,
                                                                        monkeypatch):
    _pts, csv = points

    def buggy(self, point, accuracy=None):
        raise ZeroDivisionError("float division by zero")

    monkeypatch.setattr(TestSampleCache, "margin", buggy)
    monkeypatch.delenv("STANCEPLAN_DEBUG", raising=False)
    code, _out, err = run(["margin", TRIPOD, csv], capsys)
    assert code == 3 and err.count("\n") == 1
    assert err.startswith("error: internal error: ZeroDivisionError: float division by zero")
    monkeypatch.setenv("STANCEPLAN_DEBUG", "1")
    code, _out, err = run(["margin", TRIPOD, csv], capsys)
    assert code == 3 and "Traceback" in err
    assert err.strip().splitlines()[-1].startswith("error: internal error: ")


class _FakePlanner:
    """Stands in for planner.StancePlanner: records the settings, then fails or finds none."""

    seen: typing.ClassVar[list] = []
    error: typing.ClassVar[Exception | None] = None

    def __init__(self, scenario, settings, heuristic=None, progress=None):
        _FakePlanner.seen.append(settings)

    def solve(self):
        if _FakePlanner.error is not None:
            raise _FakePlanner.error
        raise AssertionError("not reached")


def test_plan_passes_the_margin_and_a_solver_failure_during_the_search_exits_3(capsys,
                                                                              monkeypatch):
    import planner

    monkeypatch.setattr(planner, "StancePlanner", _FakePlanner)
    _FakePlanner.seen = []
    _FakePlanner.error = SolverError("Clarabel could not solve (7): MaxIterations")
    code, _out, err = run(["plan", "climber-wall", "--margin", "0.03", "--quiet"], capsys)
    assert code == 3 and err.strip().splitlines()[-1].startswith("error: solver failure: ")
    assert _FakePlanner.seen[-1].margin == 0.03
    run(["plan", "climber-wall", "--quiet"], capsys)
    from planner.search import DEFAULT_MARGIN

    assert _FakePlanner.seen[-1].margin == DEFAULT_MARGIN
    _FakePlanner.error = RuntimeError("boom")
    code, _out, err = run(["plan", "climber-wall", "--quiet"], capsys)
    assert code == 3 and "error: internal error: RuntimeError: boom" in err


def test_a_broken_pipe_exits_141_quietly(tmp_path):
    rng = np.random.default_rng(0)
    pts = rng.uniform([-0.3, -0.4], [1.5, 0.5], size=(2000, 2))
    text = "x,y\n" + "\n".join(f"{x!r},{y!r}" for x, y in pts.tolist()) + "\n"
    proc = subprocess.Popen([sys.executable, "-m", "experiments.cli", "test", str(TRIPOD), "-",
                             "--method", "project"], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    # Close the reading end before the command writes (it first reads all of stdin): like
    # `| head -1` whatever the pipe's capacity.
    proc.stdout.close()
    proc.stdin.write(text.encode())
    proc.stdin.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == cli.EXIT_BROKEN_PIPE == 141
    assert "Traceback" not in err and "error" not in err


def test_every_subcommand_help_lists_the_exit_codes(capsys):
    for command in ("region", "test", "margin", "plan", "verify"):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        out = capsys.readouterr().out
        assert "exit status" in out and "141" in out and "3 internal" in out


# ---------------------------------------------------------------------- huge and unbounded regions
def test_region_test_and_margin_answer_far_beyond_the_old_box_of_a_huge_bounded_region(
        tmp_path, capsys):
    import json

    from equilibrium import default_box_half_width
    from experiments.bench_huge_regions import opposing_slopes
    from experiments.independent_formulation import PaperFeasibility

    case = opposing_slopes("huge", 60, 50)
    path = tmp_path / "huge.json"
    case.stance.save(path)
    code, out, err = run(["region", path], capsys)
    assert code == 0, err
    doc = json.loads(out)
    old_box = default_box_half_width(case.stance)
    assert doc["status"] == "ok" and doc["box_half_width"] > old_box
    assert "region: ok" in err and "box grown from" in err
    axis = np.array(case.axis)
    pts = np.array([0.5, 0.9, 0.99, 1.01, 1.2])[:, None] * case.analytic_reach * axis
    csv = write_points(tmp_path, pts)
    truth = [PaperFeasibility(case.stance).feasible(p) for p in pts]
    assert truth == [True, True, True, False, False]
    for method in ("test-sample", "project", "socp"):
        code, out, err = run(["test", path, csv, "--method", method], capsys)
        assert code == 0, err
        got = [ln.endswith(",1") for ln in out.strip().splitlines()[1:]]
        assert got == truth, method
        assert "warning" not in err
    code, out, err = run(["margin", path, csv], capsys)
    assert code == 0 and "warning" not in err
    bounds = [[float(v) for v in ln.split(",")[2:]] for ln in out.strip().splitlines()[1:]]
    assert [lo > 0 for lo, _hi in bounds] == truth
    assert all(hi < 0 for (_lo, hi), t in zip(bounds, truth, strict=True) if not t)


def test_an_unbounded_region_says_so_in_one_warning_line(tmp_path, capsys):
    import json

    from experiments.bench_huge_regions import frictionless_chimney

    stance = frictionless_chimney().stance
    path = tmp_path / "chimney.json"
    stance.save(path)
    code, out, err = run(["region", path, "--box", "3"], capsys)
    assert code == 0
    assert json.loads(out)["status"] == "unbounded" and json.loads(out)["box_half_width"] == 3
    assert "clipped to the box of half-width 3 m" in err
    csv = write_points(tmp_path, np.array([[-1.0, 0.0], [-20.0, 0.0]]))
    for argv in (["test", path, csv], ["test", path, csv, "--method", "project"],
                 ["margin", path, csv]):
        code, out, err = run(argv, capsys)
        assert code == 0
        warnings = [ln for ln in err.splitlines() if ln.startswith("warning: ")]
        assert len(warnings) == 1 and "unbounded" in warnings[0] and "--box" in warnings[0]
    code, out, err = run(["test", path, csv], capsys)
    assert out.strip().splitlines()[1:] == ["-1.0,0.0,1", "-20.0,0.0,0"]  # clipped beyond
    code, out, err = run(["test", path, csv, "--box", "30"], capsys)
    assert out.strip().splitlines()[1:] == ["-1.0,0.0,1", "-20.0,0.0,1"]
    code, out, err = run(["test", path, csv, "--method", "socp"], capsys)
    assert "warning" not in err and out.strip().endswith("-20.0,0.0,1")  # no box in (8)
