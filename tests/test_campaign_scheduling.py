"""How a campaign's work is cut into tasks and how a worker process is set up for it.

Batches shrink towards the end of a MuJoCo campaign so that the workers finish together; the embedded
cluster runs without the statistical profiler; a worker started by a Dask nanny (``MALLOC_TRIM_THRESHOLD_``
in its environment) reuses freed arrays instead of faulting fresh pages in for each; the summary kept
during a sweep counts what the results file holds.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from wmr_mj.campaign.executor import _guided, estimate_item_s, make_batches
from wmr_mj.campaign.spec import load_campaign
from wmr_mj.campaign.store import read_results
from wmr_mj.campaign.worker import Item

REPO = Path(__file__).resolve().parents[1]

CAMPAIGN = """
base = "paper_circle"
[set]
"simulation.duration_s" = {duration}
[campaign]
samples = {samples}
seed = 3
engines = {engines}
batch_s = {batch_s}
[factors."simulation.initial_offset_y_m"]
uniform = [-0.01, 0.01]
"""


def _campaign(tmp_path, samples=32, duration=50.0, engines='["mujoco"]', batch_s=2.0):
    p = tmp_path / "c.toml"
    p.write_text(CAMPAIGN.format(samples=samples, duration=duration, engines=engines, batch_s=batch_s))
    return load_campaign(p)


def test_guided_batches_shrink_to_single_items_and_cover_every_item_once_in_order():
    sizes = [len(b) for b in _guided(list(range(32)), 3, 2)]
    assert sizes == [3, 3, 3, 3, 3, 3, 3, 3, 2, 2, 1, 1, 1, 1]
    batches = _guided(list(range(1000)), 40, 2)
    assert [x for b in batches for x in b] == list(range(1000))
    sizes = [len(b) for b in batches]
    assert sizes[0] == 40 and sizes.count(40) >= 20 and sizes[-4:] == [1, 1, 1, 1]
    assert all(a >= b for a, b in zip(sizes, sizes[1:]))  # never grows again


def test_mujoco_batches_hold_batch_s_of_work_and_end_in_single_samples(tmp_path):
    camp = _campaign(tmp_path)
    items = [Item(i, "mujoco", camp.points[i]) for i in range(camp.samples)]
    est = estimate_item_s(camp, items[0])  # 100,000 physics steps at 1.2e5 steps/s
    assert est == pytest.approx(100_000 / 1.2e5)
    batches = make_batches(camp, items, 2)
    assert [it.sample_id for b in batches for it in b] == list(range(32))
    assert len(batches[0]) == 3 and len(batches[0]) * est >= camp.batch_s  # ceil(2 s / 0.83 s)
    # the last tasks are one sample each: a worker waits at most about one sample for the other
    assert [len(b) for b in batches[-4:]] == [1, 1, 1, 1]


def test_analytic_batches_stay_whole_for_vectorising(tmp_path):
    camp = _campaign(tmp_path, samples=200, duration=10.0, engines='["analytic"]', batch_s=0.5)
    items = [Item(i, "analytic", camp.points[i]) for i in range(camp.samples)]
    sizes = [len(b) for b in make_batches(camp, items, 2)]
    # 64 at least (ceil(0.5 s / 0.02 s) = 25 would be fewer than vectorising wants), no shrinking tail
    assert sizes == [64, 64, 64, 8]


_FAULTS = r"""
import resource, sys
import numpy as np
sys.path.insert(0, {repo!r})
if {fix}:
    from wmr_mj.campaign.worker import reuse_freed_memory
    print("set", reuse_freed_memory())
def faults():
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(3):
    np.ones(1_000_000).sum()  # warm
f0 = faults()
for _ in range(50):
    np.ones(1_000_000).sum()  # 8 MB allocated, written and freed
print("faults", faults() - f0)
"""


def _faults(env_trim: bool, fix: bool) -> tuple[str, int]:
    env = {k: v for k, v in os.environ.items() if k != "MALLOC_TRIM_THRESHOLD_"}
    if env_trim:
        env["MALLOC_TRIM_THRESHOLD_"] = "65536"  # what a Dask nanny sets for its worker
    out = subprocess.run([sys.executable, "-c", _FAULTS.format(repo=str(REPO), fix=fix)], env=env,
                         capture_output=True, text=True, check=True).stdout.split("\n")
    setting = next((line.split()[1] for line in out if line.startswith("set")), "")
    return setting, int(next(line.split()[1] for line in out if line.startswith("faults")))


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc malloc")
def test_a_nanny_started_worker_reuses_freed_arrays_after_reuse_freed_memory():
    _, nanny = _faults(env_trim=True, fix=False)
    setting, fixed = _faults(env_trim=True, fix=True)
    setting_plain, plain = _faults(env_trim=False, fix=True)
    # under the nanny's setting each 8 MB array is a fresh mmap whose pages fault in again (46,600 faults for
    # the 50 arrays here); with glibc's own thresholds the freed array is reused (0)
    assert nanny > 20_000
    assert setting == "True" and fixed < nanny / 20
    # without the variable the process is left alone (glibc's dynamic thresholds already reuse the arrays)
    assert setting_plain == "False" and plain < nanny / 20


def test_the_embedded_cluster_runs_without_the_profiler_and_restores_dask_config():
    pytest.importorskip("distributed")
    import dask

    from wmr_mj.campaign.executor import DaskRunner

    before = dask.config.get("distributed.worker.profile.enabled")
    with DaskRunner(None, 1) as runner:
        enabled = runner.client.run(lambda: __import__("dask").config.get("distributed.worker.profile.enabled"))
        assert list(enabled.values()) == [False]
        assert runner.info["compiled_loop_on_workers"] in (True, False)
    assert dask.config.get("distributed.worker.profile.enabled") == before


def test_the_summary_kept_during_a_sweep_counts_the_results_file(tmp_path):
    from wmr_mj.campaign.sweep import Tally, run_sweep

    camp = _campaign(tmp_path, samples=5, duration=1.0, engines='["analytic", "mujoco"]', batch_s=0.05)
    summary, interrupted = run_sweep(camp, tmp_path / "out", 0, None, False, False)
    assert not interrupted
    t = read_results(tmp_path / "out", columns=["status", "robot_steps"]).to_pylist()
    assert summary["rows"] == len(t) == 10
    assert summary["ok"] == sum(r["status"] == "ok" for r in t)
    assert summary["robot_steps"] == sum(r["robot_steps"] for r in t) == summary["robot_steps_this_run"]
    assert summary["robot_steps"] == 5 * (2000 + 2000)  # 1 s at 2 kHz, one physics step per tick, both engines
    tally = Tally(tmp_path / "out", camp)
    assert (tally.rows, tally.steps, tally.status["ok"], len(tally.ids)) == (10, 20000, summary["ok"], 5)
    tally.add([{"sample_id": 99, "status": "error", "robot_steps": 0}])
    assert (tally.rows, tally.status["error"], len(tally.ids)) == (11, summary["error"] + 1, 6)
