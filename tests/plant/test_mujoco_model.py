"""The MuJoCo plant (wmr_mj.plant, mjcf/): actuator law, geometry and inertia from RobotParams,
castor variants, overrides that take effect, sensors, initial placement, one-line errors."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from wmr_mj.cli import main  # noqa: E402
from wmr_mj.errors import ConfigError  # noqa: E402
from wmr_mj.plant import build_model, build_spec, place_robot, settle, yaw_from_quat  # noqa: E402
from wmr_mj.model.params import RobotParams  # noqa: E402

CIRCLE = Path(__file__).resolve().parents[2] / "scenarios" / "paper_circle.toml"


def _dofs(m):
    return m.joint("wheel_right").dofadr[0], m.joint("wheel_left").dofadr[0]


def _yaw_inertia_about(m, d, point, bodies=None):
    """Total mass, first moment and yaw inertia about a vertical axis through ``point`` (world)."""
    bodies = range(1, m.nbody) if bodies is None else bodies
    mass, first, Izz = 0.0, np.zeros(3), 0.0
    for b in bodies:
        mb = m.body_mass[b]
        R = d.ximat[b].reshape(3, 3)
        Ic = R @ np.diag(m.body_inertia[b]) @ R.T
        e = d.xipos[b] - point
        mass += mb
        first += mb * e
        Izz += Ic[2, 2] + mb * (e[0] ** 2 + e[1] ** 2)
    return mass, first, Izz


@pytest.fixture(scope="module")
def ball_model(circle_scenario):
    return build_model(circle_scenario)


@pytest.fixture(scope="module")
def swivel_model(circle_scenario):
    return build_model(circle_scenario.with_overrides(mujoco={"castor": "swivel"}))


def test_actuator_force_is_the_motor_law_at_random_states(ball_model):
    """eq. (18): actuator_force = K_m1 V - K_m2 theta' with K_m1 = N K_T / R_a, K_m2 = N^2 K_T K_b / R_a."""
    p = RobotParams()
    K_m1 = p.N * p.K_T_NmA / p.R_a_ohm
    K_m2 = p.N**2 * p.K_T_NmA * p.K_b_Vs / p.R_a_ohm
    m = ball_model
    d = mujoco.MjData(m)
    rng = np.random.default_rng(3)
    dr, dl = _dofs(m)
    for _ in range(20):
        mujoco.mj_resetData(m, d)
        d.qvel[:] = rng.normal(0, 5, m.nv)
        d.qpos[7:9] = rng.normal(0, 10, 2)
        d.ctrl[:] = rng.uniform(-200, 200, 2)
        mujoco.mj_forward(m, d)
        expected = K_m1 * d.ctrl - K_m2 * d.qvel[[dr, dl]]
        np.testing.assert_allclose(d.actuator_force, expected, rtol=1e-12, atol=1e-9)
        # the generalised force on the wheel joints is the actuator force (gear 1)
        np.testing.assert_allclose(d.qfrc_actuator[[dr, dl]], expected, rtol=1e-12, atol=1e-9)


def test_motor_gains_follow_the_motor_constants_and_limits(circle_scenario):
    sc = circle_scenario.with_overrides(robot={"N": 50.0, "R_a_ohm": 2.0}, controller={"supply_voltage_v": 48.0},
                                        mujoco={"current_limit_a": 3.0})
    m = build_model(sc)
    p = sc.robot
    np.testing.assert_allclose(m.actuator_gainprm[:, 0], 50.0 * p.K_T_NmA / 2.0)
    np.testing.assert_allclose(m.actuator_biasprm[:, 2], -(50.0**2) * p.K_T_NmA * p.K_b_Vs / 2.0)
    np.testing.assert_allclose(m.actuator_ctrlrange, [[-48, 48], [-48, 48]])
    assert m.actuator_ctrllimited.all() and m.actuator_forcelimited.all()
    tmax = 50.0 * p.K_T_NmA * 3.0
    np.testing.assert_allclose(m.actuator_forcerange, [[-tmax, tmax], [-tmax, tmax]])
    d = mujoco.MjData(m)
    d.ctrl[:] = [500.0, -500.0]            # beyond the supply: clamped to +/-48 V, then to the current limit
    mujoco.mj_forward(m, d)
    np.testing.assert_allclose(d.actuator_force, [tmax, -tmax])
    # default: unlimited voltage and torque (as in the paper)
    m0 = build_model(None)
    assert not m0.actuator_ctrllimited.any() and not m0.actuator_forcelimited.any()


