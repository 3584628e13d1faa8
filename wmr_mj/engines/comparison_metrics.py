"""Metrics for comparing controllers fairly, added to every run (``wmr-mj run``, the league).

Errors of the COM S against its reference at equal time, resolved in the reference path's frame: the
*along-track* error is the component along the path tangent (positive ahead), the *cross-track* error the
component across it (positive to the left); with the heading error ``phi - phi_ref``. For each: the maximum
of the absolute value, the RMS over the run, and the integral of the absolute error (IAE, trapezoid over time).
Electrical: the energy drawn from the supply, ``int sum_wheels V i dt`` (signed: braking returns energy) with ``V``
the voltage the motors receive, the time during which a commanded motor voltage sits at the supply limit, and the
peak current. The current is the engine's (``info["extras"]["motor_current_a"]``: quasi-static, eq. 18, at the
voltage the motors receive, unless the plant models it). Per hold the energy is the trapezoid of the power over its
start and end: without an actuation delay the held command times the mean of the two currents, with one
``(V_start i_start + V_end i_end) / 2`` with the applied voltages of ``voltage_applied_v``/``voltage_applied_end_v``
(:func:`~wmr_mj.engines.run_extras.applied_voltage_v`).
"""

from __future__ import annotations

import numpy as np

from wmr_mj.engines.metric_fields import RunMetrics, names_in
from wmr_mj.engines.timeseries import TimeSeries

__all__ = ["comparison_metrics", "track_errors", "COMPARISON_KEYS"]

#: Keys added by :func:`comparison_metrics`: the ``comparison`` fields of
#: :class:`~wmr_mj.engines.metric_fields.RunMetrics` (units and meanings there).
COMPARISON_KEYS = names_in(RunMetrics, "comparison")


def track_errors(ts: TimeSeries) -> tuple[np.ndarray, np.ndarray]:
    """Along-track and cross-track error of S [m] in the frame of the reference path's tangent.

    The tangent is the direction of the reference's velocity (``numpy.gradient`` of its samples); where the
    reference stands still it is the reference heading.
    """
    ref = np.asarray(ts.ref_pose, float)
    if len(ts.t) > 1:
        vx, vy = (np.gradient(ref[:, i], ts.t) for i in (0, 1))
    else:
        vx = vy = np.zeros(1)
    speed = np.hypot(vx, vy)
    moving = speed > 1e-12
    tx = np.where(moving, vx / np.where(moving, speed, 1.0), np.cos(ref[:, 2]))
    ty = np.where(moving, vy / np.where(moving, speed, 1.0), np.sin(ref[:, 2]))
    ex, ey = ts.ex_m, ts.ey_m
    return ex * tx + ey * ty, -ex * ty + ey * tx


def _iae(t: np.ndarray, e: np.ndarray) -> float:
    return float(np.trapezoid(np.abs(e), t)) if len(t) > 1 else 0.0


def comparison_metrics(ts: TimeSeries) -> dict:
    """The :data:`COMPARISON_KEYS` of one run (the electrical ones when the engine gave the current)."""
    t = np.asarray(ts.t, float)
    along, cross = track_errors(ts)
    head = ts.heading_error_rad
    out = {
        "max_abs_along_track_m": float(np.max(np.abs(along))), "rms_along_track_m": float(np.sqrt(np.mean(along**2))),
        "iae_along_track_m_s": _iae(t, along),
        "max_abs_cross_track_m": float(np.max(np.abs(cross))), "rms_cross_track_m": float(np.sqrt(np.mean(cross**2))),
        "iae_cross_track_m_s": _iae(t, cross),
        "rms_heading_error_rad": float(np.sqrt(np.mean(head**2))), "iae_heading_error_rad_s": _iae(t, head),
    }
    ex = ts.info.get("extras") or {}
    n = len(t)
    volt = np.asarray(ts.voltage, float)
    dt = np.diff(t)
    if "motor_current_a" in ex:
        i0 = np.asarray(ex["motor_current_a"], float)[:n]
        i1 = np.asarray(ex.get("motor_current_end_a", i0), float)[:n]
        if "voltage_applied_v" in ex:  # an actuation delay: the voltage the motors receive changes within a hold
            v0 = np.asarray(ex["voltage_applied_v"], float)[:n]
            v1 = np.asarray(ex["voltage_applied_end_v"], float)[:n]
            energy = dt[:, None] * 0.5 * (v0[:-1] * i0[:-1] + v1[:-1] * i1[:-1])
        else:
            energy = dt[:, None] * volt[:-1] * 0.5 * (i0[:-1] + i1[:-1])
        out["electrical_energy_j"] = float(np.sum(energy))
        out["max_abs_current_a"] = float(max(np.max(np.abs(i0)), np.max(np.abs(i1))))
    vmax = ex.get("supply_voltage_v")
    if vmax is not None:
        at = np.max(np.abs(volt[:-1]), axis=1) >= float(vmax) * (1.0 - 1e-9) if n > 1 else np.zeros(0, bool)
        out["time_at_supply_limit_s"] = float(np.sum(dt[at]))
    else:
        out["time_at_supply_limit_s"] = 0.0
    return out
