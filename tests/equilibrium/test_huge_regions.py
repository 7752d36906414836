"""Huge bounded support regions are bounded; only regions the solver certifies unbounded are
reported unbounded (issue 13, item 4)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from equilibrium import (
    BOX_GROWTH_FACTOR,
    BOX_GROWTH_LIMIT,
    ExtremalPointSolver,
    InvalidParameter,
    RegionApproximation,
    RegionStatus,
    SolveStatus,
    TestSampleCache,
    default_box_half_width,
    project,
)
from equilibrium.bounding_box import MAX_BOX_FACTOR, grown_half_width
from experiments.bench_huge_regions import _edges, frictionless_chimney, opposing_slopes

from .independent import PaperFeasibility, PaperSupport

REL = 1e-6  # containment tolerance, relative to the region's size


def huge(reach: float, **kw):
    return opposing_slopes(f"slopes_{reach}", 60, reach, **kw)


@pytest.mark.parametrize("case", [huge(5), huge(20), huge(50), huge(20, yaw_deg=35),
                                  huge(15, right_contacts=1),
                                  opposing_slopes("walls", 80, 30)],
                         ids=lambda c: c.name)
def test_a_huge_bounded_region_is_ok_and_lies_between_inner_and_outer(case):
    stance = case.stance
    result = project(stance)
    assert result.status is RegionStatus.OK
    size = float(np.max(np.ptp(result.outer, axis=0)))
    tol = REL * size
    reach = np.max(np.linalg.norm(result.inner - stance.centroid[:2], axis=1))
    initial = default_box_half_width(stance)
    if reach > initial:
        assert result.box_half_width > initial and result.box_socps >= 1
    assert np.all(np.abs(result.outer - stance.centroid[:2]) < result.box_half_width)
    # Y ⊆ outer: every outer edge's line supports Y (second formulation, no box).
    support = PaperSupport(stance, None)
    for n, c in zip(*_edges(result.outer), strict=True):
        status, v = support.extremal_status(n)
        assert status in ("solved", "almost solved"), (n, status)
        assert float(n @ v) <= c + tol
    # inner ⊆ Y: every vertex, pulled inwards by the tolerance, is feasible.
    feasible = PaperFeasibility(stance)
    centre = result.inner.mean(axis=0)
    for v in result.inner:
        d = centre - v
        assert feasible.feasible(v + tol * d / np.linalg.norm(d)), v
    # The analytic tip dz / (2 tan δ) lies between the two polygons.
    axis = np.array(case.axis)
    assert np.max(result.inner @ axis) - tol <= case.analytic_reach
    assert case.analytic_reach <= np.max(result.outer @ axis) + tol


def test_a_fixed_box_reports_a_huge_bounded_region_as_touching_it():
    case = huge(50)
    fixed = ExtremalPointSolver(case.stance, box_half_width=default_box_half_width(case.stance),
                                grow_box=False)
    assert fixed.solve(case.axis).on_box  # the old reading: "unbounded"
    approx = RegionApproximation(case.stance)
    approx.solver.grow_box = False  # type: ignore[attr-defined]
    assert project(case.stance, approximation=approx).status is RegionStatus.UNBOUNDED
    assert project(case.stance).status is RegionStatus.OK


def test_a_region_unbounded_in_exactly_one_direction_is_reported_unbounded():
    case = frictionless_chimney()
    stance = case.stance
    result = project(stance)
    assert result.status is RegionStatus.UNBOUNDED
    box = result.box_half_width
    assert box == default_box_half_width(stance)  # certified at once: the box never grew
    assert np.all(np.abs(result.outer - stance.centroid[:2]) <= box * (1 + 1e-9))
    cache = TestSampleCache(stance)
    assert cache.status is RegionStatus.UNBOUNDED
    # The second formulation without a box: unbounded towards −x only.
    support = PaperSupport(stance, None)
    assert support.extremal_status((-1.0, 0.0))[0] == "unbounded"
    assert support.extremal_status((-1.0, 0.5))[0] == "unbounded"
    for a in [(1.0, 0.0), (0.0, 1.0), (0.0, -1.0), (1.0, 1.0)]:
        assert support.extremal_status(a)[0] == "solved", a
    # Inside the clipping box, queries agree with the second formulation's SOCP (8).
    feasible = PaperFeasibility(stance)
    rng = np.random.default_rng(3)
    c = stance.centroid[:2]
    pts = rng.uniform(c - [0.9 * box, 0.5], c + [0.9, 0.5], size=(200, 2))
    got = cache.contains_many(pts)
    truth = np.array([feasible.feasible(p) for p in pts])
    assert np.array_equal(got, truth)


def test_queries_far_beyond_the_old_box_are_answered_correctly():
    case = huge(50)
    stance = case.stance
    axis = np.array(case.axis)
    old_box = default_box_half_width(stance)
    tip = case.analytic_reach
    inside, beyond = 0.9 * tip * axis, 1.02 * tip * axis
    assert np.max(np.abs(inside - stance.centroid[:2])) > 4 * old_box
    cache = TestSampleCache(stance)
    feasible = PaperFeasibility(stance)
    assert cache.contains(inside) and feasible.feasible(inside)
    assert not cache.contains(beyond) and not feasible.feasible(beyond)
    rng = np.random.default_rng(7)
    side = np.array([-axis[1], axis[0]])
    pts = (rng.uniform(0.5, 1.05, 300)[:, None] * tip * axis
           + rng.uniform(-1.5, 1.5, 300)[:, None] * side)
    assert np.array_equal(cache.contains_many(pts), [feasible.feasible(p) for p in pts])
    assert cache.status is RegionStatus.OK
    # Margins far out: the disc fits well inside, and the distance beyond the tip is bounded.
    assert cache.contains(0.5 * tip * axis, margin=0.05)
    bounds = cache.margin(beyond)
    assert bounds.lower <= -0.02 * tip * 0.9 and bounds.upper < 0


def test_the_box_grows_by_updating_b_without_rebuilding_the_solver():
    case = huge(50)
    stance = case.stance
    L = stance.length_scale
    initial = default_box_half_width(stance)
    solver = ExtremalPointSolver(stance, box_half_width=initial)
    clarabel_solver = solver._solver
    result = solver.solve(case.axis)
    assert result.status is SolveStatus.SOLVED and not result.on_box
    assert result.extra_socps == 1 and solver.certificate_solves == 1
    assert solver._solver is clarabel_solver  # updated, not rebuilt
    growth = solver.box_half_width / initial
    assert growth > 1 and math.log(growth, BOX_GROWTH_FACTOR) == pytest.approx(
        round(math.log(growth, BOX_GROWTH_FACTOR)))
    assert np.allclose(solver._b[list(solver.form.box_rows)], solver.box_half_width / L)
    assert float(np.array(case.axis) @ result.point) == pytest.approx(case.analytic_reach,
                                                                      rel=1e-6)
    again = solver.solve(case.axis)  # now strictly inside the grown box: one SOCP
    assert not again.on_box and again.extra_socps == 0
    assert np.allclose(again.point, result.point, atol=1e-6 * case.analytic_reach)


def test_grown_half_widths_step_by_the_growth_factor_up_to_the_limit():
    assert grown_half_width(1.0, 0.5, 1.0) == 1.0
    assert grown_half_width(1.0, 1.0, 1.0) == BOX_GROWTH_FACTOR
    assert grown_half_width(1.0, 5.0, 1.0) == BOX_GROWTH_FACTOR ** 2
    assert grown_half_width(1.0, 1e9, 1.0) == BOX_GROWTH_LIMIT
    assert grown_half_width(2e4, 1e9, 1.0) == 2e4  # never shrinks below a larger start


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf, True, "1"])
def test_bad_boxes_are_still_typed_errors(bad):
    stance = huge(5).stance
    with pytest.raises(InvalidParameter):
        project(stance, box_half_width=bad)
    with pytest.raises(InvalidParameter):
        TestSampleCache(stance, box_half_width=bad)


def test_a_box_beyond_the_largest_is_refused():
    stance = huge(5).stance
    with pytest.raises(InvalidParameter, match="at most"):
        RegionApproximation(stance, box_half_width=2 * MAX_BOX_FACTOR * stance.length_scale)


@pytest.mark.parametrize("suffix", [".npz", ".json"])
def test_a_cache_file_keeps_the_grown_box_and_the_unbounded_flag(tmp_path, suffix):
    case = huge(50)
    cache = TestSampleCache(case.stance)
    far = 0.9 * case.analytic_reach * np.array(case.axis)
    assert cache.contains(far)
    cache.save(tmp_path / f"huge{suffix}")
    loaded = TestSampleCache.load(tmp_path / f"huge{suffix}", case.stance)
    assert loaded.approx.box_half_width == cache.approx.box_half_width
    assert loaded.status is RegionStatus.OK
    before = loaded.socps
    assert loaded.contains(far) and loaded.socps == before
    chimney = TestSampleCache(frictionless_chimney().stance)
    assert chimney.status is RegionStatus.UNBOUNDED
    chimney.save(tmp_path / f"chimney{suffix}")
    again = TestSampleCache.load(tmp_path / f"chimney{suffix}", chimney.stance)
    assert again.status is RegionStatus.UNBOUNDED and again.approx.solver.unbounded
