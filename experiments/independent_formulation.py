"""Independent formulations of static equilibrium, the ground truth of the tests and of the
benchmarks' misclassification counts (nothing here goes through :mod:`equilibrium`'s solvers):

* a second SOCP formulation, written straight from the paper's matrices A1, A2, t, B, u of
  eq. (6) in physical units (N, m) with 4-dimensional cones ‖B_i x_i‖ ≤ u_iᵀ x_i, built here
  with Clarabel directly (not through :mod:`equilibrium.conic_form`);
* linear programs solved with HiGHS (scipy), with each friction cone replaced by k generator
  rays, inscribed (inside the cone) or circumscribed (containing it): these bracket the exact
  region from inside and outside.
"""

from __future__ import annotations

import math

import clarabel
import numpy as np
import scipy.sparse as sp
from scipy.optimize import linprog

from equilibrium import Stance
from equilibrium.socp_data import skew


def _paper_socp(stance: Stance, with_y: bool, y_fixed=None, box=None):
    """Clarabel data of eq. (6) (with y as variables) or (8) (y fixed), straight from A1, A2,
    t, B, u. Every contact pushes (ν_iᵀx_i ≥ 0: implied by the cone when μ_i > 0, not when
    μ_i = 0, where ‖B_i x_i‖ ≤ 0 only says B_i x_i = 0); a frictionless contact's cone, which
    has no interior, is written as the equalities B_i x_i = 0 along B_i's range."""
    data = stance.socp_data()
    n3 = data.A1.shape[1]
    nv = n3 + (2 if with_y else 0)
    rows_eq = [np.hstack([data.A1, data.A2]) if with_y else data.A1]
    rhs_eq = [data.t.copy() if with_y else data.t - data.A2 @ np.asarray(y_fixed, dtype=float)]
    lin_rows, lin_rhs = [], []
    if with_y and box is not None:
        c = stance.centroid[:2]
        for k in range(2):
            for sgn in (1.0, -1.0):
                r = np.zeros(nv)
                r[n3 + k] = sgn
                lin_rows.append(r)
                lin_rhs.append(box + sgn * c[k])
    for i in range(stance.n_contacts):
        block = slice(3 * i, 3 * i + 3)
        nu = stance.contacts[i].nu
        fmax = data.max_normal_force[i]
        if np.isfinite(fmax):
            r = np.zeros(nv)
            r[block] = nu
            lin_rows.append(r)
            lin_rhs.append(fmax)
        r = np.zeros(nv)
        r[block] = -nu  # pushes only
        lin_rows.append(r)
        lin_rhs.append(0.0)
    soc = []
    for i in range(stance.n_contacts):
        block = slice(3 * i, 3 * i + 3)
        Bi = data.B[block, block]
        if not np.any(data.u[block]):
            basis = np.linalg.svd(Bi)[0][:, :2]  # B_i's range: the tangent plane
            for t in basis.T:
                r = np.zeros(nv)
                r[block] = t
                rows_eq.append(r[None, :])
                rhs_eq.append(np.zeros(1))
            continue
        blk = np.zeros((4, nv))
        blk[0, block] = -data.u[block]
        blk[1:, block] = -Bi
        soc.append(blk)
    eq = np.vstack(rows_eq)
    A = np.vstack([eq, *lin_rows, *soc])
    b = np.concatenate([*rhs_eq, lin_rhs, np.zeros(4 * len(soc))])
    cones = [clarabel.ZeroConeT(len(eq)), clarabel.NonnegativeConeT(len(lin_rows))]
    cones += [clarabel.SecondOrderConeT(4)] * len(soc)
    return A, b, cones, nv, n3


_SOLVED = (clarabel.SolverStatus.Solved, clarabel.SolverStatus.AlmostSolved)
_DECIDED = (*_SOLVED, clarabel.SolverStatus.PrimalInfeasible,
            clarabel.SolverStatus.AlmostPrimalInfeasible)


