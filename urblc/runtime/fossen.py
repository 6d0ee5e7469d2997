"""Fossen's added mass, added-mass Coriolis and damping as a force model on the root.

With ν_r = ν − [v_c; 0] the body twist relative to a uniform water current (v_c in body
axes; the current is irrotational, so only the linear part moves):

    (M_RB + M_A) ν̇ = τ − C_RB(ν) ν − g(q) − C_A(ν_r) ν_r − D_l ν_r − D_q(ν_r) ν_r
                      − M_A [ω × v_c; 0]

(Fossen 2011, eq. 10.1 with ν̇_c = [−ω × v_c; 0] for a current fixed in the world). The
rigid-body part M_RB, C_RB, g(q) and the buoyancy are Pinocchio's and the field's; this
module gives the wrench of everything but M_A ν̇ (``wrench``), the linear damping joins
the field's constant matrix (the integrator treats it implicitly), and ``MassMap`` turns
Pinocchio's acceleration into that of the heavier system. The added-mass Coriolis term,
from Kirchhoff's equations with a = M_A ν_r = [a_1; a_2]:

    C_A(ν_r) ν_r = [ω × a_1 ;  ω × a_2 + v_r × a_1]

is skew (ν_rᵀ C_A ν_r = 0: it does no work).
"""

from __future__ import annotations

import numpy as np

from urblc.compile.fossen import FossenTerms


def coriolis(added_mass: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """C_A(ν) ν [N; N·m] for the added mass matrix at the root and a twist ν there."""
    a = added_mass @ nu
    v, w = nu[:3], nu[3:]
    return np.concatenate((np.cross(w, a[:3]), np.cross(w, a[3:]) + np.cross(v, a[:3])))


class FossenModel:
    """The nonlinear Fossen terms of one vehicle (its linear damping is in the field)."""

    name = "fossen"

    def __init__(self, terms: FossenTerms) -> None:
        self.added_mass = terms.added_mass
        self.linear_damping = terms.linear_damping
        self.quadratic = terms.quadratic_damping
        self.H = terms.twist_at_point
        self.has_quadratic = bool(np.any(self.quadratic > 0))
        self.has_added_mass = bool(np.any(self.added_mass != 0))
        self.coriolis = terms.coriolis and self.has_added_mass

    def quadratic_wrench(self, nu_r: np.ndarray) -> np.ndarray:
        """−Hᵀ D_q |H ν_r| H ν_r: quadratic damping at its point, moved to the root."""
        at_point = self.H @ nu_r
        return -(self.H.T @ (self.quadratic * np.abs(at_point) * at_point))

    def quadratic_jacobian(self, nu_r: np.ndarray) -> np.ndarray:
        """∂/∂ν of ``quadratic_wrench``: −Hᵀ diag(2 d_q |H ν_r|) H."""
        at_point = self.H @ nu_r
        return -(self.H.T * (2.0 * self.quadratic * np.abs(at_point))) @ self.H

    def wrench(self, nu_r: np.ndarray, flow: np.ndarray) -> np.ndarray:
        """Wrench at the root [N; N·m] of all but −M_A ν̇ and −D_l ν_r.

        ``nu_r`` the twist relative to the water, ``flow`` the current in body axes [m/s].
        """
        out = np.zeros(6)
        if self.coriolis:
            out -= coriolis(self.added_mass, nu_r)
        if self.has_added_mass and flow.any():
            out -= self.added_mass[:, :3] @ np.cross(nu_r[3:], flow)
        if self.has_quadratic:
            out += self.quadratic_wrench(nu_r)
        return out


class MassMap:
    """ν̇ of the system with added mass from Pinocchio's ν̇ without it.

    Pinocchio's ABA solves M a = τ − b(q, v) with the rigid mass matrix M (constant in body
    axes for a rigid vehicle whose rotors are axisymmetric discs). With added mass on the
    root, (M + Â) v̇ = τ − b, so v̇ = (M + Â)⁻¹ M a: one constant matrix, exact and
    implicit (this step's acceleration, never the last one's).
    """

    def __init__(self, mass_matrix: np.ndarray, added_mass: np.ndarray) -> None:
        nv = len(mass_matrix)
        total = mass_matrix.copy()
        total[:6, :6] += added_mass
        self.matrix = np.linalg.solve(total, mass_matrix)
        self.nv = nv

    def __call__(self, acceleration: np.ndarray) -> np.ndarray:
        return self.matrix @ acceleration
