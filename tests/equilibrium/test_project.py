"""PROJECT (Fig. 3) against analytic regions, a second formulation and Theorem 1."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from equilibrium import (
    Contact,
    InvalidParameter,
    RegionStatus,
    Stance,
    convex_hull,
    linearized_region,
    points_in_convex_polygon,
    polygon_area,
    project,
    support_polygon,
    theorem1_bound,
    theorem1_iterations,
)

from .independent import lp_extremal, lp_feasible, paper_extremal, paper_feasible
from .strategies import stances


def C(p, n, mu, fmax=None):
    return Contact.make(p, n, mu, fmax)


def assert_same_polygon(a: np.ndarray, b: np.ndarray, tol: float):
    assert abs(polygon_area(a) - polygon_area(b)) <= tol * max(1.0, polygon_area(b))
    # Every vertex of one lies (within tol) inside the other.
    assert points_in_convex_polygon(a, b, tol).all()
    assert points_in_convex_polygon(b, a, tol).all()


def steep_outside_stance() -> Stance:
    """Fig. 1(c): cones that do not contain the vertical put the region outside the base."""
    a, b = math.radians(40), math.radians(45)
    return Stance.make([C((0, 0.3, 0), (math.sin(a), 0, math.cos(a)), 0.3),
                        C((0, -0.3, 0), (math.sin(a), 0, math.cos(a)), 0.3),
                        C((0.4, 0, 1.0), (-math.sin(b), 0, math.cos(b)), 0.3)], 10.0)


@settings(max_examples=25)
@given(stances(min_contacts=3, max_contacts=8, flat=True))
def test_flat_ground_gives_the_convex_hull_of_the_contacts(stance):
    hull = convex_hull(stance.positions[:, :2])
    result = project(stance, 1e-9)
    if len(hull) < 3 or polygon_area(hull) < 1e-6:
        assert result.status in (RegionStatus.DEGENERATE, RegionStatus.OK)
        return
    assert result.status is RegionStatus.OK
    assert_same_polygon(result.inner, hull, 1e-6)


@settings(max_examples=15)
@given(stances(min_contacts=3, max_contacts=6, flat=True, frictionless=True),
       st.lists(st.floats(-1.0, 1.0), min_size=8, max_size=8))
def test_frictionless_vertical_normals_at_different_heights_give_the_convex_hull(stance, dz):
    lifted = Stance.make([C((c.position[0], c.position[1], h), (0, 0, 1), 0.0)
                          for c, h in zip(stance.contacts, dz, strict=False)], stance.mass)
    hull = convex_hull(lifted.positions[:, :2])
    if len(hull) < 3 or polygon_area(hull) < 1e-6:
        return
    result = project(lifted, 1e-9)
    assert result.status is RegionStatus.OK
    assert_same_polygon(result.inner, hull, 1e-6)


def test_a_steep_stance_has_its_region_outside_the_support_polygon():
    stance = steep_outside_stance()
    result = project(stance, 1e-6)
    assert result.status is RegionStatus.OK and result.area_inner > 0.05
    sp = support_polygon(stance)
    # Separated by the vertical line x = 0.4 (the polygon's largest x).
    assert sp[:, 0].max() < result.outer[:, 0].min()


def test_inner_vertices_are_feasible_and_outer_half_planes_valid_in_a_second_formulation(
        shipped_stance):
    result = project(shipped_stance, 1e-3)
    if result.status is RegionStatus.EMPTY:
        assert paper_extremal(shipped_stance, (1, 0), 10.0)[0] != "solved"
        return
    L = shipped_stance.length_scale
    inner, outer = result.inner, result.outer
    centre = inner.mean(axis=0)
    for v in inner:
        assert paper_feasible(shipped_stance, v + 1e-7 * (centre - v) / L)
        assert lp_feasible(shipped_stance, v, 256, inscribed=False)
    for a, b in zip(outer, np.roll(outer, -1, axis=0), strict=True):
        d = b - a
        if np.linalg.norm(d) < 1e-9:
            continue
        normal = np.array([d[1], -d[0]]) / np.linalg.norm(d)
        status, y = paper_extremal(shipped_stance, normal, result.approximation.box_half_width)
        assert status == "solved"
        assert normal @ y <= normal @ a + 1e-6 * L


def test_inscribed_and_circumscribed_linearisations_bracket_the_region(shipped_stance):
    result = project(shipped_stance, 1e-6)
    if result.status is RegionStatus.EMPTY:
        return
    box = result.approximation.box_half_width
    L = shipped_stance.length_scale
    for theta in np.linspace(0, 2 * np.pi, 24, endpoint=False):
        a = np.array([np.cos(theta), np.sin(theta)])
        inside = lp_extremal(shipped_stance, a, 64, True, box)
        outside = lp_extremal(shipped_stance, a, 64, False, box)
        exact = max(result.inner @ a)
        assert inside is not None and outside is not None
        assert a @ inside <= exact + 1e-6 * L
        assert exact <= a @ outside + 1e-6 * L
        assert points_in_convex_polygon(inside[None], result.outer, 1e-6 * L)[0]


@pytest.mark.parametrize("eps", [1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8])
def test_gap_meets_eps_within_theorem_1s_iterations(eps, shipped_stance):
    result = project(shipped_stance, eps)
    if result.status is not RegionStatus.OK:
        return
    assert result.converged
    assert result.area_outer - result.area_inner <= eps * (1 + 1e-9)
    assert result.iterations <= theorem1_iterations(result.eta0, result.alpha0, eps)
    assert result.socps == result.iterations + 3


def test_polygons_are_counter_clockwise_and_nested():
    result = project(steep_outside_stance(), 1e-5)
    for poly in (result.inner, result.outer):
        assert polygon_area(poly) > 0
        e = np.roll(poly, -1, axis=0) - poly
        turns = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
        assert turns.min() >= -1e-12  # convex, counter-clockwise (collinear points allowed)
    assert points_in_convex_polygon(result.inner, result.outer, 1e-9).all()
    assert result.area_outer >= result.area_inner


def test_empty_region_when_no_cone_can_hold_the_robot():
    tilted = C((0, 0, 0), (1, 0, 0.2), 0.5)  # 79° slope, friction angle 27°
    r = project(Stance.make([tilted], 5.0))
    assert r.status is RegionStatus.EMPTY and len(r.inner) == 0 and r.area_inner == 0
    incline = Stance.load(
        __import__("pathlib").Path(__file__).parents[2] / "experiments/stances/"
        "quadruped_incline.json")
    assert project(incline).status is RegionStatus.EMPTY  # 35° slope, μ = 0.6 (31°)


def test_two_contacts_on_flat_ground_give_a_segment_and_one_contact_a_point():
    seg = project(Stance.make([C((0, 0, 0), (0, 0, 1), 0.5), C((1, 0.5, 0), (0, 0, 1), 0.5)],
                              10.0))
    assert seg.status is RegionStatus.DEGENERATE and len(seg.inner) == 2
    assert_same_polygon(seg.inner, np.array([[0, 0], [1, 0.5]]), 1e-7)
    point = project(Stance.make([C((0.3, -0.2, 0.1), (0, 0.2, 1), 0.5)], 10.0))
    assert point.status is RegionStatus.DEGENERATE
    assert np.allclose(point.inner, [[0.3, -0.2]], atol=1e-7)


def test_opposing_frictional_walls_are_unbounded_and_stay_in_the_box():
    walls = [C((-0.5, 0.3, 1.0), (1, 0, 0), 0.8), C((-0.5, -0.3, 0.8), (1, 0, 0), 0.8),
             C((0.5, 0.3, 0.5), (-1, 0, 0), 0.8), C((0.5, -0.3, 0.6), (-1, 0, 0), 0.8)]
    stance = Stance.make(walls, 10.0)
    r = project(stance, 1e-3, box_half_width=3.0)
    assert r.status is RegionStatus.UNBOUNDED
    assert np.all(np.abs(r.outer - stance.centroid[:2]) <= 3.0 + 1e-6)
    two = project(Stance.make(walls[::2], 10.0), 1e-3)
    assert two.status is RegionStatus.UNBOUNDED
    limited = project(Stance.make([C(c.position, c.normal, c.friction, 100.0) for c in walls],
                                  10.0), 1e-6)
    assert limited.status is RegionStatus.OK


def test_twelve_contacts_on_a_ring():
    ring = [C((math.cos(t), math.sin(t), 0.1 * math.sin(3 * t)),
              (0.2 * math.cos(t), 0.2 * math.sin(t), 1.0), 0.6)
            for t in np.linspace(0, 2 * math.pi, 12, endpoint=False)]
    r = project(Stance.make(ring, 50.0), 1e-6)
    assert r.status is RegionStatus.OK
    # Normals tilted outwards by 11°, inside the friction cone: the region is the hull.
    assert_same_polygon(r.inner, convex_hull(Stance.make(ring, 1.0).positions[:, :2]), 1e-5)


@pytest.mark.parametrize("scale", [1e-3, 1e-1, 1.0, 10.0, 100.0])
@pytest.mark.parametrize("mass", [1.0, 1000.0])
def test_region_scales_with_the_stance_and_not_with_mass(scale, mass):
    base = steep_outside_stance()
    ref = project(base, 1e-7)
    s = Stance.make([C(np.array(c.position) * scale + [3.0 * scale, 0, 0], c.normal,
                       c.friction) for c in base.contacts], mass)
    r = project(s, 1e-7 * scale**2)
    assert r.status is RegionStatus.OK
    assert r.area_inner / scale**2 == pytest.approx(ref.area_inner, rel=1e-5)
    shifted = (r.inner - [3.0 * scale, 0]) / scale
    assert points_in_convex_polygon(shifted, ref.outer, 1e-5).all()


def test_max_normal_force_shrinks_the_region():
    base = steep_outside_stance()
    free = project(base, 1e-6)
    limit = 0.5 * base.weight
    capped = project(Stance.make([C(c.position, c.normal, c.friction, limit)
                                  for c in base.contacts], base.mass), 1e-6)
    assert capped.status is RegionStatus.OK and capped.area_outer < free.area_inner
    assert points_in_convex_polygon(capped.inner, free.outer, 1e-7).all()


def test_linearised_regions_are_inside_and_converge_to_the_exact_one(shipped_stance):
    exact = project(shipped_stance, 1e-8)
    if exact.status is RegionStatus.EMPTY:
        assert linearized_region(shipped_stance, 6).status is RegionStatus.EMPTY
        return
    areas = []
    for k in (4, 8, 16, 64):
        lin = linearized_region(shipped_stance, k)
        assert lin.converged and lin.gap <= 1e-9
        assert points_in_convex_polygon(lin.inner, exact.outer, 1e-6).all()
        areas.append(lin.area_inner)
    assert areas[-1] == pytest.approx(exact.area_inner, rel=5e-3)
    assert areas[-1] >= areas[0] - 1e-9


def test_bad_parameters_are_typed_errors():
    s = steep_outside_stance()
    with pytest.raises(InvalidParameter):
        project(s, -1.0)
    with pytest.raises(InvalidParameter):
        project(s, math.nan)
    with pytest.raises(InvalidParameter):
        project(s, box_half_width=0.0)
    with pytest.raises(InvalidParameter, match="polyhedral"):
        project(s, 0.0)  # would never end on a curved region


def test_theorem_1_bound_is_the_papers_formula():
    assert theorem1_bound(3, 1.0, 1.0 / 8) == pytest.approx(3 * (math.sqrt(343 / 243 * 8) - 1))
    assert theorem1_bound(3, 1e-3, 1e-2) == 0.0
