"""docs/control-rate.md: its findings and verdicts are computed from the rows of the study (synthetic rows here)."""

from __future__ import annotations

import copy

import pytest

from docs.build.control_rate import headline, render, summary


def _row(engine, Tc_ms, dt_ms, rho, stable):
    return {"engine": engine, "control_period_s": Tc_ms * 1e-3, "physics_timestep_s": dt_ms * 1e-3,
            "linear_rho": rho, "stable": stable, "completed": stable, "stop_reason": "" if stable else "diverged",
            "diverged_at_s": None if stable else 0.42, "max_wheel_error_rad": 3.66e-5, "max_dist_m": 1e-4,
            "max_abs_voltage_v": 47.13, "wall_time_s": 1.0}


def _case(name="paper_circle", label="circle (paper IV-A)", limit_ms=1.35):
    rows = []
    for Tc in (0.5, 1.3, 1.4):
        rho = 0.99 if Tc < limit_ms else 1.07
        rows.append(_row("analytic", Tc, Tc / 4, rho, rho < 1))
        for j in (1, 2, 4):
            rows.append(_row("mujoco", Tc, Tc / j, rho, rho < 1 or j == 1))   # one step per period: wrongly stable
    return {"scenario": name, "label": label, "n_points": 500, "linear_limit_s": limit_ms * 1e-3,
            "K": [[4240.4, -199.6, 249.4, 0.0], [2494.4, 2993.2, 0.0, 249.4]], "gamma": 498.87,
            "M_R_eigenvalues": [0.1686, 0.9], "default_control_period_s": 5e-4, "duration_s": 10.0,
            "periods_ms": [0.5, 1.3, 1.4], "rows": rows}


def _data(cases):
    return {"cases": cases, "wheel_solref_timeconst_s": 0.005}


def test_findings_of_consistent_runs():
    c = _case()
    s = summary(c)
    assert s["analytic_slowest_stable_s"] == pytest.approx(1.3e-3)
    assert s["analytic_first_unstable_s"] == pytest.approx(1.4e-3)
    assert s["mujoco_slowest_stable_s"] == pytest.approx(1.3e-3) and s["agree_with_linear"]
    w = s["mujoco_wrong_by_divisor"]
    assert w[1] == [pytest.approx(1.4e-3)] and w[2] == [] and w[4] == []
    text = render(_data([c]))
    assert "agree with the linear limit" in text and "at least **740 Hz (circle)**" in text
    assert "(`dt = T_c`) gives the wrong verdict** at 1.4 ms on the circle: stable where the sampled plant is unstable" in text
    assert "`dt <= T_c/2`" in text   # the coarsest step whose verdicts are all right
    assert "no (diverged at t = 0.42 s) | - | - | - |" in text
    assert headline([c], [s]).startswith("Slowest stable control rate of the paper's gains (linear ZOH limit, confirmed")


def test_a_run_that_contradicts_the_linear_limit_flips_the_finding():
    c = _case()
    bad = copy.deepcopy(c)
    for r in bad["rows"]:
        if r["engine"] == "analytic" and r["control_period_s"] == 1.4e-3:
            r.update(stable=True, diverged_at_s=None, stop_reason="")
    s = summary(bad)
    assert not s["agree_with_linear"] and s["analytic_first_unstable_s"] is None
    text = render(_data([bad]))
    assert "do **not** bracket the linear limit for circle (paper IV-A)" in text
    assert "**not** bracketed by the engines' runs" in headline([bad], [s])


def test_the_rate_follows_the_linear_limit():
    text = render(_data([_case(limit_ms=1.0772 * 1.0)]))
    assert "at least **930 Hz (circle)**" in text