@pytest.mark.parametrize("castor", ["ball", "swivel"])
def test_mass_com_and_inertia_are_the_papers(circle_scenario, castor):
    """Chassis + castor = platform (m_p, COM at P, I_p about P); whole robot: m and I about S (eq. 6-8)."""
    p = circle_scenario.robot
    m = build_model(circle_scenario.with_overrides(mujoco={"castor": castor}))
    d = mujoco.MjData(m)
    mujoco.mj_resetData(m, d)
    mujoco.mj_kinematics(m, d)
    O1 = d.xpos[m.body("chassis").id]
    S = O1 + np.array([p.d_m, 0, 0])
    P = O1 + np.array([p.d_m + p.delta_m, 0, 0])
    wheels = {m.body("wheel_right").id, m.body("wheel_left").id}
    platform = [b for b in range(1, m.nbody) if b not in wheels]
    mp, first, Ip = _yaw_inertia_about(m, d, P, platform)
    assert mp == pytest.approx(p.m_p_kg, rel=1e-12)
    np.testing.assert_allclose(first[:2], 0.0, atol=1e-12)     # platform COM on the vertical through P
    assert Ip == pytest.approx(p.I_p_kgm2, rel=1e-9)
    mt, first_S, I_S = _yaw_inertia_about(m, d, S)
    assert mt == pytest.approx(p.m_kg, rel=1e-12)
    assert first_S[0] == pytest.approx(-p.K_r_kgm, rel=1e-9)   # S is not the COM: m x_com - m x_S = -K_r
    assert I_S == pytest.approx(p.I_total_kgm2, rel=1e-9)      # the paper's I = 5.716
    assert len(platform) == (2 if castor == "ball" else 3)   # chassis + castor (+ castor wheel)


def test_wheels_geometry_and_spin_inertia(ball_model):
    p = RobotParams()
    m = ball_model
    for side, y in (("right", -p.b_m), ("left", p.b_m)):
        b = m.body(f"wheel_{side}")
        np.testing.assert_allclose(b.pos, [0, y, 0], atol=1e-15)
        assert b.mass[0] == pytest.approx(p.m_w_kg)
        spin = b.inertia[1]   # hinge axis is the body y axis
        assert spin == pytest.approx(0.5 * p.m_w_kg * p.r_m**2)
        assert spin + m.dof_armature[m.joint(f"wheel_{side}").dofadr[0]] == pytest.approx(p.I_w_kgm2, rel=1e-12)
        np.testing.assert_allclose(sorted(b.inertia), sorted([p.I_m_kgm2, p.I_m_kgm2, spin]))
        np.testing.assert_allclose(m.jnt_axis[m.joint(f"wheel_{side}").id], [0, 1, 0])
    np.testing.assert_allclose(m.site("S").pos, [p.d_m, 0, 0])
    np.testing.assert_allclose(m.geom("wheel_right_collision").size[0], p.r_m)


def test_overrides_take_effect(circle_scenario):
    sc = circle_scenario.with_overrides(
        robot={"m_p_kg": 40.0, "b_m": 0.25},
        simulation={"physics_timestep_s": 0.00025, "control_period_s": 0.0005},
        mujoco={"castor": "swivel", "cone": "pyramidal", "impratio": 1.0, "noslip_iterations": 2,
                "integrator": "implicit", "wheel_friction": 0.6, "friction_timeconst_s": 0.003,
                "solref": [0.01, 1.0], "castor_x_m": 0.4,
                "bodies": {"castor_wheel": {"mass_kg": 0.5}},
                "geoms": {"wheel_left_collision": {"friction": [0.3, 0.01, 0.001]}}})
    m = build_model(sc)
    assert m.opt.timestep == 0.00025
    assert m.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL
    assert m.opt.impratio == 1.0 and m.opt.noslip_iterations == 2
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICIT
    np.testing.assert_allclose(m.body("wheel_left").pos, [0, 0.25, 0])
    assert m.body("castor_wheel").mass[0] == 0.5          # applied after the builder: a deliberate mismatch
    assert m.body("castor_fork").pos[0] == pytest.approx(0.4)
    pairs = {m.pair(i).name: i for i in range(m.npair)}
    ir, il = pairs["floor_wheel_right"], pairs["floor_wheel_left"]
    assert m.pair_friction[ir, 0] == 0.6 and m.pair_friction[il, 0] == 0.3
    np.testing.assert_allclose(m.pair_solref[ir], [0.01, 1.0])
    np.testing.assert_allclose(m.pair_solreffriction[ir], [0.003, 1.0])
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    total = m.body_subtreemass[m.body("chassis").id]
    assert total == pytest.approx(40.0 + 2 * sc.robot.m_w_kg + 0.5 - 0.15)


