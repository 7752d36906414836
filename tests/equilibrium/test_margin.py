"""Certified equilibrium margins: TEST-SAMPLE with a disc, margin bounds, and the baselines."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from equilibrium import (
    Contact,
    InvalidQuery,
    MarginBounds,
    PolygonLookup,
    RegionStatus,
    SocpPerQuery,
    Stance,
    TestSampleCache,
    default_box_half_width,
    project,
)
from equilibrium.margins import erode, signed_distance
from equilibrium.tolerances import MARGIN_POLYGON_SIDES

from .independent import independent_margin_bounds, paper_feasible
from .strategies import stances

TOL = 1e-6  # m: round-off allowed between the cache's bounds and the independent bracket


def query_box(stance: Stance, pad: float = 0.3) -> tuple[np.ndarray, np.ndarray]:
    region = project(stance, 1e-3)
    pts = region.outer if len(region.outer) else stance.positions[:, :2]
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    extent = np.maximum(hi - lo, 0.1 * stance.length_scale)
    return lo - pad * extent, hi + pad * extent


def disc_points(y, r: float, k: int = 24) -> np.ndarray:
    angles = 2 * math.pi * np.arange(k) / k
    return np.column_stack([y[0] + r * np.cos(angles), y[1] + r * np.sin(angles)])


# ---------------------------------------------------------------------- erosion
def test_erosion_of_a_square_is_the_smaller_square_and_vanishes_at_half_its_side():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])
    eroded = erode(sq, 0.25)
    assert np.allclose(sorted(map(tuple, eroded)), [(0.25, 0.25), (0.25, 0.75),
                                                     (0.75, 0.25), (0.75, 0.75)])
    assert len(erode(sq, 0.5)) == 0 and len(erode(sq, 0.7)) == 0


@settings(max_examples=60)
@given(st.integers(0, 2**31), st.floats(0.0, 0.4))
def test_erosion_holds_exactly_the_points_whose_disc_fits(seed, r):
    rng = np.random.default_rng(seed)
    from equilibrium import convex_hull

    poly = convex_hull(rng.uniform(-1, 1, size=(int(rng.integers(3, 40)), 2)))
    if len(poly) < 3:
        return
    eroded = erode(poly, r)
    pts = rng.uniform(-1.2, 1.2, size=(400, 2))
    fits = np.array([signed_distance(poly, *p) for p in pts]) >= r
    if len(eroded) == 0:
        assert not np.any(np.array([signed_distance(poly, *p) for p in pts]) > r + 1e-9)
        return
    inside = np.array([signed_distance(eroded, *p) for p in pts]) >= -1e-12
    margin = np.abs(np.array([signed_distance(poly, *p) for p in pts]) - r) > 1e-9
    assert np.array_equal(inside[margin], fits[margin])


# ---------------------------------------------------------------------- contains with a margin
def test_zero_margin_is_the_plain_test(shipped_stance):
    rng = np.random.default_rng(5)
    lo, hi = query_box(shipped_stance)
    pts = rng.uniform(lo, hi, size=(500, 2))
    a, b = TestSampleCache(shipped_stance), TestSampleCache(shipped_stance)
    assert [a.contains(p) for p in pts] == [b.contains(p, margin=0.0) for p in pts]
    assert np.array_equal(a.contains_many(pts), b.contains_many(pts, margin=0))
    assert a.stats() == b.stats()


def test_margin_answers_agree_with_the_exact_erosion_of_a_fine_region(shipped_stance):
    r = 0.01
    rng = np.random.default_rng(8)
    lo, hi = query_box(shipped_stance)
    pts = rng.uniform(lo, hi, size=(1500, 2))
    cache = TestSampleCache(shipped_stance)
    got = np.array([cache.contains(p, margin=r) for p in pts])
    fine = project(shipped_stance, 1e-7)
    lookup = PolygonLookup(fine.inner) if len(fine.inner) >= 3 else None
    if lookup is None:
        assert not got.any()
        return
    outer = fine.outer
    for p, g in zip(pts, got, strict=True):
        d_in, d_out = signed_distance(fine.inner, *p), signed_distance(outer, *p)
        if d_in >= r + 1e-5:
            assert g, p
        if d_out < r - 1e-5:
            assert not g, p
    assert cache.hits + cache.updates == cache.queries == len(pts)


@settings(max_examples=25)
@given(stances(min_contacts=2, max_contacts=5), st.integers(0, 2**31),
       st.floats(0.002, 0.08))
def test_a_margin_answer_yes_never_has_an_infeasible_point_in_its_disc(stance, seed, r):
    rng = np.random.default_rng(seed)
    cache = TestSampleCache(stance, 1e-12)
    lo, hi = query_box(stance)
    for p in rng.uniform(lo, hi, size=(40, 2)):
        declared = cache.declared
        if cache.contains(p, margin=r) and cache.declared == declared:
            inner = r * (1 - 1e-6)  # the disc itself, within round-off of its rim
            for q in [p, *disc_points(p, inner, 12)]:
                assert paper_feasible(stance, q), (p, q)


def test_the_batch_with_a_margin_equals_one_by_one(shipped_stance):
    rng = np.random.default_rng(9)
    lo, hi = query_box(shipped_stance)
    pts = rng.uniform(lo, hi, size=(800, 2))
    one, many = TestSampleCache(shipped_stance), TestSampleCache(shipped_stance)
    a = np.array([one.contains(p, margin=0.02) for p in pts])
    b = many.contains_many(pts, margin=0.02)
    assert np.array_equal(a, b)
    assert many.queries == len(pts) and many.hits + many.updates == many.queries


def test_a_margin_test_answers_and_counts_as_contains_does(shipped_stance):
    rng = np.random.default_rng(13)
    lo, hi = query_box(shipped_stance)
    pts = [(float(x), float(y)) for x, y in rng.uniform(lo, hi, size=(600, 2))]
    one, fixed = TestSampleCache(shipped_stance), TestSampleCache(shipped_stance)
    test = fixed.margin_test(0.02)
    assert [one.contains(p, margin=0.02) for p in pts] == [test(p) for p in pts]
    counters = ("queries", "hits", "updates", "declared", "fallbacks", "socps")
    assert [getattr(fixed, c) for c in counters] == [getattr(one, c) for c in counters]
    before = [getattr(fixed, c) for c in counters]
    for bad in ((math.nan, 0.0), (0.0, math.inf), (0.0, 0.0, 0.0), ("a", "b"), 1.0):
        with pytest.raises(InvalidQuery):
            test(bad)
    assert [getattr(fixed, c) for c in counters] == before  # a refused point is no query
    for margin in (0.0, -0.01, math.nan, "1 cm"):
        with pytest.raises(InvalidQuery):
            fixed.margin_test(margin)


def test_margin_queries_share_the_cache_and_its_counters():
    stance = Stance.load(__import__("pathlib").Path(__file__).parents[2]
                         / "experiments/stances/tripod_steep.json")
    cache = TestSampleCache(stance)
    rng = np.random.default_rng(2)
    lo, hi = query_box(stance)
    pts = rng.uniform(lo, hi, size=(300, 2))
    for p in pts:
        cache.contains(p, margin=0.01)
    socps = cache.socps
    assert cache.queries == 300 and cache.hits + cache.updates == 300
    assert cache.updates > 0 and socps > cache.approx.initial_socps
    assert cache.update_log == []  # Theorem 2's log holds plain queries only
    # The same points again: every answer is now a hit, with the polygons already refined.
    for p in pts:
        cache.contains(p, margin=0.01)
    assert cache.socps == socps and cache.hits == 300 + (300 - cache.updates)
    # A plain query reuses the refined polygons.
    cache.contains(pts[0])
    assert cache.queries == 601


def test_a_margin_larger_than_the_region_is_always_refused():
    stance = Stance.load(__import__("pathlib").Path(__file__).parents[2]
                         / "experiments/stances/tripod_steep.json")
    cache = TestSampleCache(stance)
    centre = cache.inner.mean(axis=0)
    assert cache.contains(centre)
    assert not cache.contains(centre, margin=10.0)


def test_degenerate_and_empty_regions_hold_no_disc():
    segment = Stance.make([Contact.make([0, 0, 0], [0, 0, 1], 0.5),
                           Contact.make([1, 0, 0], [0, 0, 1], 0.5)], 10.0)
    cache = TestSampleCache(segment)
    assert cache.status is RegionStatus.DEGENERATE
    assert cache.contains((0.5, 0.0)) and not cache.contains((0.5, 0.0), margin=1e-3)
    b = cache.margin((0.5, 0.0))
    assert b.lower <= 0.0 == b.upper
    b = cache.margin((0.5, 0.2))
    assert b.lower <= -0.2 <= b.upper < 0
    empty = Stance.make([Contact.make([0, 0, 0], [1, 0, 0.2], 0.1)], 10.0)
    cache = TestSampleCache(empty)
    assert cache.status is RegionStatus.EMPTY
    assert not cache.contains((0, 0), margin=0.1)
    assert cache.margin((0, 0)) == MarginBounds(-math.inf, -math.inf)
    assert not cache.contains_many([[0, 0], [1, 1]], margin=0.1).any()


# ---------------------------------------------------------------------- margin bounds
@settings(max_examples=20)
@given(stances(min_contacts=3, max_contacts=5), st.integers(0, 2**31))
def test_margin_bounds_bracket_an_independent_distance_on_random_stances(stance, seed):
    rng = np.random.default_rng(seed)
    cache = TestSampleCache(stance)
    if cache.status is not RegionStatus.OK:
        return
    lo, hi = query_box(stance)
    box = default_box_half_width(stance)
    acc = 1e-3 * stance.length_scale
    for p in rng.uniform(lo, hi, size=(4, 2)):
        b = cache.margin(p, acc)
        assert b.lower <= b.upper
        assert not b.converged or b.upper - b.lower <= acc
        ind = independent_margin_bounds(stance, p, box, 128)
        assert ind is not None
        tol = TOL * stance.length_scale
        # The true distance lies in both brackets: they must overlap.
        assert b.lower <= ind[1] + tol and ind[0] <= b.upper + tol, (p, b, ind)


def test_margin_bounds_of_a_region_with_a_vertex_found_twice():
    """Hypothesis found this stance: PROJECT's outer polygon held one vertex twice, a
    round-off apart, and the line through the two put the margin's upper bound at 17.3 mm where
    the independent formulation brackets the distance in 24.7-25.3 mm."""
    stance = Stance.make([
        Contact.make((0.4274820883232524, 0.3853194208954587, -0.12217698035243696),
                     (-0.007143815691491894, -0.022743076423173615, 0.9997158188066125),
                     0.7800373370709199),
        Contact.make((0.03016354739604088, 0.0016217962047349044, 0.062168397131829756),
                     (0.023582192592798756, 0.07510080119712884, 0.996897060810225),
                     0.32080491473406175),
        Contact.make((-0.3807776731673108, 0.30660493719384385, 0.4097669247148902),
                     (-0.17033459427213496, -0.29413759439159465, 0.9404622276092076),
                     1.1143189916875045)], 1.0)
    p = np.array([0.1688118, 0.3353139])
    cache = TestSampleCache(stance)
    b = cache.margin(p, 1e-3 * stance.length_scale)
    lo, hi = independent_margin_bounds(stance, p, default_box_half_width(stance), 128)
    tol = TOL * stance.length_scale
    assert b.lower <= hi + tol and lo <= b.upper + tol, (b, lo, hi)
    assert b.upper == pytest.approx(0.0247, abs=2e-4)


def test_signed_distance_ignores_a_repeated_vertex():
    """(1, 1) twice, the second a round-off lower: the "edge" between them points down, and its
    line's inner side would be x ≤ 1 turned outwards, putting the square's inside outside."""
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [1.0, 1.0 - 1e-16], [0.0, 1.0]])
    assert signed_distance(square, 0.95, 0.95) == pytest.approx(0.05)
    assert signed_distance(square, 0.5, 0.9) == pytest.approx(0.1)
    assert signed_distance(square, 0.5, 1.2) == pytest.approx(-0.2)
    eroded = erode(square, 0.1)
    assert sorted(map(tuple, np.round(eroded, 12))) == [(0.1, 0.1), (0.1, 0.9), (0.9, 0.1),
                                                        (0.9, 0.9)]


def test_margin_bounds_reach_the_accuracy_and_agree_with_contains(shipped_stance):
    cache = TestSampleCache(shipped_stance)
    if cache.status is not RegionStatus.OK:
        assert cache.margin((0.0, 0.0)).upper <= 0.0
        return
    rng = np.random.default_rng(4)
    lo, hi = query_box(shipped_stance)
    acc = 1e-4
    box = default_box_half_width(shipped_stance)
    for p in rng.uniform(lo, hi, size=(30, 2)):
        b = cache.margin(p, acc)
        assert b.converged and b.upper - b.lower <= acc
        answer = cache.contains(p, margin=0.01)
        if b.lower >= 0.01 + 1e-9:
            assert answer
        if b.upper < 0.01 - 1e-9:
            assert not answer
    for p in rng.uniform(lo, hi, size=(3, 2)):
        b = cache.margin(p, acc)
        ind = independent_margin_bounds(shipped_stance, p, box, 256)
        assert b.lower <= ind[1] + TOL and ind[0] <= b.upper + TOL


def test_margin_of_the_region_centre_is_positive_and_far_points_negative():
    stance = Stance.load(__import__("pathlib").Path(__file__).parents[2]
                         / "experiments/stances/tripod_steep.json")
    cache = TestSampleCache(stance)
    centre = cache.inner.mean(axis=0)
    inside = cache.margin(centre)
    assert 0 < inside.lower <= inside.upper
    far = cache.margin(centre + np.array([5.0, 0.0]))
    assert far.lower <= far.upper < -4.0
    assert MarginBounds(0.1, 0.3).certifies(0.05) is True
    assert MarginBounds(0.1, 0.3).certifies(0.4) is False
    assert MarginBounds(0.1, 0.3).certifies(0.2) is None


# ---------------------------------------------------------------------- bad input
@pytest.mark.parametrize("bad", [-0.01, math.nan, math.inf, "wide", True, None, [1.0]])
def test_bad_margins_raise_invalid_query(bad):
    stance = Stance.load(__import__("pathlib").Path(__file__).parents[2]
                         / "experiments/stances/tripod_steep.json")
    cache = TestSampleCache(stance)
    if bad is None:  # None is falsy: the plain test
        assert isinstance(cache.contains((0, 0), margin=bad), bool)
        return
    with pytest.raises(InvalidQuery):
        cache.contains((0.1, 0.0), margin=bad)
    with pytest.raises(InvalidQuery):
        cache.contains_many([[0.1, 0.0]], margin=bad)
    with pytest.raises(InvalidQuery):
        SocpPerQuery(stance).contains((0.1, 0.0), margin=bad)
    with pytest.raises(InvalidQuery):
        PolygonLookup(cache.inner).contains((0.1, 0.0), margin=bad)


@pytest.mark.parametrize("bad", [0.0, -1e-3, math.nan, math.inf, "fine"])
def test_bad_accuracies_raise_invalid_query(bad):
    stance = Stance.load(__import__("pathlib").Path(__file__).parents[2]
                         / "experiments/stances/tripod_steep.json")
    with pytest.raises(InvalidQuery):
        TestSampleCache(stance).margin((0.1, 0.0), bad)


def test_a_bad_query_point_raises_invalid_query_with_a_margin():
    stance = Stance.load(__import__("pathlib").Path(__file__).parents[2]
                         / "experiments/stances/tripod_steep.json")
    cache = TestSampleCache(stance)
    for bad in [(math.nan, 0.0), "xy", (1.0,)]:
        with pytest.raises(InvalidQuery):
            cache.contains(bad, margin=0.01)
        with pytest.raises(InvalidQuery):
            cache.margin(bad)


# ---------------------------------------------------------------------- baselines
def test_socp_per_query_margin_is_sufficient_and_conservative_by_the_polygon_factor():
    stance = Stance.load(__import__("pathlib").Path(__file__).parents[2]
                         / "experiments/stances/tripod_steep.json")
    fine = project(stance, 1e-7)
    per_query = SocpPerQuery(stance)
    rng = np.random.default_rng(1)
    lo, hi = query_box(stance)
    r = 0.02
    factor = 1 / math.cos(math.pi / MARGIN_POLYGON_SIDES)
    for p in rng.uniform(lo, hi, size=(30, 2)):
        got = per_query.contains(p, margin=r)
        d_in, d_out = signed_distance(fine.inner, *p), signed_distance(fine.outer, *p)
        if got:
            assert d_out >= r - 1e-6
        if d_in >= r * factor + 1e-6:
            assert got
    assert per_query.socps <= 2 * 30 * (MARGIN_POLYGON_SIDES + 1)
    assert per_query.contains_many(rng.uniform(lo, hi, size=(5, 2)), margin=0).shape == (5,)


def test_polygon_lookup_margin_is_the_exact_erosion():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1.0]])
    lookup = PolygonLookup(square)
    assert lookup.contains((0.5, 0.5), margin=0.5)
    assert not lookup.contains((0.5, 0.5), margin=0.5 + 1e-9)
    assert lookup.contains((0.2, 0.5), margin=0.2) and not lookup.contains((0.2, 0.5), 0.21)
    pts = np.array([[0.5, 0.5], [0.2, 0.5], [0.1, 0.1], [2.0, 2.0]])
    assert lookup.contains_many(pts, margin=0.15).tolist() == [True, True, False, False]
    assert not PolygonLookup(square[:2]).contains((0.5, 0.0), margin=0.01)


def test_a_sliver_narrower_than_a_repeated_vertex_stays_bounded():
    """Its two end edges are shorter than REPEATED_VERTEX of its extent and left out of the
    line tests: the bounding box keeps the points beyond its ends outside."""
    from equilibrium import points_in_convex_polygon

    sliver = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1e-10], [0.0, 1e-10]])
    assert signed_distance(sliver, 2.0, 5e-11) == pytest.approx(-1.0)
    assert signed_distance(sliver, 0.5, 5e-11) == pytest.approx(5e-11)
    assert not points_in_convex_polygon(np.array([[5.0, 5e-11]]), sliver)[0]
    assert points_in_convex_polygon(np.array([[0.5, 5e-11]]), sliver)[0]
