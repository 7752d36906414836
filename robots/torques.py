"""Torque-limited static equilibrium at a configuration: can the robot's motors hold it?

The support region (Bretl & Lall 2008, eq. 6) says whether *some* contact forces balance
gravity; the paper's limitations add that torque limits must be assumed before these necessary
conditions are sufficient. At a configuration q of a stance (limbs on holds; each contact of
:mod:`robots.contact_model` is one or more frictional point contacts of eq. 6: a point
contact's contact point, every corner of a surface contact, with the hold's normal, friction
and force limit as :meth:`robots.ContactGeometry.contacts` gives them), the static equations
of motion of the floating-base robot are

    τ = g(q) − Σ_i J_i(q)ᵀ f_i                                                  (S)

g(q) the generalised gravity (``pin.computeGeneralizedGravity``), J_i the linear rows of the
Jacobian of contact point i (LOCAL_WORLD_ALIGNED, so f_i is in world coordinates), τ the
generalised forces. The floating base's six rows are unactuated (τ_base = 0): they are the
force and moment balance of eqs. (1)–(2). The other rows are the motors' torques. We solve the
SOCP

    minimise    t                                   over the forces f and t
    subject to  base rows of (S) = 0                                            (eqs. 1–2)
                ‖(t1_i·f_i, t2_i·f_i)‖ ≤ μ_i n_i·f_i   (eq. 3; μ_i = 0: f_i along n_i)
                n_i·f_i ≤ f_max,i                      (force limits, if any)
                −t ≤ τ_j / τ_max,j ≤ t                 (every actuated joint j),  t ≥ 0

whose optimum t* is the smallest achievable largest torque ratio |τ_j| / τ_max,j. The motors
can hold q iff t* ≤ 1 (:attr:`TorqueStatus.OK`; else :attr:`TorqueStatus.INFEASIBLE`, naming
the joint that attains t* and its required and available torque). When no forces balance
gravity at all (the CM outside the support region) the status is
:attr:`TorqueStatus.NO_EQUILIBRIUM`.

Building is apart from solving: :class:`TorqueEquilibrium` fixes, once per stance, the sparsity
pattern of the constraint matrix, its cones and its constant rows (cones, force limits, the
column of t); per configuration only the Jacobian entries of A and the gravity entries of b
change (:meth:`TorqueEquilibrium.matrices` shows them), and go to Clarabel with
``solver.update(A=..., b=...)`` (presolve off, as in :mod:`equilibrium.clarabel_solver`).

Units: forces in units of the weight W = m|g| (N), the base's moment rows divided by the
robot's longest limb reach L (m), each joint row by its τ_max,j: every row is O(1).
"""

from __future__ import annotations

import enum
import logging
import math
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import clarabel
import numpy as np
import pinocchio as pin
import scipy.sparse as sp

from equilibrium.clarabel_solver import solver_settings
from equilibrium.tolerances import ACCEPT_RESIDUAL

from .exceptions import TorqueLimitError, TorqueSolverError

if TYPE_CHECKING:
    from .robot import Robot
    from .terrain import Terrain

log = logging.getLogger(__name__)

UNLIMITED_EFFORT: float = 1e300
"""Effort limits (N·m, or N for a prismatic joint) at or above this are Pinocchio's "no limit"
(``numeric_limits<double>::max()``, the free flyer's): missing, as are 0 and non-finite ones."""

TANGENT_SWITCH: float = 0.9
"""|n_x| (dimensionless) above which a normal's first tangent is built from world y, not x."""

_SOLVED = {clarabel.SolverStatus.Solved}
_INEXACT = {clarabel.SolverStatus.AlmostSolved, clarabel.SolverStatus.MaxIterations,
            clarabel.SolverStatus.MaxTime, clarabel.SolverStatus.InsufficientProgress}
_INFEASIBLE = {clarabel.SolverStatus.PrimalInfeasible,
               clarabel.SolverStatus.AlmostPrimalInfeasible}


