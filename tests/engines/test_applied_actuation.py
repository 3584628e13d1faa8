"""Logged motor currents, torques and energy are those of what the motors receive.

* With an actuation delay the motors receive the command of ``actuation_delay_s`` earlier: the logged currents
  (``info["motor_current_a"]`` and the extras) and the metered energy use that voltage on both engines, checked
  against what MuJoCo applied step by step in a replay of the run (``d.actuator_force`` of each step), against
  the analytic engine's own delay line, and by recomputing the energy from the logged arrays.
* MuJoCo's ``<dcmotor>`` with an inductance computes its force from the current at the *end* of the step
  (``actearly``): the logged wheel torque is the force MuJoCo applied in the step after each tick, checked against
  ``d.qfrc_actuator`` in a replay.
"""

from __future__ import annotations

import warnings

import mujoco
import numpy as np
import pytest

from wmr_mj.engines.analytic import AnalyticEngine
from wmr_mj.engines.metrics import run_metrics
from wmr_mj.engines.mujoco_engine import MujocoEngine
from wmr_mj.engines.run_extras import applied_voltage_v, motor_current_a
from wmr_mj.engines.setup import build_closed_loop
from wmr_mj.plant import plant_for
from wmr_mj.plant.motors import motor_state_at
from wmr_mj.plant.placement import init_delay_lines, place_robot
from wmr_mj.scenario import apply_overrides, load_scenario


