"""The certificate of a campaign row is the nominal design's W and K on the linearisations of the *sample's*
plant (its ``[plant]`` section), and a sample's set-up carries every field of the nominal set-up.

The plant's linearisations are recomputed here by hand (numpy only: the planar mass matrix of
docs/plant-model.md from the robot's numbers, not :class:`~wmr_mj.model.plant_model.PlantModel`), and the
certificate value as the largest eigenvalue of ``W A_cl^T + A_cl W``.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

from wmr_mj.campaign.plan import CampaignPlan, plant_model, sample_setup
from wmr_mj.model.plant_model import PlantModel
from wmr_mj.model.plant_params import PlantParams
from wmr_mj.scenario.loading import load_scenario
from wmr_mj.scenario.overrides import apply_overrides

SHORT = ["simulation.duration_s=1.0"]


@pytest.fixture(scope="module")
def plan():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        p = CampaignPlan(apply_overrides(load_scenario("paper_circle"), SHORT))
        p.controller(p.scenario({}))
    return p


def _cert_by_hand(rep, robot, rR, rL, KT, Kb, Ra, payload_kg=0.0, payload_com=(0.0, 0.0, 0.0), size=(0, 0, 0),
                  slope=(0.0, 0.0), phi=None):
    """lambda_max(W A_cl^T + A_cl W) over the design's nominal points for the plant given by hand.

    ``slope`` = (incline, direction in which the floor rises) [rad]: the in-plane gravity g_p = -9.81 sin(a)
    (cos(b), sin(b)) adds the wheel torques tau_g(phi) = J^T [m g_p.e_x, m_x g_p.e_y - m_y g_p.e_x], which turn
    with the heading phi = phi_0 + J[1] . (q2 - q2_0) (rolling): N_0 = -diag(1/K_m1) dtau_g/dphi J[1]^T at the
    headings ``phi`` of the nominal points (here by central differences of tau_g)."""
    p = robot
    N = p.N
    Km1 = np.array([N * KT[0] / Ra[0], N * KT[1] / Ra[1]])
    Km2 = np.array([N * N * KT[0] * Kb[0] / Ra[0], N * N * KT[1] * Kb[1] / Ra[1]])
    b = p.b_m
    J = np.array([[rR / 2, rL / 2], [rR / (2 * b), -rL / (2 * b)]])
    m = p.m_kg + payload_kg
    mx = p.m_kg * p.d_m - p.K_r_kgm + payload_kg * payload_com[0]
    my = payload_kg * payload_com[1]
    a, bb, c = size
    Izz = payload_kg / 12.0 * (a * a + bb * bb)
    # yaw inertia about the axle midpoint: the robot's I about S moved to O1 (I + m d^2 - 2 K_r d) + payload
    I_O = p.I_kgm2 + p.m_kg * p.d_m ** 2 - 2 * p.K_r_kgm * p.d_m + Izz + payload_kg * (payload_com[0] ** 2 + payload_com[1] ** 2)
    M = J.T @ np.array([[m, -my], [-my, I_O]]) @ J + p.I_w_kgm2 * np.eye(2)
    g_p = -9.81 * np.sin(slope[0]) * np.array([np.cos(slope[1]), np.sin(slope[1])])

    def tau_g(ph):
        e_x, e_y = np.array([np.cos(ph), np.sin(ph)]), np.array([-np.sin(ph), np.cos(ph)])
        return J.T @ np.array([m * g_p @ e_x, mx * g_p @ e_y - my * g_p @ e_x])

    W, K = rep.design.W, rep.design.K
    worst = -np.inf
    for i, qd in enumerate(rep.nominal.q2dot):
        v, w = J @ qd
        dc = J.T @ np.array([[0.0, -2 * mx * w], [mx * w, mx * v]]) @ J
        N2 = M / Km1[:, None]
        N1 = (dc + np.diag(Km2)) / Km1[:, None]
        N2i = np.linalg.inv(N2)
        A = np.zeros((4, 4))
        A[:2, 2:] = np.eye(2)
        A[2:, 2:] = -N2i @ N1
        if phi is not None:
            dtau = (tau_g(phi[i] + 1e-6) - tau_g(phi[i] - 1e-6)) / 2e-6
            A[2:, :2] = -N2i @ np.outer(-dtau / Km1, J[1])
        B = np.zeros((4, 2))
        B[2:, :] = N2i
        Acl = A - B @ K
        L = W @ Acl.T + Acl @ W
        worst = max(worst, float(np.max(np.linalg.eigvalsh(0.5 * (L + L.T)))))
    return worst


def _cert(plan, point):
    sc = plan.scenario(point)
    return plan.certificate(plan.controller(sc), sc)


def test_the_design_robot_reproduces_the_design_certificate(plan):
    rep = plan.controller(plan.scenario({})).setup.report
    p = plan.scenario({}).robot
    nominal = _cert(plan, {})
    by_hand = _cert_by_hand(rep, p, p.r_m, p.r_m, (p.K_T_NmA,) * 2, (p.K_b_Vs,) * 2, (p.R_a_ohm,) * 2)
    assert nominal["certified"] and nominal["cert_max_eig"] == pytest.approx(by_hand, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("point", [
    {"plant.K_T_factor_right": 1.3, "plant.K_T_factor_left": 1.3},
    {"plant.K_T_factor_right": 0.7, "plant.K_T_factor_left": 1.2, "plant.R_a_factor_right": 1.25},
    {"plant.payload_kg": 30.0},
    {"plant.payload_kg": 12.0, "plant.payload_com_m": [0.1, 0.05, 0.2]},
    {"plant.wheel_radius_right_m": 0.0979, "plant.wheel_radius_left_m": 0.0941},
])
def test_a_plant_factor_changes_the_certificate_as_computed_by_hand(plan, point):
    nominal = _cert(plan, {})
    got = _cert(plan, point)
    sc = plan.scenario(point)
    rep = plan.controller(sc).setup.report
    p = sc.robot
    pl = point.get
    rR, rL = pl("plant.wheel_radius_right_m", p.r_m), pl("plant.wheel_radius_left_m", p.r_m)
    fk = (pl("plant.K_T_factor_right", 1.0), pl("plant.K_T_factor_left", 1.0))
    fr = (pl("plant.R_a_factor_right", 1.0), pl("plant.R_a_factor_left", 1.0))
    mp = pl("plant.payload_kg", 0.0)
    com = pl("plant.payload_com_m", [0.166, 0.0, 0.224])  # the schema's default centre
    by_hand = _cert_by_hand(rep, p, rR, rL, tuple(p.K_T_NmA * f for f in fk), tuple(p.K_b_Vs * f for f in fk),
                            tuple(p.R_a_ohm * f for f in fr), mp, com, (0.3, 0.3, 0.2))
    assert got["cert_max_eig"] == pytest.approx(by_hand, rel=1e-9, abs=1e-9)
    assert got["certified"] == (by_hand < 0)
    assert abs(got["cert_max_eig"] - nominal["cert_max_eig"]) > 1e-3  # the plant is seen


def test_k_t_thirty_percent_up_breaks_the_nominal_certificate(plan):
    """Eq. 24's input uncertainty: +30 % torque constant on both motors leaves the nominal W no Lyapunov
    function of the plant's linearisations (computed by hand above; the design robot is certified)."""
    assert _cert(plan, {})["certified"]
    up = _cert(plan, {"plant.K_T_factor_right": 1.3, "plant.K_T_factor_left": 1.3})
    down = _cert(plan, {"plant.K_T_factor_right": 0.7, "plant.K_T_factor_left": 0.7})
    assert not up["certified"] and up["cert_max_eig"] > 0 and down["certified"]


