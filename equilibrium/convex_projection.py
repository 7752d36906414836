"""The general problem of Section III-A: project any SOCP-representable convex set onto 2-D.

PROJECT and TEST-SAMPLE never look at contacts: they only need the farthest point of
Y = {y : ∃x, (x, y) ∈ X} in a direction. :class:`ConvexProjection` provides that for any X given
in Clarabel's conic form, ``A_x x + A_y y + s = b, s ∈ K``, so that the algorithms can be run
on sets built for a purpose (the tight example of the paper's Figs. 12–13, for instance) with
:meth:`equilibrium.RegionApproximation.from_oracle`.
"""

from __future__ import annotations

import math

import clarabel
import numpy as np
import scipy.sparse as sp

from .clarabel_solver import (
    _INFEASIBLE,
    _SOLVED,
    _UNBOUNDED,
    ExtremalPoint,
    SolveStatus,
    solver_settings,
)
from .exceptions import InvalidParameter, SolverError


class ConvexProjection:
    """Extremal points of the projection onto y of X = {(x, y) : A_x x + A_y y + s = b, s ∈ K}.

    Args:
        A_x: m×n matrix of the auxiliary variables x (n may be 0).
        A_y: m×2 matrix of y.
        b: right-hand side (m).
        cones: Clarabel cones, in row order, of total dimension m.
    """

    def __init__(self, A_x: np.ndarray, A_y: np.ndarray, b: np.ndarray, cones: list):
        A_x = np.asarray(A_x, dtype=float).reshape(len(b), -1)
        A_y = np.asarray(A_y, dtype=float)
        b = np.asarray(b, dtype=float)
        if A_y.shape != (len(b), 2):
            raise InvalidParameter("A_y", A_y.shape, f"of shape ({len(b)}, 2)")
        if sum(c.dim for c in cones) != len(b):
            raise InvalidParameter("cones", [c.dim for c in cones], f"of total dimension {len(b)}")
        self.n_x = A_x.shape[1]
        A = np.hstack([A_x, A_y])
        n = A.shape[1]
        self._q = np.zeros(n)
        self._solver = clarabel.DefaultSolver(sp.csc_matrix((n, n)), self._q, sp.csc_matrix(A), b,
                                              cones, solver_settings())
        self.solves = 0

    def solve(self, direction) -> ExtremalPoint:
        """v = argmax aᵀy over Y (paper, eq. 7)."""
        a0, a1 = float(direction[0]), float(direction[1])
        norm = math.hypot(a0, a1)
        self._q[self.n_x] = -a0 / norm
        self._q[self.n_x + 1] = -a1 / norm
        self._solver.update(q=self._q)
        sol = self._solver.solve()
        self.solves += 1
        if sol.status in _INFEASIBLE:
            return ExtremalPoint(SolveStatus.INFEASIBLE, None, -math.inf, False, None,
                                 sol.iterations)
        if sol.status in _UNBOUNDED:
            return ExtremalPoint(SolveStatus.UNBOUNDED, None, math.inf, False, None,
                                 sol.iterations)
        if sol.status not in _SOLVED:
            raise SolverError(f"Clarabel could not solve (7): {sol.status}",
                              status=str(sol.status))
        y = np.asarray(sol.x)[self.n_x:self.n_x + 2].copy()
        return ExtremalPoint(SolveStatus.SOLVED, y, a0 * y[0] + a1 * y[1], False, None,
                             sol.iterations)
