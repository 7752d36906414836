"""TEST-SAMPLE (Fig. 7) against one SOCP (8) per query, Theorem 2, and its cache file."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from equilibrium import (
    CacheFileError,
    Contact,
    FeasibilitySolver,
    InvalidParameter,
    InvalidQuery,
    RegionStatus,
    SocpPerQuery,
    SolverError,
    Stance,
    TestSampleCache,
    project,
    theorem2_iterations,
)

from .independent import paper_feasible
from .strategies import stances


def C(p, n, mu, fmax=None):
    return Contact.make(p, n, mu, fmax)


def query_box(stance: Stance, margin: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    region = project(stance, 1e-3)
    pts = region.outer if len(region.outer) else stance.positions[:, :2]
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = margin * np.maximum(hi - lo, 0.1 * stance.length_scale)
    return lo - pad, hi + pad


def test_agrees_with_one_socp_per_query_on_thousands_of_points(shipped_stance):
    rng = np.random.default_rng(7)
    lo, hi = query_box(shipped_stance)
    points = rng.uniform(lo, hi, size=(2000, 2))
    cache = TestSampleCache(shipped_stance)
    truth = SocpPerQuery(shipped_stance).contains_many(points)
    answers = np.array([cache.contains(p) for p in points])
    assert np.array_equal(answers, truth)
    assert cache.queries == 2000
    assert cache.hits + cache.updates == cache.queries
    # The paper's point: far fewer SOCPs than queries.
    assert cache.socps < 0.1 * len(points)


@settings(max_examples=30)
@given(stances(min_contacts=2, max_contacts=6), st.integers(0, 2**31))
def test_agrees_with_the_second_formulation_on_random_stances(stance, seed):
    rng = np.random.default_rng(seed)
    lo, hi = query_box(stance)
    points = rng.uniform(lo, hi, size=(150, 2))
    cache = TestSampleCache(stance)
    answers = cache.contains_many(points)
    per_query = FeasibilitySolver(stance)
    for p, a in zip(points, answers, strict=True):
        try:
            reference = per_query.feasible(p)
        except SolverError:  # Clarabel undecided on the second formulation: the third decides
            reference = paper_feasible(stance, p)
        if a != reference:
            # Only a point within round-off of the boundary may disagree; check it with a
            # third formulation and a nudge.
            assert cache.status is not RegionStatus.EMPTY
            assert paper_feasible(stance, p) == a or _near_boundary(cache, p)


def _near_boundary(cache: TestSampleCache, p: np.ndarray) -> bool:
    inner = cache.inner
    if len(inner) < 3:
        return True
    e = np.roll(inner, -1, axis=0) - inner
    rel = p - inner
    d = np.abs(e[:, 0] * rel[:, 1] - e[:, 1] * rel[:, 0]) / np.linalg.norm(e, axis=1)
    return bool(d.min() < 1e-6 * cache.stance.length_scale)


def test_each_update_stays_within_theorem_2(shipped_stance):
    rng = np.random.default_rng(3)
    lo, hi = query_box(shipped_stance, 0.2)
    cache = TestSampleCache(shipped_stance, 1e-10)
    cache.contains_many(rng.uniform(lo, hi, size=(3000, 2)))
    for rec in cache.update_log:
        assert rec.iterations <= theorem2_iterations(rec.alpha0, cache.eps)


def test_boundary_points_are_declared_feasible_within_theorem_2():
    stance = Stance.load(__import__("pathlib").Path(__file__).parents[2]
                         / "experiments/stances/tripod_steep.json")
    exact = project(stance, 1e-6)
    cache = TestSampleCache(stance, 1e-8)
    # Points on the exact boundary: the loop ends by the ε rule, never loops forever.
    for v in exact.inner[::100]:
        assert cache.contains(v)
    assert cache.declared > 0
    for rec in cache.update_log:
        assert rec.iterations <= theorem2_iterations(rec.alpha0, cache.eps)


def test_batch_answers_equal_one_by_one_answers(shipped_stance):
    rng = np.random.default_rng(11)
    lo, hi = query_box(shipped_stance)
    points = rng.uniform(lo, hi, size=(1000, 2))
    one = TestSampleCache(shipped_stance)
    batch = TestSampleCache(shipped_stance)
    assert np.array_equal([one.contains(p) for p in points], batch.contains_many(points))
    assert batch.queries == 1000


def test_repeated_queries_are_all_cache_hits(shipped_stance):
    rng = np.random.default_rng(5)
    lo, hi = query_box(shipped_stance)
    points = rng.uniform(lo, hi, size=(500, 2))
    cache = TestSampleCache(shipped_stance)
    first = cache.contains_many(points)
    socps, hits = cache.socps, cache.hits
    assert np.array_equal(cache.contains_many(points), first)
    assert cache.socps == socps and cache.hits == hits + 500


def test_degenerate_segment_membership_is_answered_correctly():
    stance = Stance.make([C((0, 0, 0), (0, 0, 1), 0.5), C((1, 0, 0), (0, 0, 1), 0.5)], 10.0)
    cache = TestSampleCache(stance)
    assert cache.status is RegionStatus.DEGENERATE
    assert cache.contains((0.5, 0.0)) and cache.contains((0.0, 0.0)) and cache.contains((1, 0))
    assert not cache.contains((0.5, 1e-3)) and not cache.contains((1.2, 0.0))
    per_query = FeasibilitySolver(stance)
    assert per_query.feasible((0.5, 0.0)) and not per_query.feasible((0.5, 1e-3))
    assert list(cache.contains_many([[0.25, 0], [0.25, 0.1]])) == [True, False]


def test_point_region_and_empty_region_answer_without_crashing():
    point = TestSampleCache(Stance.make([C((0.3, 0.2, 0), (0, 0, 1), 0.5)], 5.0))
    assert point.contains((0.3, 0.2)) and not point.contains((0.31, 0.2))
    empty = TestSampleCache(Stance.make([C((0, 0, 0), (1, 0, 0.1), 0.3)], 5.0))
    assert not empty.contains((0.0, 0.0))
    assert not empty.contains_many(np.zeros((10, 2))).any()
    assert empty.status is RegionStatus.EMPTY


def test_unbounded_region_agrees_with_socp_inside_the_box():
    walls = [C((-0.5, 0.3, 1.0), (1, 0, 0), 0.8), C((-0.5, -0.3, 0.8), (1, 0, 0), 0.8),
             C((0.5, 0.3, 0.5), (-1, 0, 0), 0.8), C((0.5, -0.3, 0.6), (-1, 0, 0), 0.8)]
    stance = Stance.make(walls, 10.0)
    cache = TestSampleCache(stance, box_half_width=4.0)
    rng = np.random.default_rng(0)
    points = rng.uniform(-3.5, 3.5, size=(300, 2)) + stance.centroid[:2]
    assert np.array_equal(cache.contains_many(points),
                          SocpPerQuery(stance).contains_many(points))
    assert cache.status is RegionStatus.UNBOUNDED


def test_invalid_queries_and_parameters_are_typed_errors():
    cache = TestSampleCache(Stance.make([C((0, 0, 0), (0, 0, 1), 0.5)], 1.0))
    for bad in [(math.nan, 0.0), (0.0, math.inf), (1.0,), "ab", None]:
        with pytest.raises(InvalidQuery):
            cache.contains(bad)
    with pytest.raises(InvalidQuery):
        cache.contains_many(np.zeros((3, 3)))
    with pytest.raises(InvalidQuery):
        cache.contains_many([[0, 0], [math.nan, 1]])
    for eps in (0.0, -1.0, math.nan):
        with pytest.raises(InvalidParameter):
            TestSampleCache(cache.stance, eps)


@pytest.mark.parametrize("suffix", [".npz", ".json"])
def test_cache_round_trips_through_a_file_with_no_new_socps(tmp_path, suffix, shipped_stance):
    rng = np.random.default_rng(2)
    lo, hi = query_box(shipped_stance)
    points = rng.uniform(lo, hi, size=(400, 2))
    cache = TestSampleCache(shipped_stance)
    answers = cache.contains_many(points)
    path = tmp_path / f"cache{suffix}"
    cache.save(path)
    loaded = TestSampleCache.load(path, shipped_stance)
    before = loaded.socps
    assert np.array_equal(loaded.contains_many(points), answers)
    assert loaded.socps == before
    assert np.allclose(np.sort(loaded.inner, axis=0), np.sort(cache.inner, axis=0))


def test_loading_a_cache_for_another_stance_or_a_corrupt_file_fails_clearly(tmp_path):
    a = Stance.make([C((0, 0, 0), (0, 0, 1), 0.5), C((1, 0, 0), (0, 0, 1), 0.5),
                     C((0, 1, 0), (0, 0, 1), 0.5)], 1.0)
    b = Stance.make([C((0, 0, 0), (0, 0, 1), 0.5), C((1, 0, 0), (0, 0, 1), 0.5),
                     C((0, 2, 0), (0, 0, 1), 0.5)], 1.0)
    cache = TestSampleCache(a)
    cache.contains((0.2, 0.2))
    path = tmp_path / "a.json"
    cache.save(path)
    with pytest.raises(CacheFileError, match="different stance"):
        TestSampleCache.load(path, b)
    doc = json.loads(path.read_text())
    doc["arrays"]["vertices"] = doc["arrays"]["vertices"][::-1]  # clockwise
    path.write_text(json.dumps(doc))
    with pytest.raises(CacheFileError, match="counter-clockwise"):
        TestSampleCache.load(path, a)
    path.write_text('{"format": "stanceplan.test-sample-cache"')
    with pytest.raises(CacheFileError, match="corrupt"):
        TestSampleCache.load(path, a)
    npz = tmp_path / "a.npz"
    cache.save(npz)
    npz.write_bytes(npz.read_bytes()[:50])
    with pytest.raises(CacheFileError):
        TestSampleCache.load(npz, a)
    with pytest.raises(CacheFileError, match=r"\.npz or \.json"):
        cache.save(tmp_path / "a.pkl")


def test_refine_to_runs_project_on_the_cache_polygons(shipped_stance):
    cache = TestSampleCache(shipped_stance)
    cache.contains((0.0, 0.0))
    cache.refine_to(1e-5)
    if cache.status is RegionStatus.OK:
        assert cache.approx.gap() <= 1e-5


def test_a_cache_of_something_else_or_a_query_of_three_numbers_is_refused(shipped_stance):
    from equilibrium import InvalidQuery, InvalidStance

    with pytest.raises(InvalidStance, match=r"takes an equilibrium\.Stance"):
        TestSampleCache("x")
    cache = TestSampleCache(shipped_stance)
    with pytest.raises(InvalidQuery, match=r"must be \(x, y\)"):
        cache.contains((0.4, 0.1, 0.2))
    with pytest.raises(InvalidQuery, match=r"must be \(x, y\)"):
        cache.margin((0.4, 0.1, 0.2))
