"""The data of the paper's eq. (6): A1 x + A2 y = t, ‖B_i x_i‖ ≤ u_iᵀ x_i.

This is the inspectable, physical-units form (forces in N, lengths in m). The cone constraint
of eq. (6) is written ‖Bx‖ ≤ uᵀx in the paper; as eq. (3) says, it holds contact by contact:
‖B_i x_i‖ ≤ u_iᵀ x_i with B_i = I − ν_i ν_iᵀ and u_i = μ_i ν_i, the diagonal blocks of B and
the blocks of u. The solver works on a normalised copy (see :mod:`equilibrium.conic_form`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .stance import Stance


def skew(z: np.ndarray) -> np.ndarray:
    """T(z): the matrix with T(z) x = z × x (paper, Section II)."""
    return np.array([[0.0, -z[2], z[1]], [z[2], 0.0, -z[0]], [-z[1], z[0], 0.0]])


P_HORIZONTAL = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
"""P: the projection y = P c of the CM onto the horizontal plane."""


@dataclass(frozen=True)
class EquilibriumSOCP:
    """A1 (6×3n), A2 (6×2), t (6), B (3n×3n), u (3n) of eq. (6), and per-contact force limits.

    ``max_normal_force[i]`` is ``inf`` when contact i has no limit; with a limit the constraint
    ν_iᵀ x_i ≤ F_i is added to (6).
    """

    A1: np.ndarray
    A2: np.ndarray
    t: np.ndarray
    B: np.ndarray
    u: np.ndarray
    max_normal_force: np.ndarray

    @classmethod
    def from_stance(cls, stance: Stance) -> EquilibriumSOCP:
        """Assemble eqs. (4)–(6) for ``stance``."""
        n = stance.n_contacts
        mg = stance.mass * np.array(stance.gravity)
        A1 = np.zeros((6, 3 * n))
        B = np.zeros((3 * n, 3 * n))
        u = np.zeros(3 * n)
        for i, c in enumerate(stance.contacts):
            nu = c.nu
            A1[0:3, 3 * i:3 * i + 3] = np.eye(3)
            A1[3:6, 3 * i:3 * i + 3] = skew(c.r)
            B[3 * i:3 * i + 3, 3 * i:3 * i + 3] = np.eye(3) - np.outer(nu, nu)
            u[3 * i:3 * i + 3] = c.friction * nu
        A2 = np.zeros((6, 2))
        A2[3:6, :] = -skew(mg) @ P_HORIZONTAL.T
        t = np.concatenate([-mg, np.zeros(3)])
        fmax = np.array([np.inf if c.max_normal_force is None else c.max_normal_force
                         for c in stance.contacts])
        return cls(A1, A2, t, B, u, fmax)

    @property
    def n_contacts(self) -> int:
        """Number of contacts n."""
        return self.u.size // 3

    def residual(self, x: np.ndarray, y: np.ndarray) -> float:
        """‖A1 x + A2 y − t‖: violation of force and moment balance (N and N·m)."""
        return float(np.linalg.norm(self.A1 @ x + self.A2 @ np.asarray(y) - self.t))

    def cone_violation(self, x: np.ndarray) -> float:
        """Largest violation of ‖B_i x_i‖ ≤ u_iᵀ x_i and of the force limits (N)."""
        worst = 0.0
        for i in range(self.n_contacts):
            block = slice(3 * i, 3 * i + 3)
            xi = x[block]
            tangential = float(np.linalg.norm(self.B[block, block] @ xi))
            worst = max(worst, tangential - float(self.u[block] @ xi))
            mu_nu = self.u[block]
            mu = float(np.linalg.norm(mu_nu))
            if np.isfinite(self.max_normal_force[i]) and mu > 0:
                worst = max(worst, float(mu_nu @ xi) / mu - float(self.max_normal_force[i]))
        return worst
