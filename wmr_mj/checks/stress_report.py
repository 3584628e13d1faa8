"""``wmr-mj stress``: generate ``docs/stress.md``, what each plant stressor of issue 9 does to the paper's controller.

For every stress scenario of :data:`STRESS` (shipped in ``scenarios/``) and its nominal scenario, full
runs on both engines (MuJoCo only where the reduced model cannot express the stressor), and for the
paper's circle and ellipse the inductance and delay limits (:mod:`wmr_mj.checks.stress_limits`). Every
number and every verdict is computed here from the runs, never typed: the finding sentences follow
rules on the numbers beside them (:func:`finding`). ``--check`` regenerates the report in memory and
exits 1 when ``docs/stress.md`` differs (the runs are deterministic; no wall times are in the report).
"""

from __future__ import annotations

import json
import sys
import warnings
from pathlib import Path

import numpy as np

from wmr_mj.checks.stress_report_text import BROKEN_DIST_M, finding, render
from wmr_mj.errors import ConfigError

__all__ = ["STRESS", "NOMINAL", "stress_row", "open_loop_agreement", "finding", "generate", "cmd_stress",
           "BROKEN_DIST_M"]

#: Stress runs, in the order of the report: (label, shipped scenario, overrides, nominal scenario). The
#: nominal run is the nominal scenario with the stress run's timing (control period, physics step).
STRESS = [
    ("circle_payload", "circle_payload", {}, "paper_circle"),
    ("circle_heavier", "circle_heavier", {}, "paper_circle"),
    ("circle_unequal_wheels", "circle_unequal_wheels", {}, "paper_circle"),
    ("circle_unequal_motors", "circle_unequal_motors", {}, "paper_circle"),
    ("circle_dcmotor", "circle_dcmotor", {}, "paper_circle"),
    ("circle_latency", "circle_latency", {}, "paper_circle"),
    ("circle_pwm", "circle_pwm", {}, "paper_circle"),
    ("circle_slope", "circle_slope", {}, "paper_circle"),
    ("circle_rough", "circle_rough", {}, "paper_circle"),
    ("ellipse_ice_strip", "ellipse_ice_strip", {}, "paper_ellipse"),
    ("ellipse_ice_strip at 4 kHz", "ellipse_ice_strip", {"simulation": {"control_period_s": 0.00025}}, "paper_ellipse"),
]
NOMINAL = ("paper_circle", "paper_ellipse")


def _series(sc, engine: str):
    from wmr_mj.engines import get_engine
    from wmr_mj.engines.setup import build_closed_loop

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        setup = build_closed_loop(sc, emit_warnings=False)
        try:
            return setup, get_engine(engine).run(setup)
        except ConfigError as e:
            if engine == "analytic":
                return setup, str(e)
            raise


def _figures(setup, ts) -> dict:
    """The report's figures of one run (see the table's header)."""
    from wmr_mj.checks.closed_loop import odometry_pose

    p = setup.plant
    q2 = ts.info.get("q2_true", ts.q2)
    odo = odometry_pose(setup, ts)
    drift = np.hypot(ts.pose[:, 0] - odo[:, 0], ts.pose[:, 1] - odo[:, 1])
    if "motor_current_a" in ts.info:
        cur = ts.info["motor_current_a"]
    else:  # eq. 18's current, for the nominal runs
        cur = (ts.voltage - np.asarray(p.K_b_Vs) * p.robot.N * q2_rates(ts)) / np.asarray(p.R_a_ohm)
    slip = [ts.info[k] for k in ("slip_long_right_mps", "slip_long_left_mps") if k in ts.info]
    return {"completed": bool(ts.completed), "t_end_s": float(ts.t[-1]), "max_dist_m": float(np.max(ts.dist_m)),
            "final_dist_m": float(ts.dist_m[-1]),
            "max_wheel_error_rad": float(np.max(np.abs(ts.q2 - ts.q2_ref))),
            "max_true_wheel_error_rad": float(np.max(np.abs(q2 - ts.q2_ref))),
            "final_odometry_drift_m": float(drift[-1]), "max_odometry_drift_m": float(np.max(drift)),
            "max_abs_slip_mps": float(max((np.max(np.abs(s)) for s in slip), default=0.0)),
            "slip": slip, "max_abs_voltage_v": float(np.max(np.abs(ts.voltage))),
            "max_abs_current_a": float(np.max(np.abs(cur))),
            "max_heading_error_rad": float(np.max(np.abs(ts.heading_error_rad)))}


