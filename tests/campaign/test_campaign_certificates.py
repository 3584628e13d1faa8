"""What a campaign's rows and summary say about certificates and factors: the SQS certificate only in rows whose
controller has one (a campaign of the gain-scheduled LQR carries none, with the reason and the LQR's own
certificate in summary.json), and a factor that every engine of the campaign ignores warned about in one line
and recorded in summary.json."""

from __future__ import annotations

import pytest
import json
import math

import numpy as np
import scipy.linalg as sla

from controllers import certify
from wmr_mj.campaign.spec import load_campaign
from wmr_mj.campaign.store import read_results
from wmr_mj.cli import main
from wmr_mj.engines.setup import build_closed_loop

CAMPAIGN = """
base = "paper_circle"
[set]
"simulation.duration_s" = 0.2
{kind}
[campaign]
samples = 3
seed = 4
engines = {engines}
[factors."{factor}"]
uniform = {interval}
"""


def _sweep(tmp_path, capsys, kind="", engines='["analytic"]', factor="simulation.initial_offset_y_m",
           interval="[-0.01, 0.01]"):
    camp = tmp_path / "c.toml"
    camp.write_text(CAMPAIGN.format(kind=kind, engines=engines, factor=factor, interval=interval), encoding="utf-8")
    out = tmp_path / "out"
    code = main(["sweep", str(camp), "--out", str(out), "--workers", "0", "--no-report", "--json"])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    return load_campaign(camp), out, json.loads((out / "summary.json").read_text(encoding="utf-8")), cap.err


@pytest.mark.slow
def test_an_lqr_campaign_carries_no_sqs_certificate_and_says_why(tmp_path, capsys):
    campaign, out, summary, _ = _sweep(tmp_path, capsys, kind='"controller.kind" = "lqr"')
    rows = read_results(out).to_pylist()
    assert len(rows) == 3 and all(r["status"] == "ok" for r in rows)
    assert all(r["certified"] is None and math.isnan(r["cert_max_eig"]) and math.isnan(r["zoh_spectral_radius"])
               for r in rows)
    (note,) = summary["certificates"]
    assert note["controller_kind"] == "lqr" and note["certificate"] is None
    assert "'lqr'" in note["reason"] and "not this controller's" in note["reason"]
    # the LQR's own certificate, against Riccati solved here with Bryson's weights of LQR_DEFAULTS
    own = note["own_certificate"]
    ctx = build_closed_loop(campaign.nominal, emit_warnings=False).context
    Q, R = np.diag([1e4, 1e4, 4.0, 4.0]), np.eye(2) / 24.0**2
    eig = []
    for A, B in zip(ctx.A, ctx.B):
        K = np.linalg.solve(R, B.T @ sla.solve_continuous_are(A, B, Q, R))
        eig.append(np.linalg.eigvals(A - B @ K))
    assert own["kind"] == "closed_loop_eigenvalues" and own["n_points"] == len(ctx.A) == 500
    assert abs(own["max_closed_loop_real"] - np.max(np.real(eig))) < 1e-9 * abs(np.max(np.real(eig)))
    assert round(own["max_closed_loop_real"], 2) == -50.27 and own["certified"] is True


@pytest.mark.slow
def test_an_sqs_campaign_carries_the_certificate_of_its_own_w_and_k(tmp_path, capsys):
    campaign, out, summary, _ = _sweep(tmp_path, capsys)
    rows = read_results(out).to_pylist()
    setup = build_closed_loop(campaign.nominal, emit_warnings=False)
    want = certify(setup.report.design.W, setup.report.design.K, list(setup.context.A), list(setup.context.B))
    # the start offset leaves the plant alone: every row's certificate is the design's on its own linearisations
    assert all(r["certified"] is True and r["cert_max_eig"] == want.max_eig for r in rows)
    assert round(want.max_eig, 4) == -0.6729
    assert summary["certificates"] == [{"controller_kind": "sqs", "certificate": "sqs_common_lyapunov"}]
    assert summary["ignored_factors"] == {}


def test_a_factor_every_engine_ignores_is_warned_about_and_recorded(tmp_path, capsys):
    _, out, summary, err = _sweep(tmp_path, capsys, factor="mujoco.wheel_friction", interval="[0.2, 1.0]")
    lines = [ln for ln in err.splitlines() if "mujoco.wheel_friction" in ln]
    assert lines == ["warning: factors.mujoco.wheel_friction: every engine of the campaign (analytic) ignores this "
                     "key, so its samples run as if it were not set"]
    assert summary["ignored_factors"] == {"mujoco.wheel_friction": ["analytic"]}
    t = read_results(out)
    friction = t.column("mujoco.wheel_friction").to_pylist()
    assert len(set(friction)) == 3 and 0.2 <= min(friction) and max(friction) <= 1.0
    assert len(set(t.column("max_dist_m").to_pylist())) == 1  # three frictions, one result: ignored indeed


@pytest.mark.slow
def test_a_factor_one_engine_reads_is_not_warned_about(tmp_path, capsys):
    _, _, summary, err = _sweep(tmp_path, capsys, engines='["analytic", "mujoco"]', factor="mujoco.wheel_friction",
                                interval="[0.2, 1.0]")
    assert "ignores" not in err and summary["ignored_factors"] == {}


def test_an_lmi_gain_has_no_sqs_certificate_in_the_rows():
    """``design.method = "lmi_min_gain"``: the SQS law runs the LMI gain (about 107 V/rad on the diagonal, the SQS
    design's is 4240), which the design's W does not certify; the rows must not show the SQS design's certificate."""
    from wmr_mj.campaign.plan import CampaignPlan, certificate_absence, sqs_certificate_pair
    from wmr_mj.scenario import apply_overrides, load_scenario

    sc = apply_overrides(load_scenario("paper_circle"), ['design.method="lmi_min_gain"', "simulation.duration_s=0.2"])
    plan = CampaignPlan(sc)
    parts = plan.controller(sc)
    K = parts.setup.controller.K
    assert round(K[0, 0]) == 107 and round(parts.setup.report.design.K[0, 0]) == 4240
    assert sqs_certificate_pair(parts.setup) is None
    assert "lmi_min_gain" in certificate_absence(parts.setup)
    cert = plan.certificate(parts, sc)
    assert cert["certified"] is None and math.isnan(cert["cert_max_eig"])
