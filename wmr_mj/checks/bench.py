"""``wmr-mj bench``: closed-loop MuJoCo stepping against bare ``mujoco.rollout`` stepping.

In one process and on one compiled model:

* **closed loop**: :class:`~wmr_mj.engines.mujoco_engine.MujocoEngine` runs the scenario (a linear law such
  as SQS compiled, :mod:`wmr_mj.engines.compiled_linear`, else the controller in Python at every control tick,
  ``mj_step1``/``mj_step2`` + ``mj_step(nstep)`` per tick); the stepping loop is timed (model build, settling
  and post-processing excluded); the same run with the Python loop (``compiled=False``) is timed beside it
  (``python_loop_*`` keys);
* **bare**: ``mujoco.rollout.rollout`` steps the same model from the same initial state for the
  same number of physics steps, fed the closed loop's voltages open loop (so the contact work is
  the same), on one thread, into preallocated outputs.

``ratio = closed_loop_steps_per_s / bare_steps_per_s`` (target >= 0.25) and
``realtime_factor`` = simulated time / closed-loop wall time. A per-tick profile of the
closed loop's parts (measured by timing each part alone over the same ticks) says what the
remainder is spent on. This is a benchmark that prints measurements, never a timed test.
"""

from __future__ import annotations

import json
import time
import warnings

import numpy as np

__all__ = ["cmd_bench", "run_bench", "median_run", "add_arguments"]


def _per_call_us(fn, n: int) -> float:
    t = time.perf_counter()
    fn(n)
    return (time.perf_counter() - t) / n * 1e6


def run_bench(scenario=None) -> dict:
    """Measure and return the benchmark figures (see the module docstring) of ``scenario``: a loaded
    :class:`~wmr_mj.scenario.Scenario`, a path or a packaged name (default paper_circle)."""
    import mujoco
    import mujoco.rollout

    from wmr_mj.engines.setup import build_closed_loop
    from wmr_mj.engines.mujoco_engine import MujocoEngine
    from wmr_mj.plant import make_plant, place_robot
    from wmr_mj.scenario.loading import Scenario, load_scenario

    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        setup = build_closed_loop(sc, emit_warnings=False)
    plant = make_plant(sc)
    m = plant.model
    ts = MujocoEngine(plant).run(setup)
    steps = int(ts.info["physics_steps"])
    t_closed = float(ts.info["loop_wall_time_s"])
    ts_py = MujocoEngine(plant, compiled=False).run(setup)
    t_python = float(ts_py.info["loop_wall_time_s"])
    nsub = setup.substeps

    # bare stepping: same model, same initial state, the closed loop's voltages held per tick
    d = mujoco.MjData(m)
    place_robot(m, d, setup.params, setup.initial_pose, setup.initial_q2, setup.initial_q2dot, plant.settled)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    x0 = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, x0, spec)
    ctrl = np.repeat(ts.voltage[:-1], nsub, axis=0)[None, :steps, :].copy()
    state = np.empty((1, steps, x0.size))
    sensordata = np.empty((1, steps, m.nsensordata))
    t = time.perf_counter()
    mujoco.rollout.rollout(m, d, x0[None, :], ctrl, state=state, sensordata=sensordata,
                           initial_warmstart=d.qacc_warmstart[None, :].copy())
    t_bare = time.perf_counter() - t

    # profile of one closed-loop tick, part by part
    n = min(20000, setup.n_ticks)
    ctl = setup.controller
    sd = d.sensordata
    buf = np.empty((n, m.nsensordata))
    place_robot(m, d, setup.params, setup.initial_pose, setup.initial_q2, setup.initial_q2dot, plant.settled)

    def physics_split(k):
        for _ in range(k):
            mujoco.mj_step1(m, d)
            mujoco.mj_step2(m, d)
            if nsub > 1:
                mujoco.mj_step(m, d, nsub - 1)

    def physics_plain(k):
        mujoco.mj_step(m, d, k * nsub)

    def controller(k):
        v = ctl.encoder_voltage
        for i in range(k):
            v(i, 0.1, 0.2, 6.0, 6.5)

    def io(k):
        c = d.ctrl
        for i in range(k):
            row = buf[i]
            row[:] = sd
            a, b_, e, f = row[0], row[1], row[2], row[3]
            float(a), float(b_), float(e), float(f)
            c[0] = 1.0
            c[1] = 2.0

    prof = {
        "physics_split_us_per_tick": _per_call_us(physics_split, n),
        "physics_mj_step_us_per_tick": _per_call_us(physics_plain, n),
        "controller_us_per_tick": _per_call_us(controller, n),
        "sensor_copy_and_ctrl_us_per_tick": _per_call_us(io, n),
        "closed_loop_us_per_tick": t_closed / max(1, len(ts) - 1) * 1e6,
        "python_loop_us_per_tick": t_python / max(1, len(ts_py) - 1) * 1e6,
        "bare_rollout_us_per_tick": t_bare / steps * nsub * 1e6,
    }
    closed = steps / t_closed
    bare = steps / t_bare
    return {
        "scenario": sc.name,
        "physics_steps": steps,
        "substeps": nsub,
        "physics_timestep_s": float(m.opt.timestep),
        "closed_loop_wall_s": t_closed,
        "bare_wall_s": t_bare,
        "closed_loop_steps_per_s": closed,
        "bare_steps_per_s": bare,
        "ratio": closed / bare,
        "compiled_loop": bool(ts.info.get("compiled_loop", False)),
        "python_loop_steps_per_s": steps / t_python,
        "python_loop_ratio": steps / t_python / bare,
        "realtime_factor": float(ts.t[-1]) / t_closed,
        "completed": bool(ts.completed),
        "profile": prof,
        "mujoco_version": mujoco.__version__,
    }


