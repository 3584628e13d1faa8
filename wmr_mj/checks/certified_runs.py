"""Certified boxes against physics: corner runs inside the box, samples outside, on both engines.

A :class:`CornerRun` is one real robot (a :class:`~wmr_mj.design.plant_box.PlantPerturbation` of the
design robot) driven by a fixed gain designed on the nominal robot: the reference, the feedforward
(eq. 28) and the gain stay those of the nominal design; only the plant changes (the analytic engine's
reduced model and MuJoCo's MJCF are built from the plant parameters of the perturbed robot, the scenario's
``[plant]``). :func:`corner_set` is the
fixed set of such runs for a certified box -- every corner of the joint box, its centre, and one
sample beyond each end of each per-parameter interval (the certified scale times ``OUTSIDE_FACTOR``) --
meant to be handed to the campaign engine once it exists; :func:`run_corner` runs one on one engine.

A run *holds* when it completes (no divergence: wheel rates stay below 1e4 rad/s) and its wheel-angle
error stays below ``HOLD_WHEEL_ERROR_RAD``. The certificate promises the first (stability of the error
dynamics), not accuracy: a robot with 5 % of the nominal motor gain is still stable but lags its
reference, and a different wheel radius drives the right wheel angles along a scaled path.
"""

from __future__ import annotations

import dataclasses
import itertools
import time
from dataclasses import dataclass

import numpy as np

from controllers import TrackingController

from wmr_mj.design.plant_box import PARAMETERS, MIN_FACTOR, PlantPerturbation
from wmr_mj.engines import get_engine
from wmr_mj.engines.metrics import run_metrics
from wmr_mj.engines.setup import ClosedLoopSetup, build_closed_loop

__all__ = ["CornerRun", "corner_set", "gain_setup", "run_corner", "OUTSIDE_FACTOR", "HOLD_WHEEL_ERROR_RAD"]

#: Outside samples lie at this many times the certified per-parameter scale.
OUTSIDE_FACTOR = 2.0
#: A run holds while its wheel-angle error stays below this [rad] (1 rad is 9.6 cm of wheel travel).
HOLD_WHEEL_ERROR_RAD = 1.0


@dataclass(frozen=True)
class CornerRun:
    """One robot of a certified-box check.

    Attributes
    ----------
    label : str
        ``"nominal"``, ``"corner 5"``, ``"payload_kg = 96"``, ...
    perturbation : PlantPerturbation
    inside : bool
        The robot lies in the certified joint box (or per-parameter interval, for the outside samples:
        False).
    """

    label: str
    perturbation: PlantPerturbation
    inside: bool

    def as_json(self) -> dict:
        return {"label": self.label, "inside": self.inside, **self.perturbation.as_dict()}


def _beyond(k: str, end: float, factor: float) -> float:
    nom = PARAMETERS[k][0]
    return float(max(nom + factor * (end - nom), 0.0 if k == "payload_kg" else MIN_FACTOR / 2))


def corner_set(certified_box: dict, payload_x_m: float | None = None,
               outside_factor: float = OUTSIDE_FACTOR) -> list[CornerRun]:
    """The fixed runs of a certified box (module docstring).

    Parameters
    ----------
    certified_box : dict
        The ``certified_box`` object of the design JSON: ``{"joint": {"box": {name: [lo, hi]}, "at_cap": ..},
        "per_parameter": {name: {"box": ..., "at_cap": ..}}}``. A box certified up to the search cap
        gets no outside samples (its edge is not known).

    Returns
    -------
    list of CornerRun
        Nominal; the corners of the joint box; unless it is at the cap, the two corners of the joint
        box grown ``outside_factor`` times about the nominal robot with every parameter at its low and
        at its high end; for each parameter not at the cap, one sample ``outside_factor`` times beyond
        each end of its interval (others nominal).
    """
    joint = certified_box["joint"]
    names = list(joint["box"])
    runs = [CornerRun("nominal", PlantPerturbation(payload_x_m=payload_x_m), True)]
    corners = list(itertools.product(*[joint["box"][k] for k in names]))
    for i, c in enumerate(corners):
        runs.append(CornerRun(f"corner {i + 1}", PlantPerturbation(payload_x_m=payload_x_m,
                                                                   **dict(zip(names, map(float, c)))), True))
    if not joint.get("at_cap"):
        for end, label in ((0, "low"), (1, "high")):
            v = {k: _beyond(k, joint["box"][k][end], outside_factor) for k in names}
            runs.append(CornerRun(f"{outside_factor:g}x joint box, every parameter {label}",
                                  PlantPerturbation(payload_x_m=payload_x_m, **v), False))
    for k, cert in certified_box["per_parameter"].items():
        if cert.get("at_cap"):
            continue
        for end in cert["box"][k]:
            if end == PARAMETERS[k][0]:
                continue
            v = _beyond(k, end, outside_factor)
            runs.append(CornerRun(f"{k} = {v:.4g}", PlantPerturbation(payload_x_m=payload_x_m, **{k: v}), False))
    return runs


def gain_setup(scenario, K, duration_s: float | None = None) -> ClosedLoopSetup:
    """The scenario's closed loop (nominal design, reference, feedforward) with the gain ``K``, optionally
    shortened to ``duration_s`` [s] (the design's nominal points stay those of the full scenario)."""
    setup = build_closed_loop(scenario, emit_warnings=False)
    if duration_s is not None and duration_s < setup.duration_s:
        n = int(round(duration_s / setup.control_period_s))
        setup = dataclasses.replace(setup, ticks=_head(setup.ticks, n + 1))
    c = getattr(setup.controller, "tracking", setup.controller)  # the SQS controller's scalar law (or a bare law)
    m = setup.n_ticks + 1
    ctrl = TrackingController(np.asarray(K, float), c.q2_ref[:m], c.q2dot_ref[:m], c.v_ff[:m], c.supply_voltage_v)
    return dataclasses.replace(setup, controller=ctrl)


def _head(ticks, n: int):
    """The first ``n`` samples of a reference (every array field cut)."""
    return dataclasses.replace(ticks, **{f.name: getattr(ticks, f.name)[:n] for f in dataclasses.fields(ticks)
                                         if isinstance(getattr(ticks, f.name), np.ndarray)})


def run_corner(setup: ClosedLoopSetup, run: CornerRun, engine: str) -> dict:
    """Run ``setup`` (from :func:`gain_setup`) on the perturbed robot of ``run``; metrics and verdict."""
    pp = setup.scenario.plant_params
    if pp is not None and not pp.nominal:
        raise ValueError("run_corner: the scenario already has a [plant] that differs from its robot")
    # the engines build their plant from the scenario's plant parameters: the perturbed robot is the plant
    sc = dataclasses.replace(setup.scenario, plant_params=run.perturbation.plant(setup.scenario.robot))
    s = dataclasses.replace(setup, scenario=sc)
    t0 = time.perf_counter()
    ts = get_engine(engine).run(s)
    m = run_metrics(ts, time.perf_counter() - t0)
    werr = float(np.max(np.abs(ts.q2 - ts.q2_ref))) if len(ts.q2) else float("inf")
    m["max_wheel_error_rad"] = werr
    m["diverged"] = ts.info.get("stop_reason") == "diverged"
    m["holds"] = bool(ts.completed and np.isfinite(werr) and werr < HOLD_WHEEL_ERROR_RAD)
    return {**run.as_json(), "engine": engine, "metrics": m}
