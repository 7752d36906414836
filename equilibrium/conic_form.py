"""The normalised conic form of eq. (6) that Clarabel solves.

Clarabel's standard form is: minimise ½ zᵀPz + qᵀz subject to A z + s = b, s ∈ K. We write
eq. (6) in it with two changes of unit that leave the feasible set unchanged:

* forces are divided by the weight m|g| (x̃ = x / m|g|), so a 1 kg and a 1000 kg robot give
  the same numbers;
* lengths are measured from the contacts' centroid r̄ in units of the stance's length scale L
  (r̃_i = (r_i − r̄)/L, ỹ = (y − P r̄)/L); moments are taken about r̄, which is allowed because
  the forces balance gravity (eq. 4).

With g = −|g| e3, eqs. (4)–(5) become Σ x̃_i = e3 and Σ r̃_i × x̃_i + (−ỹ2, ỹ1, 0) = 0.
Rows are ordered as Clarabel wants its cones: the zero cone (balance equations, and the
tangential components of frictionless contacts), then the non-negative cone (bounding box,
force limits, pyramid faces), then one 3-dimensional second-order cone per frictional contact
(μ ν_iᵀ x̃_i ≥ ‖(t1ᵀ x̃_i, t2ᵀ x̃_i)‖, which is eq. 3 in a tangent basis).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import clarabel
import numpy as np
import scipy.sparse as sp

from .friction_models import FrictionCone, FrictionModel, FrictionPyramid
from .socp_data import skew
from .stance import Stance


@dataclass(frozen=True)
class ConicForm:
    """Clarabel data A (rows × variables), b, cones, for (7) or (8) in normalised units.

    Attributes:
        A: constraint matrix (dense; converted to CSC for the solver).
        b: right-hand side.
        cones: Clarabel cone objects, in row order.
        n_forces: number of force variables 3n (they come first).
        with_cm: whether the last two variables are the normalised CM position ỹ (problem 7).
        torque_rows: indices of the two rows whose right-hand side depends on ỹ in problem (8).
        origin: r̄ projected on the horizontal plane (m).
        length_scale: L (m).
        weight: m|g| (N).
        box_half_width: half-width of the bounding box on ỹ in normalised units (problem 7).
        box_rows: indices of the four rows ±ỹ_k ≤ box_half_width (empty without a box): their
            right-hand side is the box's half-width, updatable in the solver.
    """

    A: np.ndarray
    b: np.ndarray
    cones: list = field(repr=False)
    n_forces: int
    with_cm: bool
    torque_rows: tuple[int, int]
    origin: np.ndarray
    length_scale: float
    weight: float
    box_half_width: float
    box_rows: tuple[int, ...] = ()

    @property
    def n_variables(self) -> int:
        """Number of variables (3n, plus 2 for problem 7)."""
        return self.A.shape[1]

    def to_world(self, y_normalised: np.ndarray) -> np.ndarray:
        """Map a normalised CM position ỹ to world coordinates y (m)."""
        return self.origin + self.length_scale * np.asarray(y_normalised)

    def to_normalised(self, y: np.ndarray) -> np.ndarray:
        """Map a world CM position y (m) to normalised coordinates ỹ."""
        return (np.asarray(y, dtype=float) - self.origin) / self.length_scale


def build_conic_form(stance: Stance, friction: FrictionModel | None = None, *,
                     with_cm: bool = True, box_half_width: float = math.inf) -> ConicForm:
    """Build the normalised Clarabel data of (7) (``with_cm``) or (8) for ``stance``.

    Args:
        stance: the contacts, mass and gravity.
        friction: the friction model (default: the exact cone).
        with_cm: include ỹ as variables (problem 7) or not (problem 8, ỹ in the right side).
        box_half_width: bound |ỹ_k| ≤ this (normalised units) in problem (7); ``inf`` for none.
    """
    friction = friction or FrictionCone()
    n = stance.n_contacts
    L = stance.length_scale
    centroid = stance.centroid
    weight = stance.weight
    n_var = 3 * n + (2 if with_cm else 0)

    zero_rows: list[np.ndarray] = []
    zero_rhs: list[float] = []
    # Force balance, eq. (4): sum x~_i = e3.
    for k in range(3):
        row = np.zeros(n_var)
        row[k:3 * n:3] = 1.0
        zero_rows.append(row)
        zero_rhs.append(1.0 if k == 2 else 0.0)
    # Moment balance about the centroid, eq. (5).
    moment = np.zeros((3, n_var))
    for i, c in enumerate(stance.contacts):
        moment[:, 3 * i:3 * i + 3] = skew((c.r - centroid) / L)
    if with_cm:
        moment[0, 3 * n + 1] = -1.0
        moment[1, 3 * n + 0] = 1.0
    torque_rows = (len(zero_rows), len(zero_rows) + 1)
    for k in range(3):
        zero_rows.append(moment[k])
        zero_rhs.append(0.0)

    lin_rows: list[np.ndarray] = []
    lin_rhs: list[float] = []
    soc_rows: list[np.ndarray] = []
    boxed = with_cm and math.isfinite(box_half_width)
    if boxed:
        for k in range(2):
            for sign in (1.0, -1.0):
                row = np.zeros(n_var)
                row[3 * n + k] = sign
                lin_rows.append(row)
                lin_rhs.append(box_half_width)

    for i, c in enumerate(stance.contacts):
        cols = slice(3 * i, 3 * i + 3)
        nu = c.nu
        t1, t2 = c.tangent_basis()
        if c.max_normal_force is not None:
            row = np.zeros(n_var)
            row[cols] = nu
            lin_rows.append(row)
            lin_rhs.append(c.max_normal_force / weight)
        if isinstance(friction, FrictionPyramid) or c.friction == 0.0:
            # Unilateral: nu^T x >= 0.
            row = np.zeros(n_var)
            row[cols] = -nu
            lin_rows.append(row)
            lin_rhs.append(0.0)
        if c.friction == 0.0:
            for t in (t1, t2):
                row = np.zeros(n_var)
                row[cols] = t
                zero_rows.append(row)
                zero_rhs.append(0.0)
        elif isinstance(friction, FrictionPyramid):
            k = friction.sides
            reach = c.friction * (math.cos(math.pi / k) if friction.inscribed else 1.0)
            for j in range(k):
                phi = 2.0 * math.pi * j / k + math.pi / k
                face = math.cos(phi) * t1 + math.sin(phi) * t2
                row = np.zeros(n_var)
                row[cols] = face - reach * nu
                lin_rows.append(row)
                lin_rhs.append(0.0)
        else:
            block = np.zeros((3, n_var))
            block[0, cols] = -c.friction * nu
            block[1, cols] = -t1
            block[2, cols] = -t2
            soc_rows.extend(block)

    cones: list = [clarabel.ZeroConeT(len(zero_rows))]
    if lin_rows:
        cones.append(clarabel.NonnegativeConeT(len(lin_rows)))
    cones.extend(clarabel.SecondOrderConeT(3) for _ in range(len(soc_rows) // 3))
    # The box rows come first in the non-negative cone, after every zero-cone row.
    box_rows = tuple(len(zero_rows) + k for k in range(4)) if boxed else ()
    A = np.vstack(zero_rows + lin_rows + soc_rows)
    b = np.array(zero_rhs + lin_rhs + [0.0] * len(soc_rows))
    return ConicForm(A=A, b=b, cones=cones, n_forces=3 * n, with_cm=with_cm,
                     torque_rows=torque_rows, origin=centroid[:2].copy(), length_scale=L,
                     weight=weight, box_half_width=box_half_width, box_rows=box_rows)


def as_csc(matrix: np.ndarray) -> sp.csc_matrix:
    """Dense → CSC, keeping explicit structure only where entries are non-zero."""
    return sp.csc_matrix(matrix)