# ---------------------------------------------------------------------------------- limits
@dataclass(frozen=True)
class TorqueLimits:
    """Joint-torque limits τ_max,j: one positive finite value per actuated joint.

    Attributes:
        joints: joint names (model order).
        values: their limits (N·m; N for a prismatic joint).
        source: where they come from (``"urdf"``, a robot file's path, ``"plan"``, ...).
    """

    joints: tuple[str, ...]
    values: tuple[float, ...]
    source: str = "urdf"

    def __post_init__(self) -> None:
        joints, values = tuple(self.joints), tuple(self.values)
        if len(joints) != len(values):
            raise TorqueLimitError(f"{len(joints)} joints but {len(values)} torque limits")
        if len(set(joints)) != len(joints):
            raise TorqueLimitError("a joint has two torque limits")
        clean = []
        for joint, value in zip(joints, values, strict=True):
            if isinstance(value, bool) or not isinstance(value, (int, float, np.number)) \
                    or not math.isfinite(float(value)) or float(value) <= 0:
                raise TorqueLimitError(f"joint {joint!r}: a torque limit must be a positive "
                                       f"finite number (N·m), got {value!r}",
                                       joint=joint, value=value)
            clean.append(float(value))
        object.__setattr__(self, "joints", joints)
        object.__setattr__(self, "values", tuple(clean))

    @classmethod
    def from_mapping(cls, limits: Mapping[str, float], joints: Iterable[str],
                     source: str = "") -> TorqueLimits:
        """Limits for ``joints`` (in that order) from a joint → N·m mapping; a joint missing
        from it, or a name that is not a joint, is a :class:`TorqueLimitError`."""
        joints = tuple(joints)
        unknown = sorted(set(limits) - set(joints))
        if unknown:
            raise TorqueLimitError(f"no joint {unknown[0]!r}; joints: {', '.join(joints)}",
                                   joint=unknown[0], value=limits[unknown[0]])
        missing = [j for j in joints if j not in limits]
        if missing:
            raise TorqueLimitError(f"no torque limit for joint {missing[0]!r}"
                                   + (f" (and {len(missing) - 1} more)" if len(missing) > 1
                                      else ""), joint=missing[0])
        return cls(joints, tuple(limits[j] for j in joints), source)

    def as_dict(self) -> dict[str, float]:
        """joint → limit (N·m)."""
        return dict(zip(self.joints, self.values, strict=True))

    def __getitem__(self, joint: str) -> float:
        return self.as_dict()[joint]

    def replaced(self, changes: Mapping[str, float]) -> TorqueLimits:
        """These limits with some joints' values changed."""
        unknown = sorted(set(changes) - set(self.joints))
        if unknown:
            raise TorqueLimitError(f"no joint {unknown[0]!r}; joints: {', '.join(self.joints)}",
                                   joint=unknown[0])
        values = {**self.as_dict(), **changes}
        return TorqueLimits(self.joints, tuple(values[j] for j in self.joints), self.source)

    def scaled(self, factor: float) -> TorqueLimits:
        """Every limit times ``factor`` (dimensionless, > 0)."""
        return TorqueLimits(self.joints, tuple(factor * v for v in self.values), self.source)


def actuated_joints(model: pin.Model) -> list[tuple[str, int]]:
    """(name, velocity index) of every joint after the free flyer, in model order."""
    return [(str(model.names[j]), int(model.joints[j].idx_v)) for j in range(2, model.njoints)]


def urdf_torque_limits(model: pin.Model, where: str = "the URDF") -> TorqueLimits:
    """The URDF's effort limits (``model.effortLimit``) of every actuated joint; a missing one
    (0, non-finite, or :data:`UNLIMITED_EFFORT`) is a :class:`TorqueLimitError`."""
    names, values = [], []
    for name, iv in actuated_joints(model):
        value = float(model.effortLimit[iv])
        if not (math.isfinite(value) and 0 < value < UNLIMITED_EFFORT):
            raise TorqueLimitError(f"joint {name!r} has no effort limit in {where} (effort = "
                                   f"{value:g}); give torque limits in a robot file "
                                   "([torque_limits])", joint=name, value=value)
        names.append(name)
        values.append(value)
    return TorqueLimits(tuple(names), tuple(values), "urdf")


def joint_torque_limits(robot: Robot) -> TorqueLimits:
    """The limits the torque test uses for ``robot``: its robot file's ``[torque_limits]``
    (:mod:`robots.robot_file`) if it has them, else its URDF's effort limits."""
    from .robot_file import RobotFileSpec

    spec = robot.spec
    if isinstance(spec, RobotFileSpec) and spec.torque_limits is not None:
        return TorqueLimits.from_mapping(spec.torque_limits,
                                         [n for n, _ in actuated_joints(robot.model)],
                                         spec.source or robot.name)
    return urdf_torque_limits(robot.model, f"the URDF of {robot.name}")


