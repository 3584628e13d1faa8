"""What made a result is recorded with it: ``metrics.json``, the MCAP's metadata (read with the ``mcap`` package's
reader) and the Rerun recording's properties (read with Rerun's reader) hold the versions of python, numpy, scipy,
mujoco and numba, as the distributions' own metadata give them, and the git revision of the tree."""

from __future__ import annotations

import json
import platform
import re
import subprocess
from importlib import metadata
from pathlib import Path

import pytest
import rerun as rr
from mcap.reader import make_reader

from wmr_mj.cli import main
from wmr_mj.provenance import PACKAGES, provenance

REPO = Path(__file__).resolve().parents[2]
NUMERIC = ("numpy", "scipy", "mujoco", "numba")


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("prov") / "run"
    assert main(["run", "paper_circle", "--out", str(d), "--json", "--no-figures",
                 "--set", "simulation.duration_s=0.5"]) == 0
    return d


def _git(*args: str) -> str:
    """Output of ``git -C <tree> args``: the tests run from a git checkout (a clone), where the revision is known."""
    r = subprocess.run(["git", "-C", str(REPO), *args], capture_output=True, text=True, timeout=30)
    assert r.returncode == 0, f"git {' '.join(args)} failed in {REPO} (the tests run from a git checkout): {r.stderr}"
    return r.stdout


def _expected_git() -> str:
    rev = _git("rev-parse", "HEAD").strip()
    assert re.fullmatch(r"[0-9a-f]{40}", rev), rev
    return rev


def test_provenance_names_every_numeric_package_and_the_revision():
    p = provenance()
    assert p["versions"]["python"] == platform.python_version()
    for name in NUMERIC:
        assert name in PACKAGES and p["versions"][name] == metadata.version(name), name
    assert p["git"]["revision"] == _expected_git()
    dirty = "true" if _git("status", "--porcelain", "--untracked-files=no").strip() else "false"
    assert p["git"]["dirty"] == dirty


def test_metrics_json_states_its_versions_and_revision(run_dir):
    prov = json.loads((run_dir / "metrics.json").read_text())["provenance"]
    for name in NUMERIC:
        assert prov["versions"][name] == metadata.version(name), name
    assert prov["versions"]["python"] == platform.python_version()
    assert prov["git"]["revision"] == _expected_git()


def test_recordings_state_their_versions_and_revision(run_dir):
    d = run_dir
    with open(d / "run.mcap", "rb") as f:
        md = {m.name: dict(m.metadata) for m in make_reader(f).iter_metadata()}
    for name in NUMERIC:
        assert md["wmr_mj.versions"][name] == metadata.version(name), name
    assert md["wmr_mj.git"]["revision"] == _expected_git()
    props = {}
    for c in rr.chunk.RrdReader(d / "run.rrd").stream():
        if c.entity_path in ("/__properties/wmr_mj_versions", "/__properties/wmr_mj_git"):
            rb = c.to_record_batch()
            props[c.entity_path.rsplit("/", 1)[1]] = {k: rb.column(k).to_pylist()[0] for k in rb.schema.names
                                                      if not k.startswith("rerun.")}
    # each field of a property is a list of one value
    versions = {k.rsplit(":", 1)[-1]: v for k, v in props["wmr_mj_versions"].items()}
    for name in NUMERIC:
        assert versions[name] == [metadata.version(name)], name
    assert {k.rsplit(":", 1)[-1]: v for k, v in props["wmr_mj_git"].items()}["revision"] == [_expected_git()]
