"""The tick kernel of the analytic engines: eq. (19) with the motor law, integrated by RK4 over a held voltage.

One function per step, plain arithmetic on floats and tuples, used as Python by the one-run engines
(:mod:`wmr_mj.engines.analytic`, :mod:`wmr_mj.engines.analytic_stressed`) and compiled by numba
(:func:`compiled`: no fast-math, so no fused multiply-adds or reassociation) inside the campaign batch
(:mod:`wmr_mj.engines.batch_analytic_loop`); the same operations in the same order give every engine the same
bits. The arguments shared by every call:

``form, c``
    ``C_R`` of the model (:func:`wmr_mj.model.scalar_model.c_r`, ``model.scalar_coefficients()``).
``minv``
    ``M_R^-1`` row-major ``(m00, m01, m10, m11)`` [rad/(s^2 V)].
``hd, g``
    The slope (:func:`slope_terms`): ``hd = (on, phi_0, 1/(2b), r_R, theta_r0, r_L, theta_l0, K_m1,r,
    K_m1,l)`` gives the heading ``phi = phi_0 + (r_R (theta_r - theta_r0) - r_L (theta_l - theta_l0)) / (2b)``
    of rolling wheels and ``g`` the coefficients of :func:`~wmr_mj.model.scalar_model.slope_torque`; with
    ``on == 0`` the floor is level.

:func:`quantise_voltage` is the amplifier's voltage quantum within the supply (both engines).
"""

from __future__ import annotations

import math
import types

from controllers.linear_voltage import linear_voltage
from wmr_mj.model.scalar_model import c_r, slope_torque

__all__ = ["accel", "rk4_step", "hold", "quantise_voltage", "slope_terms", "LEVEL", "compiled"]

#: ``(hd, g)`` of a level floor.
LEVEL = ((0.0,) * 9, (0.0,) * 9)


def accel(form, c, minv, hd, g, qr, ql, wr, wl, vr, vl):
    """``q2'' = M_R^-1 (V - C_R(q2') + diag(1/K_m1) tau_g(phi))`` [rad/s^2] (eq. 19 plus the slope)."""
    cr, cl = c_r(form, c, wr, wl)
    ar, al = vr - cr, vl - cl
    if hd[0] != 0.0:
        gr, gl = slope_torque(g, hd[1] + hd[2] * (hd[3] * (qr - hd[4]) - hd[5] * (ql - hd[6])))
        ar += gr / hd[7]
        al += gl / hd[8]
    return minv[0] * ar + minv[1] * al, minv[2] * ar + minv[3] * al


def rk4_step(form, c, minv, hd, g, qr, ql, wr, wl, vr, vl, hs, h2, h6):
    """One classical RK4 step of ``hs`` [s] (``h2 = hs / 2``, ``h6 = hs / 6``) of ``(q2, q2')`` under the voltages
    ``(vr, vl)`` [V]; returns the new ``(q_r, q_l, w_r, w_l)`` and the first stage's accelerations."""
    a1r, a1l = accel(form, c, minv, hd, g, qr, ql, wr, wl, vr, vl)
    br, bl = wr + h2 * a1r, wl + h2 * a1l
    a2r, a2l = accel(form, c, minv, hd, g, qr + h2 * wr, ql + h2 * wl, br, bl, vr, vl)
    cr_, cl_ = wr + h2 * a2r, wl + h2 * a2l
    a3r, a3l = accel(form, c, minv, hd, g, qr + h2 * br, ql + h2 * bl, cr_, cl_, vr, vl)
    dr, dl = wr + hs * a3r, wl + hs * a3l
    a4r, a4l = accel(form, c, minv, hd, g, qr + hs * cr_, ql + hs * cl_, dr, dl, vr, vl)
    return (qr + h6 * (wr + 2.0 * br + 2.0 * cr_ + dr), ql + h6 * (wl + 2.0 * bl + 2.0 * cl_ + dl),
            wr + h6 * (a1r + 2.0 * a2r + 2.0 * a3r + a4r), wl + h6 * (a1l + 2.0 * a2l + 2.0 * a3l + a4l), a1r, a1l)


def hold(form, c, minv, hd, g, qr, ql, wr, wl, vr, vl, nsub, hs, h2, h6):
    """``nsub`` RK4 steps under the held voltages (one control period, zero-order hold); the new ``(q2, q2')``."""
    for _ in range(nsub):
        qr, ql, wr, wl, _a, _b = rk4_step(form, c, minv, hd, g, qr, ql, wr, wl, vr, vl, hs, h2, h6)
    return qr, ql, wr, wl


def quantise_voltage(v, res, vmax):
    """``v`` [V] to the nearest multiple of ``res`` [V] (half up), within ``[-vmax, vmax]`` [V]: a command the
    quantum rounds beyond the supply gets the largest multiple of ``res`` within it (``vmax = inf``: no supply)."""
    q = res * math.floor(v / res + 0.5)
    if q > vmax or q < -vmax:
        m = math.floor(vmax / res)
        top = res * m
        if top > vmax:  # vmax / res or res m rounded up (e.g. 0.01 4530 = 45.300000000000004 > 45.3)
            top = res * (m - 1)
        q = top if q > 0.0 else -top
    return q


def slope_terms(model, plant, phi0: float, q0: tuple) -> tuple[tuple, tuple]:
    """``(hd, g)`` of ``model`` (a :class:`~wmr_mj.model.plant_model.PlantModel` on a slope) for the wheels of
    ``plant`` starting at heading ``phi0`` [rad] and angles ``q0`` [rad]; :data:`LEVEL` on a level floor."""
    g = model.slope_coefficients() if hasattr(model, "slope_coefficients") else None
    if g is None:
        return LEVEL
    rR, rL = plant.wheel_radius_m
    k1r, k1l = (float(x) for x in plant.K_m1_NmV)
    return (1.0, float(phi0), 0.5 / plant.robot.b_m, rR, float(q0[0]), rL, float(q0[1]), k1r, k1l), g


def compiled(fn, **options):
    """A numba-compiled copy of ``fn`` (``numba.njit(**options)``) whose calls of this module's functions and of
    ``c_r``, ``slope_torque`` and ``linear_voltage`` go to their compiled copies, inlined (numba: the same IEEE 754
    operations as Python). Compiled code checks tuple indices when it compiles: pass ``c`` padded to 9 entries.

    numba caches ``fn`` by its own source file: a change of a callee's file alone is not seen by that cache.
    """
    import numba

    if not _COMPILED:
        jit = numba.njit(inline="always")
        own = dict(globals())
        for leaf in (c_r, slope_torque, linear_voltage):
            own[leaf.__name__] = jit(leaf)
        for f in (accel, rk4_step, hold, quantise_voltage):
            own[f.__name__] = jit(types.FunctionType(f.__code__, own, f.__name__, f.__defaults__))
        _COMPILED.update({k: own[k] for k in ("c_r", "slope_torque", "linear_voltage", "accel", "rk4_step", "hold",
                                              "quantise_voltage")})
    g = dict(fn.__globals__)
    g.update(_COMPILED)
    return numba.njit(**options)(types.FunctionType(fn.__code__, g, fn.__name__, fn.__defaults__))


_COMPILED: dict = {}
