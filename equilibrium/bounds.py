"""The paper's iteration bounds: Theorem 1 (PROJECT) and Theorem 2 (TEST-SAMPLE).

Both are stated for real-valued iteration counts. The proofs show slightly less for integer
counts: the last SOCP is solved while the gap still exceeds ε, so the number of SOCPs K obeys
K < bound + 1, that is K ≤ ⌈bound⌉ (:func:`theorem1_iterations`, :func:`theorem2_iterations`).
"""

from __future__ import annotations

import math

PROJECT_BOUND_CONSTANT: float = 343.0 / 243.0
"""c = 343/243 ≈ 1.412 of Theorem 1 (Lemma 7: the maximum of (1 − 3k/4n)((n + k)/n)²)."""


def _check(eta0: float, alpha0: float, eps: float) -> None:
    if not (eps > 0.0 and math.isfinite(eps)):
        raise ValueError(f"eps must be positive and finite, got {eps!r}")
    if not (alpha0 >= 0.0 and math.isfinite(alpha0)):
        raise ValueError(f"alpha0 must be non-negative and finite, got {alpha0!r}")
    if not eta0 >= 0:
        raise ValueError(f"eta0 must be non-negative, got {eta0!r}")


def theorem1_bound(eta0: int, alpha0: float, eps: float) -> float:
    """η0 (√(c α0 / ε) − 1): PROJECT's iteration bound (paper, Theorem 1), at least 0.

    Args:
        eta0: number of edges of the initial inner polygon.
        alpha0: initial gap area(Y_outer) − area(Y_inner) (m²).
        eps: the requested gap ε (m²).
    """
    _check(eta0, alpha0, eps)
    if alpha0 <= eps:
        return 0.0
    return max(0.0, eta0 * (math.sqrt(PROJECT_BOUND_CONSTANT * alpha0 / eps) - 1.0))


def theorem2_bound(alpha0: float, eps: float) -> float:
    """ln(α0/ε)/ln 4: TEST-SAMPLE's iteration bound for one query (paper, Theorem 2), ≥ 0.

    Args:
        alpha0: area of the outer triangle that contains the query, before the update (m²).
        eps: TEST-SAMPLE's ε (m²).
    """
    _check(0, alpha0, eps)
    if alpha0 <= eps:
        return 0.0
    return math.log(alpha0 / eps) / math.log(4.0)


def theorem1_iterations(eta0: int, alpha0: float, eps: float) -> int:
    """Largest integer number of PROJECT iterations the proof of Theorem 1 allows."""
    return math.ceil(theorem1_bound(eta0, alpha0, eps) - 1e-12)


def theorem2_iterations(alpha0: float, eps: float) -> int:
    """Largest integer number of SOCPs for one TEST-SAMPLE query the proof allows."""
    return math.ceil(theorem2_bound(alpha0, eps) - 1e-12)
