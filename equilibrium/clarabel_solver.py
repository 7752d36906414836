"""Clarabel solvers for the paper's SOCPs (7) and (8), built once per stance.

:class:`ExtremalPointSolver` solves (7), maximise aᵀz over the support region, for any
direction a; :class:`FeasibilitySolver` solves (8), is there an equilibrium force
distribution with the CM at y. Each builds Clarabel's problem once; between solves only the
objective q (7), the four box entries of the right-hand side b (7, when the box grows) or two
entries of b (8) change, through ``DefaultSolver.update``. How the box of (7) grows for
bounded regions and when a region is certified unbounded: :mod:`equilibrium.bounding_box`.
"""

from __future__ import annotations

import enum
import logging
import math
import time
from dataclasses import dataclass, replace

import clarabel
import numpy as np
import scipy.sparse as sp

from .bounding_box import grown_half_width
from .conic_form import ConicForm, build_conic_form
from .exceptions import SolverError
from .friction_models import FrictionModel
from .stance import Stance
from .tolerances import (
    ACCEPT_RESIDUAL,
    BOX_TOUCH,
    SOLVER_MAX_ITERATIONS,
    SOLVER_TOLERANCE,
)

log = logging.getLogger(__name__)


class SolveStatus(enum.Enum):
    """The project's reading of a Clarabel status."""

    SOLVED = "solved"
    """An optimal (7) or feasible (8) point was found."""
    INFEASIBLE = "infeasible"
    """(7): no equilibrium anywhere; (8): none with the CM at this position."""
    UNBOUNDED = "unbounded"
    """(7) without a bounding box: the region is unbounded in this direction (Clarabel's
    certificate of dual infeasibility)."""


_SOLVED = {clarabel.SolverStatus.Solved, clarabel.SolverStatus.AlmostSolved}
_INFEASIBLE = {clarabel.SolverStatus.PrimalInfeasible,
               clarabel.SolverStatus.AlmostPrimalInfeasible}
_UNBOUNDED = {clarabel.SolverStatus.DualInfeasible, clarabel.SolverStatus.AlmostDualInfeasible}


def solver_settings() -> clarabel.DefaultSettings:
    """Clarabel settings used throughout: quiet, no presolve (so updates are always allowed)."""
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.presolve_enable = False
    settings.tol_gap_abs = SOLVER_TOLERANCE
    settings.tol_gap_rel = SOLVER_TOLERANCE
    settings.tol_feas = SOLVER_TOLERANCE
    settings.max_iter = SOLVER_MAX_ITERATIONS
    return settings


@dataclass(frozen=True)
class ExtremalPoint:
    """Result of (7) in one direction.

    Attributes:
        status: solved, infeasible (empty region) or unbounded.
        point: the extremal CM position v (m), world frame (``None`` unless solved).
        value: aᵀv (m × |a|).
        on_box: v lies on the bounding box, so the true region extends beyond it (with a
            growing box, :class:`ExtremalPointSolver`: only once the region is certified
            unbounded).
        forces: contact forces at v (n×3, N).
        iterations: Clarabel's interior-point iterations.
        extra_socps: SOCPs solved beyond the one asked for: the certificate of (7) without
            the box, and re-solves in a grown box.
    """

    status: SolveStatus
    point: np.ndarray | None
    value: float
    on_box: bool
    forces: np.ndarray | None
    iterations: int
    extra_socps: int = 0


def _accept_inexact(form: ConicForm, solution, status_name: str) -> bool:
    """Whether an iterate that stopped early satisfies the constraints to ACCEPT_RESIDUAL."""
    x = np.asarray(solution.x)
    s = form.b - form.A @ x
    zero_dim = form.cones[0].dim if hasattr(form.cones[0], "dim") else None
    if zero_dim is None:
        return False
    violation = float(np.max(np.abs(s[:zero_dim]))) if zero_dim else 0.0
    row = zero_dim
    for cone in form.cones[1:]:
        dim = cone.dim
        block = s[row:row + dim]
        if isinstance(cone, clarabel.NonnegativeConeT):
            violation = max(violation, float(-block.min(initial=0.0)))
        else:
            violation = max(violation, float(np.linalg.norm(block[1:]) - block[0]))
        row += dim
    ok = violation <= ACCEPT_RESIDUAL
    log.warning("Clarabel stopped with %s; residual %.2e %s", status_name, violation,
                "accepted" if ok else "rejected")
    return ok