def q2_rates(ts):
    """True wheel rates of a run [rad/s]."""
    return ts.info.get("q2dot_true", ts.q2dot)


def _timing(sc) -> dict:
    sim = sc.simulation
    return {k: getattr(sim, k) for k in ("control_period_s", "physics_timestep_s", "duration_s")}


def stress_row(name: str, overrides: dict | None = None, duration_s: float | None = None, label: str | None = None) -> dict:
    """Both engines' figures of one scenario (``duration_s`` shortens it, for tests), and how far apart the
    engines' COM paths are where both ran."""
    from wmr_mj.scenario.loading import load_scenario

    sc = load_scenario(name)
    if overrides:
        sc = sc.with_overrides(**overrides)
    if duration_s is not None:
        sc = sc.with_overrides(simulation={"duration_s": duration_s})
    row = {"label": label or name, "scenario": name, "description": sc.description, "timing": _timing(sc)}
    runs = {}
    for eng in ("analytic", "mujoco"):
        setup, ts = _series(sc, eng)
        if eng == "analytic":
            row["free_wheel"] = _free_wheel(setup)
        runs[eng] = ts
        row[eng] = {"refused": ts} if isinstance(ts, str) else _figures(setup, ts)
        if eng == "mujoco" and not isinstance(ts, str):
            row["ice"] = _ice_slip(sc, ts)
    a, m = runs["analytic"], runs["mujoco"]
    if not isinstance(a, str):
        n = min(len(a), len(m))
        gap = np.hypot(*(a.pose[:n, :2] - m.pose[:n, :2]).T)
        row["engine_gap"] = {"max_m": float(gap.max()), "final_m": float(gap[-1]),
                             "heading_final_rad": float(abs(a.pose[n - 1, 2] - m.pose[n - 1, 2]))}
    return row


def _free_wheel(setup) -> dict:
    """The feedback's rate on a wheel without grip: ``(K_m2 + K_m1 K_v) / I_w`` [1/s] (the wheel's own spin
    inertia instead of the robot's), and the hold period a first-order loop of that rate needs (``2 / rate``)."""
    K = setup.report.design.K
    p = setup.plant
    rate = float((p.K_m2_Nms[0] + p.K_m1_NmV[0] * K[0, 2]) / p.robot.I_w_kgm2)
    return {"rate_1_s": rate, "hold_limit_s": 2.0 / rate, "control_period_s": setup.control_period_s}


def open_loop_agreement(name: str, overrides: dict | None = None, duration_s: float = 10.0) -> dict | None:
    """Open-loop analytic-vs-MuJoCo differences (profiles ``chirp`` and ``scenario_ff``) on the stressed plant,
    or None where the reduced model cannot express it."""
    from wmr_mj.checks.open_loop import run_open_loop
    from wmr_mj.engines.setup import build_closed_loop
    from wmr_mj.scenario.loading import load_scenario

    sc = load_scenario(name)
    if overrides:
        sc = sc.with_overrides(**overrides)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        setup = build_closed_loop(sc, emit_warnings=False)
        out = {}
        for prof in ("chirp", "scenario_ff"):
            try:
                diff, _, _ = run_open_loop(setup, prof, duration_s)
            except ConfigError:
                return None
            out[prof] = diff.as_dict()
    return out


def _ice_slip(sc, ts) -> dict | None:
    """Wheel slip [m/s] (largest of the four slip components per tick) while the robot is on a friction patch
    (S within 0.5 m of it) and while it is not: mean and largest."""
    patches = sc.terrain.patches
    if not patches:
        return None
    x, y = ts.pose[:, 0], ts.pose[:, 1]
    on = np.zeros(len(x), bool)
    for p in patches:
        on |= ((x >= p.x_min_m - 0.5) & (x <= p.x_max_m + 0.5)
               & (y >= p.y_min_m - 0.5) & (y <= p.y_max_m + 0.5))
    s = np.max(np.abs(np.column_stack([ts.info["slip_long_right_mps"], ts.info["slip_long_left_mps"],
                                       ts.info["slip_lat_right_mps"], ts.info["slip_lat_left_mps"]])), axis=1)
    return {"on_patch_mean_mps": float(s[on].mean()) if on.any() else 0.0,
            "on_patch_max_mps": float(s[on].max()) if on.any() else 0.0,
            "off_patch_mean_mps": float(s[~on].mean()) if (~on).any() else 0.0,
            "off_patch_max_mps": float(s[~on].max()) if (~on).any() else 0.0,
            "fraction_on": float(on.mean()), "t_first_on_s": float(ts.t[np.argmax(on)]) if on.any() else None}


