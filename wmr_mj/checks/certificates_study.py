"""The paper's SQS gain against LMI gains, certificates beside physics: every number of ``docs/certificates.md``.

For each of the paper's scenarios and each gain (``sqs``,
``lmi_min_gain`` at the SQS gain's decay rate, ``lmi_max_decay`` under the default peak-voltage bound)
it computes the LMI figures (:func:`wmr_mj.design.lmi_report.lmi_report`: decay rate, certified box,
certified control period, each with its independent check) and runs on both engines: the nominal
robot, the nominal robot on a 48 V supply, and the corner runs of the certified box
(:mod:`wmr_mj.checks.certified_runs`). Every verdict in the document is computed from these numbers; the
document renders them (``python -m docs.build certificates`` in a clone).
"""

from __future__ import annotations

import itertools
import sys
import time
from dataclasses import dataclass

import numpy as np

from wmr_mj.checks.certified_runs import HOLD_WHEEL_ERROR_RAD, OUTSIDE_FACTOR, corner_set, gain_setup, run_corner
from wmr_mj.design import design_for
from wmr_mj.design.lmi_design import LMIOptions, design_models
from wmr_mj.design.lmi_report import lmi_report
from wmr_mj.output import jsonable
from wmr_mj.scenario import load_scenario

__all__ = ["CertificatesStudy", "compute", "corner_sampling", "add_corner_sampling", "SCENARIOS", "GAINS", "ENGINES", "SUPPLY_V", "BOX_RUN_S"]

SCENARIOS = ("paper_circle", "paper_ellipse")
GAINS = ("sqs", "lmi_min_gain", "lmi_max_decay")
ENGINES = ("analytic", "mujoco")
SUPPLY_V = 48.0
#: Box runs per task of the pool (:func:`compute`).
CORNER_CHUNK = 8
#: Box runs are this long [s] (divergence shows within a second; the nominal and 48 V runs are full length).
BOX_RUN_S = 20.0


def _say(msg: str, quiet: bool) -> None:
    if not quiet:
        print(msg, file=sys.stderr, flush=True)


def _summary(rows: list[dict]) -> dict:
    """Counts and worst values of a list of run rows."""
    if not rows:
        return {"n": 0}
    m = [r["metrics"] for r in rows]
    return {"n": len(rows), "holds": sum(x["holds"] for x in m), "diverged": sum(x["diverged"] for x in m),
            "max_wheel_error_rad": max(x["max_wheel_error_rad"] for x in m),
            "max_dist_m": max(x["max_dist_m"] for x in m), "max_abs_voltage_v": max(x["max_abs_voltage_v"] for x in m)}


def corner_sampling(name: str, K, joint_box: dict) -> dict:
    """ZOH spectral radius at the scenario's control period of every corner robot of the joint box (the
    box certificate is continuous-time): ``{"period_s", "max_rho", "n_corners", "n_unstable", "unstable"}``."""
    from controllers.lmi_sampled import closed_loop_zoh

    from wmr_mj.design.plant_box import PlantPerturbation
    from wmr_mj.design.robust_models import grid_models

    sc = load_scenario(name)
    Tc = sc.simulation.control_period_s
    w = design_models(sc).nominal.q2dot
    names = list(joint_box)
    rows = []
    for c in itertools.product(*[joint_box[k] for k in names]):
        A, B = grid_models(sc.robot, [PlantPerturbation(**dict(zip(names, map(float, c))))], w)
        rho = float(np.max(np.abs(np.linalg.eigvals(closed_loop_zoh(A, B, np.asarray(K, float), Tc)))))
        rows.append((rho, dict(zip(names, map(float, c)))))
    bad = [{"rho": r, **c} for r, c in rows if r >= 1]
    return {"period_s": Tc, "max_rho": max(r for r, _ in rows), "n_corners": len(rows), "n_unstable": len(bad),
            "unstable": bad}


@dataclass
class CertificatesStudy:
    """Every number of the certificates study (:func:`compute`), JSON-able.

    Attributes
    ----------
    options : dict
        The LMI options (peak feedback voltage, initial-error box), the 48 V supply, the hold threshold, the
        outside factor and the length of the box runs.
    scenarios : dict
        Scenario -> ``{"gains": {gain: {"lmi", "lmi_wall_time_s", "initial_feedback_v", "runs", "corner_runs",
        "corner_sampling"}}, "paper", "F_abscissa"}``.
    wall_time_s : float
        The time :func:`compute` took [s].
    """

    options: dict
    scenarios: dict
    wall_time_s: float = 0.0

    def as_json(self) -> dict:
        return {"options": self.options, "scenarios": self.scenarios, "wall_time_s": self.wall_time_s}


def add_corner_sampling(data: dict) -> dict:
    """Add :func:`corner_sampling` to every gain of ``data`` that lacks it."""
    for name, sc in data["scenarios"].items():
        for g in sc["gains"].values():
            if "corner_sampling" not in g:
                g["corner_sampling"] = jsonable(corner_sampling(name, g["lmi"]["K"],
                                                                g["lmi"]["certified_box"]["joint"]["box"]))
    return data


def _gain_lmi(name: str, g: str) -> dict:
    """The LMI figures of gain ``g`` on the packaged scenario ``name`` (one task of :func:`compute`)."""
    opts = LMIOptions()
    sc = load_scenario(name)
    t = time.perf_counter()
    lr = lmi_report(sc, design_for(sc), g, opts, certify_box=True, control_period=True, models=design_models(sc))
    K = np.asarray(lr.K)
    return {"lmi": jsonable(lr.as_json()), "lmi_wall_time_s": time.perf_counter() - t,
            "initial_feedback_v": float(np.max(np.abs(opts.initial_errors() @ K.T)))}