class ExtremalPointSolver:
    """Problem (7): v = argmax aᵀz over the support region, for a stance (built once).

    Args:
        stance: the contacts.
        friction: friction model (default: exact cone).
        box_half_width: initial half-width (m) of a square bounding box, centred on the
            contacts' centroid, inside which the region is computed; ``inf`` for none.
        grow_box: when an extremal point lies on the box, solve (7) without the box in that
            direction: if Clarabel certifies it unbounded (dual infeasibility), the region is
            unbounded (``unbounded`` is set and the point on the box returned, ``on_box``);
            otherwise the true extremal point is returned and the box grows until it holds it
            strictly (:mod:`equilibrium.bounding_box`). ``False``: the box is fixed and every
            point on it is returned as such (the behaviour before boxes could grow).

    Attributes:
        box_half_width: the box's current half-width (m).
        unbounded: the solver has certified that the region is unbounded.
        box_growths: how many times the box grew.
        certificate_solves: SOCPs (7) solved without the box.
    """

    def __init__(self, stance: Stance, friction: FrictionModel | None = None,
                 box_half_width: float = math.inf, *, grow_box: bool = True):
        L = stance.length_scale
        self.stance = stance
        self.friction = friction
        self.form = build_conic_form(stance, friction, with_cm=True,
                                     box_half_width=box_half_width / L)
        self.box_half_width = float(box_half_width)
        self.grow_box = grow_box and math.isfinite(box_half_width)
        self.unbounded = False
        self.box_growths = 0
        self.certificate_solves = 0
        self._unboxed: ExtremalPointSolver | None = None
        n_var = self.form.n_variables
        self._q = np.zeros(n_var)
        self._box_rows = np.array(self.form.box_rows, dtype=np.int64)
        self._b = self.form.b.copy()
        self._solver = clarabel.DefaultSolver(
            sp.csc_matrix((n_var, n_var)), self._q, sp.csc_matrix(self.form.A), self.form.b,
            self.form.cones, solver_settings())
        self.solves = 0
        self.solve_time = 0.0

    def set_box(self, half_width: float) -> None:
        """Change the box's half-width (m): four entries of b, no rebuild."""
        if not self.form.box_rows:
            raise ValueError("this solver was built without a bounding box")
        self.box_half_width = float(half_width)
        values = np.full(4, self.box_half_width / self.form.length_scale)
        self._b[self._box_rows] = values
        self._solver.update(b=(self._box_rows, values))

    def solve(self, direction: np.ndarray | tuple[float, float]) -> ExtremalPoint:
        """Solve (7) in ``direction`` a (any non-zero 2-vector)."""
        result = self._solve_in_box(direction)
        if not (result.on_box and self.grow_box and not self.unbounded):
            return result
        return self._beyond_box(direction, result)

    def _beyond_box(self, direction, boxed: ExtremalPoint) -> ExtremalPoint:
        """An extremal point on the box: certify unboundedness, or grow the box."""
        if self._unboxed is None:
            self._unboxed = ExtremalPointSolver(self.stance, self.friction, math.inf)
        self.certificate_solves += 1
        try:
            free = self._unboxed.solve(direction)
        except SolverError as exn:  # no certificate either way: grow the box and see
            log.warning("(7) without the box in direction %s: %s; growing the box instead",
                        tuple(direction), exn.status)
            return self._grow_until_inside(direction, boxed)
        if free.status is SolveStatus.UNBOUNDED:
            self.unbounded = True
            return replace(boxed, extra_socps=1)
        if free.status is not SolveStatus.SOLVED or free.point is None:
            raise SolverError(f"(7) without the box is {free.status.value} in direction "
                              f"{tuple(direction)}, with the box it was solved",
                              status=free.status.value)
        form = self.form
        needed = float(np.max(np.abs(free.point - form.origin)))
        grown = grown_half_width(self.box_half_width, needed, form.length_scale)
        if grown > self.box_half_width:
            self.box_growths += 1
            self.set_box(grown)
        return replace(free, on_box=False, extra_socps=1)

    def _grow_until_inside(self, direction, boxed: ExtremalPoint) -> ExtremalPoint:
        """Fallback without a certificate: grow the box and re-solve while the point stays
        on it; a point still on the largest box marks the region unbounded."""
        extra = 1
        result = boxed
        while result.on_box:
            grown = grown_half_width(self.box_half_width, self.box_half_width,
                                     self.form.length_scale)
            if grown <= self.box_half_width:
                log.warning("extremal point on the largest box (half-width %g m): taking the "
                            "region as unbounded", self.box_half_width)
                self.unbounded = True
                break
            self.box_growths += 1
            self.set_box(grown)
            result = self._solve_in_box(direction)
            extra += 1
        return replace(result, extra_socps=extra)

    def _solve_in_box(self, direction: np.ndarray | tuple[float, float]) -> ExtremalPoint:
        form = self.form
        n = form.n_forces
        a0, a1 = float(direction[0]), float(direction[1])
        scale = math.hypot(a0, a1)
        q = self._q
        q[n] = -a0 / scale
        q[n + 1] = -a1 / scale
        start = time.perf_counter()
        self._solver.update(q=q)
        solution = self._solver.solve()
        self.solve_time += time.perf_counter() - start
        self.solves += 1
        status = solution.status
        if status in _INFEASIBLE:
            return ExtremalPoint(SolveStatus.INFEASIBLE, None, -math.inf, False, None,
                                 solution.iterations)
        if status in _UNBOUNDED:
            return ExtremalPoint(SolveStatus.UNBOUNDED, None, math.inf, False, None,
                                 solution.iterations)
        if status not in _SOLVED and not _accept_inexact(_with_b(form, self._b), solution,
                                                         str(status)):
            raise SolverError(f"Clarabel could not solve (7) in direction {(a0, a1)}: "
                              f"{status}", status=str(status))
        x = np.asarray(solution.x)
        y_norm = x[n:n + 2]
        point = form.to_world(y_norm)
        box = self.box_half_width / form.length_scale
        on_box = bool(math.isfinite(box) and np.max(np.abs(y_norm)) >= box - BOX_TOUCH)
        forces = x[:n].reshape(-1, 3) * form.weight
        return ExtremalPoint(SolveStatus.SOLVED, point, a0 * point[0] + a1 * point[1], on_box,
                             forces, solution.iterations)


