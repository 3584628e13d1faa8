"""The analytic closed loop on both paper scenarios, and the accuracy of its integration."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from wmr_mj.engines.setup import build_closed_loop
from wmr_mj.engines.analytic import AnalyticEngine
from wmr_mj.model.kinematics import pose_rate
from wmr_mj.engines.metrics import run_metrics


@pytest.fixture(scope="module")
def circle_run(circle_setup):
    return AnalyticEngine().run(circle_setup)


@pytest.fixture(scope="module")
def ellipse_run(ellipse_setup):
    return AnalyticEngine().run(ellipse_setup)


def test_paper_circle_tracks_to_one_twentieth_of_paper(circle_run, circle_scenario):
    m = run_metrics(circle_run, 0.0)
    assert circle_run.completed and m["sim_time_s"] == pytest.approx(50.0)
    assert m["max_dist_m"] <= circle_scenario.paper.max_dist_m / 20  # 11.5 mm: 1/20 of the paper's figure
    assert 1e-6 < m["max_dist_m"] < 1e-3  # regression bound: 0.12 mm measured (eq. 28 counts c twice)
    # wheel errors stay small all along
    assert np.max(np.abs(circle_run.q2 - circle_run.q2_ref)) < 1e-3


def test_paper_ellipse_tracks_to_one_twentieth_of_paper(ellipse_run, ellipse_scenario):
    m = run_metrics(ellipse_run, 0.0)
    assert ellipse_run.completed
    assert m["max_dist_m"] <= ellipse_scenario.paper.max_dist_m / 20  # 19 mm: 1/20 of the paper's figure
    assert 1e-5 < m["max_dist_m"] < 2e-3  # regression bound: 0.66 mm measured
    # the ellipse needs far more than a 48 V supply on the paper's motor
    assert m["max_abs_voltage_v"] > 100.0


@pytest.mark.slow
def test_integration_matches_high_accuracy_ode(circle_setup, circle_run):
    """Replay the recorded zero-order-hold voltages through the full 7-state ODE (eqs. 16, 19) with DOP853."""
    setup = circle_setup
    model = setup.model
    n = 4000  # 2 s
    V = circle_run.voltage
    Tc = setup.control_period_s

    def rhs(tt, z):
        k = min(int(tt / Tc + 1e-9), n - 1)
        w = z[5:7]
        xd, yd, phid = pose_rate(z[2], w[0], w[1], setup.params)
        return np.concatenate([[xd, yd, phid], w, model.wheel_acceleration(w, V[k])])

    z = np.concatenate([setup.initial_pose, setup.initial_q2, setup.initial_q2dot])
    out = [z]
    for k in range(n):
        sol = solve_ivp(rhs, (k * Tc, (k + 1) * Tc), z, method="DOP853", rtol=1e-11, atol=1e-12)
        z = sol.y[:, -1]
        out.append(z)
    out = np.array(out)
    assert np.max(np.abs(out[:, 0:3] - circle_run.pose[: n + 1])) < 1e-8
    assert np.max(np.abs(out[:, 3:5] - circle_run.q2[: n + 1])) < 1e-8
    assert np.max(np.abs(out[:, 5:7] - circle_run.q2dot[: n + 1])) < 1e-7


def test_feedforward_and_feedback_parts_sum_to_command(circle_run):
    assert np.allclose(circle_run.voltage_ff + circle_run.voltage_fb, circle_run.voltage, atol=1e-9)


def test_initial_offset_is_invisible_to_wheel_angle_feedback(circle_scenario):
    """Starting 5 cm off the path, wheel-angle feedback cannot see the pose error (the paper's controller feeds
    back wheel angles only): the run is the nominal run translated by the offset, the COM error stays 5 cm and
    the wheels track as in the nominal run."""
    sc0 = circle_scenario.with_overrides(simulation={"duration_s": 5.0})
    sc = sc0.with_overrides(simulation={"initial_offset_x_m": 0.05})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ts = AnalyticEngine().run(build_closed_loop(sc))
        nominal = AnalyticEngine().run(build_closed_loop(sc0))
    # the same wheel history and the nominal pose moved by (0.05 m, 0): measured 0 and 2.6e-16 m
    np.testing.assert_array_equal(ts.q2, nominal.q2)
    np.testing.assert_allclose(ts.pose, nominal.pose + [0.05, 0.0, 0.0], rtol=0, atol=1e-12)
    assert ts.dist_m[0] == pytest.approx(0.05, abs=1e-12)
    assert np.max(np.abs(ts.dist_m - 0.05)) < 3e-5  # measured 1.06e-5 m (the tracking error of S), bound 3x
    assert np.max(np.abs(ts.q2 - ts.q2_ref)) < 1e-4  # measured 3.7e-5 rad, bound 3x


def test_paper_as_printed_variant_runs(circle_scenario):
    sc = circle_scenario.with_overrides(model={"variant": "paper_as_printed"}, simulation={"duration_s": 10.0})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        setup = build_closed_loop(sc)
    ts = AnalyticEngine().run(setup)
    m = run_metrics(ts, 0.0)
    assert ts.completed and np.isfinite(m["max_dist_m"])
    # no back-EMF in the printed eq. (19): the feedforward is much smaller than on the corrected model
    assert m["max_abs_voltage_v"] < 10.0


def test_too_slow_control_rate_diverges(circle_scenario):
    sc = circle_scenario.with_overrides(simulation={"duration_s": 5.0, "control_period_s": 0.004,
                                                    "physics_timestep_s": 0.0005})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ts = AnalyticEngine().run(build_closed_loop(sc))
    assert not ts.completed and ts.info["stop_reason"] == "diverged"


def test_printed_start_heading_reproduces_paper_circle_errors(circle_scenario):
    """Starting on the printed heading phi(0) = 0 instead of the feasible asin(d/R) = 0.0232 rad leaves a
    heading error the wheel-angle feedback cannot see; it rotates the travelled circle about its start and
    gives the paper's figures (0.224 / 0.115 / 0.23 m) to within 5 %."""
    sc = circle_scenario.with_overrides(simulation={"initial_heading": "given"})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        setup = build_closed_loop(sc)
    assert setup.initial_pose[2] == pytest.approx(0.0, abs=1e-12)
    m = run_metrics(AnalyticEngine().run(setup), 0.0)
    paper = circle_scenario.paper
    for key in ("max_abs_ex_m", "max_abs_ey_m", "max_dist_m"):
        assert m[key] == pytest.approx(getattr(paper, key), rel=0.05), key