def test_plant_scale_keys_give_the_reduced_model_of_the_plant_robot(plan):
    sc = plan.scenario({"plant.scale.R_a_ohm": 1.2})
    m = plant_model(sc)
    assert type(m).__name__ == "ReducedModel" and m.params.R_a_ohm == pytest.approx(1.2 * sc.robot.R_a_ohm)
    p = sc.robot
    rep = plan.controller(sc).setup.report
    by_hand = _cert_by_hand(rep, p, p.r_m, p.r_m, (p.K_T_NmA,) * 2, (p.K_b_Vs,) * 2, (1.2 * p.R_a_ohm,) * 2)
    assert _cert(plan, {"plant.scale.R_a_ohm": 1.2})["cert_max_eig"] == pytest.approx(by_hand, rel=1e-9, abs=1e-9)


def test_plant_model_linearisation_is_the_derivative_of_its_dynamics():
    """``N1 = dC_R/dq2'`` and, on a slope, ``N0 = dC_R/dq2`` through the heading, by central differences of
    ``C_R - diag(1/K_m1) tau_g(phi)`` for an asymmetric plant."""
    from wmr_mj.model.params import RobotParams

    p = RobotParams()
    pl = PlantParams(robot=p, wheel_radius_m=(0.097, 0.094), K_T_NmA=(0.08, 0.07), K_b_Vs=(0.08, 0.07),
                     R_a_ohm=(4.0, 5.0), payload_kg=10.0, payload_com_m=(0.1, 0.02, 0.2), payload_size_m=(0.3, 0.3, 0.2))
    m = PlantModel(pl, (0.5, -0.3))

    def cr(qd, phi):
        return m.C_R(qd) - m.gravity_torque(phi) / m.K_m1_NmV

    q, phi, e = np.array([2.0, 3.5]), 0.3, 1e-6
    n1 = np.column_stack([(cr(q + e * u, phi) - cr(q - e * u, phi)) / (2 * e) for u in np.eye(2)])
    j1 = m.J[1]
    n0 = np.column_stack([(cr(q, phi + e * j1[k]) - cr(q, phi - e * j1[k])) / (2 * e) for k in range(2)])
    assert np.allclose(m.N1(q), n1, atol=1e-7) and np.allclose(m.N0(q, phi), n0, atol=1e-7)
    assert np.abs(m.N0(q, phi)).max() > 0.05
    with pytest.raises(ValueError):
        m.N0(q)
    assert np.array_equal(PlantModel(pl).N0(np.zeros((3, 2))), np.zeros((3, 2, 2)))