@dataclass(frozen=True)
class FeasibilityResult:
    """Result of (8) at one CM position: ``feasible`` and, if so, contact forces (n×3, N)."""

    feasible: bool
    forces: np.ndarray | None
    iterations: int


class FeasibilitySolver:
    """Problem (8): is there x with A1 x = t − A2 y, ‖B_i x_i‖ ≤ u_iᵀ x_i? (built once)."""

    def __init__(self, stance: Stance, friction: FrictionModel | None = None):
        self.form = build_conic_form(stance, friction, with_cm=False)
        n_var = self.form.n_variables
        self._b = self.form.b.copy()
        self._rows = np.array(self.form.torque_rows)
        self._solver = clarabel.DefaultSolver(
            sp.csc_matrix((n_var, n_var)), np.zeros(n_var), sp.csc_matrix(self.form.A),
            self._b, self.form.cones, solver_settings())
        self.solves = 0
        self.solve_time = 0.0

    def solve(self, y: np.ndarray | tuple[float, float]) -> FeasibilityResult:
        """Solve (8) with the CM's horizontal position at ``y`` (m)."""
        form = self.form
        y_norm = form.to_normalised(np.array([float(y[0]), float(y[1])]))
        # Moment rows: sum T(r~) x~ = (y~2, -y~1, 0).
        values = np.array([y_norm[1], -y_norm[0]])
        start = time.perf_counter()
        self._solver.update(b=(self._rows, values))
        solution = self._solver.solve()
        self.solve_time += time.perf_counter() - start
        self.solves += 1
        status = solution.status
        self._b[self._rows] = values
        if status not in _SOLVED and status not in _INFEASIBLE:
            # An updated solver keeps the scaling of its first data; near the region's
            # boundary that can stall it. One fresh solve with this b decides most such cases.
            rescue = clarabel.DefaultSolver(
                sp.csc_matrix((form.n_variables, form.n_variables)),
                np.zeros(form.n_variables), sp.csc_matrix(form.A), self._b.copy(), form.cones,
                solver_settings())
            fresh = rescue.solve()
            self.solves += 1
            log.info("(8) at y = %s stopped with %s; fresh solve: %s", (y[0], y[1]), status,
                     fresh.status)
            if fresh.status in _SOLVED or fresh.status in _INFEASIBLE:
                solution, status = fresh, fresh.status
        if status in _INFEASIBLE:
            return FeasibilityResult(False, None, solution.iterations)
        if status in _SOLVED or (status not in _UNBOUNDED and _accept_inexact(
                _with_b(form, self._b), solution, str(status))):
            forces = np.asarray(solution.x).reshape(-1, 3) * form.weight
            return FeasibilityResult(True, forces, solution.iterations)
        # Any other status (maximum iterations or insufficient progress with a large residual,
        # a numerical error, dual infeasibility of a problem with no objective) says nothing
        # about feasibility: it is a failure, never an "infeasible" answer.
        raise SolverError(f"Clarabel could not solve (8) at y = {(float(y[0]), float(y[1]))}: "
                          f"{status}", status=str(status))

    def feasible(self, y: np.ndarray | tuple[float, float]) -> bool:
        """Whether the CM at ``y`` (m) admits static equilibrium."""
        return self.solve(y).feasible


def _with_b(form: ConicForm, b: np.ndarray) -> ConicForm:
    from dataclasses import replace

    return replace(form, b=b.copy())
