"""Stance kinematics: the closure constraint, its Jacobian, projection and sampling.

A stance holds some limbs on holds. Its *closure constraint* in the planner's coordinates
x = (p, r, joints) is F(x) = 0: per point contact, the limb's point minus its place on the hold
(3 rows); per surface contact, the end frame's position and rotation errors (6 rows;
:mod:`robots.contact_model`). Its Jacobian is Pinocchio's frame Jacobian times dv/dx, where
for the free flyer v_lin = Rᵀ ṗ and ω = J_r(r) ṙ (J_r: right Jacobian of SO(3)'s exponential).
:func:`project_to_manifold` puts any x on the stance manifold {F = 0} by damped Newton steps,
respecting joint limits, optionally pulling the CM's horizontal position towards a target (the
planner uses it to sample transitions inside the support region).
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dposv as _dposv

from equilibrium import Stance

from .contact_model import ContactGeometry
from .exceptions import ContactDoesNotFit, InvalidConfiguration, UnknownLimb
from .robot import Robot
from .terrain import Hold, Terrain

PROJECTION_TOLERANCE: float = 1e-6
"""Largest contact error (m, any coordinate) for a configuration to be on a stance manifold."""

PROJECTION_MAX_ITERATIONS: int = 60
"""Damped-Newton iterations of :func:`project_to_manifold` before it gives up."""

DAMPING: float = 1e-6
"""Levenberg–Marquardt damping λ² (m²) of the Newton steps."""

COM_TOLERANCE: float = 1e-3
"""Distance (m) at which the CM task of :func:`project_to_manifold` counts as reached."""

MAX_STEP: float = 0.3
"""Largest change of any coordinate in one Newton step (m or rad)."""

STALL_WINDOW: int = 10
"""Iterations over which :func:`project_to_manifold`'s CM task, and its contacts' error, must
make progress (by default: ``stall_window``) ..."""

STALL_DECREASE: float = 0.5
"""... by at least this fraction of its error (the CM task converges geometrically at
``com_weight`` per iteration, and the contacts' Newton steps faster, when nothing stops them),
or the CM target is given up and the contacts polished alone, and contacts that stall alone
fail: a hold out of reach (Newton then settles at the least-squares posture) used to cost the
full iteration budget, 90 iterations per failed transition sample on TALOS's stairs."""

RANK_TOLERANCE: float = 1e-8
"""Relative singular value (dimensionless, of the largest) below which a row of the closure's
Jacobian counts as dependent on the others (:func:`independent_rows`)."""


@dataclass(frozen=True)
class ContactAssignment:
    """One contact of a stance: a limb on a hold (index into the terrain's holds)."""

    limb: str
    hold: int


def as_assignments(contacts: Mapping[str, int] | Sequence[tuple[str, int]]
                   | Sequence[ContactAssignment]) -> tuple[ContactAssignment, ...]:
    """Normalise {limb: hold} / [(limb, hold)] / [ContactAssignment] (sorted by limb)."""
    if isinstance(contacts, Mapping):
        items = [ContactAssignment(k, int(v)) for k, v in contacts.items()]
    else:
        items = [c if isinstance(c, ContactAssignment) else ContactAssignment(c[0], int(c[1]))
                 for c in contacts]
    limbs = [c.limb for c in items]
    if len(set(limbs)) != len(limbs):
        raise ValueError(f"a limb appears twice in a stance: {limbs}")
    return tuple(sorted(items, key=lambda c: c.limb))


class _KinematicsPass:
    """One forward-kinematics pass of a robot (joint Jacobians and frame placements at the
    planner coordinates whose bytes are ``key``) and what is derived from it (the CM and its
    Jacobian, the free flyer's tangent map): none of it depends on the stance, so every
    :class:`StanceKinematics` of one robot shares one. A search builds one per stance and one
    per virtual hold of a swing's waypoints, and a Pinocchio ``Data`` costs 174 µs on TALOS
    (56 µs on the climber): about 3 % of a talos-stairs search (docs/NOTES.md, session 24).
    The pass at one x also serves the next stance asked at that x. So the stances of one robot
    are not independent: two threads must not query them at once (searches run in processes:
    racing forks, batch tasks in child processes)."""

    __slots__ = ("base_map", "com", "data", "key")

    def __init__(self, robot: Robot):
        self.data = robot.model.createData()
        self.key: bytes | None = None
        self.com: tuple[np.ndarray, np.ndarray] | None = None
        self.base_map: np.ndarray | None = None


_PASSES: weakref.WeakKeyDictionary[Robot, _KinematicsPass] = weakref.WeakKeyDictionary()


def _kinematics_pass(robot: Robot) -> _KinematicsPass:
    """The robot's shared :class:`_KinematicsPass` (made at its first use)."""
    kp = _PASSES.get(robot)
    if kp is None:
        kp = _PASSES[robot] = _KinematicsPass(robot)
    return kp


class StanceKinematics:
    """Closure constraint of a stance and the equilibrium model at its holds.

    Each contact keeps its limb's :class:`robots.ContactGeometry` on its hold
    (:mod:`robots.physical_rules`, rule 1): a point contact's point at ``hold + radius·normal``
    (3 equations), a surface contact's end frame at the pose the hold imposes (6 equations:
    position, and the rotation error log₃(R_targetᵀ R) in rad).

    Args:
        robot: the robot.
        terrain: the holds.
        contacts: limb → hold index.
    """

    def __init__(self, robot: Robot, terrain: Terrain,
                 contacts: Mapping[str, int] | Sequence[tuple[str, int]]):
        self.robot = robot
        self.terrain = terrain
        self.contacts = as_assignments(contacts)
        self.frames = [robot.limb_frame(c.limb) for c in self.contacts]
        self.holds: list[Hold] = [terrain.hold(c.hold) for c in self.contacts]
        self.geometry: list[ContactGeometry] = [robot.contact_geometry[c.limb]
                                                for c in self.contacts]
        for c, g, h in zip(self.contacts, self.geometry, self.holds, strict=True):
            if not g.fits(h):
                raise ContactDoesNotFit(c.limb, h.name or c.hold)
        self.targets = np.array([g.target_position(h) for g, h in
                                 zip(self.geometry, self.holds, strict=True)]).reshape(-1, 3)
        self.target_rotations = [g.target_rotation(h) if g.is_surface else None
                                 for g, h in zip(self.geometry, self.holds, strict=True)]
        self._offsets = [g.centre for g in self.geometry]  # a point contact's point
        rows = [0]
        for g in self.geometry:
            rows.append(rows[-1] + g.residual_size)
        self._rows = rows
        # Per contact, what the residual and Jacobian need (built once: they run ~10⁵ times a
        # search, from OMPL's closure callbacks and every Newton step).
        self._terms = [(f, rows[i], self.targets[i], self.target_rotations[i],
                        off if off.any() else None)
                       for i, (f, off) in enumerate(zip(self.frames, self._offsets, strict=True))]
        self._pass = _kinematics_pass(robot)

    @property
    def codimension(self) -> int:
        """Number of scalar constraints (3 per point contact, 6 per surface contact)."""
        return self._rows[-1]

    def equilibrium_stance(self) -> Stance:
        """The :class:`equilibrium.Stance` of these contacts (every point contact, every corner
        of every surface contact) for this robot's mass."""
        contacts = [c for g, h in zip(self.geometry, self.holds, strict=True)
                    for c in g.contacts(h)]
        return Stance.make(contacts, self.robot.mass)

    # ------------------------------------------------------------------ constraint
    def _contact_rows(self, data, x: np.ndarray, residual: bool, jacobian: bool
                      ) -> tuple[np.ndarray, np.ndarray]:
        """F and (planner-coordinate) dF/dx at the pass in ``data``, in one walk over the
        contacts, each only if asked (an empty array otherwise): OMPL's closure callbacks ask
        F and dF/dx apart, the Newton steps of :func:`project_to_manifold` both at once, each
        ~10⁵ times a search, and a frame's placement and a sole's rotation error are read
        once for both."""
        model = self.robot.model
        m = self.codimension
        e = np.empty(m if residual else 0)
        J = np.empty((m, model.nv) if jacobian else (0, 0))
        oMf = data.oMf
        for f, r0, target, R_t, off in self._terms:
            if jacobian:
                Jf = pin.getFrameJacobian(model, data, f, pin.LOCAL_WORLD_ALIGNED)
            if R_t is None and off is None:  # a point contact at the end frame's origin
                if residual:
                    e[r0:r0 + 3] = oMf[f].translation - target
                if jacobian:
                    J[r0:r0 + 3] = Jf[:3]
                continue
            M = oMf[f]
            if R_t is None:  # a point contact at ``off`` in the end frame
                d = M.rotation @ off
                if residual:
                    e[r0:r0 + 3] = M.translation + d - target
                if jacobian:
                    J[r0:r0 + 3] = Jf[:3] - pin.skew(d) @ Jf[3:]
            else:  # a surface contact: the end frame's position and rotation error
                R = M.rotation
                E = R_t.T @ R
                if residual:
                    e[r0:r0 + 3] = M.translation - target
                    e[r0 + 3:r0 + 6] = pin.log3(E)
                if jacobian:
                    J[r0:r0 + 3] = Jf[:3]
                    J[r0 + 3:r0 + 6] = (pin.Jlog3(E) @ R.T) @ Jf[3:]
        return e, (self._to_planner(J, x) if jacobian else J)

    def _evaluate(self, x: np.ndarray):
        """One kinematics pass at x (joint Jacobians and frame placements), reused by every
        query at the same x: OMPL asks F(x) then dF/dx at each Newton step of its
        projection, and :func:`project_to_manifold` asks F, dF/dx, the CM and its Jacobian."""
        key = x.tobytes()
        kp = self._pass
        if key != kp.key:
            q = self.robot.to_q(x)
            model, data = self.robot.model, kp.data
            pin.computeJointJacobians(model, data, q)
            pin.updateFramePlacements(model, data)
            kp.key = key
            kp.com = None
            kp.base_map = None
        return kp.data

    def _to_planner(self, Jv: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Jv · dv/dx (:meth:`tangent_map`) in place, without forming the product: the free
        flyer's six columns times blockdiag(Rᵀ, J_r(r)) (built once per x: the contacts' and
        the CM's Jacobians at one x share it), the joints' unchanged. One 6 × 6 product
        instead of two 3 × 3 ones on strided column slices: 6 µs → 2 µs per call, which OMPL's
        closure callbacks and every Newton step pay."""
        T = self._pass.base_map
        if T is None:
            T = np.zeros((6, 6))
            T[:3, :3] = pin.exp3(x[3:6]).T  # the free flyer's rotation
            T[3:, 3:] = pin.Jexp3(x[3:6])
            self._pass.base_map = T
        Jv[:, :6] = Jv[:, :6] @ T
        return Jv

    def residual(self, x: np.ndarray) -> np.ndarray:
        """F(x): contact errors (m; rad for a surface's rotation), stacked."""
        x = np.asarray(x, dtype=float)
        return self._contact_rows(self._evaluate(x), x, True, False)[0]

    def contact_errors(self, x: np.ndarray) -> dict[str, float]:
        """Per limb, the largest of its contact's residual coordinates at x (m; rad for a
        surface's rotation): how far each contact is from its hold."""
        e = np.abs(self.residual(x))
        return {c.limb: float(np.max(e[a:b])) for c, a, b in
                zip(self.contacts, self._rows[:-1], self._rows[1:], strict=True)}

    def tangent_map(self, x: np.ndarray) -> np.ndarray:
        """dv/dx (nv × n): Pinocchio velocity per planner-coordinate rate."""
        robot = self.robot
        n = robot.n_coordinates
        T = np.zeros((robot.model.nv, n))
        R = pin.exp3(np.asarray(x[3:6]))
        T[0:3, 0:3] = R.T
        T[3:6, 3:6] = pin.Jexp3(np.asarray(x[3:6]))
        T[6:, 6:] = np.eye(n - 6)
        return T

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """dF/dx (codimension × n), analytic."""
        x = np.asarray(x, dtype=float)
        return self._contact_rows(self._evaluate(x), x, False, True)[1]

    def residual_and_jacobian(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """F(x) and dF/dx from one kinematics pass and one walk over the contacts."""
        x = np.asarray(x, dtype=float)
        return self._contact_rows(self._evaluate(x), x, True, True)

    def com_and_jacobian(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """CM (m) and d(CM)/dx (3 × n) from the pass at x (:meth:`_evaluate`)."""
        x = np.asarray(x, dtype=float)
        data = self._evaluate(x)
        kp = self._pass
        if kp.com is None:
            Jc = np.array(pin.jacobianCenterOfMass(self.robot.model, data, False))
            kp.com = (data.com[0].copy(), self._to_planner(Jc, x))
        return kp.com

    def com_jacobian(self, x: np.ndarray) -> np.ndarray:
        """d(CM)/dx (3 × n)."""
        return self.com_and_jacobian(x)[1].copy()

    def com(self, x: np.ndarray) -> np.ndarray:
        """CM (m) at planner coordinates x."""
        return self.com_and_jacobian(x)[0].copy()


@dataclass
class ProjectionResult:
    """Outcome of :func:`project_to_manifold`: ``success``, the coordinates, iterations, final
    error (m)."""

    success: bool
    x: np.ndarray
    iterations: int
    error: float

    @property
    def q(self) -> np.ndarray:
        """Not stored: use ``robot.to_q(result.x)``."""
        raise AttributeError("use robot.to_q(result.x)")


def independent_rows(J: np.ndarray, tolerance: float = RANK_TOLERANCE) -> np.ndarray:
    """Indices of a largest set of linearly independent rows of J, in order.

    A stance can constrain a robot redundantly: Solo-8's legs have no sideways joint, so with
    four feet down their four lateral constraints act on the base's three sideways freedoms,
    and on the manifold (holds in line) the Jacobian has rank 10 of 12. OMPL's atlas needs a
    full-rank constraint (its chart is the Jacobian's kernel, of dimension n − codimension).
    The kept rows describe a manifold that contains the stance's; they describe the same one
    only where the rank is constant, which it need not be (Solo-8's is 11 near its in-line
    postures), so a caller that plans on them projects the result back onto every row
    (:func:`planner.plan_one_step` does). Rows are picked by QR with column pivoting of Jᵀ; the
    rank counts singular values above ``tolerance`` × the largest."""
    import scipy.linalg

    if J.size == 0:
        return np.arange(J.shape[0])
    s = np.linalg.svd(J, compute_uv=False)
    rank = int(np.count_nonzero(s > tolerance * s[0])) if s[0] > 0 else 0
    if rank == J.shape[0]:
        return np.arange(J.shape[0])
    _, _, pivots = scipy.linalg.qr(J.T, mode="economic", pivoting=True)
    return np.sort(pivots[:rank])


def clamp_joints(robot: Robot, x: np.ndarray) -> np.ndarray:
    """x with its joint coordinates clipped to the limits."""
    x = x.copy()
    np.clip(x[6:], robot.lower, robot.upper, out=x[6:])
    return x


def project_to_manifold(kin: StanceKinematics, x0: np.ndarray, *,
                        com_target: np.ndarray | None = None, com_weight: float = 0.3,
                        posture: np.ndarray | None = None, posture_gain: float = 0.0,
                        tolerance: float = PROJECTION_TOLERANCE,
                        max_iterations: int = PROJECTION_MAX_ITERATIONS,
                        stall_window: int = STALL_WINDOW) -> ProjectionResult:
    """Damped Newton projection of x0 onto the stance manifold, within joint limits.

    Args:
        kin: the stance.
        x0: starting coordinates.
        com_target: optional horizontal CM target (m): a secondary task, solved in the null
            space of the contacts, that pulls the CM towards it.
        com_weight: fraction of the CM error corrected per iteration.
        posture, posture_gain: optional null-space pull towards a posture (planner coords).
        tolerance: success when every contact coordinate is within it (m).
        max_iterations: iteration limit.
        stall_window: iterations over which each task must make progress
            (:func:`_stalled`; a sampler that only wants a valid configuration gives up sooner).
    """
    robot = kin.robot
    if max_iterations < 0 or stall_window < 1:
        raise ValueError(f"max_iterations must be ≥ 0 and stall_window ≥ 1, got "
                         f"{max_iterations} and {stall_window}")
    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (robot.n_coordinates,):  # a non-finite x0 fails to converge, reported so
        raise InvalidConfiguration(f"{robot.name}: x0 must be {robot.n_coordinates} planner "
                                   f"coordinates, got shape {x0.shape}")
    x = clamp_joints(robot, x0)
    err = math.inf
    n = len(x)
    m = kin.codimension
    use_posture = posture is not None and posture_gain > 0
    secondary = com_target is not None or use_posture
    if com_target is not None:
        if np.shape(com_target) != (2,):
            raise ValueError(f"com_target must be a horizontal position (2 values), got "
                             f"shape {np.shape(com_target)}")
        tx, ty = float(com_target[0]), float(com_target[1])
    com_errors: list[float] = []
    errors: list[float] = []
    lower, upper = robot.lower, robot.upper
    rhs = np.empty((m, n + 1))  # [e, J_free]: one solve for the step and the null space
    for it in range(max_iterations + 1):
        e, J = kin.residual_and_jacobian(x)
        err = float(np.abs(e).max()) if m else 0.0
        errors.append(err)
        com_done = True
        if com_target is not None:
            com, Jcom = kin.com_and_jacobian(x)
            ecx, ecy = float(com[0]) - tx, float(com[1]) - ty
            com_errors.append(math.hypot(ecx, ecy))
            com_done = com_errors[-1] < COM_TOLERANCE
        if err <= tolerance and com_done:
            return ProjectionResult(True, x, it, err)
        if it == max_iterations or _stalled(com_errors, stall_window) \
                or _stalled(errors, stall_window):
            break
        # Joints at a limit that the step would push further out are frozen (their columns
        # dropped) and the step recomputed: clipping them instead stalls the contacts' error.
        j = x[6:]
        at_lower, at_upper = j <= lower, j >= upper
        limited = bool(at_lower.any() or at_upper.any())
        free: np.ndarray | None = None  # None: every coordinate free
        Jf = J
        for _ in range(3):
            A = Jf @ Jf.T
            A.flat[::m + 1] += DAMPING
            if secondary:
                # One solve for the step and for S = A⁻¹ J_f, which applies the null-space
                # projector of the contact task (within the free coordinates) without forming
                # it: N v = F v − J_fᵀ (S v), F the free coordinates' selector.
                rhs[:, 0] = e
                rhs[:, 1:] = Jf
                solved = _spd_solve(A, rhs)
                S = solved[:, 1:]
                step = -(solved[:, 0] @ Jf)
                # v: the secondary tasks' velocity, before the null space (posture, CM)
                v = posture_gain * (posture - x) if use_posture else np.zeros(n)
                if com_target is not None:
                    # The CM task in the null space: J_c = J_com N, the damped 2 × 2 normal
                    # equations solved in closed form.
                    Jc2 = Jcom[:2]
                    Jc = (Jc2 if free is None else Jc2 * free) - (Jc2 @ Jf.T) @ S
                    G = Jc @ Jc.T
                    a, b = float(G[0, 0]) + DAMPING, float(G[0, 1])
                    d = float(G[1, 1]) + DAMPING
                    det = a * d - b * b
                    r0, r1 = com_weight * ecx, com_weight * ecy
                    z0, z1 = (d * r0 - b * r1) / det, (a * r1 - b * r0) / det
                    v -= z0 * Jc[0] + z1 * Jc[1]
                step += (v if free is None else v * free) - (S @ v) @ Jf
            else:
                step = -(_spd_solve(A, e) @ Jf)
            if not limited:
                break
            dj = step[6:]
            blocked = (at_lower & (dj < 0)) | (at_upper & (dj > 0))
            if free is not None:
                blocked &= free[6:] > 0.0
            if not blocked.any():
                break
            if free is None:
                free = np.ones(n)
            free[6:][blocked] = 0.0
            Jf = J * free
        biggest = float(np.abs(step).max())
        if biggest > MAX_STEP:
            step *= MAX_STEP / biggest
        x = x + step
        np.maximum(x[6:], lower, out=x[6:])
        np.minimum(x[6:], upper, out=x[6:])
    if secondary:
        # The secondary tasks may keep the contacts from converging: polish closure alone.
        polished = project_to_manifold(kin, x, tolerance=tolerance, max_iterations=max_iterations,
                                       stall_window=stall_window)
        polished.iterations += it
        return polished
    return ProjectionResult(False, x, it, err)


def _spd_solve(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """A⁻¹ b for a damped normal matrix A = J Jᵀ + λ²I (symmetric positive definite), by
    LAPACK's Cholesky solver: a third of ``numpy.linalg.solve``'s per-call cost at these sizes
    (6–36 rows), which the Newton steps pay ~10⁵ times a search. Falls back to the LU solve if
    the factorisation fails (A numerically indefinite)."""
    _, x, info = _dposv(A, b)
    return x if info == 0 else np.linalg.solve(A, b)


def _stalled(errors: list[float], window: int = STALL_WINDOW) -> bool:
    """Whether a task has stopped converging: its error fell by less than
    :data:`STALL_DECREASE` over the last ``window`` iterations (a CM target the
    contacts or the joint limits keep out of reach, contacts that the secondary tasks keep
    from their holds; the contacts are then polished alone)."""
    if len(errors) <= window:
        return False
    return errors[-1] > (1.0 - STALL_DECREASE) * errors[-1 - window]


def limb_contacts(kin: StanceKinematics) -> dict[str, int]:
    """limb → hold of a stance."""
    return {c.limb: c.hold for c in kin.contacts}


def with_contact(robot: Robot, terrain: Terrain, contacts: Mapping[str, int], limb: str,
                 hold: int) -> StanceKinematics:
    """The stance with ``limb`` moved to (or added on) ``hold``."""
    if limb not in robot.limbs:
        raise UnknownLimb(robot.name, limb, robot.limbs)
    new = dict(contacts)
    new[limb] = hold
    return StanceKinematics(robot, terrain, new)


def sample_on_manifold(kin: StanceKinematics, rng: np.random.Generator, x_nominal: np.ndarray,
                       *, base_spread: float = 0.1, rotation_spread: float = 0.3,
                       attempts: int = 20) -> ProjectionResult:
    """A random configuration on the stance manifold near ``x_nominal``.

    Base position and rotation are perturbed (``base_spread`` m, ``rotation_spread`` rad,
    normal), joints drawn uniformly within their limits, then projected. Returns the first
    successful projection, or the last failure after ``attempts``.
    """
    robot = kin.robot
    result = ProjectionResult(False, x_nominal.copy(), 0, math.inf)
    for _ in range(attempts):
        x = x_nominal.copy()
        x[:3] += rng.normal(0.0, base_spread, 3)
        x[3:6] += rng.normal(0.0, rotation_spread, 3)
        x[6:] = rng.uniform(robot.lower, robot.upper)
        result = project_to_manifold(kin, x)
        if result.success:
            return result
    return result