@pytest.mark.parametrize("direction_rad", [0.0, 2.0])
def test_a_slope_enters_the_certificate_as_computed_by_hand(plan, direction_rad):
    """A 0.1 rad slope: the certificate with the gravity term N_0 at the reference's headings, by hand."""
    point = {"terrain.slope_rad": 0.1, "terrain.slope_direction_rad": direction_rad}
    nominal, got = _cert(plan, {}), _cert(plan, point)
    sc = plan.scenario(point)
    parts = plan.controller(sc)
    rep, p = parts.setup.report, sc.robot
    phi = parts.setup.reference.sample(np.asarray(rep.nominal.t, float)).phi  # the design robot rolls on it
    args = (rep, p, p.r_m, p.r_m, (p.K_T_NmA,) * 2, (p.K_b_Vs,) * 2, (p.R_a_ohm,) * 2)
    by_hand = _cert_by_hand(*args, slope=(0.1, direction_rad), phi=phi)
    assert got["cert_max_eig"] == pytest.approx(by_hand, rel=2e-12)  # measured 8.8e-14 and 4.8e-13 relative
    assert got["certified"] == (by_hand < 0)
    assert abs(by_hand - _cert_by_hand(*args)) > 1e-3  # the gravity term is seen
    assert abs(got["cert_max_eig"] - nominal["cert_max_eig"]) > 1e-3


@pytest.mark.slow
def test_sample_setup_keeps_every_field_of_the_nominal_setup():
    """A campaign on a base with another controller kind runs and labels that controller (not "sqs")."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        base = apply_overrides(load_scenario("paper_circle"), SHORT + ["controller.kind=lqr"])
        plan = CampaignPlan(base)
        sc = plan.scenario({"simulation.initial_offset_y_m": 0.01, "plant.payload_kg": 5.0})
        parts = plan.controller(sc)
    s = sample_setup(parts, sc)
    assert s.controller_kind == "lqr" and parts.setup.controller_kind == "lqr"
    assert s.context is parts.setup.context and s.context is not None and s.controller is parts.setup.controller
    assert s.scenario is sc and s.initial_pose[1] == pytest.approx(parts.setup.ticks.pose[0][1] + 0.01)
    for f in dataclasses.fields(s):
        if f.name not in ("scenario", "initial_pose", "initial_q2", "initial_q2dot", "warnings"):
            assert getattr(s, f.name) is getattr(parts.setup, f.name), f.name


@pytest.mark.slow
def test_a_sample_of_an_lqr_base_runs_what_wmr_mj_run_runs():
    """The sample's set-up on the analytic engine gives the trajectory of the scenario built alone (the LQR
    controller, the payload plant), bit for bit."""
    from wmr_mj.engines.analytic import AnalyticEngine
    from wmr_mj.engines.setup import build_closed_loop

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        base = apply_overrides(load_scenario("paper_circle"), SHORT + ["controller.kind=lqr"])
        plan = CampaignPlan(base)
        plan.controller(plan.scenario({}))  # the shipped controller is the nominal sample's
        sc = plan.scenario({"plant.payload_kg": 20.0, "simulation.initial_offset_x_m": -0.02})
        alone = build_closed_loop(sc, emit_warnings=False)
    a = AnalyticEngine().run(sample_setup(plan.controller(sc), sc))
    b = AnalyticEngine().run(alone)
    assert alone.controller_kind == "lqr"
    for f in ("q2", "q2dot", "voltage", "pose"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
