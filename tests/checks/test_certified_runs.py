"""The corner runs of docs/certificates.md: a gain's closed loop (``gain_setup``) is the scenario's own loop
when the gain is the scenario's, and a perturbed corner runs on the perturbed robot."""

from __future__ import annotations

import numpy as np

from wmr_mj.checks.certified_runs import CornerRun, gain_setup, run_corner
from wmr_mj.design.plant_box import PlantPerturbation
from wmr_mj.engines.analytic import AnalyticEngine
from wmr_mj.engines.setup import build_closed_loop
from wmr_mj.scenario import apply_overrides, load_scenario


def test_the_scenarios_own_gain_gives_the_scenarios_run_bit_for_bit():
    sc = apply_overrides(load_scenario("paper_circle"), ["simulation.duration_s=2.0", "design.n_points=20"])
    ref = build_closed_loop(sc, emit_warnings=False)
    K = ref.controller.K
    a = AnalyticEngine().run(ref)
    b = AnalyticEngine().run(gain_setup(sc, K))
    for f in ("q2", "q2dot", "voltage", "pose"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
    short = AnalyticEngine().run(gain_setup(sc, K, duration_s=1.0))
    assert short.t[-1] == 1.0 and np.array_equal(short.q2, a.q2[: len(short.q2)])


def test_a_corner_runs_on_its_perturbed_robot():
    sc = apply_overrides(load_scenario("paper_circle"), ["simulation.duration_s=2.0", "design.n_points=20"])
    setup = gain_setup(sc, build_closed_loop(sc, emit_warnings=False).controller.K)
    nominal = run_corner(setup, CornerRun("nominal", PlantPerturbation(), True), "analytic")
    assert nominal["metrics"]["completed"]
    for engine in ("analytic", "mujoco"):
        base = run_corner(setup, CornerRun("nominal", PlantPerturbation(), True), engine)["metrics"]
        for p in (PlantPerturbation(payload_kg=20.0), PlantPerturbation(motor_gain_factor=0.6)):
            m = run_corner(setup, CornerRun("corner", p, True), engine)["metrics"]
            # the plant is the perturbed robot (a run on the nominal robot would give the nominal error to the last bit): a payload
            # or a weaker motor changes the wheels' error by more than half (here it shrinks it: the nominal
            # error is the feedforward's, and the heavier / weaker plant answers the feedback more slowly)
            rel = abs(m["max_wheel_error_rad"] - base["max_wheel_error_rad"]) / base["max_wheel_error_rad"]
            assert m["completed"] and rel > 0.5, (engine, p, rel)
