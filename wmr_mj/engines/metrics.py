"""Tracking metrics as the paper reports them (Section IV), plus RMS, final error and peak voltage, and the
controller-comparison metrics of :mod:`wmr_mj.engines.comparison_metrics` (along/cross-track and heading
errors, electrical energy, time at the supply limit, peak current).

Errors compare the COM S with its reference *at equal time* (not the nearest point of the path).
"""

from __future__ import annotations

import numpy as np

from wmr_mj.engines.comparison_metrics import comparison_metrics
from wmr_mj.engines.timeseries import TimeSeries

__all__ = ["run_metrics", "METRIC_KEYS", "PAPER_METRIC_KEYS"]

#: Keys of the metrics object (the JSON contract of ``wmr-mj run --json``).
METRIC_KEYS = ("max_abs_ex_m", "max_abs_ey_m", "max_dist_m", "rms_dist_m", "final_dist_m", "max_abs_voltage_v",
               "sim_time_s", "wall_time_s")
#: Metrics the paper prints (Section IV-A and IV-B).
PAPER_METRIC_KEYS = ("max_abs_ex_m", "max_abs_ey_m", "max_dist_m")


def error_metrics(ex_m: np.ndarray, ey_m: np.ndarray, voltage_v: np.ndarray) -> dict:
    """Metrics from COM errors [m] and commanded voltages [V] sampled over a run."""
    dist = np.hypot(ex_m, ey_m)
    return {
        "max_abs_ex_m": float(np.max(np.abs(ex_m))),
        "max_abs_ey_m": float(np.max(np.abs(ey_m))),
        "max_dist_m": float(np.max(dist)),
        "rms_dist_m": float(np.sqrt(np.mean(dist**2))),
        "final_dist_m": float(dist[-1]),
        "max_abs_voltage_v": float(np.max(np.abs(voltage_v))),
    }


def run_metrics(ts: TimeSeries, wall_time_s: float) -> dict:
    """All metrics of one run; ``sim_time_s`` is the simulated time reached [s]."""
    m = error_metrics(ts.ex_m, ts.ey_m, ts.voltage)
    m["sim_time_s"] = float(ts.t[-1])
    m["wall_time_s"] = float(wall_time_s)
    m["max_abs_wheel_rate_rad_s"] = float(np.max(np.abs(ts.q2dot)))
    m["max_abs_heading_error_rad"] = float(np.max(np.abs(ts.heading_error_rad)))
    if "motor_current_a" in ts.info:  # runs with a plant stressor record the motor currents
        m["max_abs_current_a"] = float(np.max(np.abs(ts.info["motor_current_a"])))
    m["completed"] = bool(ts.completed)
    m.update(comparison_metrics(ts))
    return m
