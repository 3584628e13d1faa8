"""Reduced-order dynamics of the robot in the wheel angles ``q2 = [theta_r, theta_l]`` (eqs. 14-19).

Two forms, both with wheel order (right, left):

* torque level (eq. 17): ``M q2'' + c(q2') = tau``, ``M`` [kg m^2], ``c`` [N m];
* voltage level (eq. 19, motor law eq. 18 substituted):
  ``M_R q2'' + C_R(q2') = V``, ``M_R = M / K_m1`` [V s^2/rad],
  ``C_R = (c(q2') + K_m2 q2') / K_m1`` [V].

Variants
--------
``"corrected"``
    Derived from eqs. (6)-(10) and the constraint; it conserves kinetic energy and
    equals MuJoCo's mass matrix and bias forces projected on the constraint::

        c_r = +2 b h^3 (m d - K_r) theta_l' (theta_r' - theta_l')
        c_l = -2 b h^3 (m d - K_r) theta_r' (theta_r' - theta_l')

    and the back-EMF term ``K_m2 q2' / K_m1`` in ``C_R``.
``"paper_as_printed"``
    ``C_1, C_2`` exactly as printed after eq. (17) (a cubic term with wrong units,
    a wrong ``K_r`` term) and eq. (19) without the back-EMF term.

The inertia matrix is the same in both (the printed ``M_11``, ``M_12`` are right).
``C_R`` does not depend on ``q2``, so ``N_0i = dC_R/dq2 = 0`` (eq. 25).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wmr_mj.errors import ConfigError
from wmr_mj.model.params import RobotParams
from wmr_mj.model.scalar_model import CORRECTED, PRINTED

__all__ = ["ReducedModel", "VARIANTS"]

VARIANTS = ("corrected", "paper_as_printed")


@dataclass(frozen=True)
class ReducedModel:
    """The reduced model of one robot in one variant.

    Parameters
    ----------
    params : RobotParams
        Robot and motor parameters.
    variant : {"corrected", "paper_as_printed"}
        Which form of ``C`` and ``C_R`` to use.
    """

    params: RobotParams
    variant: str = "corrected"

    def __post_init__(self) -> None:
        if self.variant not in VARIANTS:
            raise ConfigError(f"model.variant: {self.variant!r} is not one of {', '.join(VARIANTS)}")

    # ---------------- torque level (eq. 17) ----------------
    @property
    def mass_matrix_torque(self) -> np.ndarray:
        """``M`` of eq. (17) [kg m^2] (2x2, symmetric, constant)."""
        p = self.params
        h2 = p.h**2
        m11 = p.I_w_kgm2 + p.I_kgm2 * h2 + p.m_kg * h2 * (p.b_m**2 + p.d_m**2) - 2 * p.K_r_kgm * h2 * p.d_m
        m12 = -p.I_kgm2 * h2 + p.m_kg * h2 * (p.b_m**2 - p.d_m**2) + 2 * p.K_r_kgm * h2 * p.d_m
        return np.array([[m11, m12], [m12, m11]])

    @property
    def coriolis_coefficient(self) -> float:
        """``2 b h^3 (m d - K_r)`` [kg m^2] of the corrected ``c`` (``m d - K_r`` is the
        first moment of mass about the axle midpoint)."""
        p = self.params
        return 2.0 * p.b_m * p.h**3 * (p.m_kg * p.d_m - p.K_r_kgm)

    def coriolis_torque(self, q2dot: np.ndarray) -> np.ndarray:
        """Velocity-product torques ``c(q2')`` of eq. (17) [N m], shape (..., 2)."""
        q2dot = np.asarray(q2dot, dtype=float)
        wr, wl = q2dot[..., 0], q2dot[..., 1]
        p = self.params
        dw = wr - wl
        if self.variant == "corrected":
            k = self.coriolis_coefficient
            return np.stack([k * wl * dw, -k * wr * dw], axis=-1)
        h3 = p.h**3
        t1 = 0.5 * p.K_r_kgm * p.r_m * h3 * dw**3
        t2 = p.K_r_kgm * h3 * p.b_m * (wr**2 - wl**2)
        t3 = 2.0 * p.m_kg * h3 * p.b_m * p.d_m
        return np.stack([t1 - t2 + t3 * wl * dw, t1 + t2 - t3 * wr * dw], axis=-1)

    def coriolis_torque_jacobian(self, q2dot: np.ndarray) -> np.ndarray:
        """``dc/dq2'`` [N m s/rad], shape (..., 2, 2)."""
        q2dot = np.asarray(q2dot, dtype=float)
        wr, wl = q2dot[..., 0], q2dot[..., 1]
        p = self.params
        dw = wr - wl
        J = np.empty(q2dot.shape[:-1] + (2, 2))
        if self.variant == "corrected":
            k = self.coriolis_coefficient
            J[..., 0, 0] = k * wl
            J[..., 0, 1] = k * (wr - 2 * wl)
            J[..., 1, 0] = -k * (2 * wr - wl)
            J[..., 1, 1] = k * wr
            return J
        h3 = p.h**3
        a = 1.5 * p.K_r_kgm * p.r_m * h3 * dw**2
        kb = p.K_r_kgm * h3 * p.b_m
        t3 = 2.0 * p.m_kg * h3 * p.b_m * p.d_m
        J[..., 0, 0] = a - 2 * kb * wr + t3 * wl
        J[..., 0, 1] = -a + 2 * kb * wl + t3 * (wr - 2 * wl)
        J[..., 1, 0] = a + 2 * kb * wr - t3 * (2 * wr - wl)
        J[..., 1, 1] = -a - 2 * kb * wl + t3 * wr
        return J

    # ---------------- voltage level (eq. 19) ----------------
    @property
    def back_emf_damping(self) -> float:
        """``K_m2 / K_m1`` [V s/rad] in ``C_R``; 0 for the printed variant (missing in eq. 19)."""
        p = self.params
        return p.K_m2_Nms / p.K_m1_NmV if self.variant == "corrected" else 0.0

    @property
    def M_R(self) -> np.ndarray:
        """``M_R = M / K_m1`` [V s^2/rad] of eq. (19)."""
        return self.mass_matrix_torque / self.params.K_m1_NmV

    def C_R(self, q2dot: np.ndarray) -> np.ndarray:
        """``C_R(q2')`` [V] of eq. (19), shape (..., 2)."""
        q2dot = np.asarray(q2dot, dtype=float)
        return (self.coriolis_torque(q2dot) / self.params.K_m1_NmV) + self.back_emf_damping * q2dot

    def N1(self, q2dot: np.ndarray) -> np.ndarray:
        """``N_1i = dC_R/dq2'`` at ``q2'`` [V s/rad] (eq. 25), shape (..., 2, 2)."""
        J = self.coriolis_torque_jacobian(q2dot) / self.params.K_m1_NmV
        return J + self.back_emf_damping * np.eye(2)

    def N0(self, q2dot: np.ndarray) -> np.ndarray:
        """``N_0i = dC_R/dq2`` [V/rad] (eq. 25): zero, ``C_R`` does not depend on ``q2``."""
        return np.zeros(np.shape(q2dot)[:-1] + (2, 2))

    def wheel_acceleration(self, q2dot: np.ndarray, voltage: np.ndarray) -> np.ndarray:
        """``q2'' = M_R^{-1} (V - C_R(q2'))`` [rad/s^2] (eq. 19 solved)."""
        rhs = np.asarray(voltage, dtype=float) - self.C_R(q2dot)
        return np.linalg.solve(self.M_R, rhs[..., None])[..., 0]

    def inverse_dynamics(self, q2dot: np.ndarray, q2ddot: np.ndarray) -> np.ndarray:
        """Voltages ``M_R q2'' + C_R(q2')`` [V] that produce ``q2''`` at ``q2'`` exactly."""
        return np.asarray(q2ddot) @ self.M_R.T + self.C_R(q2dot)

    def scalar_coefficients(self) -> tuple[int, tuple]:
        """``(form, coefficients)`` of ``C_R`` for :func:`wmr_mj.model.scalar_model.c_r` (simulation loops)."""
        p = self.params
        km1 = p.K_m1_NmV
        if self.variant == "corrected":
            return CORRECTED, (self.coriolis_coefficient / km1, self.back_emf_damping)
        h3 = p.h**3
        return PRINTED, (0.5 * p.K_r_kgm * p.r_m * h3 / km1, p.K_r_kgm * h3 * p.b_m / km1,
                         2.0 * p.m_kg * h3 * p.b_m * p.d_m / km1)

    def kinetic_energy(self, q2dot: np.ndarray) -> np.ndarray:
        """Kinetic energy ``1/2 q2'^T M q2'`` [J] of the whole robot (torque-level ``M``)."""
        q2dot = np.asarray(q2dot, dtype=float)
        return 0.5 * np.einsum("...i,ij,...j->...", q2dot, self.mass_matrix_torque, q2dot)
