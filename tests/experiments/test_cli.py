"""The command-line contract: ``stanceplan region`` and ``stanceplan test``."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from equilibrium import SocpPerQuery, Stance
from experiments.cli import main

STANCES = Path(__file__).resolve().parents[2] / "experiments" / "stances"
TRIPOD = STANCES / "tripod_steep.json"


def run(argv, capsys):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_region_writes_the_documented_json_and_a_plot(tmp_path, capsys):
    out_json, out_png = tmp_path / "r.json", tmp_path / "r.png"
    code, _out, err = run(["region", TRIPOD, "--eps", "1e-4", "--json", out_json,
                          "--plot", out_png], capsys)
    assert code == 0, err
    doc = json.loads(out_json.read_text())
    assert {"status", "inner", "outer", "area_inner", "area_outer", "socps"} <= set(doc)
    assert doc["status"] == "ok"
    assert doc["area_outer"] - doc["area_inner"] <= 1e-4
    assert all(len(p) == 2 for p in doc["inner"])
    assert out_png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_region_prints_json_to_stdout_without_json_option(capsys):
    code, out, err = run(["region", STANCES / "quadruped_incline.json"], capsys)
    assert code == 0
    doc = json.loads(out)
    assert doc["status"] == "empty" and doc["inner"] == [] and doc["area_inner"] == 0.0
    assert "region: empty" in err


def test_test_prints_answers_in_input_order_with_a_summary(tmp_path, capsys):
    rng = np.random.default_rng(0)
    pts = rng.uniform([-0.3, -0.4], [1.5, 0.5], size=(300, 2))
    csv = tmp_path / "p.csv"
    csv.write_text("x,y\n" + "\n".join(f"{x!r},{y!r}" for x, y in pts.tolist()) + "\n")
    truth = SocpPerQuery(Stance.load(TRIPOD)).contains_many(pts)
    for method in ("test-sample", "socp", "project"):
        code, out, err = run(["test", TRIPOD, csv, "--method", method], capsys)
        assert code == 0, err
        lines = out.strip().splitlines()
        assert lines[0] == "x,y,feasible" and len(lines) == 301
        got = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
        assert np.array_equal(got[:, :2], pts)
        if method != "project":
            assert np.array_equal(got[:, 2].astype(bool), truth)
        else:  # lookup in PROJECT's inner polygon: misses only points in the gap
            assert (got[:, 2].astype(bool) != truth).sum() <= 3
        assert err.count("\n") == 1 and "queries=300" in err and "socps=" in err


BAD_STANCES = {
    "malformed.json": '{"mass": 1.0, "contacts": [',
    "missing.json": '{"contacts": [{"position": [0,0,0], "normal": [0,0,1], "friction": 1}]}',
    "nan.json": '{"mass": 1.0, "contacts": [{"position": [NaN,0,0], "normal": [0,0,1], '
                '"friction": 1}]}',
    "inf.json": '{"mass": 1.0, "contacts": [{"position": [1e999,0,0], "normal": [0,0,1], '
                '"friction": 1}]}',
    "zero_normal.json": '{"mass": 1.0, "contacts": [{"position": [0,0,0], "normal": [0,0,0], '
                        '"friction": 1}]}',
    "neg_friction.json": '{"mass": 1.0, "contacts": [{"position": [0,0,0], "normal": [0,0,1], '
                         '"friction": -1}]}',
    "neg_mass.json": '{"mass": -1.0, "contacts": [{"position": [0,0,0], "normal": [0,0,1], '
                     '"friction": 1}]}',
    "no_contacts.json": '{"mass": 1.0, "contacts": []}',
    "string_mass.json": '{"mass": "heavy", "contacts": [{"position": [0,0,0], '
                        '"normal": [0,0,1], "friction": 1}]}',
    "list.json": "[1, 2, 3]",
    "typo.json": '{"mass": 1.0, "contacts": [{"position": [0,0,0], "normal": [0,0,1], '
                 '"friction": 1, "max_force": 3}]}',
}


@pytest.mark.parametrize("name", sorted(BAD_STANCES))
@pytest.mark.parametrize("command", ["region", "test"])
def test_bad_stance_files_give_one_error_line_and_exit_2(tmp_path, capsys, name, command):
    path = tmp_path / name
    path.write_text(BAD_STANCES[name])
    csv = tmp_path / "p.csv"
    csv.write_text("x,y\n0,0\n")
    argv = ["region", path] if command == "region" else ["test", path, csv]
    code, _out, err = run(argv, capsys)
    assert code == 2
    assert err.startswith("error: ") and err.count("\n") == 1
    assert "Traceback" not in err


BAD_CSVS = {
    "no_header.csv": ("0.1,0.2\n", "header"),
    "word.csv": ("x,y\n0.1,0.2\n0.3,abc\n", ":3:"),
    "short.csv": ("x,y\n0.1,0.2\n0.1\n", ":3:"),
    "nan.csv": ("x,y\n0.1,0.2\n0.2,0.2\nnan,0.1\n", ":4:"),
    "inf.csv": ("x,y\ninf,0.2\n", ":2:"),
    "empty.csv": ("", "empty"),
}


@pytest.mark.parametrize("name", sorted(BAD_CSVS))
def test_bad_csv_rows_are_reported_with_their_line_number(tmp_path, capsys, name):
    text, expected = BAD_CSVS[name]
    csv = tmp_path / name
    csv.write_text(text)
    code, _out, err = run(["test", TRIPOD, csv], capsys)
    assert code == 2 and err.startswith("error: ") and err.count("\n") == 1
    assert expected in err


@pytest.mark.parametrize("argv", [
    ["region"], ["region", "/nonexistent.json"], ["region", TRIPOD, "--eps", "-1"],
    ["region", TRIPOD, "--eps", "nan"], ["test", TRIPOD, "/nonexistent.csv"],
    ["test", TRIPOD, "x.csv", "--method", "magic"], ["frobnicate"], [],
    ["region", TRIPOD, "--box", "0"], ["region", TRIPOD, "--eps", "0"],
])
def test_bad_arguments_give_one_error_line_and_exit_2(capsys, argv):
    code, _out, err = run(argv, capsys)
    assert code == 2 and err.startswith("error: ") and err.count("\n") == 1


def test_the_console_script_runs_as_a_separate_process(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    proc = subprocess.run([sys.executable, "-m", "experiments.cli", "region", str(bad)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and proc.stderr.startswith("error: ")
    assert "Traceback" not in proc.stderr
    ok = subprocess.run([sys.executable, "-m", "experiments.cli", "region", str(TRIPOD)],
                        capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0 and json.loads(ok.stdout)["status"] == "ok"
