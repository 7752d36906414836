"""Wedge-local margin certificates agree with the whole-polygon ones they replace."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from equilibrium import ExtremalPoint, RegionApproximation, SolveStatus, Stance, TestSampleCache
from equilibrium import test_sample as test_sample_module
from equilibrium.local_certificate import (
    certify_disc,
    nearest_refinable,
    triangle_distance,
    wedges_meeting_disc,
)
from equilibrium.margins import signed_distance, triangle_distances


class Ellipse:
    """Support oracle of an ellipse (centre, semi-axes, rotation): an analytic convex set."""

    def __init__(self, centre, axes, angle):
        self.c = np.asarray(centre, dtype=float)
        rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
        self.M = rot @ np.diag(axes)  # the ellipse is {c + M u : |u| ≤ 1}

    def solve(self, direction):
        a = np.asarray(direction, dtype=float)
        u = self.M.T @ a
        point = self.c + self.M @ (u / np.linalg.norm(u))
        return ExtremalPoint(SolveStatus.SOLVED, point, float(a @ point), False, None, 0)


def refined_pair(seed: int):
    rng = np.random.default_rng(seed)
    oracle = Ellipse(rng.uniform(-1, 1, 2), rng.uniform(0.05, 1.0, 2), rng.uniform(0, math.pi))
    approx = RegionApproximation.from_oracle(oracle, 1.0)
    approx.refine_to(10.0 ** rng.uniform(-6, -1))
    return approx.pair, rng


def whole_polygon_certificate(pair, x, y, r):
    if signed_distance(pair.inner_vertices(), x, y) >= r:
        return True
    if signed_distance(pair.outer_vertices(), x, y) < r:
        return False
    return None


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31))
def test_the_wedge_certificate_equals_the_whole_polygon_certificate(seed):
    pair, rng = refined_pair(seed)
    inner, outer = pair.inner_vertices(), pair.outer_vertices()
    lo, hi = outer.min(axis=0), outer.max(axis=0)
    pad = 0.3 * (hi - lo)
    near = outer[rng.integers(0, len(outer), 200)] + rng.normal(size=(200, 2)) * 10.0 ** \
        rng.uniform(-4, -1, size=(200, 1))  # about the boundary, where answers get undecided
    for x, y in np.vstack([rng.uniform(lo - pad, hi + pad, size=(200, 2)), near]):
        r = float(10.0 ** rng.uniform(-4, 0))
        d_in, d_out = signed_distance(inner, x, y), signed_distance(outer, x, y)
        if min(abs(d_in - r), abs(d_out - r)) < 1e-9:
            continue  # on a certificate's boundary: round-off may go either way
        assert certify_disc(pair, x, y, r) == whole_polygon_certificate(pair, x, y, r)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**31))
def test_every_triangle_within_reach_lies_in_the_wedges_meeting_the_disc(seed):
    pair, rng = refined_pair(seed)
    a, w, b = pair.triangles()
    outer = pair.outer_vertices()
    lo, hi = outer.min(axis=0), outer.max(axis=0)
    n = len(pair)
    for x, y in rng.uniform(lo - 0.5, hi + 0.5, size=(100, 2)):
        reach = float(10.0 ** rng.uniform(-4, 0.5))
        j0, m = wedges_meeting_disc(pair, x, y, reach)
        assert 1 <= m <= n
        listed = {(j0 + i) % n for i in range(m)}
        near = np.flatnonzero(triangle_distances(x, y, a, w, b) < reach)
        assert set(near.tolist()) <= listed
        assert pair.locate(x, y)[1] in listed  # the wedge of the centre itself


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31))
def test_the_nearest_refinable_triangle_is_the_whole_polygon_argmin(seed):
    pair, rng = refined_pair(seed)
    a, w, b = pair.triangles()
    area = pair.areas()
    outer = pair.outer_vertices()
    lo, hi = outer.min(axis=0), outer.max(axis=0)
    for x, y in rng.uniform(lo - 0.3, hi + 0.3, size=(100, 2)):
        reach = float(10.0 ** rng.uniform(-3, 0))
        eps = float(np.quantile(area, rng.uniform(0, 1)))
        dist = triangle_distances(x, y, a, w, b)
        ok = (dist < reach) & (area > eps)
        got = nearest_refinable(pair, x, y, reach, eps)
        if not ok.any():
            assert got is None
            continue
        assert got is not None and ok[got]
        assert triangle_distance(x, y, *a[got], *w[got], *b[got]) == pytest.approx(
            dist[ok].min(), abs=1e-12)


def test_a_disc_around_the_centre_checks_every_wedge():
    pair, _ = refined_pair(3)
    assert wedges_meeting_disc(pair, pair.cx, pair.cy, 1e-6) == (0, len(pair))


def tripod() -> Stance:
    return Stance.load(__import__("pathlib").Path(__file__).parents[2]
                       / "experiments/stances/tripod_steep.json")


def test_margin_answers_and_socps_do_not_depend_on_when_the_erosion_is_rebuilt(monkeypatch):
    stance = tripod()
    rng = np.random.default_rng(11)
    probe = TestSampleCache(stance)
    outer = probe.outer
    lo, hi = outer.min(axis=0) - 0.1, outer.max(axis=0) + 0.1
    pts = rng.uniform(lo, hi, size=(1500, 2))
    results = []
    for threshold in (0, 2, 10**9):  # rebuild at every miss, the default, never
        monkeypatch.setattr(test_sample_module, "REBUILD_MISSES", threshold)
        cache = TestSampleCache(stance)
        answers = [cache.contains(p, margin=0.01) for p in pts]
        results.append((answers, cache.socps, cache.hits, cache.updates))
    assert results[0] == results[1] == results[2]


def test_a_stale_erosion_is_rebuilt_only_after_its_share_of_misses(monkeypatch):
    builds = []
    original = test_sample_module._Erosion.build

    def counting(self, pair):
        builds.append(len(pair))
        original(self, pair)

    monkeypatch.setattr(test_sample_module._Erosion, "build", counting)
    stance = tripod()
    cache = TestSampleCache(stance)
    rng = np.random.default_rng(4)
    outer = cache.outer
    lo, hi = outer.min(axis=0) - 0.1, outer.max(axis=0) + 0.1
    for p in rng.uniform(lo, hi, size=(3000, 2)):
        cache.contains(p, margin=0.01)
    er = cache._erosions[0.01]
    # Never more builds than misses allow: each build follows REBUILD_MISSES·N misses.
    assert 0 < len(builds) <= cache.queries / (test_sample_module.REBUILD_MISSES * 3)
    assert er.misses < test_sample_module.REBUILD_MISSES * len(cache._pair)
    # A fresh erosion decides every query outside the band without counting a miss.
    er.build(cache._pair)
    before = er.misses
    for p in rng.uniform(lo, hi, size=(500, 2)):
        cache.contains(p, margin=0.01)
    if er.version == cache._pair.version:
        assert er.misses == before


def test_a_side_a_round_off_long_certifies_nothing():
    """A closed triangle whose apex lies a round-off from its vertex (PROJECT can return one
    point twice) has a side whose line points anywhere: it must not certify that a disc
    leaves Y_outer. The unit square, its bottom triangle closed that way, its right one open
    (apex (1.5, 0.5)); a disc across the right edge lies in Y_outer but not in Y_inner."""
    from equilibrium.polygons import PolygonPair

    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    apexes = np.array([[1e-16, 1e-16], [1.5, 0.5], [0.5, 1.0], [0.0, 0.5]])
    pair = PolygonPair(square, apexes, exact_height=1e-9)
    assert certify_disc(pair, 0.95, 0.15, 0.1) is None
    assert certify_disc(pair, 0.5, 0.5, 0.1) is True
    assert certify_disc(pair, 0.5, 0.05, 0.1) is False  # across the closed bottom edge
