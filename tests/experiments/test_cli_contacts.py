"""Bad contact input on the command line: one ``error:`` line and exit status 2."""

from __future__ import annotations

import json

import pytest

from experiments.cli import main
from robots import load_scenario


def talos_walk_data() -> dict:
    return load_scenario("talos-walk").source_data()


def write(tmp_path, data) -> str:
    path = tmp_path / "scenario.json"
    path.write_text(json.dumps(data))
    return str(path)


def one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), err
    return err[0]


def test_a_sole_larger_than_its_patch_is_refused(tmp_path, capsys):
    data = talos_walk_data()
    sc = load_scenario("talos-walk")
    hold = sc.terrain.holds[sc.start_stance["left_foot"]]
    x, y, z = hold.position
    # A 6 cm square patch under a 19.5 × 11.7 cm sole.
    patch = [[x - 0.03, y - 0.03, z], [x + 0.03, y - 0.03, z], [x + 0.03, y + 0.03, z],
             [x - 0.03, y + 0.03, z]]
    data["terrain"].setdefault("holds", []).append(
        {"position": [x, y, z], "normal": [0, 0, 1], "friction": 0.8, "name": "tiny",
         "patch": patch})
    data["start"]["stance"]["left_foot"] = "tiny"
    assert main(["scenario", "show", write(tmp_path, data)]) == 2
    line = one_error_line(capsys)
    assert "start.stance.left_foot" in line and "does not fit" in line


def test_a_patch_that_is_not_planar_is_refused(tmp_path, capsys):
    data = talos_walk_data()
    data["terrain"]["holds"] = [{"position": [0, 0, 0], "normal": [0, 0, 1], "friction": 0.8,
                                 "patch": [[-1, -1, 0], [1, -1, 0], [1, 1, 0.05], [-1, 1, 0]]}]
    assert main(["scenario", "show", write(tmp_path, data)]) == 2
    assert "terrain.holds[0]" in one_error_line(capsys)


@pytest.mark.parametrize("margin", ["-0.01", "nan"])
def test_a_negative_or_nan_planning_margin_is_refused(capsys, margin):
    assert main(["plan", "talos-walk", "--margin", margin]) == 2
    assert "margin" in one_error_line(capsys)
