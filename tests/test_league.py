"""``wmr-mj league``: results JSON, files per run, figures, and the generated document with its --check mode."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from wmr_mj.engines.comparison_metrics import COMPARISON_KEYS


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "wmr_mj.cli", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=900)


@pytest.mark.slow
def test_league_json_files_and_figures(tmp_path):
    out = tmp_path / "lg"
    r = _cli("league", "line", "paper_circle", "--controllers", "sqs,kanayama", "--engine", "both", "--json",
             "--set", "simulation.duration_s=1", "--out", str(out))
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout)["results"]
    assert [(x["scenario"], x["controller"], x["engine"]) for x in res] == [
        (s, c, e) for s in ("line", "paper_circle") for c in ("sqs", "kanayama") for e in ("analytic", "mujoco")]
    for x in res:
        assert x["sensors"] == "odometry" and set(COMPARISON_KEYS) <= set(x["metrics"]) and x["metrics"]["completed"]
        assert "certified" in x["certificate"]
    # kanayama corrects the line's offset from the start, sqs does not
    line = {(x["controller"], x["engine"]): x["metrics"]["final_dist_m"] for x in res if x["scenario"] == "line"}
    assert line["sqs", "mujoco"] > 0.049 and line["kanayama", "mujoco"] < 0.045
    assert json.loads((out / "league.json").read_text()) == json.loads(r.stdout)
    assert "| kanayama | mujoco |" in (out / "league.md").read_text()
    assert (out / "figures" / "max_dist_m.png").stat().st_size > 1000
    entry = out / "runs" / "line" / "kanayama"
    m = json.loads((entry / "metrics.json").read_text())
    assert set(m["metrics"]) == {"analytic", "mujoco"} and m["controller"] == "kanayama"
    from mcap.reader import make_reader

    with open(entry / "run.mcap", "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary.statistics.message_count > 0
    assert (entry / "run.rrd").stat().st_size > 0
    # every controller's robot of a scenario side by side in one Rerun recording, read with Rerun's own reader
    import rerun as rr

    robots = {c.entity_path.split("/")[2] for c in rr.chunk.RrdReader(out / "runs" / "line" / "side_by_side.rrd").stream()
              if c.entity_path.startswith("/world/") and c.entity_path.count("/") >= 3}
    assert {"sqs_analytic", "sqs_mujoco", "kanayama_analytic", "kanayama_mujoco"} <= robots
    r = _cli("league", "line", "--out", str(out), "--controllers", "sqs")
    assert r.returncode == 2 and "--force" in r.stderr


@pytest.mark.slow
def test_league_document_regenerates_and_checks(tmp_path):
    doc = tmp_path / "league.md"
    args = ["league", "--doc", str(doc), "--controllers", "sqs,sqs_pose", "--no-recordings",
            "--set", "simulation.duration_s=0.5"]
    r = _cli(*args, "--out", str(tmp_path / "o"))
    assert r.returncode == 0, r.stderr
    text = doc.read_text()
    for s in ("paper_circle", "paper_ellipse", "lemniscate", "line", "ellipse_slippery", "ellipse_135v"):
        assert f"### {s}" in text
    assert "## Finding" in text and "SQS loses wherever the pose error is invisible to the wheels" in text
    # the headline README.md copies: the line's final distances of sqs / sqs_pose (kanayama not run: "-")
    head = text.split("<!-- generated league-summary")[1].split("<!-- end generated league-summary")[0]
    line = next(x for x in head.splitlines() if x.startswith("| line started 5 cm"))
    assert line.count(" | -") == 2                              # kanayama is not in this league
    ell = next(x for x in head.splitlines() if x.startswith("| paper_ellipse"))
    assert ell.count(" | -") == 2                               # nor is lqr
    r = _cli(*args, "--check")
    assert r.returncode == 0, r.stderr
    doc.write_text(text.replace("| sqs |", "| sqs* |", 1))
    r = _cli(*args, "--check")
    assert r.returncode == 1 and "differs" in r.stderr
    r = _cli(*args, "--out", str(tmp_path / "o2"))
    assert r.returncode == 2 and "--force" in r.stderr


@pytest.mark.parametrize("args,needle", [(["--check"], "--check"), ([], "SCENARIO"),
                                         (["line", "--engine", "nope"], "--engine")])
def test_league_bad_arguments_exit_2(tmp_path, args, needle):
    r = _cli("league", *args)
    assert r.returncode == 2 and needle in r.stderr and r.stderr.startswith("wmr-mj: error:")
