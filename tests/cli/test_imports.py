"""A command imports only what it uses: the heavy libraries a fresh process of each command loads.

Each command runs in a fresh process (``python -m wmr_mj.cli ...``) that reports, at exit, which of the
heavy libraries are in ``sys.modules``. Not a timing test: it asserts which modules were loaded.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
HEAVY = ("scipy", "scipy.integrate", "scipy.linalg", "mujoco", "rerun", "foxglove", "mcap", "pyarrow", "pandas",
         "matplotlib")
#: Modules the probe reports: the heavy libraries and the testbed's heavy layers.
TRACKED = HEAVY + ("wmr_mj.engines.setup", "wmr_mj.league.runner", "dask", "numba")

PROBE = """
import atexit, json, sys
out = sys.argv.pop(1)
atexit.register(lambda: json.dump(sorted(m for m in %r if m in sys.modules), open(out, "w")))
from wmr_mj.cli import main
sys.exit(main(sys.argv[1:]))
""" % (TRACKED,)


def _loaded(tmp_path, *args) -> set[str]:
    out = tmp_path / "modules.json"
    r = subprocess.run([sys.executable, "-c", PROBE, str(out), *args], cwd=tmp_path, capture_output=True, text=True,
                       env=dict(os.environ), timeout=300)
    assert r.returncode == 0, r.stderr
    return set(json.loads(out.read_text()))


SHORT = '[simulation]\nduration_s = 0.2\n[design]\nn_points = 10\n'


@pytest.mark.parametrize("args, never", [
    (["--help"], TRACKED),
    (["schema"], HEAVY),
    (["control-rate", "--help"], HEAVY),
    (["run", "SHORT", "--no-mcap", "--no-rrd", "--no-figures", "--out", "r"], ("mujoco", "rerun", "foxglove", "mcap", "pandas",
                                                               "matplotlib")),
])
@pytest.mark.slow
def test_commands_load_only_what_they_use(tmp_path, args, never):
    (tmp_path / "short.toml").write_text(SHORT)
    args = [str(tmp_path / "short.toml") if a == "SHORT" else a for a in args]
    loaded = _loaded(tmp_path, *args)
    assert not loaded & set(never), f"wmr-mj {' '.join(args)} loaded {sorted(loaded & set(never))}"


@pytest.mark.slow
def test_inspect_loads_no_numerics_it_does_not_use(tmp_path):
    (tmp_path / "short.toml").write_text(SHORT)
    from wmr_mj.cli import main

    assert main(["run", str(tmp_path / "short.toml"), "--no-rrd", "--out", str(tmp_path / "r"), "--json"]) == 0
    loaded = _loaded(tmp_path, "inspect", str(tmp_path / "r" / "run.mcap"))
    assert not loaded & {"scipy", "mujoco", "rerun"}, sorted(loaded)


@pytest.mark.slow
def test_an_analytic_run_with_recordings_compiles_the_mujoco_model_to_draw_the_robot(tmp_path):
    """The recordings draw the robot from the compiled MJCF model, also for a run on the analytic engine.

    ``wmr_mj.recording.writer`` calls :func:`wmr_mj.plant.geometry.robot_geometry`, which compiles the
    scenario's MuJoCo model for the shapes (``run.rrd`` says so in ``world/robot_geometry``, read back with
    Rerun's reader); a run without recordings loads no MuJoCo (the parametrized test above). A crash of the
    run fails here (``_loaded`` asserts exit code 0).
    """
    import rerun as rr

    (tmp_path / "short.toml").write_text(SHORT)
    loaded = _loaded(tmp_path, "run", str(tmp_path / "short.toml"), "--engine", "analytic", "--out", "r")
    assert "mujoco" in loaded, sorted(loaded)
    assert (tmp_path / "r" / "run.mcap").is_file()
    [text] = [c.to_record_batch().column("TextDocument:text").to_pylist()
              for c in rr.chunk.RrdReader(tmp_path / "r" / "run.rrd").stream()
              if c.entity_path == "/world/robot_geometry"]
    assert text == [["robot shapes from: mjcf"]]