def add_arguments(p) -> None:
    """Arguments of ``wmr-mj bench``."""
    p.add_argument("scenario", nargs="?", default=None, help="scenario .toml or packaged name (default paper_circle)")
    p.add_argument("--repeat", type=int, default=1, metavar="N", help="measure N times, report the median ratio")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def median_run(runs: list[dict]) -> dict:
    """The run of ``runs`` (:func:`run_bench`) with the median ratio (the lower of the two middle ones)."""
    import statistics

    med = statistics.median_low([x["ratio"] for x in runs])
    return next(x for x in runs if x["ratio"] == med)


def cmd_bench(args) -> int:
    """``wmr-mj bench [SCENARIO] [--repeat N] [--json] [--set SECTION.KEY=VALUE ...]``."""
    from wmr_mj.errors import ConfigError

    repeat = int(getattr(args, "repeat", 1) or 1)
    if repeat < 1 or repeat > 100:
        raise ConfigError(f"--repeat: an integer in [1, 100], got {repeat}")
    from wmr_mj.scenario.overrides import scenario_from_args

    sc = scenario_from_args(args)  # the scenario with its --set overrides, checked before any measurement
    runs = [run_bench(sc) for _ in range(repeat)]
    r = median_run(runs)
    if getattr(args, "json", False):
        print(json.dumps({**r, "ratios": [x["ratio"] for x in runs]} if repeat > 1 else r, indent=2))
        return 0
    p = r["profile"]
    print(f"bench {r['scenario']}: {r['physics_steps']} physics steps of {r['physics_timestep_s'] * 1e3:g} ms, "
          f"{r['substeps']} per control tick (MuJoCo {r['mujoco_version']})")
    print(f"  closed loop (MujocoEngine)   {r['closed_loop_steps_per_s']:12.0f} steps/s   ({r['closed_loop_wall_s']:.3f} s)")
    print(f"  bare (mujoco.rollout)        {r['bare_steps_per_s']:12.0f} steps/s   ({r['bare_wall_s']:.3f} s)")
    ratios = ", ".join(format(x["ratio"], ".3f") for x in runs)
    print(f"  ratio closed / bare          {r['ratio']:12.3f}   (target >= 0.25; "
          f"{'compiled law' if r['compiled_loop'] else 'Python loop'})"
          + (f"; median of {repeat}: {ratios}" if repeat > 1 else ""))
    print(f"  Python loop (compiled=False) {r['python_loop_steps_per_s']:12.0f} steps/s   ratio {r['python_loop_ratio']:.3f}")
    print(f"  real-time factor             {r['realtime_factor']:12.1f} x")
    print(f"  per control tick [us]: closed loop {p['closed_loop_us_per_tick']:.2f}; the Python loop "
          f"{p['python_loop_us_per_tick']:.2f} = physics (step1/step2 split) {p['physics_split_us_per_tick']:.2f}"
          f" [plain mj_step {p['physics_mj_step_us_per_tick']:.2f}, rollout {p['bare_rollout_us_per_tick']:.2f}]"
          f" + controller {p['controller_us_per_tick']:.2f} + sensor copy/ctrl {p['sensor_copy_and_ctrl_us_per_tick']:.2f}"
          " + loop bookkeeping")
    return 0
