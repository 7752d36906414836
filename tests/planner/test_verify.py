"""``stanceplan verify`` against plans built here with our own inverse kinematics.

The fixtures do not use the planner (it is what verify must be able to reject): configurations
come from a small Gauss–Newton IK on Pinocchio frame Jacobians that puts each foot sphere on its
hold (centre at hold + radius·normal, the radius read from the collision model) or each TALOS
sole flat on the ground, with a CM task.
"""

from __future__ import annotations

import json
import math

import coal
import numpy as np
import pinocchio as pin
import pytest

from experiments.cli import main
from planner import Plan, PlanFileError, verify_plan
from planner.plan import LimbContact
from robots.catalog import CATALOG
from robots.physical_rules import PENETRATION_TOLERANCE, hold_frame

LIMBS = ("fl", "hl", "hr", "fr")
UP = np.array([0.0, 0.0, 1.0])
GROUND = {"center": [0.0, 0.0, -0.05], "size": [3.0, 3.0, 0.1], "rotation": [0.0, 0.0, 0.0],
          "name": "ground"}


def build(name: str):
    spec = CATALOG[name]
    model, gmodel, _ = pin.buildModelsFromUrdf(str(spec.urdf_path()),
                                               package_dirs=spec.package_dirs(),
                                               root_joint=pin.JointModelFreeFlyer())
    pin.loadReferenceConfigurations(model, str(spec.srdf_path()))
    return spec, model, gmodel


def solve_ik(model, q0, tasks, com_target=None, iterations=200) -> np.ndarray:
    """Gauss–Newton: tasks are (frame id, target position, target rotation or None)."""
    data = model.createData()
    q = q0.copy()
    for _ in range(iterations):
        pin.computeJointJacobians(model, data, q)
        pin.framesForwardKinematics(model, data, q)
        rows, errors = [], []
        for fid, p, R in tasks:
            M = data.oMf[fid]
            J = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
            if R is None:
                rows.append(J[:3])
                errors.append(p - M.translation)
            else:
                rows.append(J)
                errors.append(np.r_[p - M.translation, pin.log3(R @ M.rotation.T)])
        if com_target is not None:
            c = pin.centerOfMass(model, data, q)
            rows.append(pin.jacobianCenterOfMass(model, data, q)[:2])
            errors.append(np.asarray(com_target) - c[:2])
        e = np.concatenate(errors)
        if np.linalg.norm(e) < 1e-11:
            return q
        J = np.vstack(rows)
        q = pin.integrate(model, q, J.T @ np.linalg.solve(J @ J.T + 1e-12 * np.eye(len(e)), e))
    raise AssertionError(f"IK did not converge: {np.linalg.norm(e)}")


def foot_radius(model, gmodel, frame: str) -> float:
    for g in gmodel.geometryObjects:
        if model.frames[g.parentFrame].name == frame and isinstance(g.geometry, coal.Sphere):
            return float(g.geometry.radius)
    raise AssertionError(f"no sphere on {frame}")


class Climber:
    """The climber on flat ground, holds under its standing feet."""

    def __init__(self):
        self.spec, self.model, self.gmodel = build("climber")
        self.fid = {limb: self.model.getFrameId(f"{limb}_foot") for limb in LIMBS}
        self.radius = foot_radius(self.model, self.gmodel, "fl_foot")
        q = self.model.referenceConfigurations["standing"].copy()
        data = self.model.createData()
        pin.framesForwardKinematics(self.model, data, q)
        feet = {limb: data.oMf[f].translation.copy() for limb, f in self.fid.items()}
        q[2] += self.radius - feet["fl"][2]
        self.holds = {limb: np.array([feet[limb][0], feet[limb][1], 0.0]) for limb in LIMBS}
        self.index = {limb: i for i, limb in enumerate(LIMBS)}
        self.q_ref = q
        self.centre = np.mean([self.holds[limb][:2] for limb in LIMBS], axis=0)
        self.towards_hl = (self.holds["hl"][:2] - self.holds["fr"][:2])
        self.towards_hl /= np.linalg.norm(self.towards_hl)
        self.mass = float(sum(i.mass for i in self.model.inertias))

    def q(self, com, lift=None, q0=None, height=0.0):
        """Feet on their holds (``lift``: that foot ``height`` above or below its hold)."""
        tasks = []
        for limb in LIMBS:
            target = self.holds[limb] + self.radius * UP
            if limb == lift:
                target = target + height * UP
            tasks.append((self.fid[limb], target, None))
        return solve_ik(self.model, self.q_ref if q0 is None else q0, tasks, com)

    def plan(self, steps, stances, *, boxes=(GROUND,), margin=0.0, start=None, limbs=None):
        holds = [{"position": self.holds[limb].tolist(), "normal": UP.tolist(), "friction": 0.8,
                  "max_normal_force": None} for limb in LIMBS]
        if limbs is None:
            limbs = {limb: {"frame": f"{limb}_foot", "points": [[0.0, 0.0, 0.0]],
                            "radius": self.radius} for limb in LIMBS}
        doc = {"robot": "climber", "urdf": str(self.spec.urdf_path()), "mass": self.mass,
               "gravity": [0.0, 0.0, -9.81], "holds": holds, "boxes": list(boxes),
               "limbs": limbs,
               "stances": [[{"limb": limb, "hold": self.index[limb]} for limb in s]
                           for s in stances],
               "steps": [{"stance": s, "path": [np.asarray(q).tolist() for q in path]}
                         for s, path in steps],
               "package_dirs": self.spec.package_dirs(), "srdf": str(self.spec.srdf_path()),
               "margin": margin, "stats": {}}
        if start is not None:
            doc["start"] = [{"limb": limb, "hold": self.index[limb]} for limb in start]
        return doc


