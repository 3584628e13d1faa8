"""Per-wheel velocity PID on the reference wheel rates, no model: what a stock differential-drive controller does.

For each wheel, with the rate error ``e = q2'_ref - q2'``::

    V = K_p e + K_i int e dt - K_d d/dt(w_f),   tau_f w_f' = q2' - w_f

(derivative on the measured rate, through a first-order filter of time constant ``tau_f``, backward Euler;
the integrator stops while the voltage is saturated its way). No feedforward and no model: the integrator
supplies the running voltage. With ``bumpless_start`` the integrator starts at ``V_ff(0) / K_i``, as if the
controller had been running before t = 0 (the scenarios start in motion on the reference).

The integral of the rate error is the angle error, so ``K_i`` acts as a wheel-angle stiffness: the PI law
is a PD law on the wheel angles with ``K = [K_i I, K_p I]``; the certificate gives the eigenvalues of the
linearised closed loop at the nominal points (with the derivative filter's state when ``K_d > 0``).
"""

from __future__ import annotations

import math

import numpy as np

from .interface import Controller, ControllerContext, Measurement, integrate_and_saturate
from .sampled import sampled_spectral_radius

__all__ = ["WheelPID", "PID_DEFAULTS"]

#: Default parameters of :class:`WheelPID`.
PID_DEFAULTS = {"kp_v_s_rad": 50.0, "ki_v_rad": 1500.0, "kd_v_s2_rad": 0.0, "derivative_filter_s": 0.005,
                "bumpless_start": True}


class WheelPID(Controller):
    """Two independent wheel-rate PID loops (see the module docstring).

    Parameters
    ----------
    context : ControllerContext
    kp_v_s_rad, ki_v_rad, kd_v_s2_rad : float
        ``K_p`` [V s/rad], ``K_i`` [V/rad], ``K_d`` [V s^2/rad].
    derivative_filter_s : float
        ``tau_f`` [s].
    bumpless_start : bool
        Start the integrator at ``V_ff(0) / K_i``.
    """

    kind = "pid_wheels"
    needs_pose = False
    clamps_to_supply = True

    def __init__(self, context: ControllerContext, kp_v_s_rad: float = PID_DEFAULTS["kp_v_s_rad"],
                 ki_v_rad: float = PID_DEFAULTS["ki_v_rad"], kd_v_s2_rad: float = PID_DEFAULTS["kd_v_s2_rad"],
                 derivative_filter_s: float = PID_DEFAULTS["derivative_filter_s"],
                 bumpless_start: bool = PID_DEFAULTS["bumpless_start"]):
        super().__init__(context)
        self._p = {"kp_v_s_rad": float(kp_v_s_rad), "ki_v_rad": float(ki_v_rad), "kd_v_s2_rad": float(kd_v_s2_rad),
                   "derivative_filter_s": float(derivative_filter_s), "bumpless_start": bool(bumpless_start)}
        for name in ("kp_v_s_rad", "ki_v_rad", "kd_v_s2_rad"):
            if not (math.isfinite(self._p[name]) and self._p[name] >= 0):
                raise ValueError(f"{name}: must be a number >= 0, got {self._p[name]!r}")
        if not (math.isfinite(self._p["derivative_filter_s"]) and self._p["derivative_filter_s"] > 0):
            raise ValueError(f"derivative_filter_s: must be a positive number, got {derivative_filter_s!r}")
        c = context
        self._w = np.ascontiguousarray(c.ref_q2dot, float).tolist()
        self._T = c.control_period_s
        self._alpha = self._T / (self._p["derivative_filter_s"] + self._T)
        self._vmax = c.supply_voltage_v
        self.reset()

    def reset(self) -> None:
        ki = self._p["ki_v_rad"]
        if self._p["bumpless_start"] and ki > 0:
            self._ir, self._il = (float(v) / ki for v in self.context.v_ff[0])
        else:
            self._ir = self._il = 0.0
        self._fr = self._fl = None

    def voltage(self, m: Measurement) -> tuple[float, float]:
        wr_d, wl_d = self._w[m.k]
        wr, wl = m.w_r_rad_s, m.w_l_rad_s
        er, el = wr_d - wr, wl_d - wl
        p = self._p
        kp, ki, kd = p["kp_v_s_rad"], p["ki_v_rad"], p["kd_v_s2_rad"]
        T = self._T
        vr = kp * er + ki * self._ir
        vl = kp * el + ki * self._il
        if kd:
            if self._fr is None:
                self._fr, self._fl = wr, wl
            a = self._alpha
            fr, fl = self._fr + a * (wr - self._fr), self._fl + a * (wl - self._fl)
            vr -= kd * (fr - self._fr) / T
            vl -= kd * (fl - self._fl) / T
            self._fr, self._fl = fr, fl
        self._ir, self._il, vr, vl = integrate_and_saturate(self._ir, self._il, er, el, vr, vl, self._vmax, T)
        return vr, vl

    @property
    def feedforward_v(self) -> np.ndarray:
        """No feedforward (the law has no model): zeros."""
        return np.zeros_like(self.context.v_ff)

    def params(self) -> dict:
        return dict(self._p)

    def closed_loop_matrices(self) -> np.ndarray:
        """The linearised closed loop at each nominal point, state ``[dq2, dq2', w_f]`` (6x6), or ``[dq2, dq2']``
        (4x4) when ``K_d = 0``: ``dV = -K_i dq2 - K_p dq2' - K_d (dq2' - w_f) / tau_f``."""
        c = self.context
        p = self._p
        kp, ki, kd, tau = p["kp_v_s_rad"], p["ki_v_rad"], p["kd_v_s2_rad"], p["derivative_filter_s"]
        I2 = np.eye(2)
        out = []
        for A, B in zip(c.A, c.B):
            if kd == 0:
                out.append(A - B @ np.hstack([ki * I2, kp * I2]))
                continue
            Kx = np.hstack([ki * I2, (kp + kd / tau) * I2])
            top = np.hstack([A - B @ Kx, B @ (kd / tau * I2)])
            bottom = np.hstack([np.zeros((2, 2)), I2 / tau, -I2 / tau])
            out.append(np.vstack([top, bottom]))
        return np.array(out)

    def certificate(self) -> dict:
        """Eigenvalues of the linearised closed loop at the nominal points; with ``K_d = 0`` also the spectral
        radius of the sampled loop at the control period."""
        c = self.context
        Acl = self.closed_loop_matrices()
        eig = np.linalg.eigvals(Acl)
        out = {"kind": "closed_loop_eigenvalues", "n_points": len(Acl), "max_closed_loop_real": float(eig.real.max())}
        if self._p["kd_v_s2_rad"] == 0:
            K = np.broadcast_to(np.hstack([self._p["ki_v_rad"] * np.eye(2), self._p["kp_v_s_rad"] * np.eye(2)]),
                                (len(c.A), 2, 4))
            out["max_sampled_spectral_radius"] = float(sampled_spectral_radius(c.A, c.B, K, c.control_period_s).max())
        out["certified"] = bool(out["max_closed_loop_real"] < 0 and out.get("max_sampled_spectral_radius", 0.0) < 1)
        return out
