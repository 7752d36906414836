"""Rule 7, joint torques within their limits: our own SOCP, written from the physics.

For a plan made with torque limits (``"torque_limits": true``, the limits in
``joint_torque_limits``). At a configuration q, unknowns are a force f_i ∈ R³ (world) at every
contact point p_i where the configuration puts it (a foot sphere's lowest point towards its
hold, every sole corner) and a bound t. The joint torques that hold q still are the static
equations of motion, τ = G(q) − Σ_i J_i(q)ᵀ f_i, with G(q) from Pinocchio's recursive
Newton–Euler algorithm at zero velocity and acceleration (``pin.rnea(model, data, q, 0, 0)``)
and J_i the world-frame linear Jacobian of the body point at p_i, obtained from the frame's
LOCAL Jacobian: J_i = R (J_v − [r_i]× J_ω), r_i = Rᵀ (p_i − o) the point in the frame. Then

    minimise t
    subject to  τ_base = 0                           (the free flyer's six rows: eqs. 1–2)
                |τ_j| ≤ t τ_max,j                    (every actuated joint)
                ‖(t1·f_i, t2·f_i)‖ ≤ μ_i n_i·f_i     (eq. 3; μ = 0: f_i ∥ n_i)
                Σ_{i ∈ hold h} n_h·f_i ≤ f_max,h     (a hold's limit bounds the sum)

(forces in units of m|g|, the base's moment rows divided by the contacts' largest distance
from the base). The motors hold q iff the optimum t* ≤ 1 (``verify`` allows
:data:`robots.physical_rules.TORQUE_RATIO_TOLERANCE` over 1); otherwise the joint attaining t*
is reported with its required and available torque. A fresh Clarabel solver per configuration;
nothing of the planner's solver is used.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import clarabel
import numpy as np
import pinocchio as pin
import scipy.sparse as sp

from .equilibrium_check import (
    CERTIFIED_STATUSES,
    LENGTH_SCALE_FLOOR,
    SOLUTION_TOLERANCE,
    _tangents,
)


class TorqueAnswer(enum.Enum):
    """Answer of one torque SOCP."""

    SOLVED = "solved"
    """t* found (compare it with 1)."""
    NO_EQUILIBRIUM = "no equilibrium"
    """No forces balance gravity at these contact points."""
    SOLVER_FAILED = "solver failed"


@dataclass(frozen=True)
class TorqueCheck:
    """The torque SOCP's answer at one configuration.

    Attributes:
        answer: :class:`TorqueAnswer`.
        ratio: t*, the smallest achievable largest |τ_j| / τ_max,j (``inf`` unless solved).
        joint: the joint attaining it; required, available: its |τ_j| and τ_max,j (N·m).
        status: Clarabel's status.
    """

    answer: TorqueAnswer
    ratio: float
    joint: str | None
    required: float
    available: float
    status: str


@dataclass(frozen=True)
class TorquePoint:
    """A contact point for the torque check: the frame it is fixed to, where it is (world, m),
    its hold's unit normal, friction and index."""

    frame: int
    position: np.ndarray
    normal: np.ndarray
    friction: float
    hold: int