@pytest.fixture(scope="module")
def climber():
    c = Climber()
    c.slide = [c.q(c.centre + np.array([0.002 * k, 0.0])) for k in range(6)]
    inside = c.centre + 0.03 * c.towards_hl
    c.q_tripod = c.q(inside)
    heights = [0.0, 0.005, 0.01, 0.015, 0.02, 0.015, 0.01, 0.005, 0.0]
    c.lift = [c.q_tripod]
    for h in heights[1:]:
        c.lift.append(c.q(inside, "fr", c.lift[-1], h))
    return c


def four(c) -> dict:
    return c.plan([(0, c.slide)], [LIMBS])


def multi(c, **kwargs) -> dict:
    """Stand on four, lift fr and put it back, stand on four (A, B, A)."""
    return c.plan([(0, [c.q_tripod]), (1, c.lift), (0, [c.lift[-1]])],
                  [LIMBS, LIMBS[:3]], start=LIMBS, **kwargs)


def verify(doc: dict):
    return verify_plan(Plan.from_dict(json.loads(json.dumps(doc))))


# ---------------------------------------------------------------------- valid plans
def test_feet_resting_on_their_holds_verify(climber):
    report = verify(four(climber))
    assert report.ok, report.failures
    assert report.worst_depth_outside_features == 0.0
    assert report.worst_contact_error < 1e-9
    assert any("start stance" in n and "skipped" in n for n in report.notes)


