"""The arithmetic of a linear tracking law, ``V = sat(v0 + G (x_ref - x))`` (eqs. 27-30), in scalars.

One function, plain arithmetic on floats and tuples (no numpy, no numba), so the same operations in the same
order run as Python (:meth:`controllers.TrackingController.voltage`) and compiled inside the testbed's loops
(numba compiles this function there): every path gives the same bits.
"""

from __future__ import annotations

__all__ = ["linear_voltage"]


def linear_voltage(ref, gain, q_r, q_l, w_r, w_l, limited, vmax):
    """``(V_r, V_l)`` [V] of the law at one tick.

    Parameters
    ----------
    ref : sequence of 6 floats
        ``theta_r^d, theta_l^d`` [rad], ``theta_r'^d, theta_l'^d`` [rad/s] and the offsets ``v0_r, v0_l`` [V].
    gain : sequence of 8 floats
        ``G`` row-major (right row, then left row) [V/rad, V s/rad].
    q_r, q_l, w_r, w_l : float
        Measured wheel angles [rad] and rates [rad/s].
    limited : bool
        Saturate each voltage to ``[-vmax, vmax]`` [V] (a NaN stays NaN).
    vmax : float
    """
    e0, e1, e2, e3 = ref[0] - q_r, ref[1] - q_l, ref[2] - w_r, ref[3] - w_l
    vr = ref[4] + gain[0] * e0 + gain[1] * e1 + gain[2] * e2 + gain[3] * e3
    vl = ref[5] + gain[4] * e0 + gain[5] * e1 + gain[6] * e2 + gain[7] * e3
    if limited:
        vr = vmax if vr > vmax else (-vmax if vr < -vmax else vr)
        vl = vmax if vl > vmax else (-vmax if vl < -vmax else vl)
    return vr, vl
