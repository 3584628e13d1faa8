"""docs/robustness.md: generated from the shipped campaigns, not stale, and its generator works end to end
on a small version of a campaign; the shipped campaigns all validate."""

from __future__ import annotations

from pathlib import Path

import pytest

from wmr_mj.campaign import robustness_doc
from wmr_mj.campaign.spec import load_campaign

REPO = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("name", robustness_doc.CAMPAIGNS)
def test_shipped_campaigns_validate_by_name(name):
    c = load_campaign(name)
    assert c.name == name and c.samples >= 10 and c.factors


def test_the_committed_document_is_not_stale():
    assert robustness_doc.stale(REPO / "docs" / "robustness.md") == []


def test_the_generator_on_a_small_campaign(tmp_path):
    text = robustness_doc.generate(None, tmp_path, workers=0, small=2, names=("control_period",))
    assert "## control_period" in text and "**Finding.**" in text
    assert f"fingerprint `{robustness_doc.file_fingerprint('control_period')}`" in text
    assert (tmp_path / "control_period" / "report.md").is_file()
    assert (tmp_path / "control_period" / "campaign.rrd").is_file()
