"""Fingerprints of the default runs: SHA-256 of every array of their time series, bit for bit.

Used by ``tests/engines/test_default_runs_unchanged.py`` to show that options which are off by default (the plant
stressors, the fast paths) leave every default result exactly as it was. The reference fingerprints in
``tests/data/default_runs_sha256.json`` are written by ``python tests/default_runs.py --write`` in the locked
environment (``.ci/lock.txt``); they hold for the machine, numpy and MuJoCo build that wrote them
(``environment``), and the test fails with a message naming the difference anywhere else.
"""

from __future__ import annotations

import hashlib
import json
import platform
import sys
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
DATA = HERE / "data" / "default_runs_sha256.json"

#: (label, scenario, overrides, engine): every shipped scenario on both engines, full length, and a few
#: existing [mujoco] options (swivel castor, encoder model, current limit, supply) on a short circle.
RUNS = [(f"{s}-{e}", s, {}, e) for s in ("paper_circle", "paper_ellipse", "lemniscate", "line")
        for e in ("analytic", "mujoco")] + [
    ("paper_circle-options-mujoco", "paper_circle",
     {"simulation": {"duration_s": 5.0}, "controller": {"supply_voltage_v": 40.0},
      "mujoco": {"castor": "swivel", "encoder_counts_per_rev": 4096, "encoder_rate_noise_rad_s": 0.01,
                 "current_limit_a": 5.0}}, "mujoco"),
    ("paper_circle-printed-analytic", "paper_circle",
     {"simulation": {"duration_s": 5.0}, "model": {"variant": "paper_as_printed"}}, "analytic"),
]


def environment() -> dict:
    import mujoco

    return {"machine": platform.machine(), "python": platform.python_version(), "numpy": np.__version__,
            "mujoco": mujoco.__version__}


def _digest(a) -> str:
    a = np.ascontiguousarray(np.asarray(a, dtype=float))
    return hashlib.sha256(a.tobytes() + str(a.shape).encode()).hexdigest()


def fingerprint(ts) -> dict:
    """SHA-256 of every array of a time series (info arrays included; the model XML by its text)."""
    out = {}
    for name in ("t", "ref_pose", "pose", "q2_ref", "q2", "q2dot_ref", "q2dot", "voltage", "voltage_ff", "voltage_fb"):
        out[name] = _digest(getattr(ts, name))
    for k, v in sorted(ts.info.items()):
        if isinstance(v, np.ndarray):
            out[f"info.{k}"] = _digest(v)
        elif k == "mjcf_xml":
            out[f"info.{k}"] = hashlib.sha256(v.encode()).hexdigest()
    out["completed"] = bool(ts.completed)
    return out


def run_one(scenario: str, overrides: dict, engine: str):
    from wmr_mj.engines import get_engine
    from wmr_mj.engines.setup import build_closed_loop
    from wmr_mj.scenario import load_scenario

    sc = load_scenario(scenario)
    if overrides:
        sc = sc.with_overrides(**overrides)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        setup = build_closed_loop(sc, emit_warnings=False)
    return get_engine(engine).run(setup)


def all_fingerprints() -> dict:
    return {label: fingerprint(run_one(s, o, e)) for label, s, o, e in RUNS}


if __name__ == "__main__":
    if "--write" not in sys.argv:
        print(json.dumps(all_fingerprints(), indent=1))
        sys.exit(0)
    import subprocess

    rev = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, cwd=HERE).stdout.strip()
    DATA.write_text(json.dumps({"commit": rev, "environment": environment(), "runs": all_fingerprints()},
                               indent=1, sort_keys=True) + "\n", encoding="utf-8")
    print(f"wrote {DATA}")
