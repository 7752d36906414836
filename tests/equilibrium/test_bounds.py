"""Theorems 1 and 2 as functions, and the list-of-areas abstraction of their proofs."""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from equilibrium import (
    PROJECT_BOUND_CONSTANT,
    theorem1_bound,
    theorem1_iterations,
    theorem2_bound,
    theorem2_iterations,
)


def test_constant_is_the_maximum_of_lemma_7s_ratio():
    k_over_n = np.linspace(0, 1, 100001)
    ratio = (1 - 0.75 * k_over_n) * (1 + k_over_n) ** 2
    assert ratio.max() == pytest.approx(PROJECT_BOUND_CONSTANT, rel=1e-9)
    assert k_over_n[ratio.argmax()] == pytest.approx(5 / 9, abs=1e-4)


def test_theorem_2_bound_is_log4_of_the_area_ratio():
    assert theorem2_bound(16e-8, 1e-8) == pytest.approx(2.0)
    assert theorem2_iterations(16e-8, 1e-8) == 2
    assert theorem2_iterations(17e-8, 1e-8) == 3
    assert theorem2_bound(1e-9, 1e-8) == 0.0


@settings(max_examples=60)
@given(st.lists(st.floats(1e-4, 1.0), min_size=3, max_size=12),
       st.floats(1e-6, 1e-2), st.integers(0, 2**31))
def test_any_sequence_of_quarter_splits_meets_theorem_1(areas, eps, seed):
    """Appendix I: each iteration replaces the largest area p by a + b ≤ p/4."""
    rng = np.random.default_rng(seed)
    heap = [-a for a in areas]
    heapq.heapify(heap)
    eta0, alpha0 = len(areas), sum(areas)
    total_area, k = alpha0, 0
    while total_area > eps:
        top = -heapq.heappop(heap)
        total = top / 4 * (rng.uniform(0.5, 1.0) if rng.uniform() < 0.9 else 1.0)
        share = rng.uniform()
        heapq.heappush(heap, -total * share)
        heapq.heappush(heap, -total * (1 - share))
        total_area += total - top
        k += 1
    assert k <= theorem1_iterations(eta0, alpha0, eps)


@given(st.floats(1e-6, 1.0), st.floats(1e-10, 1e-3))
def test_the_tight_sequence_of_eighths_meets_theorem_1_at_its_worst_point(alpha, eps):
    """With equal areas split into two eighths, α_k at k = 5n/9 meets Lemma 7 with equality."""
    n = 9
    p = [alpha / n] * n
    for _ in range(5):
        p.sort(reverse=True)
        top = p.pop(0)
        p += [top / 8, top / 8]
    assert sum(p) == pytest.approx(PROJECT_BOUND_CONSTANT * (n / (n + 5)) ** 2 * alpha)
    assert theorem1_bound(n, alpha, sum(p)) == pytest.approx(5.0)
    assert math.isfinite(theorem1_bound(n, alpha, eps))