def _setup(name, duration_s):
    sc = apply_overrides(load_scenario(name), [f"simulation.duration_s={duration_s}"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return sc, build_closed_loop(sc, emit_warnings=False)


def _replay(sc, setup, volt, on_step):
    """The MuJoCo run again, step by step, with the run's commanded voltages ``volt``, starting as the engine does;
    ``on_step(k, j, m, d, w_before)`` after physics step ``j`` of hold ``k`` (``w_before``: the wheel rates at the
    step's start). Returns the true wheel angles at the ticks."""
    plant = plant_for(sc)
    m, d = plant.model, plant.data
    place_robot(m, d, setup.params, setup.initial_pose, setup.initial_q2, setup.initial_q2dot, plant.settled)
    if setup.actuation_delay_steps or setup.sensing_delay_steps:
        init_delay_lines(m, d, setup.feedforward_v[0], setup.initial_q2, setup.initial_q2dot)
    if m.na:
        d.act[:2] = motor_state_at(setup.plant, setup.feedforward_v[0], setup.initial_q2dot)
        mujoco.mj_forward(m, d)
    dofs = [m.joint(f"wheel_{s}").dofadr[0] for s in ("right", "left")]
    q = np.zeros((len(volt), 2))
    for k in range(len(volt)):
        mujoco.mj_step1(m, d)
        q[k] = d.qpos[[m.joint(f"wheel_{s}").qposadr[0] for s in ("right", "left")]]
        if k == len(volt) - 1:
            break
        d.ctrl[:2] = volt[k]
        w = d.qvel[dofs].copy()
        mujoco.mj_step2(m, d)
        on_step(k, 0, m, d, w)
        for j in range(1, setup.substeps):
            w = d.qvel[dofs].copy()
            mujoco.mj_step(m, d)
            on_step(k, j, m, d, w)
    return q


def test_with_an_actuation_delay_both_engines_log_and_meter_the_applied_voltage():
    sc, setup = _setup("circle_latency", 2.0)
    assert setup.actuation_delay_steps == 1 and setup.substeps == 2
    a, mj = AnalyticEngine().run(setup), MujocoEngine().run(setup)
    n = len(mj.t)
    assert a.completed and mj.completed and len(a.t) == n == 4001

    # what MuJoCo applied in each physics step, from its actuator force K_m1 V - K_m2 theta'
    applied = np.zeros((n, setup.substeps, 2))
    torque0 = np.zeros((n, 2))

    def on_step(k, j, m, d, w):
        gain, bias = m.actuator_gainprm[:2, 0], m.actuator_biasprm[:2, 2]
        applied[k, j] = (d.actuator_force[:2] - bias * w) / gain
        if j == 0:
            torque0[k] = d.actuator_force[:2]

    q = _replay(sc, setup, mj.voltage, on_step)
    assert np.array_equal(q, mj.info["q2_true"])  # the replay is the run
    ex = mj.info["extras"]
    va0, va1 = ex["voltage_applied_v"], ex["voltage_applied_end_v"]
    assert np.allclose(va0[:-1], applied[:-1, 0], rtol=0, atol=1e-9)
    assert np.allclose(va1[:-1], applied[:-1, -1], rtol=0, atol=1e-9)
    assert np.array_equal(va0[1:], mj.voltage[:-1]) and np.array_equal(va0[0], setup.feedforward_v[0])
    assert np.allclose(mj.info["motor_torque_Nm"][:-1], torque0[:-1], rtol=0, atol=1e-12)

    # the logged current is the applied voltage's, on both engines; the analytic engine's own delay line (its
    # info current) is the applied voltage of applied_voltage_v exactly
    assert np.array_equal(a.info["motor_current_a"], a.info["extras"]["motor_current_a"])
    for ts in (a, mj):
        i_applied = motor_current_a(setup.plant, ts.info["extras"]["voltage_applied_v"], ts.info["q2dot_true"])
        assert np.allclose(ts.info["motor_current_a"], i_applied, rtol=0, atol=1e-12), ts.engine
        i_commanded = motor_current_a(setup.plant, ts.voltage, ts.info["q2dot_true"])
        assert np.max(np.abs(i_commanded - i_applied)) > 1.8, ts.engine  # what logging the command would give
    diff = np.max(np.abs(a.info["motor_current_a"] - mj.info["motor_current_a"]))
    assert diff < 0.03  # measured 0.0251 A (the engines' voltages differ by up to 0.118 V); 1.90 A by the command
    assert np.max(np.abs(a.info["extras"]["motor_current_a"] - mj.info["extras"]["motor_current_a"])) < 0.03

    # the metered energy: the power of the applied voltage, trapezoid over each hold, recomputed from the logs
    T = setup.control_period_s
    for ts in (a, mj):
        e = ts.info["extras"]
        i0, i1 = e["motor_current_a"], e["motor_current_end_a"]
        v0, v1 = e["voltage_applied_v"], e["voltage_applied_end_v"]
        assert np.array_equal(i1[:-1, 0], (v1[:-1, 0] - setup.plant.robot.N * setup.plant.K_b_Vs[0]
                                           * ts.info["q2dot_true"][1:, 0]) / setup.plant.R_a_ohm[0])
        energy = sum(T * 0.5 * float(v0[k] @ i0[k] + v1[k] @ i1[k]) for k in range(n - 1))
        met = run_metrics(ts, 0.0)
        assert met["electrical_energy_j"] == pytest.approx(energy, rel=1e-12), ts.engine
        assert met["max_abs_current_a"] == pytest.approx(max(np.max(np.abs(i0)), np.max(np.abs(i1))), rel=0)
        commanded = sum(T * float(ts.voltage[k] @ (0.5 * (i0[k] + i1[k]))) for k in range(n - 1))
        assert abs(commanded - energy) > 1e-4 * abs(energy), ts.engine  # the command's energy is another number
    assert run_metrics(a, 0.0)["electrical_energy_j"] == pytest.approx(run_metrics(mj, 0.0)["electrical_energy_j"],
                                                                         rel=0.02)


def test_applied_voltage_of_a_delay_longer_than_a_hold():
    """3 physics steps of delay, 2 steps a hold: step s applies the command of step s - 3, the feedforward before."""
    v = np.array([[1.0, -1.0], [2.0, -2.0], [3.0, -3.0], [4.0, -4.0]])
    start, end = applied_voltage_v(v, [9.0, -9.0], 3, 2)
    # steps 0, 2, 4, 6 start the holds: commands of steps -3, -1, 1, 3 = before, before, tick 0, tick 1
    assert start[:, 0].tolist() == [9.0, 9.0, 1.0, 2.0]
    # steps 1, 3, 5 end them: commands of steps -2, 0, 2 = before, tick 0, tick 1; the last row's end is its start
    assert end[:, 0].tolist() == [9.0, 1.0, 2.0, 2.0] and end[:, 1].tolist() == [-9.0, -1.0, -2.0, -2.0]


def test_dcmotor_torque_is_what_mujoco_applied_in_the_step_after_the_tick():
    sc, setup = _setup("circle_dcmotor", 0.5)
    assert setup.substeps == 1
    ts = MujocoEngine().run(setup)
    n = len(ts.t)
    qfrc = np.zeros((n, 2))

    def on_step(k, j, m, d, w):
        qfrc[k] = d.qfrc_actuator[[m.joint(f"wheel_{s}").dofadr[0] for s in ("right", "left")]]

    q = _replay(sc, setup, ts.voltage, on_step)
    assert np.array_equal(q, ts.q2)
    tau = ts.info["motor_torque_Nm"]
    scale = np.max(np.abs(tau))
    assert scale > 0.2
    assert np.max(np.abs(tau[:-1] - qfrc[:-1])) < 1e-12 * scale
    # the dcmotor applies the current at the end of its step: the torque of tick k is N K_T i at tick k + 1 (one
    # step a hold), not at tick k (which lags by a step: up to 0.047 N m here)
    pl = setup.plant
    of_current = pl.robot.N * np.asarray(pl.K_T_NmA) * ts.info["motor_current_a"]
    assert np.max(np.abs(tau[:-1] - of_current[1:])) < 1e-12 * scale
    assert np.max(np.abs(tau - of_current)) > 0.04