def _nominal_runs(name: str, K) -> dict:
    """The nominal robot's full-length runs with the gain ``K``, on an unlimited and on a 48 V supply, both engines."""
    sc = load_scenario(name)
    runs = {}
    for label, scen in (("nominal", sc), ("supply_48v", sc.with_overrides(controller={"supply_voltage_v": SUPPLY_V}))):
        setup = gain_setup(scen, K)
        base = corner_set({"joint": {"box": {}, "at_cap": True}, "per_parameter": {}})[0]
        runs[label] = {e: run_corner(setup, base, e)["metrics"] for e in ENGINES}
    return runs


def _corner_runs(name: str, K, runs: list, engine: str) -> list[dict]:
    """The box runs ``runs`` (:class:`~wmr_mj.checks.certified_runs.CornerRun`) of the gain ``K`` on ``engine``."""
    setup = gain_setup(load_scenario(name), K, BOX_RUN_S)
    return [run_corner(setup, c, engine) for c in runs]


def compute(quiet: bool = True, scenarios=SCENARIOS, with_corners: bool = True,
            workers: int | None = 0) -> CertificatesStudy:
    """Every number of the document, the independent parts on ``workers`` processes
    (:class:`wmr_mj.checks.parallel.TaskPool`; the numbers do not depend on it): the LMI figures of every gain,
    and each gain's runs (nominal and 48 V; the box runs per engine) as soon as its figures are there."""
    from concurrent.futures import as_completed

    from wmr_mj.checks.parallel import Task, TaskPool

    progress = None if quiet else (lambda m: _say(m, False))
    t0 = time.perf_counter()
    opts = LMIOptions()
    out = {"options": {"peak_feedback_v": opts.peak_feedback_v, "initial_error_rad": opts.initial_error_rad,
                       "initial_rate_error_rad_s": opts.initial_rate_error_rad_s, "supply_v": SUPPLY_V,
                       "hold_wheel_error_rad": HOLD_WHEEL_ERROR_RAD, "outside_factor": OUTSIDE_FACTOR,
                       "box_run_s": BOX_RUN_S},
           "scenarios": {}}
    pairs = [(name, g) for name in scenarios for g in GAINS]
    lmis, where, futures = {}, [], []
    with TaskPool(workers) as pool:
        lmi_futures = {pool.submit(Task(_gain_lmi, p)): p for p in pairs}
        # each gain's runs start as soon as its LMI figures are there (they need its K and certified box)
        for f in as_completed(lmi_futures):
            name, g = lmi_futures[f]
            row = lmis[(name, g)] = f.result()
            if progress:
                progress(f"{name}: {g}: LMI certificates done")
            K = row["lmi"]["K"]
            where.append((name, g, "runs", None))
            futures.append(pool.submit(Task(_nominal_runs, (name, K))))
            if with_corners:
                cs = corner_set(row["lmi"]["certified_box"])
                for e in ENGINES:
                    for i in range(0, len(cs), CORNER_CHUNK):  # small tasks: the two workers finish together
                        where.append((name, g, "corners", e))
                        futures.append(pool.submit(Task(_corner_runs, (name, K, cs[i:i + CORNER_CHUNK], e))))
        results = [f.result() for f in futures]
    lmis = [lmis[p] for p in pairs]
    corner_rows = {p: [] for p in pairs}
    for (name, g, kind, e), res in zip(where, results):
        if kind == "runs":
            lmis[pairs.index((name, g))]["runs"] = res
        else:
            corner_rows[(name, g)].extend(res)
    for name in scenarios:
        sc = load_scenario(name)
        gains = {}
        for g in GAINS:
            row = lmis[pairs.index((name, g))]
            if with_corners:
                cs = corner_set(row["lmi"]["certified_box"])
                # the rows in the order of the serial loop: every robot on every engine
                by = {(r["label"], r["engine"]): r for r in corner_rows[(name, g)]}
                rows = [by[(c.label, e)] for c in cs for e in ENGINES]
                row["corner_runs"] = {
                    "n_robots": len(cs),
                    "inside": {e: _summary([r for r in rows if r["inside"] and r["engine"] == e]) for e in ENGINES},
                    "outside": {e: _summary([r for r in rows if not r["inside"] and r["engine"] == e]) for e in ENGINES},
                    "outside_rows": [{"label": r["label"], "engine": r["engine"], "holds": r["metrics"]["holds"],
                                      "diverged": r["metrics"]["diverged"],
                                      "max_wheel_error_rad": r["metrics"]["max_wheel_error_rad"],
                                      "max_dist_m": r["metrics"]["max_dist_m"]} for r in rows if not r["inside"]],
                }
            gains[g] = {k: row[k] for k in ("lmi", "lmi_wall_time_s", "initial_feedback_v", "runs", "corner_runs")
                        if k in row}
        out["scenarios"][name] = {"gains": gains, "paper": {"gamma": sc.paper.gamma},
                                  "F_abscissa": float(np.max(np.linalg.eigvals(np.asarray(sc.design.F)).real))}
    data = add_corner_sampling(jsonable(out))
    return CertificatesStudy(data["options"], data["scenarios"], time.perf_counter() - t0)