def _solve(A, b, cones, nv: int, q, stance: Stance, fixed_y: bool):
    """Clarabel on the data of :func:`_paper_socp`; when it ends undecided (insufficient
    progress, say: a hypothesis stance of 801 kg at a CM 11 cm inside its region), once more
    with the forces in units of the weight (x / |mg|). With y fixed that divides every
    right-hand side by |mg| (t - A2 y and the force bounds; the cones are homogeneous) and is
    the same problem; with y free the columns of y would scale too, so it is not retried."""
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    sol = clarabel.DefaultSolver(sp.csc_matrix((nv, nv)), q, sp.csc_matrix(A), b, cones,
                                 settings).solve()
    if sol.status in _DECIDED or not fixed_y:
        return sol
    weight = stance.mass * float(np.linalg.norm(stance.gravity))
    return clarabel.DefaultSolver(sp.csc_matrix((nv, nv)), q, sp.csc_matrix(A), b / weight,
                                  cones, settings).solve()


def paper_extremal(stance: Stance, direction, box: float) -> tuple[str, np.ndarray | None]:
    """max aᵀy over the region ∩ box, second formulation: (status, y)."""
    A, b, cones, nv, n3 = _paper_socp(stance, True, box=box)
    q = np.zeros(nv)
    q[n3:] = -np.asarray(direction, dtype=float)
    sol = _solve(A, b, cones, nv, q, stance, fixed_y=False)
    if sol.status in _SOLVED:
        return "solved", np.asarray(sol.x)[n3:]
    return str(sol.status), None


def paper_feasible(stance: Stance, y) -> bool:
    """SOCP (8) in the second formulation."""
    A, b, cones, nv, _ = _paper_socp(stance, False, y_fixed=y)
    return _solve(A, b, cones, nv, np.zeros(nv), stance, fixed_y=True).status in _SOLVED


def _generators(stance: Stance, sides: int, inscribed: bool) -> list[np.ndarray]:
    gens = []
    for c in stance.contacts:
        nu = c.nu
        t1, t2 = c.tangent_basis()
        radius = c.friction if inscribed else c.friction / math.cos(math.pi / sides)
        g = [nu + radius * (math.cos(2 * math.pi * j / sides) * t1
                            + math.sin(2 * math.pi * j / sides) * t2) for j in range(sides)]
        gens.append(np.array(g))
    return gens


def _lp_matrices(stance: Stance, sides: int, inscribed: bool):
    """Equality rows of eqs. (1)-(2) with x_i = sum_j lambda_ij g_ij; variables (lambda, y)."""
    gens = _generators(stance, sides, inscribed)
    mg = stance.mass * np.array(stance.gravity)
    cols = []
    for c, g in zip(stance.contacts, gens, strict=True):
        for gj in g:
            cols.append(np.concatenate([gj, np.cross(c.r, gj)]))
    G = np.array(cols).T  # 6 x (n k)
    Y = np.zeros((6, 2))
    # c x mg = |mg| (-c2, c1, 0): moves to the left side as -(c x mg).
    w = abs(mg[2])
    Y[3, 1] = -w
    Y[4, 0] = w
    rhs = np.concatenate([-mg, np.zeros(3)])
    return G, Y, rhs


def lp_extremal(stance: Stance, direction, sides: int, inscribed: bool, box: float):
    """max aᵀy with pyramidal cones (HiGHS): y or None if infeasible."""
    G, Y, rhs = _lp_matrices(stance, sides, inscribed)
    nl = G.shape[1]
    c = np.concatenate([np.zeros(nl), -np.asarray(direction, dtype=float)])
    cen = stance.centroid[:2]
    bounds = [(0, None)] * nl + [(cen[0] - box, cen[0] + box), (cen[1] - box, cen[1] + box)]
    res = linprog(c, A_eq=np.hstack([G, Y]), b_eq=rhs, bounds=bounds, method="highs")
    return res.x[nl:] if res.status == 0 else None


def lp_feasible(stance: Stance, y, sides: int, inscribed: bool) -> bool:
    """Whether the CM at y is feasible with pyramidal cones (HiGHS)."""
    G, Y, rhs = _lp_matrices(stance, sides, inscribed)
    nl = G.shape[1]
    res = linprog(np.zeros(nl), A_eq=G, b_eq=rhs - Y @ np.asarray(y, dtype=float),
                  bounds=[(0, None)] * nl, method="highs")
    return res.status == 0


def contacts_have_no_force_limits(stance: Stance) -> bool:
    """The LP brackets ignore force limits: use them only on stances without."""
    return all(c.max_normal_force is None for c in stance.contacts)


_FAILED = np.array([math.nan, math.nan])
"""What :meth:`PaperSupport.extremal` returns when the solver stops early in a direction."""