class TorqueChecker:
    """Torque checks of one plan's model, limits (joint → N·m, every actuated joint), holds'
    force limits (hold index → N or ``None``) and gravity (m/s²)."""

    def __init__(self, model: pin.Model, limits: dict[str, float],
                 hold_limits: dict[int, float | None], gravity: np.ndarray):
        self.model = model.copy()
        self.model.gravity = pin.Motion(np.asarray(gravity, dtype=float), np.zeros(3))
        self.data = self.model.createData()
        self.joints: list[str] = []
        rows = []
        for j in range(2, model.njoints):
            name = str(model.names[j])
            self.joints.append(name)
            rows.append(model.joints[j].idx_v)
        self.missing = [j for j in self.joints if j not in limits]
        self.unknown = sorted(set(limits) - set(self.joints))
        self.rows = np.array(rows, dtype=int)
        self.tau_max = np.array([limits.get(j, math.inf) for j in self.joints])
        self.hold_limits = hold_limits
        mass = float(sum(inertia.mass for inertia in model.inertias))
        self.weight = mass * float(np.linalg.norm(gravity))
        """m|g| (N): the force unit."""

    def _jacobian(self, point: TorquePoint) -> np.ndarray:
        """World linear Jacobian (3 × nv) of the body point at ``point.position``."""
        J = pin.getFrameJacobian(self.model, self.data, point.frame, pin.LOCAL)
        M = self.data.oMf[point.frame]
        r = M.rotation.T @ (point.position - M.translation)
        skew = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
        return M.rotation @ (J[:3] - skew @ J[3:])

    def check(self, q: np.ndarray, points: list[TorquePoint]) -> TorqueCheck:
        """The SOCP of the module docstring at q with these contact points."""
        model, data = self.model, self.data
        nv = model.nv
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        gravity = pin.rnea(model, data, q, np.zeros(nv), np.zeros(nv))
        k = len(points)
        W = self.weight
        JT = np.hstack([self._jacobian(p).T for p in points])  # nv × 3k
        base = data.oMi[1].translation
        scale = max(max(float(np.linalg.norm(p.position - base)) for p in points),
                    LENGTH_SCALE_FLOOR)
        n = 3 * k + 1  # forces / W, then t
        zero_A, zero_b = [], []
        row_scale = np.array([1.0, 1.0, 1.0, 1 / scale, 1 / scale, 1 / scale])
        # base rows: JT f = G, i.e. JT f̃ = G / W (moment rows / scale)
        zero_A.append(np.hstack([JT[:6] * row_scale[:, None], np.zeros((6, 1))]))
        zero_b.append(gravity[:6] * row_scale / W)
        lin_A, lin_b, soc_A = [], [], []
        for i, p in enumerate(points):
            t1, t2 = _tangents(p.normal)
            block = np.zeros((3, n))
            if p.friction > 0:
                block[0, 3 * i:3 * i + 3] = -p.friction * p.normal
                block[1, 3 * i:3 * i + 3] = -t1
                block[2, 3 * i:3 * i + 3] = -t2
                soc_A.append(block)
            else:
                block[0, 3 * i:3 * i + 3] = t1
                block[1, 3 * i:3 * i + 3] = t2
                zero_A.append(block[:2])
                zero_b.append(np.zeros(2))
                row = np.zeros((1, n))
                row[0, 3 * i:3 * i + 3] = -p.normal
                lin_A.append(row)
                lin_b.append(np.zeros(1))
        for hold in sorted({p.hold for p in points}):
            limit = self.hold_limits.get(hold)
            if limit is None:
                continue
            row = np.zeros((1, n))
            for i, p in enumerate(points):
                if p.hold == hold:
                    row[0, 3 * i:3 * i + 3] = p.normal
            lin_A.append(row)
            lin_b.append(np.array([limit / W]))
        # |G_j − W (JT f̃)_j| ≤ t τ_max,j, divided by τ_max,j
        tj = self.tau_max[:, None]
        Jj = W * JT[self.rows] / tj
        gj = gravity[self.rows] / self.tau_max
        ones = np.ones((len(self.rows), 1))
        lin_A += [np.hstack([-Jj, -ones]), np.hstack([Jj, -ones])]
        lin_b += [-gj, gj]
        A = np.vstack(zero_A + lin_A + soc_A)
        b = np.concatenate(zero_b + lin_b + [np.zeros(3 * len(soc_A))])
        n_zero = sum(len(a) for a in zero_A)
        n_lin = sum(len(a) for a in lin_A)
        cones = [clarabel.ZeroConeT(n_zero), clarabel.NonnegativeConeT(n_lin)]
        cones += [clarabel.SecondOrderConeT(3) for _ in soc_A]
        c = np.zeros(n)
        c[-1] = 1.0
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        solution = clarabel.DefaultSolver(sp.csc_matrix((n, n)), c, sp.csc_matrix(A), b,
                                          cones, settings).solve()
        status = solution.status
        if status == clarabel.SolverStatus.PrimalInfeasible:
            return TorqueCheck(TorqueAnswer.NO_EQUILIBRIUM, math.inf, None, math.nan, math.nan,
                               str(status))
        if status not in CERTIFIED_STATUSES:  # else the solution is checked below
            return TorqueCheck(TorqueAnswer.SOLVER_FAILED, math.inf, None, math.nan, math.nan,
                               str(status))
        x = np.asarray(solution.x)
        s = b - A @ x
        balance = float(np.max(np.abs(s[:n_zero])))
        # The force rows (frictionless contacts push, holds' limits), not the torque rows
        # (the last 2 per joint: the ratio below is computed from the forces, not from t).
        pushes = s[n_zero:n_zero + n_lin - 2 * len(self.rows)]
        cone = s[n_zero + n_lin:].reshape(-1, 3)
        if balance > SOLUTION_TOLERANCE or (len(pushes) and float(-np.min(pushes))
                                             > SOLUTION_TOLERANCE) or (len(cone) and float(np.max(
                np.linalg.norm(cone[:, 1:], axis=1) - cone[:, 0])) > SOLUTION_TOLERANCE):
            return TorqueCheck(TorqueAnswer.SOLVER_FAILED, math.inf, None, math.nan, math.nan,
                               f"{status} with residual above tolerance")
        tau = (gravity - W * JT @ x[:3 * k])[self.rows]
        ratios = np.abs(tau) / self.tau_max
        worst = int(np.argmax(ratios))
        return TorqueCheck(TorqueAnswer.SOLVED, float(ratios[worst]), self.joints[worst],
                           float(abs(tau[worst])), float(self.tau_max[worst]), str(status))
