"""Independent formulations used as ground truth in the tests.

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
    data = stance.socp_data()
    n3 = data.A1.shape[1]
    nv = n3 + (2 if with_y else 0)
    rows_eq = np.hstack([data.A1, data.A2]) if with_y else data.A1
    rhs_eq = data.t.copy() if with_y else data.t - data.A2 @ np.asarray(y_fixed, dtype=float)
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
        fmax = data.max_normal_force[i]
        if np.isfinite(fmax):
            r = np.zeros(nv)
            r[3 * i:3 * i + 3] = stance.contacts[i].nu
            lin_rows.append(r)
            lin_rhs.append(fmax)
    soc = []
    for i in range(stance.n_contacts):
        blk = np.zeros((4, nv))
        blk[0, 3 * i:3 * i + 3] = -data.u[3 * i:3 * i + 3]
        blk[1:, 3 * i:3 * i + 3] = -data.B[3 * i:3 * i + 3, 3 * i:3 * i + 3]
        soc.append(blk)
    A = np.vstack([rows_eq, *lin_rows, *soc])
    b = np.concatenate([rhs_eq, lin_rhs, np.zeros(4 * len(soc))])
    cones = [clarabel.ZeroConeT(6)]
    if lin_rows:
        cones.append(clarabel.NonnegativeConeT(len(lin_rows)))
    cones += [clarabel.SecondOrderConeT(4)] * len(soc)
    return A, b, cones, nv, n3


def paper_extremal(stance: Stance, direction, box: float) -> tuple[str, np.ndarray | None]:
    """max aᵀy over the region ∩ box, second formulation: (status, y)."""
    A, b, cones, nv, n3 = _paper_socp(stance, True, box=box)
    q = np.zeros(nv)
    q[n3:] = -np.asarray(direction, dtype=float)
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    s = clarabel.DefaultSolver(sp.csc_matrix((nv, nv)), q, sp.csc_matrix(A), b, cones, settings)
    sol = s.solve()
    if sol.status in (clarabel.SolverStatus.Solved, clarabel.SolverStatus.AlmostSolved):
        return "solved", np.asarray(sol.x)[n3:]
    return str(sol.status), None


def paper_feasible(stance: Stance, y) -> bool:
    """SOCP (8) in the second formulation."""
    A, b, cones, nv, _ = _paper_socp(stance, False, y_fixed=y)
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    s = clarabel.DefaultSolver(sp.csc_matrix((nv, nv)), np.zeros(nv), sp.csc_matrix(A), b,
                               cones, settings)
    sol = s.solve()
    return sol.status in (clarabel.SolverStatus.Solved, clarabel.SolverStatus.AlmostSolved)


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


__all__ = ["lp_extremal", "lp_feasible", "paper_extremal", "paper_feasible", "skew"]