def test_sensors_read_qpos_qvel_and_the_pose_of_S(swivel_model):
    m = swivel_model
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    adr = {m.sensor(i).name: m.sensor_adr[i] for i in range(m.nsensor)}
    dr, dl = _dofs(m)
    qr, ql = m.joint("wheel_right").qposadr[0], m.joint("wheel_left").qposadr[0]
    for _ in range(5):
        mujoco.mj_resetData(m, d)
        d.qpos[0:3] = rng.normal(0, 3, 3)
        q = rng.normal(size=4)
        d.qpos[3:7] = q / np.linalg.norm(q)
        d.qpos[qr], d.qpos[ql] = rng.normal(0, 50, 2)
        d.qvel[:] = rng.normal(0, 3, m.nv)
        mujoco.mj_forward(m, d)
        s = d.sensordata
        assert s[adr["wheel_right_pos"]] == d.qpos[qr] and s[adr["wheel_left_pos"]] == d.qpos[ql]
        assert s[adr["wheel_right_vel"]] == d.qvel[dr] and s[adr["wheel_left_vel"]] == d.qvel[dl]
        np.testing.assert_allclose(s[adr["S_pos"]:adr["S_pos"] + 3], d.site("S").xpos, atol=1e-12)
        quat = s[adr["chassis_quat"]:adr["chassis_quat"] + 4]
        qc = d.qpos[3:7] * np.sign(d.qpos[3] * quat[0] or 1.0)
        np.testing.assert_allclose(quat, qc, atol=1e-12)
        assert s[adr["castor_swivel_pos"]] == d.qpos[m.joint("castor_swivel").qposadr[0]]
        # the world-frame angular velocity sensor is R * (body-frame qvel[3:6])
        R = d.xmat[m.body("chassis").id].reshape(3, 3)
        np.testing.assert_allclose(s[adr["chassis_angvel"]:adr["chassis_angvel"] + 3], R @ d.qvel[3:6], atol=1e-12)


@pytest.mark.parametrize("castor", ["ball", "swivel"])
def test_placed_robot_rolls_at_the_requested_pose(circle_scenario, castor):
    """S at the pose, at rest height, the wheel contact points at rest (rolling, eq. 16)."""
    m = build_model(circle_scenario.with_overrides(mujoco={"castor": castor}))
    d = mujoco.MjData(m)
    st = settle(m)
    assert 0 < st.penetration_m < 1e-4
    p = circle_scenario.robot
    pose, q2, q2dot = (1.5, -2.0, 2.5), (0.3, -0.7), (6.8, 5.9)
    place_robot(m, d, p, pose, q2, q2dot, st)
    np.testing.assert_allclose(d.site("S").xpos[:2], pose[:2], atol=1e-12)
    assert float(yaw_from_quat(d.qpos[3:7])) == pytest.approx(pose[2], abs=1e-12)
    assert d.qpos[2] == pytest.approx(st.z_m)
    for side, w in (("right", q2dot[0]), ("left", q2dot[1])):
        b = m.body(f"wheel_{side}").id
        jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        point = d.xpos[b] - np.array([0, 0, p.r_m])
        mujoco.mj_jac(m, d, jp, jr, point, b)
        np.testing.assert_allclose(jp @ d.qvel, 0.0, atol=1e-3 * p.r_m * abs(w))
    # and with the back-EMF voltage holding the wheel rates it stays at its height (no drop, no bounce)
    d.ctrl[:] = np.array(q2dot) * p.K_m2_Nms / p.K_m1_NmV
    mujoco.mj_step(m, d, 20)
    assert abs(d.qpos[2] - st.z_m) < 1e-6