# ---------------------------------------------------------------------------------- result
class TorqueStatus(enum.Enum):
    """Answer of the torque-limited equilibrium SOCP at one configuration."""

    OK = "ok"
    """Forces exist that balance gravity with every |τ_j| ≤ τ_max,j."""
    INFEASIBLE = "infeasible"
    """Forces balance gravity, but every such choice needs some joint over its limit."""
    NO_EQUILIBRIUM = "no equilibrium"
    """No forces in the friction cones and force limits balance gravity (eq. 6 infeasible)."""


@dataclass(frozen=True)
class TorqueResult:
    """The torque test at one configuration.

    Attributes:
        status: :class:`TorqueStatus`.
        ratio: the smallest achievable largest ratio |τ_j| / τ_max,j (dimensionless; ``inf``
            without equilibrium): the motors hold the posture iff ratio ≤ 1.
        worst_joint: the joint attaining it (``None`` without equilibrium).
        required: that joint's |τ_j| (N·m) with the optimal forces.
        available: its limit τ_max,j (N·m).
        torques: every actuated joint's τ_j (N·m, in the limits' order), or ``None``.
        forces: contact forces (k × 3, N, world; one row per point contact or sole corner), or
            ``None``.
        iterations: Clarabel's interior-point iterations.
    """

    status: TorqueStatus
    ratio: float
    worst_joint: str | None = None
    required: float = math.nan
    available: float = math.nan
    torques: np.ndarray | None = None
    forces: np.ndarray | None = None
    iterations: int = 0

    @property
    def feasible(self) -> bool:
        """Whether the motors can hold the configuration (status OK)."""
        return self.status is TorqueStatus.OK

    def describe(self) -> str:
        """One line: the worst joint's required against available torque."""
        if self.worst_joint is None:
            return "no contact forces balance gravity"
        return (f"{self.worst_joint} needs {self.required:.3g} N·m of {self.available:.3g} N·m "
                f"(ratio {self.ratio:.3f})")


