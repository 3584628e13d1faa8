"""docs/robustness.md: generated from the shipped campaigns, not stale, and its generator works end to end
on a small version of a campaign; the shipped campaigns all validate."""

from __future__ import annotations

from pathlib import Path

import pytest

from docs.build import robustness as robustness_doc
from wmr_mj.campaign.spec import load_campaign

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("name", robustness_doc.CAMPAIGNS)
def test_shipped_campaigns_validate_by_name(name):
    c = load_campaign(name)
    assert c.name == name and c.samples >= 10 and c.factors


def test_the_committed_document_is_not_stale():
    assert robustness_doc.stale(REPO / "docs" / "robustness.md") == []


@pytest.mark.slow
def test_the_generator_on_a_small_campaign(tmp_path):
    text = robustness_doc.generate(None, tmp_path, workers=0, small=2, names=("control_period",))
    assert "## control_period" in text and "**Finding.**" in text
    assert f"fingerprint `{robustness_doc.file_fingerprint('control_period')}`" in text
    assert (tmp_path / "control_period" / "report.md").is_file()
    assert (tmp_path / "control_period" / "campaign.rrd").is_file()


@pytest.mark.slow
def test_the_generator_on_a_small_plant_campaign(tmp_path):
    text = robustness_doc.generate(None, tmp_path, workers=0, small=2, names=("motor_constants",))
    assert "## motor_constants" in text and "`K_m1 = N K_T / R_a` scales" in text
    assert "**analytic**: " in text and "**mujoco**: " in text


def test_every_shipped_campaign_is_in_the_document_and_the_readme():
    files = sorted(p.stem for p in (REPO / "scenarios" / "campaigns").glob("*.toml"))
    assert sorted(robustness_doc.CAMPAIGNS) == files
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    doc = (REPO / "docs" / "robustness.md").read_text(encoding="utf-8")
    for name in files:
        assert f"| `{name}` |" in readme, name
        assert f"## {name}\n" in doc, name


@pytest.mark.slow
@pytest.mark.parametrize("name", ["payload_circle", "motor_constants", "wheel_radii"])
def test_the_plant_campaigns_vary_the_plant_not_the_design(name):
    """Their factors are [plant] keys: one controller for every sample, and a plant that differs."""
    from wmr_mj.campaign.plan import CampaignPlan, controller_key, plant_model
    from wmr_mj.model.plant_model import PlantModel

    c = load_campaign(name)
    assert all(k.startswith("plant.") for k in c.factor_keys)
    scs = [c.sample_scenario(i) for i in range(3)]
    assert len({controller_key(s) for s in scs}) == 1
    assert all(isinstance(plant_model(s), PlantModel) and not s.plant_params.nominal for s in scs)
    plan = CampaignPlan(c.nominal)
    certs = {plan.certificate(plan.controller(s), s)["cert_max_eig"] for s in scs}
    assert len(certs) == 3  # each sample's own plant


def test_rolling_drift_of_equally_scaled_wheels_is_the_circle_run_ahead():
    """Both wheels (1 + e) times the design's on the circle: the same circle driven (1 + e) times as far, so
    after the lap S is a chord of the angle 2 pi e ahead of its reference: 2 R |sin(pi e)|."""
    import math

    from docs.build.plant_findings import inertial_voltage, rolling_drift

    c = load_campaign("wheel_radii")
    r = c.nominal.robot.r_m
    assert rolling_drift(c, r, r)[0] < 1e-6  # the trapezoid rule of the quadrature
    for e in (0.002, 0.01, -0.02):
        mx, final = rolling_drift(c, r * (1 + e), r * (1 + e))
        assert final == pytest.approx(2 * 5.0 * abs(math.sin(math.pi * e)), abs=1e-6)
    inert, peak = inertial_voltage(c)  # constant wheel speeds on the circle: no inertial voltage
    assert inert < 1e-6 and peak == pytest.approx(47.1, abs=0.05)  # README: the circle needs 47.1 V
