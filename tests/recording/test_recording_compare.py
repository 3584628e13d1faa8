"""`wmr-mj inspect A.mcap --against B.mcap`: two recordings compared from their logged messages."""

from __future__ import annotations

import json

import pytest

from wmr_mj.cli import main


def _run(tmp_path, name, *extra):
    out = tmp_path / name
    assert main(["run", "paper_circle", "--out", str(out), "--no-rrd", "--json", "--set", "simulation.duration_s=2",
                 *extra]) == 0
    return out / "run.mcap"


@pytest.mark.slow
def test_against_reports_the_offset_between_two_runs(tmp_path, capsys):
    a = _run(tmp_path, "a")
    b = _run(tmp_path, "b", "--set", "simulation.initial_offset_y_m=0.03")
    capsys.readouterr()
    assert main(["inspect", str(a), "--against", str(b), "--json"]) == 0
    js = json.loads(capsys.readouterr().out)
    (pair,) = js["pairs"]
    assert pair["a_engine"] == pair["b_engine"] == "analytic"
    d = pair["diff"]
    assert d["common_samples"] == 201  # 2 s at 100 Hz
    # the wheel-angle feedback cannot see a pose offset: it stays 3 cm in y, nothing in the wheels
    assert d["max_abs_diff_ey_m"] == pytest.approx(0.03, abs=1e-3)
    assert d["max_abs_diff_wheel_rate_rad_s"] < 1e-6
    assert pair["metrics_b"]["max_dist_m"] - pair["metrics_a"]["max_dist_m"] == pytest.approx(0.03, abs=1e-3)
    # a recording against itself differs by nothing
    assert main(["inspect", str(a), "--against", str(a), "--json"]) == 0
    same = json.loads(capsys.readouterr().out)["pairs"][0]["diff"]
    assert same["max_abs_diff_dist_m"] == 0.0 and same["max_abs_diff_voltage_v"] == 0.0


@pytest.mark.slow
def test_against_a_missing_file_is_a_one_line_error(tmp_path, capsys):
    a = _run(tmp_path, "a")
    capsys.readouterr()
    assert main(["inspect", str(a), "--against", str(tmp_path / "nope.mcap")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nope.mcap" in err[0]
