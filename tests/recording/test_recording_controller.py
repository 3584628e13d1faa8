"""Which controller ran, in every result of a run: ``metrics.json``, the MCAP's metadata (read with the ``mcap``
package's reader), the Rerun recording's properties (read with Rerun's own reader), and ``inspect --against``
naming the controller of each side."""

from __future__ import annotations

import json

import numpy as np
import pytest
import rerun as rr
from mcap.reader import make_reader

import wmr_mj as wm
from wmr_mj.cli import main

#: every test here shares runs made once for the module, which take seconds: the module is in the slow set
pytestmark = pytest.mark.slow

LQR_SET = ["--set", "controller.kind=lqr", "--set", "controller.lqr.max_voltage_v=20",
           "--set", "controller.lqr.max_rate_error_rad_s=0.25"]
LQR_PARAMS = {"max_angle_error_rad": 0.01, "max_rate_error_rad_s": 0.25, "max_voltage_v": 20.0}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The paper circle for 1 s on both engines, once with SQS (the default) and once with LQR and two of its
    parameters changed."""
    root = tmp_path_factory.mktemp("ctrl")
    out = {}
    for name, extra in (("sqs", []), ("lqr", LQR_SET)):
        d = root / name
        assert main(["run", "paper_circle", "--engine", "both", "--out", str(d), "--json", "--no-figures",
                     "--set", "simulation.duration_s=1", *extra]) == 0
        out[name] = d
    return out


def _mcap_metadata(path) -> dict:
    with open(path, "rb") as f:
        return {m.name: dict(m.metadata) for m in make_reader(f).iter_metadata()}


def _rrd_property(path, name) -> dict:
    """A recording property of an rrd, read with Rerun's reader: ``/__properties/<name>``'s fields."""
    for c in rr.chunk.RrdReader(path).stream():
        if c.entity_path == f"/__properties/{name}":
            rb = c.to_record_batch()
            return {k: rb.column(k).to_pylist()[0] for k in rb.schema.names if not k.startswith("rerun.")}
    raise AssertionError(f"no property {name} in {path}")


def test_metrics_json_names_the_controller_and_its_parameters(runs, capsys):
    sqs = json.loads((runs["sqs"] / "metrics.json").read_text())["controller"]
    lqr = json.loads((runs["lqr"] / "metrics.json").read_text())["controller"]
    assert sqs["kind"] == "sqs" and lqr["kind"] == "lqr"
    assert lqr["params"] == LQR_PARAMS
    # SQS's parameter is the gain it ran: the design's K, recomputed here from the scenario
    K = wm.design(wm.load_scenario("paper_circle", {"simulation.duration_s": 1.0})).K
    np.testing.assert_array_equal(np.asarray(sqs["params"]["K"]), K)
    assert sqs["certificate"]["certified"] is True and sqs["certificate"]["kind"] == "sqs_common_lyapunov"
    assert lqr["certificate"]["kind"] == "closed_loop_eigenvalues" and lqr["certificate"]["max_closed_loop_real"] < 0


def test_mcap_metadata_holds_the_controller(runs):
    for name, params in (("sqs", None), ("lqr", LQR_PARAMS)):
        md = _mcap_metadata(runs[name] / "run.mcap")
        assert md["wmr_mj.run"]["controller_kind"] == name
        for engine in ("analytic", "mujoco"):
            rec = md[f"wmr_mj.engine.{engine}"]
            assert rec["controller_kind"] == name
            assert json.loads(rec["controller_params"]) == json.loads(md["wmr_mj.run"]["controller_params"])
        if params is not None:
            assert json.loads(md["wmr_mj.run"]["controller_params"]) == params
    K = json.loads(_mcap_metadata(runs["sqs"] / "run.mcap")["wmr_mj.run"]["controller_params"])["K"]
    assert np.asarray(K).shape == (2, 4)
    # the API's reader says the same
    assert wm.read_recording(runs["lqr"] / "run.mcap").controllers == {
        e: {"kind": "lqr", "params": LQR_PARAMS} for e in ("analytic", "mujoco")}


def test_rrd_properties_hold_each_robots_controller(runs):
    for name in ("sqs", "lqr"):
        prop = _rrd_property(runs[name] / "run.rrd", "wmr_mj_controller")
        assert prop["robot"] == ["analytic", "mujoco"] and prop["kind"] == [name, name]
        params = [json.loads(p) for p in prop["params"]]
        assert params[0] == params[1]
        if name == "lqr":
            assert params[0] == LQR_PARAMS
        else:
            assert np.asarray(params[0]["K"]).shape == (2, 4)
        run = _rrd_property(runs[name] / "run.rrd", "wmr_mj_run")
        assert run["scenario_name"] == ["paper_circle"] and run["engines"] == ["analytic,mujoco"]
        assert json.loads(run["plant"][0]) == json.loads((runs[name] / "metrics.json").read_text())["plant"]


def test_inspect_against_names_the_controller_of_each_run(runs, capsys):
    a, b = runs["sqs"] / "run.mcap", runs["lqr"] / "run.mcap"
    capsys.readouterr()
    assert main(["inspect", str(a), "--against", str(b), "--json"]) == 0
    js = json.loads(capsys.readouterr().out)
    assert [(p["a_engine"], p["b_engine"]) for p in js["pairs"]] == [("analytic", "analytic"), ("mujoco", "mujoco")]
    ma = json.loads((runs["sqs"] / "metrics.json").read_text())["metrics"]
    mb = json.loads((runs["lqr"] / "metrics.json").read_text())["metrics"]
    for p in js["pairs"]:
        assert p["a_controller"]["kind"] == "sqs" and p["b_controller"] == {"kind": "lqr", "params": LQR_PARAMS}
        assert p["same_controller"] is False
        # every tick is not logged (100 Hz of 2 kHz): the recomputed maxima are at most the run's
        e = p["a_engine"]
        assert p["metrics_a"]["max_dist_m"] <= ma[e]["max_dist_m"] * (1 + 1e-12)
        assert p["metrics_b"]["max_dist_m"] <= mb[e]["max_dist_m"] * (1 + 1e-12)
        assert p["diff"]["common_samples"] == 101 and p["diff"]["max_abs_diff_voltage_v"] > 0
    assert main(["inspect", str(a), "--against", str(b)]) == 0
    text = capsys.readouterr().out
    assert "A: analytic, controller sqs" in text and 'B: analytic, controller lqr {"max_angle_error_rad": 0.01' in text
    assert "the two runs have different controllers" in text and "B: mujoco lqr" in text
    # the same controller against itself: not "different"
    assert main(["inspect", str(b), "--against", str(b)]) == 0
    assert "different" not in capsys.readouterr().out