def _in_weight_units(stance: Stance, A: np.ndarray, b: np.ndarray,
                     n3: int) -> tuple[np.ndarray, np.ndarray]:
    """Forces in units of the weight W (the cones are homogeneous; rows with a force are
    divided by W): with forces in newtons, Clarabel's "Solved" can be millimetres off."""
    weight = stance.weight
    A = A.copy()
    b = b.copy()
    A[:, :n3] *= weight
    rows = np.any(A[:, :n3] != 0.0, axis=1)
    A[rows] /= weight
    b[rows] /= weight
    return A, b


def _tight_settings() -> clarabel.DefaultSettings:
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.presolve_enable = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = 1e-10
    return settings


class PaperFeasibility:
    """SOCP (8) in the second formulation, forces in units of the weight (well conditioned
    when the forces are many times the weight), one fresh solver per query."""

    def __init__(self, stance: Stance):
        self.stance = stance

    def feasible(self, y) -> bool:
        """Whether the CM at ``y`` (m) admits static equilibrium."""
        A, b, cones, nv, n3 = _paper_socp(self.stance, False, y_fixed=y)
        A, b = _in_weight_units(self.stance, A, b, n3)
        s = clarabel.DefaultSolver(sp.csc_matrix((nv, nv)), np.zeros(nv), sp.csc_matrix(A), b,
                                   cones, _tight_settings())
        sol = s.solve()
        return sol.status in (clarabel.SolverStatus.Solved, clarabel.SolverStatus.AlmostSolved)


_DECISIVE = (clarabel.SolverStatus.Solved, clarabel.SolverStatus.PrimalInfeasible,
             clarabel.SolverStatus.AlmostPrimalInfeasible, clarabel.SolverStatus.DualInfeasible,
             clarabel.SolverStatus.AlmostDualInfeasible)


class PaperSupport:
    """Support function h(a) = max aᵀy over the region ∩ box, second formulation, with one
    Clarabel solver reused for every direction (only q changes); ``box=None`` for no box
    (then :meth:`extremal_status` tells unbounded directions)."""

    def __init__(self, stance: Stance, box: float | None):
        A, b, cones, nv, n3 = _paper_socp(stance, True, box=box)
        A, b = _in_weight_units(stance, A, b, n3)
        self.nv, self.n3 = nv, n3
        self._data = (sp.csc_matrix(A), b, cones)
        self._q = np.zeros(nv)
        self._solver = clarabel.DefaultSolver(sp.csc_matrix((nv, nv)), self._q,
                                              sp.csc_matrix(A), b, cones, _tight_settings())

    def extremal(self, direction) -> np.ndarray | None:
        """The extremal point in ``direction`` (None if the region is empty, NaNs if the solver
        stopped early: leaving out a direction keeps both bounds valid)."""
        self._q[:] = 0.0
        self._q[self.n3:] = -np.asarray(direction, dtype=float)
        self._solver.update(q=self._q)
        sol = self._solver.solve()
        if sol.status == clarabel.SolverStatus.Solved:  # "almost" can be mm off (unscaled)
            return np.asarray(sol.x)[self.n3:].copy()
        if sol.status in (clarabel.SolverStatus.PrimalInfeasible,
                          clarabel.SolverStatus.AlmostPrimalInfeasible):
            return None
        return _FAILED

    def extremal_status(self, direction) -> tuple[str, np.ndarray | None]:
        """("solved", y), ("almost solved", y) (to Clarabel's reduced tolerances, after a
        fresh re-solve), ("infeasible", None), ("unbounded", None) (Clarabel's certificate of
        dual infeasibility: the region is unbounded in ``direction``) or (other status,
        None)."""
        self._q[:] = 0.0
        self._q[self.n3:] = -np.asarray(direction, dtype=float)
        self._solver.update(q=self._q)
        sol = self._solver.solve()
        if sol.status not in _DECISIVE:  # an updated solver can stall: once more, afresh
            A, b, cones = self._data
            sol = clarabel.DefaultSolver(sp.csc_matrix((self.nv, self.nv)), self._q.copy(), A,
                                         b, cones, _tight_settings()).solve()
        if sol.status == clarabel.SolverStatus.Solved:
            return "solved", np.asarray(sol.x)[self.n3:].copy()
        if sol.status == clarabel.SolverStatus.AlmostSolved:  # to reduced tolerances
            return "almost solved", np.asarray(sol.x)[self.n3:].copy()
        if sol.status in (clarabel.SolverStatus.PrimalInfeasible,
                          clarabel.SolverStatus.AlmostPrimalInfeasible):
            return "infeasible", None
        if sol.status in (clarabel.SolverStatus.DualInfeasible,
                          clarabel.SolverStatus.AlmostDualInfeasible):
            return "unbounded", None
        return str(sol.status), None