def generate(progress=None, duration_s: float | None = None, limits: bool = True) -> str:
    """The Markdown text of ``docs/stress.md`` (see the module docstring)."""
    import mujoco

    from wmr_mj.scenario.loading import load_scenario

    say = progress or (lambda msg: None)
    nominal, rows = {}, []
    for label, name, over, nom in STRESS:
        say(f"runs: {label}")
        row = stress_row(name, over, duration_s, label)
        key = (nom, row["timing"]["control_period_s"], row["timing"]["physics_timestep_s"])
        if key not in nominal:
            say(f"runs: {nom} at the same timing")
            timing = {k: v for k, v in row["timing"].items() if k != "duration_s"}
            nominal[key] = stress_row(nom, {"simulation": timing}, duration_s,
                                      f"{nom} (T_c {timing['control_period_s'] * 1e3:g} ms, "
                                      f"step {timing['physics_timestep_s'] * 1e3:g} ms)")
        row["nominal_key"] = key
        if not over:
            say(f"open loop: {label}")
            row["open_loop"] = open_loop_agreement(name)
        rows.append(row)
    agree = [r for k, r in nominal.items() if k == ("paper_circle", 0.0005, 0.0005)]
    for r in agree:
        r["open_loop"] = open_loop_agreement("paper_circle")
    lim = {}
    if limits:
        from wmr_mj.checks.stress_limits import delay_rows, inductance_rows

        for name in NOMINAL:
            say(f"inductance limit: {name}")
            lim[name] = {"inductance": inductance_rows(load_scenario(name))}
            say(f"delay limit: {name}")
            lim[name]["delay"] = delay_rows(load_scenario(name))
    return render(rows, nominal, agree, lim, mujoco.__version__)


def cmd_stress(args) -> int:
    """``wmr-mj stress [--out docs/stress.md] [--force] [--check] [--json]``: writes (or checks) the document and
    README.md's copy of its summary; ``--json`` prints ``{"documents": [{"path", "state"}], "up_to_date"}`` instead
    of a line per document and no progress messages."""
    from wmr_mj.checks.docgen import EXIT_CHECK_FAILED, ensure_writable, update_copies, update_document
    from wmr_mj.checks.stress_report_text import COMMAND

    out = Path(args.out)
    progress = None if getattr(args, "json", False) else (lambda m: print(m, file=sys.stderr, flush=True))
    if args.check:
        if not out.is_file():
            raise ConfigError(f"--check: {out} is not a file")
    elif out.exists() and not args.force:
        raise ConfigError(f"--out: {out} exists; pass --force to regenerate it")
    else:
        ensure_writable(out)
    text = generate(progress)
    docs = [update_document(out, text, check=args.check), *update_copies(text, out, COMMAND, check=args.check)]
    stale = [d for d in docs if not d.up_to_date] if args.check else []
    states = [("up to date" if d.up_to_date else "differs from a fresh run") if args.check else "written" for d in docs]
    if getattr(args, "json", False):
        print(json.dumps({"documents": [{"path": str(d.path), "state": st} for d, st in zip(docs, states)],
                          "up_to_date": not stale}))
    for d, st in zip(docs, states):  # a stale document is said on stderr, also under --json
        if d in stale or not getattr(args, "json", False):
            print(f"{d.path}: {st}", file=sys.stderr if d in stale else sys.stdout)
        if d in stale and d.diff:
            print(d.diff, file=sys.stderr)
    if stale:
        print(f"wmr-mj: regenerate with '{COMMAND}'", file=sys.stderr)
        return EXIT_CHECK_FAILED
    return 0
