"""The nominal points of a scenario's design, its feasible reference, and the check of the paper's printed heading."""

from __future__ import annotations

import math

import numpy as np

from wmr_mj.model.references import HeadingCheck, Reference, ReferenceSamples, check_given_heading, make_shape
from wmr_mj.scenario import Scenario

__all__ = ["nominal_times", "build_reference", "control_ticks", "given_heading_check"]


def nominal_times(scenario: Scenario) -> np.ndarray:
    """Nominal points: ``design.n_points`` times spread evenly over the run [s]."""
    n = scenario.design.n_points
    T = scenario.simulation.duration_s
    return np.linspace(0.0, T, n) if n > 1 else np.array([0.0])


def build_reference(scenario: Scenario) -> Reference:
    """The feasible reference of a scenario."""
    shape = make_shape(scenario.reference.shape, **scenario.shape_kwargs)
    return Reference(shape, scenario.robot, scenario.simulation.duration_s, scenario.reference.warmup_s)


def control_ticks(scenario: Scenario) -> np.ndarray:
    """The control ticks ``t_k = k T_c``, ``k = 0 .. floor(T / T_c)`` [s]."""
    Tc, T = scenario.simulation.control_period_s, scenario.simulation.duration_s
    return np.arange(int(math.floor(T / Tc + 1e-9)) + 1) * Tc


def given_heading_check(scenario: Scenario, reference: Reference | None = None,
                        ticks: ReferenceSamples | None = None) -> HeadingCheck | None:
    """The paper's printed heading against the feasible one at the control ticks (errata E9, E10).

    Parameters
    ----------
    scenario : Scenario
    reference : Reference, optional
        The scenario's feasible reference (built when not given).
    ticks : ReferenceSamples, optional
        ``reference`` sampled at :func:`control_ticks` (sampled when not given).

    Returns
    -------
    HeadingCheck or None
        ``None`` unless ``[reference] given_heading = "paper"`` and the shape has a printed heading.
    """
    if scenario.reference.given_heading != "paper":
        return None
    if reference is None:
        reference = build_reference(scenario)
    return check_given_heading(reference.shape, ticks if ticks is not None else reference.sample(control_ticks(scenario)))