def _hull_ccw(points: np.ndarray) -> np.ndarray:
    """Convex hull by gift wrapping (written here, not equilibrium's monotone chain)."""
    pts = np.unique(np.round(points, 12), axis=0)
    if len(pts) < 3:
        return pts
    start = int(np.lexsort((pts[:, 1], pts[:, 0]))[0])
    hull, cur = [], start
    while True:
        hull.append(cur)
        cand = (cur + 1) % len(pts)
        for k in range(len(pts)):
            d1, d2 = pts[cand] - pts[cur], pts[k] - pts[cur]
            cr = d1[0] * d2[1] - d1[1] * d2[0]
            if cr < 0 or (cr == 0 and d2 @ d2 > d1 @ d1):
                cand = k
        cur = cand
        if cur == start or len(hull) > len(pts):
            break
    return pts[hull]


def _dist_to_polygon(y: np.ndarray, poly: np.ndarray) -> float:
    """Distance from y to the (filled) convex CCW polygon ``poly`` (0 inside)."""
    best = math.inf
    inside = True
    for i in range(len(poly)):
        p, q = poly[i], poly[(i + 1) % len(poly)]
        d = q - p
        if d[0] * (y[1] - p[1]) - d[1] * (y[0] - p[0]) < 0:
            inside = False
        dd = d @ d
        s = 0.0 if dd == 0 else min(1.0, max(0.0, (y - p) @ d / dd))
        best = min(best, float(np.linalg.norm(y - p - s * d)))
    return 0.0 if inside else best


def independent_margin_bounds(stance: Stance, y, box: float,
                              directions: int = 256) -> tuple[float, float] | None:
    """Bounds on the signed distance from y to the region's boundary (positive inside) from
    ``directions`` support-function SOCPs h(a) of the second formulation (None if empty).

    Upper bound: the region lies in every half-plane aᵀz ≤ h(a); inside, the distance to the
    boundary is at most min_a (h(a) − aᵀy); outside, at least max_a (aᵀy − h(a)), so minus
    that is an upper bound. Lower bound: the polygon P of the extremal points lies in the
    region: inside P, the distance to P's boundary (min over its edge lines); outside P, minus
    the distance to P.
    """
    oracle = PaperSupport(stance, box)
    y = np.asarray(y, dtype=float)
    pts, gaps = [], []
    for k in range(directions):
        a = np.array([math.cos(2 * math.pi * k / directions),
                      math.sin(2 * math.pi * k / directions)])
        v = oracle.extremal(a)
        if v is None:
            return None
        if np.isnan(v).any():
            continue
        pts.append(v)
        gaps.append(float(a @ v - a @ y))
    hmin = min(gaps)
    upper = hmin if hmin >= 0 else -_outside_lower(gaps)
    poly = _hull_ccw(np.array(pts))
    if len(poly) < 3:
        lower = -_dist_to_polygon(y, poly) if len(poly) else -math.inf
        if len(poly) == 2:
            p, q = poly
            d = q - p
            s = min(1.0, max(0.0, (y - p) @ d / (d @ d)))
            lower = -float(np.linalg.norm(y - p - s * d))
        elif len(poly) == 1:
            lower = -float(np.linalg.norm(y - poly[0]))
        return lower, upper
    dist = _dist_to_polygon(y, poly)
    if dist > 0:
        return -dist, upper
    edge = []
    for i in range(len(poly)):
        p, q = poly[i], poly[(i + 1) % len(poly)]
        d = q - p
        edge.append((d[0] * (y[1] - p[1]) - d[1] * (y[0] - p[0])) / np.linalg.norm(d))
    return float(min(edge)), upper


def _outside_lower(gaps: list[float]) -> float:
    """Outside: distance ≥ the largest violation of a supporting half-plane."""
    return max(-g for g in gaps)


__all__ = ["PaperFeasibility", "PaperSupport", "independent_margin_bounds", "lp_extremal",
           "lp_feasible", "paper_extremal", "paper_feasible", "skew"]
