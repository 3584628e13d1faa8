"""The memory of a run (issue 8.7): what is shared instead of copied, and what is computed in blocks is bit for
bit what the whole-run computation gives.

The peak RSS itself is measured by ``benchmarks/recording_memory.py`` (docs/recordings.md, section Cost), not
here: no test depends on the machine's allocator.
"""

from __future__ import annotations

import importlib.util
import pickle
from pathlib import Path

import numpy as np
import pytest

import wmr_mj.engines.analytic as analytic
import wmr_mj.model.references as references
from wmr_mj.api.series import Series
from docs.build.sections import UNCHECKED_BEGIN, UNCHECKED_END, checked_text, read_section
from wmr_mj.engines.analytic import AnalyticEngine, integrate_pose
from wmr_mj.engines.memory import release_freed_memory

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def circle_run(circle_setup):
    return AnalyticEngine().run(circle_setup)


def test_the_reference_pose_and_twist_are_made_once_and_shared(circle_setup, circle_run):
    tk = circle_setup.ticks
    assert tk.pose is tk.pose and tk.twist is tk.twist
    assert not tk.pose.flags.writeable and not tk.twist.flags.writeable
    np.testing.assert_array_equal(tk.pose, np.column_stack([tk.x, tk.y, tk.phi]))
    np.testing.assert_array_equal(tk.twist, np.column_stack([tk.v, tk.phidot]))
    # the controller's context and the engine's time series read the same memory, no copies
    assert np.shares_memory(circle_setup.context.ref_pose, tk.pose)
    assert np.shares_memory(circle_setup.context.ref_twist, tk.twist)
    assert np.shares_memory(circle_run.ref_pose, tk.pose) and np.shares_memory(circle_run.t, tk.t)


def test_the_sqs_law_reads_the_setups_block_without_a_copy(circle_setup):
    law = circle_setup.controller.tracking
    tk = circle_setup.ticks
    assert law._rows.shape == (len(tk.t), 6)
    assert np.shares_memory(law._rows, tk.q2) and np.shares_memory(law._rows, tk.q2dot)
    assert np.shares_memory(law._rows, circle_setup.context.v_ff)
    np.testing.assert_array_equal(law._rows, np.hstack([tk.q2, tk.q2dot, circle_setup.context.v_ff]))
    # a law given separate arrays copies them into its own rows, with the same results
    from controllers import TrackingController

    own = TrackingController(law.K, tk.q2.copy(), tk.q2dot.copy(), law.v_ff.copy(), law.supply_voltage_v)
    assert not np.shares_memory(own._rows, tk.q2)
    k, meas = 12345, (0.1, -0.2, 1.5, 2.5)
    assert own.voltage(k, *meas) == law.voltage(k, *meas)
    # and it still pickles (campaign workers), reading its rows after the trip
    back = pickle.loads(pickle.dumps(law))
    assert back.voltage(k, *meas) == law.voltage(k, *meas)


def test_sampling_in_blocks_changes_no_bit(circle_setup, monkeypatch):
    ref = circle_setup.reference
    t = circle_setup.ticks.t[:5000]
    whole = ref.sample(t)
    monkeypatch.setattr(references, "SAMPLE_BLOCK", 777)  # 7 blocks, the last one short
    blocks = ref.sample(t)
    for name in ("t", "x", "y", "phi", "phidot", "v", "q2", "q2dot", "q2ddot"):
        assert np.array_equal(getattr(whole, name), getattr(blocks, name)), name


def test_pose_integration_in_blocks_changes_no_bit(circle_setup, circle_run, monkeypatch):
    ts = circle_run
    n = 4000
    q2, q2dot, v = ts.q2[:n], ts.q2dot[:n], ts.voltage[:n]
    Minv = np.linalg.inv(circle_setup.model.M_R)
    acc_a = (v[:-1] - circle_setup.model.C_R(q2dot[:-1])) @ Minv.T
    acc_b = (v[:-1] - circle_setup.model.C_R(q2dot[1:])) @ Minv.T
    whole = integrate_pose(circle_setup, q2, q2dot, acc_a, acc_b)
    np.testing.assert_array_equal(whole, ts.pose[:n])  # as the engine's run (one block of 65536 for 4000 rows)
    for block in (1, 999, 3999, 4000):
        monkeypatch.setattr(analytic, "_POSE_BLOCK", block)
        assert np.array_equal(integrate_pose(circle_setup, q2, q2dot, acc_a, acc_b), whole), block


def test_the_series_errors_are_made_when_first_read(circle_run):
    s = Series.from_timeseries(circle_run)
    assert "dist_m" in s and "dist_m" not in s._cols._ready
    assert list(s.columns)[:11] == ["t_s", "x_m", "y_m", "phi_rad", "x_ref_m", "y_ref_m", "phi_ref_rad", "ex_m",
                                    "ey_m", "dist_m", "heading_error_rad"]
    np.testing.assert_array_equal(s["dist_m"], np.hypot(circle_run.pose[:, 0] - circle_run.ref_pose[:, 0],
                                                        circle_run.pose[:, 1] - circle_run.ref_pose[:, 1]))
    assert s["dist_m"] is s.dist_m  # made once
    np.testing.assert_array_equal(s.heading_error_rad, circle_run.heading_error_rad)
    with pytest.raises(KeyError):
        s["no_such_column"]
    assert s.take(slice(0, 3))["ex_m"].tolist() == circle_run.ex_m[:3].tolist()


def test_release_freed_memory_trims_on_glibc():
    import platform

    done = release_freed_memory(collect=True)
    assert isinstance(done, bool)
    if platform.system() == "Linux" and platform.libc_ver()[0] == "glibc":
        assert done


def _benchmark():
    spec = importlib.util.spec_from_file_location("recording_memory", REPO / "benchmarks" / "recording_memory.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _row(duration_s: float, peak: float) -> dict:
    return {"duration_s": duration_s, "log_rate_hz": 1000.0, "engine": "analytic", "peak_rss_mb": peak,
            "peak_rss_without_recordings_mb": peak - 100, "recordings_add_mb": 100.0,
            "rss_before_recordings_mb": peak - 150, "recording_phase_adds_mb": 150.0, "mcap_mb": 1.0, "rrd_mb": 1.0,
            "logged_rows": int(duration_s * 1000) + 1}


@pytest.mark.parametrize("peak, verdict", [(399.0, "under"), (401.0, "over")])
def test_memory_section_verdict_is_computed_from_the_numbers(peak, verdict):
    bm = _benchmark()
    body = bm.doc_section([_row(50.0, 300.0), _row(200.0, peak)], "python benchmarks/recording_memory.py", (1.0, 2.0))
    assert f"peaks at {peak:.0f} MB: {verdict} the 400 MB target" in body
    growth = peak - 300.0
    assert f"grows by {growth:.0f} MB, {growth * 2**20 / 300000:.0f} bytes a control tick" in body
    assert "the recording phase adds 150 MB at 50 s and 150 MB at 200 s" in body
    # the measured numbers are unchecked; the runs and their logged rows are checked
    checked = checked_text(body)
    assert "50 s (50001 logged rows), 200 s (200001 logged rows)" in checked
    assert f"{peak:.0f}" not in checked


def test_recordings_doc_has_the_generated_memory_section():
    text = (REPO / "docs" / "recordings.md").read_text(encoding="utf-8")
    body = read_section(text, "recording-memory", "docs/recordings.md")
    assert "python benchmarks/recording_memory.py --durations 50,200,1000 --log-rate-hz 1000" in body
    assert UNCHECKED_BEGIN in body and UNCHECKED_END in body
    assert "MB target" in body
