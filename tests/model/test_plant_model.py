"""The reduced model of a plant that differs from the design robot (docs/plant-model.md), checked against
independent computations: the kinetic energy of the rigid bodies, the power of gravity, the corrected
eq. (17) for the design robot, and MuJoCo's compiled masses for the payload."""

from __future__ import annotations

import numpy as np
import pytest

from wmr_mj.model import ReducedModel, RobotParams
from wmr_mj.model.plant_model import PlantModel
from wmr_mj.model.plant_params import PlantParams, box_inertia
from wmr_mj.scenario.plant_section import MotorSection, PlantSection, plant_params
from wmr_mj.model.scalar_model import c_r, slope_torque

P = RobotParams()
RNG = np.random.default_rng(7)
RATES = RNG.uniform(-20, 20, (200, 2))


def _stressed() -> PlantParams:
    return plant_params(P, PlantSection(wheel_radius_right_m=0.1, wheel_radius_left_m=0.093, payload_kg=12.0,
                                        payload_com_m=[0.31, 0.12, 0.22], payload_size_m=[0.4, 0.3, 0.2],
                                        K_T_factor_left=0.9, R_a_factor_right=1.2), MotorSection(model="quasi_static"))


def test_design_robot_gives_the_corrected_eq17():
    pm, rm = PlantModel(PlantParams.of(P)), ReducedModel(P)
    assert np.allclose(pm.mass_matrix_torque, rm.mass_matrix_torque, rtol=1e-14, atol=0)
    assert np.allclose(pm.coriolis_torque(RATES), rm.coriolis_torque(RATES), rtol=1e-12, atol=1e-14)
    assert np.allclose(pm.C_R(RATES), rm.C_R(RATES), rtol=1e-13, atol=1e-13)
    form, cf = pm.scalar_coefficients()
    assert np.allclose([c_r(form, cf, *w) for w in RATES], rm.C_R(RATES), rtol=1e-13, atol=1e-13)


def test_mass_matrix_is_the_kinetic_energy_of_the_bodies():
    """1/2 q2'^T M q2' against the energy summed body by body from the plant's parameters (no matrices)."""
    pl = _stressed()
    p = pl.robot
    pm = PlantModel(pl)
    rR, rL = pl.wheel_radius_m
    for w in RATES[:50]:
        v = 0.5 * (rR * w[0] + rL * w[1])
        om = 0.5 * (rR * w[0] - rL * w[1]) / p.b_m
        # platform (mass m_p at P = d + Delta, yaw inertia I_p about P), wheels at (0, -/+b), payload box
        bodies = [(p.m_p_kg, p.d_m + p.delta_m, 0.0, p.I_p_kgm2), (p.m_w_kg, 0.0, -p.b_m, p.I_m_kgm2),
                  (p.m_w_kg, 0.0, p.b_m, p.I_m_kgm2),
                  (pl.payload_kg, pl.payload_com_m[0], pl.payload_com_m[1], float(box_inertia(pl.payload_kg,
                                                                                            pl.payload_size_m)[2]))]
        T = 0.5 * p.I_w_kgm2 * (w[0] ** 2 + w[1] ** 2)
        for m, x, y, Iz in bodies:
            vx, vy = v - om * y, om * x
            T += 0.5 * m * (vx * vx + vy * vy) + 0.5 * Iz * om * om
        assert pm.kinetic_energy(w) == pytest.approx(T, rel=1e-12)


def test_velocity_products_do_no_work_and_gravity_does_the_work_of_its_force():
    pl = _stressed()
    g = (0.4, -0.9)
    pm = PlantModel(pl, g)
    assert np.max(np.abs(np.einsum("ij,ij->i", RATES, pm.coriolis_torque(RATES)))) < 1e-12
    mx, my = pl.first_moment_kgm
    xg, yg = mx / pl.mass_kg, my / pl.mass_kg
    for w, phi in zip(RATES[:50], RNG.uniform(-np.pi, np.pi, 50)):
        v, om = pm.twist(w[0], w[1])
        c, s = np.cos(phi), np.sin(phi)
        # velocity of the centre of mass in world axes, and the power of m g_p on it
        vG = v * np.array([c, s]) + om * (xg * np.array([-s, c]) - yg * np.array([c, s]))
        assert pm.gravity_torque(phi) @ w == pytest.approx(pl.mass_kg * np.dot(g, vG), rel=1e-12, abs=1e-12)
        assert slope_torque(pm.slope_coefficients(), phi) == pytest.approx(tuple(pm.gravity_torque(phi)), rel=1e-13,
                                                                        abs=1e-13)


def test_plant_keys_resolve_to_the_plant():
    pl = plant_params(P, PlantSection.model_validate({"robot": {"m_p_kg": 40.0}, "scale": {"I_total_kgm2": 1.1},
                                                      "K_T_factor_right": 0.8, "R_a_factor_left": 1.3}),
                      MotorSection(model="dcmotor"))
    assert pl.robot.m_p_kg == 40.0 and pl.robot.I_total_kgm2 == pytest.approx(1.1 * P.I_total_kgm2)
    assert pl.K_T_NmA == pytest.approx((0.8 * P.K_T_NmA, P.K_T_NmA))
    assert pl.K_b_Vs == pytest.approx((0.8 * P.K_b_Vs, P.K_b_Vs))
    assert pl.R_a_ohm == pytest.approx((P.R_a_ohm, 1.3 * P.R_a_ohm))
    assert pl.K_m1_NmV == pytest.approx([P.N * 0.8 * P.K_T_NmA / P.R_a_ohm, P.N * P.K_T_NmA / (1.3 * P.R_a_ohm)])
    assert pl.inductance_h == 1e-3 and pl.electrical and not pl.nominal
    assert plant_params(P, PlantSection(), MotorSection(model="quasi_static")).nominal


def test_payload_box_inertia_is_mujocos():
    """The box inertia of the payload against MuJoCo's inertia of a box geom of that mass."""
    import mujoco

    s = mujoco.MjSpec()
    b = s.worldbody.add_body(name="b")
    b.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.2, 0.15, 0.1], mass=12.0)
    m = s.compile()
    assert box_inertia(12.0, (0.4, 0.3, 0.2)) == pytest.approx(m.body_inertia[1], rel=1e-12)


def test_compiled_plant_has_the_payload_mass_and_centre():
    """MuJoCo's compiled robot carries the payload where [plant] puts it: total mass and first moment."""
    import mujoco

    from wmr_mj.plant import build_model
    from wmr_mj.scenario import load_scenario

    sc = load_scenario("circle_payload")
    pl = sc.plant_params
    m = build_model(sc)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    ch = m.body("chassis").id
    assert m.body_subtreemass[ch] == pytest.approx(pl.mass_kg, rel=1e-12)
    com = d.subtree_com[ch] - d.xpos[ch]          # chassis at yaw 0: body axes are world axes
    assert com[:2] * pl.mass_kg == pytest.approx(pl.first_moment_kgm, rel=1e-9, abs=1e-9)
