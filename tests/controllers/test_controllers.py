"""The controller interface and the shipped controllers on matrices and arrays (no engine).

Independent checks: the LQR gain against ``scipy.linalg.solve_continuous_are`` recomputed here and the
Riccati residual; ``C_R`` as a polynomial against the reduced model; odometry against the exact arc of a
constant-curvature motion; the pose estimator's latency compensation against a known motion; the PID law
against the static gain it equals; Kanayama's Lyapunov derivative evaluated numerically.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import scipy.linalg as sla

from controllers import SHIPPED, Controller, Measurement, TrackingController
from controllers.interface import ControllerInterfaceError, bias_monomials, check_interface
from controllers.kanayama import kanayama_twist, posture_error
from controllers.odometry import Odometry, PoseEstimator

from wmr_mj.engines.controller_factory import bias_polynomial
from wmr_mj.engines.setup import build_closed_loop
from wmr_mj.model.reduced_model import ReducedModel


@pytest.fixture(scope="module")
def ellipse_setup(ellipse_scenario):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return build_closed_loop(ellipse_scenario.with_overrides(simulation={"duration_s": 10.0},
                                                                 design={"n_points": 50}), emit_warnings=False)


def _meas(k, q_r, q_l, w_r, w_l):
    m = Measurement()
    m.k, m.q_r_rad, m.q_l_rad, m.w_r_rad_s, m.w_l_rad_s = k, q_r, q_l, w_r, w_l
    return m


@pytest.mark.slow
def test_lqr_gain_at_a_nominal_point_is_the_riccati_solution(ellipse_setup):
    ctx = ellipse_setup.context
    lqr = SHIPPED["lqr"](ctx, max_angle_error_rad=0.02, max_rate_error_rad_s=0.4, max_voltage_v=30.0)
    i = 17
    A, B = ctx.A[i], ctx.B[i]
    Q = np.diag([1 / 0.02**2] * 2 + [1 / 0.4**2] * 2)
    R = np.eye(2) / 30.0**2
    P = sla.solve_continuous_are(A, B, Q, R)
    K = np.linalg.inv(R) @ B.T @ P
    np.testing.assert_allclose(lqr.K_nominal[i], K, rtol=1e-10, atol=1e-9)
    residual = A.T @ P + P @ A - P @ B @ np.linalg.inv(R) @ B.T @ P + Q
    assert np.max(np.abs(residual)) < 1e-6 * np.max(np.abs(Q))
    # the ellipse's points differ, so the gains do; a tick between two nominal points gets the interpolated gain
    assert np.max(np.abs(lqr.K_nominal[0] - lqr.K_nominal[12])) > 1e-3
    tn, t = ctx.nominal_t_s, ctx.t_s
    k = int(np.searchsorted(t, 0.5 * (tn[i] + tn[i + 1])))
    f = (t[k] - tn[i]) / (tn[i + 1] - tn[i])
    np.testing.assert_allclose(lqr.gains[k], (1 - f) * lqr.K_nominal[i] + f * lqr.K_nominal[i + 1], rtol=1e-12)
    cert = lqr.certificate()
    assert cert["certified"] and cert["max_closed_loop_real"] < 0 and cert["max_sampled_spectral_radius"] < 1


@pytest.mark.slow
def test_lqr_scalar_law_equals_its_linear_law(ellipse_setup):
    ctx = ellipse_setup.context
    lqr = SHIPPED["lqr"](ctx)
    law = lqr.linear_law()
    rng = np.random.default_rng(3)
    ks = rng.integers(0, ctx.n_ticks, 20)
    q2 = ctx.ref_q2[ks] + rng.normal(0, 1e-3, (20, 2))
    w2 = ctx.ref_q2dot[ks] + rng.normal(0, 1e-2, (20, 2))
    v = np.array([lqr.voltage(_meas(int(k), *q, *w)) for k, q, w in zip(ks, q2, w2)])
    eta = np.hstack([ctx.ref_q2[ks] - q2, ctx.ref_q2dot[ks] - w2])
    expect = ctx.v_ff[ks] + np.einsum("kij,kj->ki", lqr.gains[ks], eta)
    np.testing.assert_allclose(v, expect, rtol=1e-12, atol=1e-9)
    assert law.gain.shape == (ctx.n_ticks + 1, 2, 4)


def test_sqs_controller_is_the_tracking_law_bit_for_bit(ellipse_setup):
    ctx = ellipse_setup.context
    sqs = SHIPPED["sqs"](ctx)
    ref = TrackingController(ellipse_setup.report.design.K, ctx.ref_q2, ctx.ref_q2dot, ctx.v_ff, ctx.supply_voltage_v)
    for k, q in ((0, (0.0, 0.0, 1.0, 2.0)), (500, (0.1, -0.2, 3.0, 4.0)), (ctx.n_ticks, (5.0, 6.0, 7.0, 8.0))):
        assert sqs.encoder_voltage(k, *q) == ref.voltage(k, *q) == sqs.voltage(_meas(k, *q))
    cert = sqs.certificate()
    assert cert["certified"] and cert["max_eig"] < 0
    np.testing.assert_array_equal(sqs.linear_law().gain[0], ellipse_setup.report.design.K)


@pytest.mark.parametrize("variant", ["corrected", "paper_as_printed"])
def test_bias_polynomial_is_the_reduced_models_C_R(circle_scenario, variant):
    model = ReducedModel(circle_scenario.robot, variant)
    coef = bias_polynomial(model)
    w = np.random.default_rng(0).uniform(-25, 25, (200, 2))
    mono = np.stack(np.broadcast_arrays(*bias_monomials(w[:, 0], w[:, 1])), axis=-1)
    C = model.C_R(w)
    np.testing.assert_allclose(mono @ coef.T, C, rtol=1e-9, atol=1e-9 * np.abs(C).max())


def test_odometry_is_exact_on_an_arc():
    r, b, d = 0.096, 0.207, 0.116
    odo = Odometry(r, b, d)
    odo.reset(1.0, 2.0, 0.3, 0.0, 0.0)
    wr, wl, T, n = 7.0, 5.0, 0.01, 400
    v, om = r * (wr + wl) / 2, r * (wr - wl) / (2 * b)
    for k in range(1, n + 1):
        odo.update(wr * k * T, wl * k * T)
    # exact arc of the axle midpoint: centre at distance v/om to the left
    x0, y0 = 1.0 - d * math.cos(0.3), 2.0 - d * math.sin(0.3)
    R = v / om
    phi = 0.3 + om * n * T
    xa = x0 + R * (math.sin(phi) - math.sin(0.3))
    ya = y0 - R * (math.cos(phi) - math.cos(0.3))
    assert abs(odo.x - xa) < 1e-12 and abs(odo.y - ya) < 1e-12 and abs(odo.phi - phi) < 1e-12
    xc, yc, pc = odo.com()
    assert abs(xc - (xa + d * math.cos(phi))) < 1e-12 and abs(pc - phi) < 1e-12


def test_pose_estimator_composes_a_late_sample_with_the_odometry_since(ellipse_setup):
    """The robot drives an arc, the true pose is the odometry's shifted by a constant transform; a sample taken
    at tick s and delivered at k puts the estimate exactly on the truth at k."""
    import dataclasses

    ctx = dataclasses.replace(ellipse_setup.context, pose_source="external", pose_period_ticks=10,
                              pose_latency_ticks=7)
    est = PoseEstimator(ctx)
    r, b, d = ctx.wheel_radius_m, ctx.half_track_m, ctx.com_offset_m
    truth_odo = Odometry(r, b, d)
    x0, y0, p0 = 3.0, -1.0, 0.7  # the true start, unknown to the estimator (its prior is the reference's start)
    truth_odo.reset(x0, y0, p0, 0.0, 0.0)
    truth = [truth_odo.com()]
    m = Measurement()
    for k in range(60):
        q_r, q_l = 0.05 * k, 0.03 * k
        if k:
            truth_odo.update(q_r, q_l)
            truth.append(truth_odo.com())
        m.k, m.q_r_rad, m.q_l_rad = k, q_r, q_l
        s = ((k - 7) // 10) * 10 if k >= 7 else -1
        if s >= 0:
            m.pose_valid, m.pose_k = True, s
            m.x_m, m.y_m, m.phi_rad = truth[s]
        xe, ye, pe = est.update(m)
        if k < 7:
            assert abs(xe - truth[k][0]) > 1.0  # only the prior so far
        else:
            np.testing.assert_allclose((xe, ye, pe), truth[k], atol=1e-12)


def test_pid_is_the_static_gain_it_equals(ellipse_setup):
    ctx = ellipse_setup.context
    pid = SHIPPED["pid_wheels"](ctx, kp_v_s_rad=40.0, ki_v_rad=900.0, bumpless_start=False)
    K = np.hstack([900.0 * np.eye(2), 40.0 * np.eye(2)])
    np.testing.assert_allclose(pid.closed_loop_matrices(), ctx.A - ctx.B @ K)
    # the integral of the rate error is the angle error: the PI law is K eta with eta = [q_ref - q, w_ref - w]
    pid.reset()
    q, w = np.zeros(2), np.array(ctx.ref_q2dot[0]) + 0.3
    T = ctx.control_period_s
    for k in range(50):
        pid.voltage(_meas(k, *q, *w))
        q = q + T * w
    eta = np.hstack([ctx.ref_q2[50] - q, ctx.ref_q2dot[50] - w])
    # after 50 ticks the integrator holds sum T e_w = int of the rate error = the angle error (rectangle rule)
    integral = np.array([pid._ir, pid._il])
    np.testing.assert_allclose(integral, sum(T * (ctx.ref_q2dot[j] - w) for j in range(50)), rtol=1e-12)
    assert np.all(np.abs(eta[:2] - integral) < 5 * T * np.abs(ctx.ref_q2dot).max())
    cert = SHIPPED["pid_wheels"](ctx, kd_v_s2_rad=0.5).certificate()
    assert cert["max_closed_loop_real"] < 0 and cert["certified"]


def test_kanayama_lyapunov_function_decreases():
    """V = (e_x^2 + e_y^2)/2 + (1 - cos e_phi)/K_y along the unicycle under the law: V' = -K_x e_x^2 - v_r K_phi
    sin^2(e_phi)/K_y, checked by a finite difference of V along the true kinematics."""
    kx, ky, kp = 10.0, 64.0, 16.0
    rng = np.random.default_rng(5)
    for _ in range(200):
        x, y, phi = rng.normal(0, 0.3, 3)
        xr, yr, pr = rng.normal(0, 0.3, 3)
        vr, wr = rng.uniform(0, 1.0), rng.normal(0, 1.0)
        ex, ey, ep = posture_error(x, y, phi, xr, yr, pr)
        v, w = kanayama_twist(ex, ey, ep, vr, wr, kx, ky, kp)
        h = 1e-7
        x2, y2, p2 = x + h * v * math.cos(phi), y + h * v * math.sin(phi), phi + h * w
        xr2, yr2, pr2 = xr + h * vr * math.cos(pr), yr + h * vr * math.sin(pr), pr + h * wr
        V = lambda e: 0.5 * (e[0] ** 2 + e[1] ** 2) + (1 - math.cos(e[2])) / ky  # noqa: E731
        dV = (V(posture_error(x2, y2, p2, xr2, yr2, pr2)) - V((ex, ey, ep))) / h
        expect = -kx * ex**2 - vr * kp * math.sin(ep) ** 2 / ky
        assert abs(dV - expect) < 1e-5 * (1 + abs(expect))
        assert dV <= 1e-6


def test_pose_controllers_on_the_reference_command_the_reference(ellipse_setup):
    """With a pose estimate on the reference, sqs_pose is SQS and Kanayama commands the reference wheel rates."""
    import dataclasses

    ctx = dataclasses.replace(ellipse_setup.context, pose_source="odometry")
    sqs = SHIPPED["sqs"](ctx)
    for kind in ("sqs_pose", "kanayama"):
        c = SHIPPED[kind](ctx)
        c.reset()
        m = Measurement()
        for k in (0, 1, 2):
            m.k, (m.q_r_rad, m.q_l_rad), (m.w_r_rad_s, m.w_l_rad_s) = k, ctx.ref_q2[k], ctx.ref_q2dot[k]
            m.pose_valid, m.pose_k = True, k
            m.x_m, m.y_m, m.phi_rad = ctx.ref_pose[k]
            v = c.voltage(m)
            if kind == "sqs_pose":
                np.testing.assert_allclose(v, sqs.voltage(m), atol=1e-9)
            else:
                wr, wl, *_ = c.wheel_rate_command(m)
                np.testing.assert_allclose((wr, wl), ctx.ref_q2dot[k], atol=1e-9)
        assert c.certificate()["certified"]


def test_interface_check_rejects_what_is_not_a_controller(ellipse_setup):
    class NoVoltage:
        def reset(self):
            pass

    with pytest.raises(ControllerInterfaceError, match="voltage"):
        check_interface(NoVoltage())

    class BadFF(Controller):
        feedforward_v = np.zeros((3, 2))

        def voltage(self, m):
            return 0.0, 0.0

    with pytest.raises(ControllerInterfaceError, match="feedforward_v"):
        check_interface(BadFF(ellipse_setup.context))
    with pytest.raises(TypeError, match="unknown parameter"):
        Controller(ellipse_setup.context, gain=1.0)
