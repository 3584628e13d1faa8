"""``docs/certificates.md``: the paper's SQS gain against LMI gains, certificates beside physics.

``python -m wmr_mj.checks.certificates_report --out docs/certificates.md --force`` regenerates it;
``--check`` regenerates it in memory and compares with the file (numbers to 1 % relative, timings
excluded), exit code 1 if they differ. For each of the paper's scenarios and each gain (``sqs``,
``lmi_min_gain`` at the SQS gain's decay rate, ``lmi_max_decay`` under the default peak-voltage bound)
it computes the LMI figures (:func:`wmr_mj.design.lmi_report.lmi_report`: decay rate, certified box,
certified control period, each with its independent check) and runs on both engines: the nominal
robot, the nominal robot on a 48 V supply, and the corner runs of the certified box
(:mod:`wmr_mj.checks.certified_runs`). Every verdict in the document is computed from these numbers.
"""

from __future__ import annotations

import argparse
import itertools
import json
import re
import sys
import time
from pathlib import Path

import numpy as np

from wmr_mj.checks.certified_runs import HOLD_WHEEL_ERROR_RAD, OUTSIDE_FACTOR, corner_set, gain_setup, run_corner
from wmr_mj.checks.certificates_render import render
from wmr_mj.design import design_for
from wmr_mj.design.lmi_design import LMIOptions, design_models
from wmr_mj.design.lmi_report import lmi_report
from wmr_mj.output import jsonable
from wmr_mj.scenario import load_scenario

__all__ = ["compute", "main", "SCENARIOS", "GAINS", "same_document"]

SCENARIOS = ("paper_circle", "paper_ellipse")
GAINS = ("sqs", "lmi_min_gain", "lmi_max_decay")
ENGINES = ("analytic", "mujoco")
SUPPLY_V = 48.0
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


def add_corner_sampling(data: dict) -> dict:
    """Add :func:`corner_sampling` to every gain of ``data`` that lacks it."""
    for name, sc in data["scenarios"].items():
        for g in sc["gains"].values():
            if "corner_sampling" not in g:
                g["corner_sampling"] = jsonable(corner_sampling(name, g["lmi"]["K"],
                                                                g["lmi"]["certified_box"]["joint"]["box"]))
    return data


def compute(quiet: bool = True, scenarios=SCENARIOS, with_corners: bool = True) -> dict:
    """Every number of the document (JSON-able)."""
    opts = LMIOptions()
    out = {"options": {"peak_feedback_v": opts.peak_feedback_v, "initial_error_rad": opts.initial_error_rad,
                       "initial_rate_error_rad_s": opts.initial_rate_error_rad_s, "supply_v": SUPPLY_V,
                       "hold_wheel_error_rad": HOLD_WHEEL_ERROR_RAD, "outside_factor": OUTSIDE_FACTOR,
                       "box_run_s": BOX_RUN_S},
           "scenarios": {}}
    for name in scenarios:
        sc = load_scenario(name)
        rep = design_for(sc)
        models = design_models(sc)
        x0 = opts.initial_errors()
        gains = {}
        for g in GAINS:
            _say(f"{name}: {g}: LMI certificates", quiet)
            t = time.perf_counter()
            lr = lmi_report(sc, rep, g, opts, certify_box=True, control_period=True, models=models)
            js = jsonable(lr.as_json())
            K = np.asarray(lr.K)
            row = {"lmi": js, "lmi_wall_time_s": time.perf_counter() - t,
                   "initial_feedback_v": float(np.max(np.abs(x0 @ K.T)))}
            runs = {}
            for label, scen in (("nominal", sc), ("supply_48v", sc.with_overrides(controller={"supply_voltage_v": SUPPLY_V}))):
                setup = gain_setup(scen, K)
                base = corner_set({"joint": {"box": {}, "at_cap": True}, "per_parameter": {}})[0]
                runs[label] = {e: run_corner(setup, base, e)["metrics"] for e in ENGINES}
            row["runs"] = runs
            if with_corners:
                setup = gain_setup(sc, K, BOX_RUN_S)
                cs = corner_set(js["certified_box"])
                _say(f"{name}: {g}: {len(cs)} box runs on {', '.join(ENGINES)}", quiet)
                rows = [run_corner(setup, c, e) for c in cs for e in ENGINES]
                row["corner_runs"] = {
                    "n_robots": len(cs),
                    "inside": {e: _summary([r for r in rows if r["inside"] and r["engine"] == e]) for e in ENGINES},
                    "outside": {e: _summary([r for r in rows if not r["inside"] and r["engine"] == e]) for e in ENGINES},
                    "outside_rows": [{"label": r["label"], "engine": r["engine"], "holds": r["metrics"]["holds"],
                                      "diverged": r["metrics"]["diverged"],
                                      "max_wheel_error_rad": r["metrics"]["max_wheel_error_rad"],
                                      "max_dist_m": r["metrics"]["max_dist_m"]} for r in rows if not r["inside"]],
                }
            gains[g] = row
        out["scenarios"][name] = {"gains": gains, "paper": {"gamma": sc.paper.gamma},
                                  "F_abscissa": float(np.max(np.linalg.eigvals(np.asarray(sc.design.F)).real))}
    return add_corner_sampling(jsonable(out))


