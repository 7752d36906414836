"""Rule 3, static equilibrium with a margin: our own SOCP, written from the physics.

Unknowns: a force f_i ∈ R³ at every contact point p_i (a point contact's hold position, every
corner of a surface contact where the configuration puts it). With gravity m g along −z and the
CM at c = (x, y, ·) (Bretl & Lall 2008, eqs. 1–3; only the horizontal CM matters):

    Σ f_i = (0, 0, m|g|)                                   (force balance)
    Σ p_i × f_i = m|g| (y, −x, 0)                          (moments: c × Σ f, free of c_z)
    ‖(t1·f_i, t2·f_i)‖ ≤ μ_i n_i·f_i                       (friction cones; μ = 0: f_i ∥ n_i)
    Σ_{i ∈ hold h} n_h·f_i ≤ f_max,h                       (a hold's limit bounds the sum)

Forces are scaled by m|g| and lengths by the contacts' size about their centroid. The problem
is feasible iff the CM is in the support region. A margin r is certified by the CM and the N
vertices of a regular N-gon circumscribing the disc of radius r' = (1 − ε) r with circumradius
r'/cos(π/N) ≤ r (N minimal): by convexity the disc of radius r' is then inside.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import clarabel
import numpy as np
import scipy.sparse as sp

from robots.physical_rules import MARGIN_RELATIVE_TOLERANCE

LENGTH_SCALE_FLOOR: float = 0.01
"""Smallest length scale (m) of the SOCP's conditioning (a single contact has size 0)."""

SOLUTION_TOLERANCE: float = 1e-6
"""Largest residual (in units of m|g|, scaled lengths) of a solution the solver calls solved:
equalities, cones and force limits are re-checked on it."""

CERTIFIED_STATUSES = frozenset({clarabel.SolverStatus.Solved, clarabel.SolverStatus.AlmostSolved})
"""Solver statuses whose solution is checked as a certificate of equilibrium (its residual at
most SOLUTION_TOLERANCE): the forces themselves prove the CM is held, whatever label the solver
puts on them. Clarabel stops at ``AlmostSolved`` when its termination criteria hold only to
its reduced tolerances: on go2-stones seed 5 of session 25's suite, four margin points of
three configurations, with forces satisfying every constraint to 1.5e-13."""


class Equilibrium(enum.Enum):
    """Answer of one SOCP."""

    FEASIBLE = "feasible"
    INFEASIBLE = "infeasible"
    SOLVER_FAILED = "solver failed"


@dataclass(frozen=True)
class ContactPoints:
    """The SOCP's contacts: positions (k × 3, m), unit normals (k × 3), friction (k), the
    hold of each (k, an index), and each hold's force limit (N, or ``None``)."""

    positions: np.ndarray
    normals: np.ndarray
    friction: np.ndarray
    hold_of: np.ndarray
    limits: dict[int, float | None]