def test_bad_overrides_raise_one_line_config_errors(circle_scenario):
    with pytest.raises(ConfigError, match=r"^mujoco\.bodies\.nosuch: no body called 'nosuch'; bodies: chassis"):
        build_model(circle_scenario.with_overrides(mujoco={"bodies": {"nosuch": {"mass_kg": 1.0}}}))
    with pytest.raises(ConfigError, match=r"^mujoco\.geoms\.nosuch: no geom called"):
        build_model(circle_scenario.with_overrides(mujoco={"geoms": {"nosuch": {"priority": 1}}}))
    with pytest.raises(ConfigError, match=r"^mujoco\.bodies\.chassis\.mass_kg: must be > 0, got -1"):
        circle_scenario.with_overrides(mujoco={"bodies": {"chassis": {"mass_kg": -1.0}}})
    with pytest.raises(ConfigError, match=r"^mujoco\.impratio: must be finite, got nan"):
        circle_scenario.with_overrides(mujoco={"impratio": float("nan")})
    with pytest.raises(ConfigError, match=r"^mujoco\.castor: must be one of 'ball', 'swivel', got 'x'"):
        circle_scenario.with_overrides(mujoco={"castor": "x"})
    with pytest.raises(ConfigError, match=r"^mujoco\.wheel_spin_inertia_kgm2: .* exceeds the paper's I_w"):
        build_model(circle_scenario.with_overrides(mujoco={"wheel_spin_inertia_kgm2": 0.08}))
    with pytest.raises(ConfigError, match=r"^mujoco\.castor_x_m: the castor at 0\.1 m is not ahead"):
        build_model(circle_scenario.with_overrides(mujoco={"castor_x_m": 0.1}))
    with pytest.raises(ConfigError, match=r"^mujoco\.bodies\.chassis\.colour: unknown key"):
        circle_scenario.with_overrides(mujoco={"bodies": {"chassis": {"colour": 1}}})


@pytest.mark.parametrize("body, needle", [
    ("[mujoco.bodies.nosuch]\nmass_kg = 1.0\n", "mujoco.bodies.nosuch: no body called 'nosuch'"),
    ("[mujoco.bodies.chassis]\nmass_kg = -3.0\n", "mujoco.bodies.chassis.mass_kg: must be > 0"),
    ("[mujoco]\nimpratio = inf\n", "mujoco.impratio: must be finite"),
    ("[mujoco]\nsolref = [0.01, nan]\n", "mujoco.solref[1]: must be finite"),
    ("[mujoco]\ncastor = \"wheel\"\n", "mujoco.castor: must be one of 'ball', 'swivel'"),
    ("[mujoco]\nnosuch = 1\n", "mujoco.nosuch: unknown key in [mujoco]"),
])
def test_bad_overrides_exit_2_through_the_cli(tmp_path, capsys, body, needle):
    text = CIRCLE.read_text().replace("duration_s = 50.0", "duration_s = 0.05")
    f = tmp_path / "bad.toml"
    f.write_text(text + "\n" + body)
    rc = main(["run", str(f), "--engine", "mujoco", "--out", str(tmp_path / "out"), "--no-mcap", "--no-rrd"])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert err.startswith("wmr-mj: error: ") and needle in err
    assert len(err.splitlines()) == 1


def test_saved_xml_compiles_to_the_same_model(circle_scenario):
    """MjSpec.to_xml writes 6 significant digits: the saved model equals the run's to ~1e-6 relative."""
    spec = build_spec(circle_scenario.with_overrides(mujoco={"castor": "swivel"}))
    m = spec.compile()
    m2 = mujoco.MjModel.from_xml_string(spec.to_xml())
    assert (m2.nbody, m2.nq, m2.nu, m2.npair, m2.nsensordata) == (m.nbody, m.nq, m.nu, m.npair, m.nsensordata)
    np.testing.assert_allclose(m2.body_mass, m.body_mass, rtol=5e-6)
    np.testing.assert_allclose(m2.body_inertia, m.body_inertia, rtol=5e-6)
    np.testing.assert_allclose(m2.actuator_biasprm, m.actuator_biasprm, rtol=5e-6)
    assert math.isclose(m2.opt.timestep, m.opt.timestep)
