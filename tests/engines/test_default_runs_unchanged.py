"""Every default run is bit for bit what it was when its fingerprint was recorded.

The fingerprints (SHA-256 of every array of each run's time series, ``tests/default_runs.py``) hold for the
machine, numpy and MuJoCo that wrote them: the locked environment (``.ci/lock.txt``), which the README's test
command installs and CI runs. In another environment the comparison fails with one message naming what differs
(floating-point results depend on the numpy and MuJoCo builds), instead of comparing digests that cannot match.
"""

from __future__ import annotations

import json

import pytest

import locked
from default_runs import DATA, RUNS, environment, fingerprint, run_one

REF = json.loads(DATA.read_text(encoding="utf-8"))


def test_the_fingerprints_are_those_of_the_locked_environment():
    pins = locked.locked_versions()
    assert REF["environment"]["mujoco"] == pins["mujoco"] and REF["environment"]["numpy"] == pins["numpy"]


@pytest.mark.slow
@pytest.mark.parametrize("label,scenario,overrides,engine", RUNS, ids=[r[0] for r in RUNS])
def test_default_run_is_bit_for_bit_unchanged(label, scenario, overrides, engine):
    here = environment()
    differs = {k: (here.get(k), v) for k, v in REF["environment"].items() if k != "python" and here.get(k) != v}
    assert not differs, ("fingerprints hold for the locked environment; here "
                         + ", ".join(f"{k} {h} (recorded: {v})" for k, (h, v) in differs.items()))
    now = fingerprint(run_one(scenario, overrides, engine))
    then = REF["runs"][label]
    changed = [k for k in then if now.get(k) != then[k]]
    assert not changed, f"{label}: arrays changed since {REF['commit'][:10]}: {changed}"
