"""One-step planning's OMPL constraint on a stance that constrains the robot redundantly."""

from __future__ import annotations

import numpy as np
import pytest

from planner.one_step import closure_constraint
from robots import (
    Hold,
    NoFeasibleConfiguration,
    StanceKinematics,
    Terrain,
    find_start_configuration,
    independent_rows,
    load,
    load_scenario,
)
from tests.robots.test_robot_file import SOLO8


@pytest.fixture(scope="module")
def solo8(tmp_path_factory):
    path = tmp_path_factory.mktemp("solo8") / "solo8.toml"
    path.write_text(SOLO8)
    return path


def feet_on_holds(robot, shift: float = 0.0):
    """A terrain with a hold under each foot of the reference posture (holds in line, as
    the legs' planes are), the hind holds ``shift`` (m) sideways; the posture on them."""
    q = robot.q_ref.copy()
    feet = robot.limb_positions(q)
    radius = robot.contact_geometry["fl"].radius
    lowest = min(p[2] for p in feet.values())
    holds = {}
    for limb, p in feet.items():
        dy = shift if limb.startswith("h") else 0.0
        holds[limb] = {"position": (float(p[0]), float(p[1] + dy), 0.0),
                       "normal": (0.0, 0.0, 1.0), "friction": 0.8, "name": limb}
    q[2] -= lowest - radius
    return holds, q


def _ompl_atlas(kin, constraint, x):
    from ompl import base as ob

    n = kin.robot.n_coordinates
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    for i in range(n):
        bounds.setLow(i, float(x[i]) - 4.0)
        bounds.setHigh(i, float(x[i]) + 4.0)
    space.setBounds(bounds)
    css = ob.AtlasStateSpace(space, constraint)
    state = css.allocState()
    state.copy([float(v) for v in x])
    return css, state


def test_a_redundant_stance_gets_a_constraint_omplss_atlas_can_chart(solo8):
    """Solo-8's legs have no sideways joint: four feet down make its 12 contact constraints
    rank 10 (the four lateral ones act on the base's sideways freedoms). The one-step
    planner's constraint keeps 10 independent rows, which OMPL's atlas charts; the whole set
    is what made the atlas fail ('Initial chart creation failed')."""
    from ompl import base as ob

    robot = load(str(solo8), fresh=True)
    holds, q = feet_on_holds(robot)
    terrain = Terrain(tuple(Hold(h["position"], h["normal"], h["friction"], name=h["name"])
                            for h in holds.values()), ())
    kin = StanceKinematics(robot, terrain, {limb: k for k, limb in enumerate(holds)})
    x = robot.to_x(q)
    assert np.max(np.abs(kin.residual(x))) < 1e-9
    J = kin.jacobian(x)
    rows = independent_rows(J)
    assert len(rows) == 10 == np.linalg.matrix_rank(J)
    assert np.linalg.matrix_rank(J[rows]) == 10  # independent, and they span J's rows
    css, state = _ompl_atlas(kin, closure_constraint(kin, x), x)
    css.anchorChart(state)  # raised before

    class Whole(ob.Constraint):  # the full, redundant set: the premise of the reduction
        def __init__(self):
            super().__init__(len(x), kin.codimension, 1e-5)

        def function(self, y, out):
            out[:] = kin.residual(np.asarray(y))

        def jacobian(self, y, out):
            out[:] = kin.jacobian(np.asarray(y))

    css, state = _ompl_atlas(kin, Whole(), x)
    with pytest.raises(RuntimeError, match="chart"):
        css.anchorChart(state)


def test_independent_rows_of_analytic_matrices():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(4, 9))
    assert independent_rows(A).tolist() == [0, 1, 2, 3]
    B = np.vstack([A, A[1] - 2 * A[3], A[0]])  # two dependent rows
    rows = independent_rows(B)
    assert len(rows) == 4 and np.linalg.matrix_rank(B[rows]) == 4
    assert independent_rows(np.zeros((3, 5))).tolist() == []


def test_no_start_posture_names_each_contacts_distance_and_the_rank(solo8, tmp_path):
    """Hind holds 2 cm to the side of the front ones: Solo-8 cannot stand on them."""
    robot = load(str(solo8), fresh=True)
    holds, q = feet_on_holds(robot, shift=0.02)
    text = ['name = "solo8-skew"', f'robot = "{solo8}"', "[terrain]", "holds = ["]
    text += [f'  {{ position = {list(h["position"])}, normal = [0, 0, 1], friction = 0.8, '
             f'name = "{h["name"]}" }},' for h in holds.values()]
    text += ["]", "[start]", "stance = { " + ", ".join(f'{k} = "{k}"' for k in holds) + " }",
             f"base_position = {[float(v) for v in q[:3]]}", "[goal]",
             f"cm_min = [{float(q[0]) + 0.1}, -10.0, -10.0]"]
    path = tmp_path / "solo8-skew.toml"
    path.write_text("\n".join(text) + "\n")
    with pytest.raises(NoFeasibleConfiguration) as info:
        find_start_configuration(load_scenario(path), attempts=3)
    message = str(info.value)
    assert "the nearest attempt left" in message and "mm from their holds" in message
    rank = int(message.split("12 constraints have rank ")[1].split()[0])
    assert rank < 12, message