_NUM = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")
_TIMES = re.compile(r"<!-- times -->.*?<!-- /times -->", re.S)


def same_document(a: str, b: str, rel: float = 1e-2) -> tuple[bool, str]:
    """Equal up to numbers within ``rel`` and the timings section; ``(equal, first difference)``."""
    a, b = _TIMES.sub("", a), _TIMES.sub("", b)
    la, lb = a.splitlines(), b.splitlines()
    if len(la) != len(lb):
        return False, f"{len(la)} lines against {len(lb)}"
    for i, (x, y) in enumerate(zip(la, lb)):
        if _NUM.sub("#", x) != _NUM.sub("#", y):
            return False, f"line {i + 1}: {x!r} != {y!r}"
        for u, v in zip(_NUM.findall(x), _NUM.findall(y)):
            fu, fv = float(u), float(v)
            if abs(fu - fv) > rel * max(abs(fu), abs(fv)) + 1e-12:
                return False, f"line {i + 1}: {u} != {v}: {x!r}"
    return True, ""


def main(argv=None) -> int:
    from wmr_mj.errors import ConfigError

    ap = argparse.ArgumentParser(prog="python -m wmr_mj.checks.certificates_report",
                                 description="Regenerate docs/certificates.md (LMI certificates against physics).")
    ap.add_argument("--out", default="docs/certificates.md", help="the Markdown file (default docs/certificates.md)")
    ap.add_argument("--check", action="store_true", help="compare a fresh document with --out; exit 1 if different")
    ap.add_argument("--force", action="store_true", help="overwrite --out")
    ap.add_argument("--save-json", metavar="FILE", help="also write every computed number to FILE (JSON)")
    ap.add_argument("--from-json", metavar="FILE", help="render the numbers a --save-json run saved (no runs)")
    a = ap.parse_args(argv)
    out = Path(a.out)
    try:
        if a.check and not out.exists():
            raise ConfigError(f"--out: {out} does not exist; nothing to check")
        if not a.check and out.exists() and not a.force:
            raise ConfigError(f"--out: {out} exists; use --force to overwrite it")
        quiet = not sys.stderr.isatty()
        t0 = time.perf_counter()
        if a.from_json:
            f = Path(a.from_json)
            if not f.is_file():
                raise ConfigError(f"--from-json: {f} is not a file")
            data = add_corner_sampling(json.loads(f.read_text(encoding="utf-8")))
            wall = data.get("wall_time_s", 0.0)
        else:
            data = compute(quiet=quiet)
            wall = time.perf_counter() - t0
            data["wall_time_s"] = wall
        text = render(data, wall)
        if a.save_json:
            from wmr_mj.output import write_json_atomic

            write_json_atomic(Path(a.save_json), data)
    except ConfigError as e:
        print(f"wmr-mj: error: {e}", file=sys.stderr)
        return 2
    if a.check:
        ok, why = same_document(out.read_text(encoding="utf-8"), text)
        print(f"{out}: {'up to date' if ok else 'differs: ' + why}")
        return 0 if ok else 1
    tmp = out.with_name(out.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(out)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