def _tangents(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = np.cross(n, a)
    t1 /= np.linalg.norm(t1)
    return t1, np.cross(n, t1)


def _skew(p: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


@dataclass
class EquilibriumProblem:
    """The SOCP data (Clarabel form A x + s = b, s ∈ cones) of one set of contact points.

    ``b`` depends on the CM only through its moment rows (:meth:`rhs`).
    """

    A: sp.csc_matrix
    b: np.ndarray
    cones: list
    n_zero: int
    n_nonneg: int
    origin: np.ndarray
    scale: float
    weight: float

    @classmethod
    def build(cls, contacts: ContactPoints, weight: float) -> EquilibriumProblem:
        """Build for contacts and the robot's weight m|g| (N)."""
        k = len(contacts.positions)
        origin = contacts.positions.mean(axis=0)
        rel = contacts.positions - origin
        scale = max(float(np.max(np.linalg.norm(rel, axis=1))), LENGTH_SCALE_FLOOR)
        rel = rel / scale
        zero = np.zeros((6, 3 * k))
        for i in range(k):
            zero[0:3, 3 * i:3 * i + 3] = np.eye(3)
            zero[3:6, 3 * i:3 * i + 3] = _skew(rel[i])
        zero_rows, zero_b = [zero], [np.zeros(6)]
        nonneg_rows, nonneg_b, soc_rows = [], [], []
        for i in range(k):
            n = contacts.normals[i]
            t1, t2 = _tangents(n)
            mu = float(contacts.friction[i])
            block = np.zeros((3, 3 * k))
            if mu > 0:
                block[0, 3 * i:3 * i + 3] = -mu * n
                block[1, 3 * i:3 * i + 3] = -t1
                block[2, 3 * i:3 * i + 3] = -t2
                soc_rows.append(block)
            else:  # frictionless: no tangential force, pushing only
                block[0, 3 * i:3 * i + 3] = t1
                block[1, 3 * i:3 * i + 3] = t2
                zero_rows.append(block[:2])
                zero_b.append(np.zeros(2))
                row = np.zeros((1, 3 * k))
                row[0, 3 * i:3 * i + 3] = -n
                nonneg_rows.append(row)
                nonneg_b.append(np.zeros(1))
        for hold, limit in contacts.limits.items():
            if limit is None:
                continue
            row = np.zeros((1, 3 * k))
            for i in (int(j) for j in np.flatnonzero(contacts.hold_of == hold)):
                row[0, 3 * i:3 * i + 3] = contacts.normals[i]
            nonneg_rows.append(row)
            nonneg_b.append(np.array([limit / weight]))
        A = np.vstack(zero_rows + nonneg_rows + soc_rows)
        b = np.concatenate(zero_b + nonneg_b + [np.zeros(3 * len(soc_rows))])
        b[2] = 1.0
        n_zero = sum(len(r) for r in zero_rows)
        n_nonneg = len(nonneg_rows)
        cones: list = [clarabel.ZeroConeT(n_zero)]
        if n_nonneg:
            cones.append(clarabel.NonnegativeConeT(n_nonneg))
        cones.extend(clarabel.SecondOrderConeT(3) for _ in soc_rows)
        return cls(sp.csc_matrix(A), b, cones, n_zero, n_nonneg, origin, scale, weight)

    def rhs(self, cm_xy: np.ndarray) -> np.ndarray:
        """b for a horizontal CM position (m)."""
        b = self.b.copy()
        c = (np.asarray(cm_xy, dtype=float) - self.origin[:2]) / self.scale
        b[3], b[4] = c[1], -c[0]
        return b

    def residual(self, x: np.ndarray, b: np.ndarray) -> float:
        """Largest violation of the constraints by x (scaled units)."""
        s = b - self.A @ x
        worst = float(np.max(np.abs(s[:self.n_zero])))
        lin = s[self.n_zero:self.n_zero + self.n_nonneg]
        if len(lin):
            worst = max(worst, float(np.max(-lin)))
        socs = s[self.n_zero + self.n_nonneg:].reshape(-1, 3)
        if len(socs):
            worst = max(worst, float(np.max(np.linalg.norm(socs[:, 1:], axis=1) - socs[:, 0])))
        return worst

    def solve(self, cm_xy: np.ndarray) -> tuple[Equilibrium, str]:
        """Feasibility of the CM at ``cm_xy`` (m): the answer and the solver's status."""
        if self.A.shape[1] == 0:
            return Equilibrium.INFEASIBLE, "no contacts"
        b = self.rhs(cm_xy)
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        settings.presolve_enable = False
        n = self.A.shape[1]
        solver = clarabel.DefaultSolver(sp.csc_matrix((n, n)), np.zeros(n), self.A, b,
                                        self.cones, settings)
        solution = solver.solve()
        status = solution.status
        if status in CERTIFIED_STATUSES:
            if self.residual(np.asarray(solution.x), b) <= SOLUTION_TOLERANCE:
                return Equilibrium.FEASIBLE, str(status)
            return Equilibrium.SOLVER_FAILED, f"{status} with residual above tolerance"
        if status == clarabel.SolverStatus.PrimalInfeasible:
            return Equilibrium.INFEASIBLE, str(status)
        return Equilibrium.SOLVER_FAILED, str(status)


def certificate_points(cm_xy: np.ndarray, margin: float) -> np.ndarray:
    """The CM and, for a margin r > 0, the vertices of the smallest regular N-gon
    circumscribing the disc of radius (1 − MARGIN_RELATIVE_TOLERANCE)·r within radius r."""
    cm_xy = np.asarray(cm_xy, dtype=float)
    if margin <= 0:
        return cm_xy[None, :]
    sides = polygon_sides()
    inner = (1.0 - MARGIN_RELATIVE_TOLERANCE) * margin
    radius = inner / math.cos(math.pi / sides)
    a = 2 * math.pi * np.arange(sides) / sides
    ring = cm_xy + radius * np.column_stack([np.cos(a), np.sin(a)])
    return np.vstack([cm_xy, ring])


def polygon_sides() -> int:
    """Smallest N with (1 − MARGIN_RELATIVE_TOLERANCE) / cos(π/N) ≤ 1."""
    n = 3
    while (1.0 - MARGIN_RELATIVE_TOLERANCE) / math.cos(math.pi / n) > 1.0:
        n += 1
    return n