# ---------------------------------------------------------------------------------- problem
def _tangents(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < TANGENT_SWITCH else np.array([0.0, 1.0, 0.0])
    t1 = np.cross(n, a)
    t1 /= np.linalg.norm(t1)
    return t1, np.cross(n, t1)


def _skews(d: np.ndarray) -> np.ndarray:
    """[d_k]× for each column d_k of a 3 × n array: n × 3 × 3."""
    n = d.shape[1]
    S = np.zeros((n, 3, 3))
    S[:, 0, 1], S[:, 0, 2], S[:, 1, 2] = -d[2], d[1], -d[0]
    S[:, 1, 0], S[:, 2, 0], S[:, 2, 1] = d[2], -d[1], d[0]
    return S


@dataclass(frozen=True)
class _ContactPoint:
    limb: str
    frame: int
    local: np.ndarray  # point in the end frame (m)
    shift: np.ndarray  # world offset added to it (m): −radius·normal for a foot sphere
    normal: np.ndarray
    friction: float
    max_normal_force: float | None


class TorqueEquilibrium:
    """The torque-limited equilibrium SOCP of one stance (see the module docstring), built
    once; :meth:`solve` answers it at any configuration of the stance.

    Args:
        robot: the robot (its model; its contact geometry).
        terrain: the holds.
        contacts: the stance, limb → hold index.
        limits: τ_max per joint (default :func:`joint_torque_limits` of the robot).

    Attributes:
        limits: the limits used.
        points: number of frictional point contacts (point contacts and sole corners).
        weight: m|g| (N), the unit of the SOCP's forces; length: the robot's longest limb
            reach (m), the unit of its base moment rows.
        solver: the Clarabel solver (built at the first :meth:`solve`; the benchmark times
            its bare ``solve()``).
        solves, solve_time: number of :meth:`solve` calls and seconds spent in them.
    """

    def __init__(self, robot: Robot, terrain: Terrain, contacts: Mapping[str, int],
                 limits: TorqueLimits | None = None):
        self.robot = robot
        self.contacts = dict(sorted(contacts.items()))
        self.limits = limits if limits is not None else joint_torque_limits(robot)
        model = robot.model
        self._model = model
        self._data = model.createData()
        index = dict(actuated_joints(model))
        missing = sorted(set(index) - set(self.limits.joints))
        if missing:
            raise TorqueLimitError(f"no torque limit for joint {missing[0]!r}", joint=missing[0])
        unknown = sorted(set(self.limits.joints) - set(index))
        if unknown:
            raise TorqueLimitError(f"no joint {unknown[0]!r} in {robot.name}", joint=unknown[0])
        self._v = np.array([index[j] for j in self.limits.joints], dtype=int)
        self._tau_max = np.array(self.limits.values)
        self.weight = robot.mass * float(np.linalg.norm(model.gravity.linear))
        self.length = max(robot.limb_reach.values(), default=1.0) or 1.0
        self._points: list[_ContactPoint] = []
        for limb, h in self.contacts.items():
            geometry = robot.contact_geometry[limb]
            hold = terrain.hold(h)
            fid = robot.limb_frame(limb)
            shift = -geometry.radius * hold.nu if not geometry.is_surface else np.zeros(3)
            for local, c in zip(geometry.local_points, geometry.contacts(hold), strict=True):
                self._points.append(_ContactPoint(limb, fid, local.copy(), shift,
                                                  np.array(c.normal), float(c.friction),
                                                  c.max_normal_force))
        self.points = len(self._points)
        # Points grouped by frame: (frame, their columns of M, local points (3 × n), world
        # shifts (3 × n), and their constant skew matrices when d does not depend on q).
        self._groups = []
        for frame in dict.fromkeys(p.frame for p in self._points):
            idx = [i for i, p in enumerate(self._points) if p.frame == frame]
            cols: slice | np.ndarray = (
                slice(3 * idx[0], 3 * idx[-1] + 3) if idx == list(range(idx[0], idx[-1] + 1))
                else np.array([3 * i + a for i in idx for a in range(3)], dtype=int))
            local = np.array([self._points[i].local for i in idx]).T
            shift = np.array([self._points[i].shift for i in idx]).T
            fixed = _skews(shift) if not np.any(local) else None
            self._groups.append((frame, cols, local, shift, fixed))
        self._build()
        self.solver: clarabel.DefaultSolver | None = None
        self.solves = 0
        self.solve_time = 0.0

    # ------------------------------------------------------------------ structure
    def _chain(self, frame: int) -> set[int]:
        """Velocity indices of every joint moving ``frame`` (the base's six included)."""
        model = self._model
        out: set[int] = set()
        j = model.frames[frame].parentJoint
        while j > 0:
            jm = model.joints[j]
            out.update(range(jm.idx_v, jm.idx_v + jm.nv))
            j = model.parents[j]
        return out

    def _build(self) -> None:
        """Rows, cones, constant entries and the positions of the per-configuration ones."""
        k = self.points
        n_var = 3 * k + 1
        t_col = 3 * k
        W, L = self.weight, self.length
        rows: list[dict[int, float]] = []  # sparse rows: column → constant value
        var: list[tuple[int, int, int, int, float]] = []  # (row, col, M row, M col, coef)
        b_const: list[float] = []
        b_var: list[tuple[int, int, float]] = []  # (row, g index, coef)
        chains = [self._chain(p.frame) for p in self._points]

        def add(entries: dict[int, float], rhs: float = 0.0) -> int:
            rows.append(entries)
            b_const.append(rhs)
            return len(rows) - 1

        # Zero cone: the base's six rows of (S), Σ J_iᵀ f̃_i = g / W (moments / L) ...
        for r in range(6):
            coef = 1.0 if r < 3 else 1.0 / L
            row = add({})
            for i in range(k):
                for a in range(3):
                    rows[row][3 * i + a] = 0.0
                    var.append((row, 3 * i + a, r, 3 * i + a, coef))
            b_var.append((row, r, coef / W))
        # ... and no tangential force at a frictionless contact.
        frictionless = [i for i, p in enumerate(self._points) if p.friction <= 0]
        for i in frictionless:
            for t in _tangents(self._points[i].normal):
                add({3 * i + a: float(t[a]) for a in range(3)})
        n_zero = len(rows)
        # Non-negative cone: t ≥ 0; ±τ_j/τ_max,j ≤ t; frictionless pushing; force limits.
        add({t_col: -1.0})
        for iv, tmax in zip(self._v, self._tau_max, strict=True):
            for sign in (1.0, -1.0):
                # s = t − sign·(g_j − W Σ J f̃)/τ_max ≥ 0
                row = add({t_col: -1.0})
                for i in range(k):
                    if iv in chains[i]:
                        for a in range(3):
                            rows[row][3 * i + a] = 0.0
                            var.append((row, 3 * i + a, int(iv), 3 * i + a, -sign * W / tmax))
                b_var.append((row, int(iv), -sign / tmax))
        for i in frictionless:
            n = self._points[i].normal
            add({3 * i + a: -float(n[a]) for a in range(3)})
        for i, p in enumerate(self._points):
            if p.max_normal_force is not None:
                add({3 * i + a: float(p.normal[a]) for a in range(3)}, p.max_normal_force / W)
        n_nonneg = len(rows) - n_zero
        # Second-order cones: (μ n·f̃, t1·f̃, t2·f̃).
        socs = [i for i, p in enumerate(self._points) if p.friction > 0]
        for i in socs:
            p = self._points[i]
            t1, t2 = _tangents(p.normal)
            for vec in (p.friction * p.normal, t1, t2):
                add({3 * i + a: -float(vec[a]) for a in range(3)})
        # CSC with a fixed pattern (structural zeros kept: updates need the same pattern).
        n_rows = len(rows)
        cols: list[list[tuple[int, float]]] = [[] for _ in range(n_var)]
        for r, entries in enumerate(rows):
            for c, v in entries.items():
                cols[c].append((r, v))
        indptr = [0]
        indices: list[int] = []
        data: list[float] = []
        position: dict[tuple[int, int], int] = {}
        for c, column in enumerate(cols):
            for r, v in sorted(column):
                position[(r, c)] = len(data)
                indices.append(r)
                data.append(v)
            indptr.append(len(data))
        self._indptr = np.array(indptr, dtype=np.int64)
        self._indices = np.array(indices, dtype=np.int64)
        self._A_data = np.array(data)
        self._shape = (n_rows, n_var)
        self._var_pos = np.array([position[(r, c)] for r, c, _, _, _ in var], dtype=int)
        self._var_m = (np.array([m for _, _, m, _, _ in var], dtype=int),
                       np.array([mc for _, _, _, mc, _ in var], dtype=int))
        self._var_coef = np.array([coef for *_, coef in var])
        self._var_unique = np.unique(self._var_pos)  # the entries of A.data that change
        self._b = np.array(b_const)
        self._b_rows = np.array([r for r, _, _ in b_var], dtype=int)
        self._b_g = np.array([g for _, g, _ in b_var], dtype=int)
        self._b_coef = np.array([c for _, _, c in b_var])
        self._q = np.zeros(n_var)
        self._q[t_col] = 1.0
        self.n_zero, self.n_nonneg, self.n_soc = n_zero, n_nonneg, len(socs)
        self._cones: list = [clarabel.ZeroConeT(n_zero), clarabel.NonnegativeConeT(n_nonneg)]
        self._cones += [clarabel.SecondOrderConeT(3) for _ in socs]
        self._M = np.zeros((self._model.nv, 3 * k))
        self._g = np.zeros(self._model.nv)

    # ------------------------------------------------------------------ data per configuration
    def _fill(self, q: np.ndarray) -> None:
        """Jacobians and gravity at q into A's data and b (in place)."""
        model, data, M = self._model, self._data, self._M
        pin.computeJointJacobians(model, data, q)
        for frame, cols, local, shift, fixed in self._groups:
            J = pin.getFrameJacobian(model, data, frame, pin.LOCAL_WORLD_ALIGNED)  # sets oMf
            # Contact point p = frame origin + d (world, m): its velocity is v + ω × d, so its
            # Jacobian is J_v − [d]× J_ω; d is constant (−radius·normal) for a foot sphere
            # centred on the frame.
            S = fixed if fixed is not None else _skews(data.oMf[frame].rotation @ local + shift)
            M[:, cols] = (J[:3] - S @ J[3:]).reshape(-1, J.shape[1]).T
        self._g[:] = pin.computeGeneralizedGravity(model, data, q)
        self._A_data[self._var_pos] = self._var_coef * M[self._var_m]
        self._b[self._b_rows] = self._b_coef * self._g[self._b_g]

    def matrices(self, q: np.ndarray) -> tuple[sp.csc_matrix, np.ndarray]:
        """The SOCP's A (CSC, with its structural zeros) and b at q, for inspection; the
        variables are (f̃_1, ..., f̃_k, t), f̃ = f / W."""
        self._fill(np.asarray(q, dtype=float))
        return self._csc(), self._b.copy()

    def _csc(self) -> sp.csc_matrix:
        return sp.csc_matrix((self._A_data.copy(), self._indices, self._indptr),
                             shape=self._shape)

    def contact_jacobians(self, q: np.ndarray) -> np.ndarray:
        """Σ-ready transposed Jacobians at q: an nv × 3k matrix [J_1ᵀ ... J_kᵀ] (m, rad)."""
        self._fill(np.asarray(q, dtype=float))
        return self._M.copy()

    def generalized_forces(self, q: np.ndarray, forces: np.ndarray) -> np.ndarray:
        """τ = g(q) − Σ J_i(q)ᵀ f_i (nv: the base's six rows, then the joints) for given contact
        forces (k × 3, N, world): (S) of the module docstring."""
        self._fill(np.asarray(q, dtype=float))
        return self._g - self._M @ np.asarray(forces, dtype=float).reshape(-1)

    # ------------------------------------------------------------------ solving
    def _fresh(self) -> clarabel.DefaultSolver:
        n = self._shape[1]
        return clarabel.DefaultSolver(sp.csc_matrix((n, n)), self._q, self._csc(),
                                      self._b.copy(), self._cones, solver_settings())

    def _residual(self, x: np.ndarray) -> float:
        """Largest constraint violation of x (scaled units)."""
        s = self._b - self._csc() @ x
        worst = float(np.max(np.abs(s[:self.n_zero]), initial=0.0))
        lin = s[self.n_zero:self.n_zero + self.n_nonneg]
        worst = max(worst, float(np.max(-lin, initial=0.0)))
        cones = s[self.n_zero + self.n_nonneg:].reshape(-1, 3)
        if len(cones):
            worst = max(worst, float(np.max(np.linalg.norm(cones[:, 1:], axis=1) - cones[:, 0])))
        return worst

    def _usable(self, solution) -> bool:
        status = solution.status
        if status in _SOLVED or status in _INFEASIBLE:
            return True
        return status in _INEXACT and self._residual(np.asarray(solution.x)) <= ACCEPT_RESIDUAL

    def solve(self, q: np.ndarray) -> TorqueResult:
        """The torque test at configuration q (Pinocchio order); raises
        :class:`TorqueSolverError` when Clarabel's answer says nothing about feasibility."""
        start = time.perf_counter()
        q = np.asarray(q, dtype=float)
        self._fill(q)
        if self.solver is None:
            self.solver = self._fresh()
        else:
            self.solver.update(A=(self._var_unique, self._A_data[self._var_unique]),
                               b=(self._b_rows, self._b[self._b_rows]))
        solution = self.solver.solve()
        if not self._usable(solution):
            # An updated solver keeps the scaling of its first data (docs/NOTES.md): one fresh
            # solve with this data decides most such cases.
            fresh = self._fresh().solve()
            log.info("torque SOCP stopped with %s; fresh solve: %s", solution.status,
                     fresh.status)
            if not self._usable(fresh):
                self.solve_time += time.perf_counter() - start
                self.solves += 1
                raise TorqueSolverError(f"Clarabel could not solve the torque-limited "
                                        f"equilibrium SOCP of {self.robot.name}: "
                                        f"{fresh.status}", status=str(fresh.status))
            solution = fresh
        result = self._read(solution)
        self.solve_time += time.perf_counter() - start
        self.solves += 1
        return result

    def _read(self, solution) -> TorqueResult:
        if solution.status in _INFEASIBLE:
            return TorqueResult(TorqueStatus.NO_EQUILIBRIUM, math.inf,
                                iterations=int(solution.iterations))
        forces = np.array(solution.x[:3 * self.points])
        joints = self._g[self._v] - self.weight * (self._M[self._v] @ forces)
        ratios = np.abs(joints) / self._tau_max
        worst = int(np.argmax(ratios))
        ratio = float(ratios[worst])
        return TorqueResult(TorqueStatus.OK if ratio <= 1.0 else TorqueStatus.INFEASIBLE,
                            ratio, self.limits.joints[worst], float(abs(joints[worst])),
                            float(self._tau_max[worst]), joints.copy(),
                            forces.reshape(-1, 3) * self.weight, int(solution.iterations))


def torque_test(robot: Robot, terrain: Terrain, contacts: Mapping[str, int], q: np.ndarray,
                limits: TorqueLimits | None = None) -> TorqueResult:
    """The torque test at one configuration (builds the stance's SOCP and solves it once)."""
    return TorqueEquilibrium(robot, terrain, contacts, limits).solve(q)
