"""How far results move between two environments (e.g. the lock and the newest versions pyproject.toml allows).

Runs the same scenarios with each environment's Python (``python -m wmr_mj.cli run ... --json``, this tree on the
path) and writes a table of the relative differences of their metrics, with each environment's versions::

    python benchmarks/version_drift.py --env locked=/tmp/venv-lock/bin/python --env newest=/tmp/venv-new/bin/python \
        --out docs/version-drift.md

Both environments need wmr-mj's dependencies installed (``pip install --require-hashes -r .ci/lock.txt`` for the
locked one; ``pip install .`` for the newest).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
#: (scenario, engine): the paper's two paths on both engines, and plants whose contacts differ most.
RUNS = [("paper_circle", "analytic"), ("paper_circle", "mujoco"), ("paper_ellipse", "analytic"),
        ("paper_ellipse", "mujoco"), ("circle_dcmotor", "mujoco"), ("ellipse_slippery", "mujoco"),
        ("circle_rough", "mujoco")]
METRICS = ("max_dist_m", "rms_dist_m", "max_abs_voltage_v", "max_abs_wheel_rate_rad_s")
_VERSIONS = ("import json, platform; from importlib import metadata as m; print(json.dumps({'python': "
             "platform.python_version(), **{p: m.version(p) for p in ('numpy', 'scipy', 'mujoco', 'numba')}}))")


def _run(python: str, scenario: str, engine: str, out: Path) -> dict:
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    r = subprocess.run([python, "-m", "wmr_mj.cli", "run", scenario, "--engine", engine, "--json", "--no-figures",
                        "--no-mcap", "--no-rrd", "--out", str(out)], capture_output=True, text=True, env=env,
                       cwd=REPO, check=True)
    return json.loads(r.stdout)["metrics"]


def _versions(python: str) -> dict:
    return json.loads(subprocess.run([python, "-c", _VERSIONS], capture_output=True, text=True, check=True).stdout)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", action="append", required=True, metavar="NAME=PYTHON",
                    help="an environment's name and its Python interpreter (twice: the first is the reference)")
    ap.add_argument("--out", type=Path, help="write the Markdown table here (default: print it)")
    args = ap.parse_args(argv)
    envs = [tuple(e.split("=", 1)) for e in args.env]
    if len(envs) != 2 or any(len(e) != 2 for e in envs):
        ap.error("--env NAME=PYTHON: give exactly two")
    (name_a, py_a), (name_b, py_b) = envs
    lines = [f"# Drift between two environments: {name_a} and {name_b}", "",
             f"Made by `python benchmarks/version_drift.py --env {name_a}=... --env {name_b}=...`. Each cell is "
             f"|{name_b} - {name_a}| / |{name_a}| of one metric of one run (the whole scenario, as shipped).", ""]
    for name, py in envs:
        lines.append(f"- {name}: " + ", ".join(f"{k} {v}" for k, v in _versions(py).items()))
    lines += ["", "| scenario | engine | " + " | ".join(f"`{m}`" for m in METRICS) + " |",
              "|---|---|" + "---|" * len(METRICS)]
    with tempfile.TemporaryDirectory() as tmp:
        for scenario, engine in RUNS:
            a = _run(py_a, scenario, engine, Path(tmp) / f"a-{scenario}-{engine}")
            b = _run(py_b, scenario, engine, Path(tmp) / f"b-{scenario}-{engine}")
            cells = [f"{abs(b[m] - a[m]) / abs(a[m]):.1e}" if a[m] else "0" for m in METRICS]
            lines.append(f"| {scenario} | {engine} | " + " | ".join(cells) + " |")
            print(lines[-1], file=sys.stderr)
    text = "\n".join(lines) + "\n"
    if args.out:
        args.out.write_text(text, encoding="utf-8")
    else:
        print(text, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
