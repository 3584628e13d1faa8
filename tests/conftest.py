"""Shared fixtures: the packaged paper scenarios and their closed-loop setups (built once)."""

from __future__ import annotations

import warnings
from pathlib import Path

import pytest

from wmr_mj.closed_loop import build_closed_loop
from wmr_mj.scenario import load_scenario

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / "scenarios"


@pytest.fixture(scope="session")
def circle_scenario():
    return load_scenario(SCENARIOS / "paper_circle.toml")


@pytest.fixture(scope="session")
def ellipse_scenario():
    return load_scenario(SCENARIOS / "paper_ellipse.toml")


@pytest.fixture(scope="session")
def circle_setup(circle_scenario):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return build_closed_loop(circle_scenario)


@pytest.fixture(scope="session")
def ellipse_setup(ellipse_scenario):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return build_closed_loop(ellipse_scenario)