def test_a_plan_whose_urdf_has_moved_is_one_error_line(climber, tmp_path, capsys):
    doc = four(climber)
    doc["urdf"] = str(tmp_path / "gone" / "climber.urdf")
    with pytest.raises(PlanFileError, match="no such file"):
        verify(doc)
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(doc))
    assert main(["verify", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ")


def test_lifting_a_foot_and_putting_it_back_verifies_with_its_start(climber):
    report = verify(multi(climber))
    assert report.ok, report.failures
    assert report.configurations == 11
    assert not any("skipped" in n for n in report.notes)


def test_a_sole_mesh_touching_only_within_its_features_is_accepted(talos):
    """TALOS's sole face is its ankle mesh's lowest face: standing, the mesh touches the ground
    (to round-off: the corners lie 0.45 mm below the sole frame, where the mesh's lowest
    vertex is), within the feature, and that is no collision."""
    report = verify(talos.plan([talos.q]))
    assert report.ok, report.failures
    assert report.worst_depth_inside_features <= PENETRATION_TOLERANCE
    assert report.worst_depth_outside_features == 0.0


# ---------------------------------------------------------------------- one per kind
def test_a_contact_off_its_hold_is_a_contact_violation(climber):
    doc = four(climber)
    doc["holds"][0]["position"][0] += 0.01
    report = verify(doc)
    assert report.count("contact") == len(climber.slide)
    assert report.tallies["contact"].worst == pytest.approx(0.01, abs=1e-6)


def test_a_joint_beyond_its_limit_is_a_joint_limit_violation(climber):
    doc = four(climber)
    upper = climber.model.upperPositionLimit
    doc["steps"][0]["path"][2][8] = float(upper[8]) + 0.01
    report = verify(doc)
    assert report.count("joint limit") == 1
    assert report.tallies["joint limit"].worst == pytest.approx(0.01, abs=1e-9)


def test_a_shin_through_an_obstacle_is_a_penetration_though_the_foot_stands(climber):
    data = climber.model.createData()
    q = climber.slide[0]
    pin.framesForwardKinematics(climber.model, data, q)
    knee = data.oMi[climber.model.getJointId("fl_knee")].translation
    middle = (knee + data.oMf[climber.fid["fl"]].translation) / 2
    block = {"center": middle.tolist(), "size": [0.03, 0.03, 0.03], "rotation": [0, 0, 0]}
    report = verify(climber.plan([(0, [q])], [LIMBS], boxes=(GROUND, block)))
    assert report.count("terrain penetration") == 1
    assert report.worst_depth_outside_features > PENETRATION_TOLERANCE


def test_a_swing_foot_below_the_ground_is_a_penetration(climber):
    inside = climber.centre + 0.03 * climber.towards_hl
    q = climber.q(inside, "fr", climber.q_tripod, -0.02)
    report = verify(climber.plan([(0, [q])], [LIMBS[:3]]))
    assert report.count("terrain penetration") == 1
    assert report.worst_depth_outside_features == pytest.approx(0.02, abs=1e-3)
    assert report.count("equilibrium") == 0


def test_sphere_centres_on_the_holds_sink_the_feet_too_deep(climber):
    """The old convention (frame on the hold) puts the sphere half into the ground."""
    q = climber.slide[0].copy()
    q[2] -= climber.radius
    old = {limb: f"{limb}_foot" for limb in LIMBS}
    report = verify(climber.plan([(0, [q])], [LIMBS], limbs=old))
    assert report.count("contact") == 0
    assert report.count("terrain penetration") >= 1
    # The deepest point, the sphere's bottom, is the feature radius (the sphere's) from the
    # hold: where the exact check resolves places to FEATURE_LOCATION_RESOLUTION, either side.
    deepest = max(report.worst_depth_inside_features, report.worst_depth_outside_features)
    assert deepest == pytest.approx(climber.radius, abs=1e-3)


def test_lift_off_and_touch_down_features_are_active_only_around_their_step(climber):
    bump = {"center": (climber.holds["fr"] + np.array([0, 0, -0.049])).tolist(),
            "size": [0.01, 0.01, 0.1], "rotation": [0, 0, 0]}  # 1 mm above the hold
    assert verify(multi(climber, boxes=(GROUND, bump))).ok
    alone = climber.plan([(0, climber.lift)], [LIMBS[:3]], boxes=(GROUND, bump))
    report = verify(alone)  # no lift-off or touch-down: the foot on its hold is a collision
    assert report.count("terrain penetration") == 2
    assert report.worst_depth_outside_features == pytest.approx(0.001, abs=2e-4)


def test_a_cm_moved_out_of_the_tripod_is_not_in_equilibrium(climber):
    outside = climber.centre - 0.03 * climber.towards_hl
    q = climber.q(outside, "fr", climber.q_tripod, 0.03)
    report = verify(climber.plan([(0, [q])], [LIMBS[:3]]))
    assert report.count("equilibrium") == 1 and report.not_in_equilibrium == 1
    assert report.count("solver failure") == 0


def test_a_margin_within_the_support_polygon_verifies_and_a_larger_one_fails(climber):
    square = np.array([climber.holds[limb][:2] for limb in LIMBS])
    data = climber.model.createData()
    worst = math.inf
    for q in climber.slide:
        c = pin.centerOfMass(climber.model, data, q)[:2]
        for a, b in zip(square, np.roll(square, -1, axis=0), strict=True):
            e = (b - a) / np.linalg.norm(b - a)
            worst = min(worst, abs(float(e[0] * (c - a)[1] - e[1] * (c - a)[0])))
    assert verify(climber.plan([(0, climber.slide)], [LIMBS], margin=0.9 * worst)).ok
    report = verify(climber.plan([(0, climber.slide)], [LIMBS], margin=1.2 * worst))
    assert report.count("margin") >= 1 and report.count("equilibrium") == 0


def test_a_jump_between_configurations_is_a_continuity_violation(climber):
    doc = climber.plan([(0, [climber.slide[0], climber.q_tripod])], [LIMBS])
    report = verify(doc)
    assert report.count("continuity") == 1
    doc = multi(climber)
    doc["steps"][2]["path"][0][2] += 0.001
    assert verify(doc).count("continuity") == 1


def test_stances_differing_by_two_contacts_break_the_sequence(climber):
    doc = climber.plan([(0, [climber.q_tripod]), (1, [climber.q_tripod])],
                       [LIMBS, LIMBS[:2]])
    assert verify(doc).count("stance sequence") == 1


def test_a_repeated_stance_breaks_the_sequence(climber):
    doc = climber.plan([(0, [climber.q_tripod]), (0, [climber.q_tripod])], [LIMBS])
    assert verify(doc).count("stance sequence") == 1


def test_a_first_stance_that_is_not_the_start_breaks_the_sequence(climber):
    doc = climber.plan([(0, climber.slide)], [LIMBS], start=LIMBS[:3])
    report = verify(doc)
    assert report.count("stance sequence") == 1 and not report.ok


def test_a_plan_without_steps_is_rejected(climber):
    doc = climber.plan([], [LIMBS])
    report = verify(doc)
    assert report.count("empty steps") == 1 and not report.ok


def test_a_plan_mass_unlike_the_urdf_is_a_mass_violation(climber):
    doc = four(climber)
    doc["mass"] *= 1.01
    report = verify(doc)
    assert report.count("mass") == 1
    assert report.tallies["mass"].worst == pytest.approx(0.01, rel=1e-6)


# ---------------------------------------------------------------------- TALOS soles
SOLES = {"left_foot": ("left_sole_link", (-0.103, 0.092), (-0.055, 0.062)),
         "right_foot": ("right_sole_link", (-0.103, 0.092), (-0.062, 0.055))}
"""TALOS's soles: the footprint of the ankle's collision mesh in the sole frame (m)."""


class Talos:

    def __init__(self):
        self.spec, self.model, self.gmodel = build("talos")
        q = self.model.referenceConfigurations["half_sitting"].copy()
        data = self.model.createData()
        pin.framesForwardKinematics(self.model, data, q)
        self.corners, self.holds, tasks = {}, [], []
        for limb, (frame, (x0, x1), (y0, y1)) in SOLES.items():
            # TALOS's definition (verify checks a plan's limbs against it): the footprint, on
            # the sole face 0.45 mm below the sole frame.
            corners = np.array(self.spec.limbs[limb].points, dtype=float)
            assert np.allclose(corners[:, :2], [[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
            self.corners[frame] = corners
            M = data.oMf[self.model.getFrameId(frame)]
            centre = M.act(corners.mean(axis=0))
            hold = np.array([centre[0], centre[1], 0.0])
            self.holds.append(hold)
            R = hold_frame(UP, 0.0)
            tasks.append((self.model.getFrameId(frame), hold - R @ corners.mean(axis=0), R))
        self.tasks = tasks
        com = pin.centerOfMass(self.model, data, q)[:2]
        self.com = com
        self.q = solve_ik(self.model, q, tasks, com)

    def tilted(self, degrees: float) -> np.ndarray:
        fid, p, R = self.tasks[0]
        R5 = R @ pin.exp3(np.array([math.radians(degrees), 0.0, 0.0]))
        centre = self.corners["left_sole_link"].mean(axis=0)
        target = p + R @ centre - R5 @ centre
        return solve_ik(self.model, self.q, [(fid, target, R5), self.tasks[1]], self.com)

    def plan(self, path) -> dict:
        limbs = {limb: {"frame": frame, "points": self.corners[frame].tolist()}
                 for limb, (frame, _, _) in SOLES.items()}
        hand = self.spec.limbs["left_hand"]
        limbs["left_hand"] = {"frame": hand.frame, "points": [list(p) for p in hand.points]}
        return {"robot": "talos", "urdf": str(self.spec.urdf_path()),
                "mass": float(sum(i.mass for i in self.model.inertias)),
                "gravity": [0, 0, -9.81],
                "holds": [{"position": h.tolist(), "normal": [0, 0, 1], "friction": 0.8,
                           "max_normal_force": None,
                           "patch": [(h + [x, y, 0]).tolist() for x, y in
                                     ((-0.2, -0.2), (0.2, -0.2), (0.2, 0.2), (-0.2, 0.2))]}
                          for h in self.holds],
                "boxes": [GROUND], "limbs": limbs,
                "stances": [[{"limb": "left_foot", "hold": 0},
                             {"limb": "right_foot", "hold": 1}]],
                "steps": [{"stance": 0, "path": [np.asarray(q).tolist() for q in path]}],
                "package_dirs": self.spec.package_dirs(), "srdf": str(self.spec.srdf_path()),
                "stats": {}}


@pytest.fixture(scope="module")
def talos():
    return Talos()


def test_a_sole_tilted_by_five_degrees_is_a_sole_tilt_violation(talos):
    report = verify(talos.plan([talos.tilted(5.0)]))
    assert report.count("sole tilt") == 1
    assert report.tallies["sole tilt"].worst == pytest.approx(5.0, abs=1e-6)
    assert report.count("contact") == 1


def test_a_sole_outside_its_patch_is_a_patch_violation(talos):
    doc = talos.plan([talos.q])
    doc["holds"][0]["patch"] = [[p[0] + 0.15, p[1], p[2]] for p in doc["holds"][0]["patch"]]
    report = verify(doc)
    assert report.count("patch") == 1
    assert report.tallies["patch"].worst == pytest.approx(0.15 - 0.2 + 0.0975, abs=1e-6)


# ---------------------------------------------------------------------- plan files, CLI
def test_old_plan_files_still_load(tmp_path, climber):
    doc = four(climber)
    doc["limbs"] = {limb: f"{limb}_foot" for limb in LIMBS}
    for key in ("margin",):
        doc.pop(key)
    doc["ignored_pairs"], doc["resolution"] = [["a", "b"]], 0.05
    path = tmp_path / "old.json"
    path.write_text(json.dumps(doc))
    plan = Plan.load(path)
    assert plan.margin == 0.0 and plan.start is None
    assert plan.contact_geometry("fl") == LimbContact("fl_foot", "point", ((0.0, 0.0, 0.0),))
    plan.save(tmp_path / "again.json")
    assert Plan.load(tmp_path / "again.json").to_dict() == plan.to_dict()


@pytest.mark.parametrize(("change", "key"), [
    (lambda d: d["limbs"].update(fl={"frame": "fl_foot", "points": [[0, 0, 0], [1, 0, 0]]}),
     "limbs.fl.points"),
    (lambda d: d["limbs"].update(fl={"frame": "fl_foot",
                                     "points": [[0, 0, 0], [1, 0, 0], [1, 1, 0.01]]}),
     "limbs.fl.points"),
    (lambda d: d["limbs"].update(fl={"frame": "fl_foot", "points": [[0, 0, 0]],
                                     "radius": -0.01}), "limbs.fl.radius"),
    (lambda d: d.update(margin=-0.1), "margin"),
    (lambda d: d["holds"][0].update(patch=[[0, 0, 0], [1, 0, 0], [1, 1, 0.5]]),
     "holds[0].patch"),
    (lambda d: d.update(start=[{"limb": "xx", "hold": 0}]), "start"),
])
def test_malformed_contact_keys_name_the_key(climber, change, key):
    doc = four(climber)
    change(doc)
    with pytest.raises(PlanFileError, match=key.replace("[", r"\[").replace("]", r"\]")):
        Plan.from_dict(doc)


def test_the_command_line_verifies_a_good_plan_and_rejects_a_bad_one(tmp_path, climber,
                                                                     capsys):
    good, bad = tmp_path / "good.json", tmp_path / "bad.json"
    good.write_text(json.dumps(four(climber)))
    doc = four(climber)
    doc["holds"][0]["position"][0] += 0.01
    bad.write_text(json.dumps(doc))
    assert main(["verify", str(good)]) == 0
    out = capsys.readouterr().out
    assert "plan verified" in out and "contact: ok, largest" in out
    assert main(["verify", str(bad)]) == 1
    out = capsys.readouterr().out
    assert "NOT verified" in out and "contact: 6 violations, worst 0.01" in out


# ---------------------------------------------------------------------- independence
def test_our_socp_agrees_with_the_equilibrium_package_on_a_steep_stance():
    """Cross-check against an independent formulation (the equilibrium package's conic form),
    with force limits and a frictionless contact."""
    from equilibrium import Contact, SocpPerQuery, Stance
    from planner.verify.equilibrium_check import ContactPoints, Equilibrium, EquilibriumProblem

    rng = np.random.default_rng(4)
    pos = np.array([[0.3, 0.2, 0.1], [-0.2, 0.3, 0.5], [-0.1, -0.3, 0.2], [0.25, -0.2, 0.8]])
    nrm = np.array([[0.7, 0.1, 0.7], [0.2, -0.9, 0.4], [-0.1, 0.8, 0.6], [-0.9, 0.1, 0.45]])
    nrm /= np.linalg.norm(nrm, axis=1)[:, None]
    mu = np.array([0.8, 0.6, 0.0, 1.0])
    limits = [None, 300.0, None, 150.0]
    mass = 20.0
    truth = SocpPerQuery(Stance.make([Contact.make(p, n, m, f) for p, n, m, f in
                                      zip(pos, nrm, mu, limits, strict=True)], mass))
    ours = EquilibriumProblem.build(ContactPoints(pos, nrm, mu, np.arange(4),
                                                  dict(enumerate(limits))), mass * 9.81)
    pts = rng.uniform([-0.5, -0.5], [0.5, 0.5], size=(300, 2))
    expected = truth.contains_many(pts)
    got = np.array([ours.solve(p)[0] is Equilibrium.FEASIBLE for p in pts])
    assert 0 < expected.sum() < len(pts)
    assert np.array_equal(got, expected)


def test_an_almost_solved_answer_is_judged_by_its_forces(monkeypatch):
    """A solution the solver labels ``AlmostSolved`` certifies equilibrium when its forces
    satisfy every constraint (the residual check, as for ``Solved``), and is a solver failure
    when they do not: the label alone decides nothing."""
    import clarabel

    from planner.verify.equilibrium_check import ContactPoints, Equilibrium, EquilibriumProblem

    corners = np.array([[0.1, 0.1, 0], [-0.1, 0.1, 0], [-0.1, -0.1, 0], [0.1, -0.1, 0]], float)
    problem = EquilibriumProblem.build(ContactPoints(corners, np.tile(UP, (4, 1)),
                                                     np.full(4, 0.5), np.arange(4),
                                                     dict.fromkeys(range(4))), 100.0)
    assert problem.solve(np.zeros(2))[0] is Equilibrium.FEASIBLE  # Solved, as it comes
    real = clarabel.DefaultSolver

    class Relabelled:  # the real solution, labelled AlmostSolved, its forces scaled
        def __init__(self, solution, scale):
            self.status, self.x = clarabel.SolverStatus.AlmostSolved, np.asarray(solution.x)
            self.x = self.x * scale

    for scale, answer in ((1.0, Equilibrium.FEASIBLE), (1.5, Equilibrium.SOLVER_FAILED)):
        def solver(*args, scale=scale):
            inner = real(*args)
            return type("S", (), {"solve": lambda self: Relabelled(inner.solve(), scale)})()
        monkeypatch.setattr(clarabel, "DefaultSolver", solver)
        got, status = problem.solve(np.zeros(2))
        assert got is answer and "AlmostSolved" in status
    monkeypatch.setattr(clarabel, "DefaultSolver", real)
    assert problem.solve(np.array([0.5, 0.0]))[0] is Equilibrium.INFEASIBLE  # outside


def test_a_sole_limit_bounds_the_sum_of_its_corner_forces():
    from planner.verify.equilibrium_check import ContactPoints, Equilibrium, EquilibriumProblem

    corners = np.array([[0.1, 0.1, 0], [-0.1, 0.1, 0], [-0.1, -0.1, 0], [0.1, -0.1, 0]], float)
    normals = np.tile(UP, (4, 1))
    weight = 100.0
    for limit, answer in ((99.0, Equilibrium.INFEASIBLE), (101.0, Equilibrium.FEASIBLE)):
        problem = EquilibriumProblem.build(ContactPoints(corners, normals, np.full(4, 0.5),
                                                         np.zeros(4, int), {0: limit}), weight)
        assert problem.solve(np.zeros(2))[0] is answer


def test_verify_imports_none_of_the_planners_checks():
    import ast
    from pathlib import Path

    import planner.verify as package

    forbidden = ("planner.validity", "robots.collision", "robots.kinematics", "equilibrium")
    for path in Path(package.__file__).parent.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                name = ("planner." if node.level else "") + (node.module or "")
                if node.level == 2:
                    name = "planner." + (node.module or "")
                names = [name]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            for name in names:
                assert not name.startswith(forbidden), (path.name, name)
                if name.startswith("robots"):
                    # The rules' tolerances, and the robot's definition (the catalogue, the
                    # robot-file parser, where shipped files live): never the planner's checks.
                    assert name in ("robots.physical_rules", "robots.catalog",
                                    "robots.robot_file", "robots.paths"), (path.name, name)



def test_the_verifiers_collision_queries_see_a_shallow_penetration():
    """The climber's coxa cylinder 0.5 mm into a ledge box, where a session-11 plan put it:
    coal's boolean query, Pinocchio's default, reports no collision; the verifier's geometry
    data (contacts computed) does."""
    from planner.verify.model import exact_geometry_data
    from robots import CollisionChecker, load_scenario
    from tests.robots.test_contact_rule import SHALLOW_COXA_Q

    scenario = load_scenario("climber-traverse")
    robot = scenario.robot()
    checker = CollisionChecker(robot, scenario.terrain, simplified=False)
    src, src_data = checker.geometry_model, pin.GeometryData(checker.geometry_model)
    pin.updateGeometryPlacements(robot.model, robot.model.createData(), src, src_data,
                                 np.array(SHALLOW_COXA_Q))
    gm = pin.GeometryModel()
    for name in ("hl_coxa_0", "terrain_ledge_2_3"):
        g = src.getGeometryId(name)
        gm.addGeometryObject(pin.GeometryObject(name, 0, 0, src_data.oMg[g],
                                                src.geometryObjects[g].geometry))
    gm.addCollisionPair(pin.CollisionPair(0, 1))
    model = pin.Model()
    data = model.createData()
    q = np.zeros(0)
    plain = pin.GeometryData(gm)
    assert not pin.computeCollisions(model, data, gm, plain, q, False)
    assert pin.computeDistance(gm, plain, 0).min_distance < -4e-4
    assert pin.computeCollisions(model, data, gm, exact_geometry_data(gm), q, False)


# ---------------------------------------------------------------------- the robot's definition
def test_a_plan_cannot_redefine_the_robots_contact_geometry(climber, talos):
    """Rule 1 is checked on the robot's own contact geometry: soles drawn three times larger
    (a margin the real soles do not have) or a foot sphere of another radius are violations."""
    doc = four(climber)
    doc["limbs"]["fl"]["radius"] *= 2
    report = verify(doc)
    assert report.count("model") == 1
    assert "limbs.fl: the plan's contact geometry is not climber's: radius" in \
        report.tallies["model"].worst_message
    doc = talos.plan([talos.q])
    sole = np.array(doc["limbs"]["left_foot"]["points"])
    doc["limbs"]["left_foot"]["points"] = (3 * (sole - sole.mean(axis=0))
                                          + sole.mean(axis=0)).tolist()
    report = verify(doc)
    assert report.count("model") == 1 and "points up to" in report.tallies["model"].worst_message


def test_a_plan_cannot_switch_the_robots_srdf_or_name_an_unknown_robot(climber):
    doc = four(climber)
    doc["srdf"] = str(CATALOG["hyq"].srdf_path())
    report = verify(doc)
    assert report.count("model") >= 1 and "srdf:" in report.tallies["model"].worst_message
    doc = four(climber)
    doc["robot"] = "no_such_robot"
    report = verify(doc)
    assert not report.ok and "its definition does not load" in \
        report.tallies["model"].worst_message


def test_a_plan_without_a_recorded_reference_posture_uses_the_robots(climber):
    report = verify(four(climber))  # the test plans record none
    assert report.ok, report.failures
    assert any("climber's (standing) used" in n for n in report.notes)


def test_verify_plan_takes_a_plan_not_a_path():
    with pytest.raises(TypeError, match=r"Plan.load\(path\)"):
        verify_plan("plan.json")


def test_a_copy_of_the_robots_files_is_the_robot_an_edited_one_is_not(climber, tmp_path):
    """A plan made in another checkout names its own copy of the robot's files: the same
    bytes verify; an edited SRDF (its disabled pairs, say) is not the robot's."""
    import shutil

    doc = four(climber)
    srdf = tmp_path / "climber.srdf"
    shutil.copy(doc["srdf"], srdf)
    doc["srdf"] = str(srdf)
    assert verify(doc).ok
    srdf.write_text(srdf.read_text().replace("</robot>", "<!-- edited --></robot>"))
    report = verify(doc)
    assert report.count("model") == 1 and "srdf:" in report.tallies["model"].worst_message
