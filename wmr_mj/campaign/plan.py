"""What a campaign ships to its workers: the controller designed once, and each sample's run set-up.

Robustness means the controller does not know the perturbation. A scenario's keys split in two:

* **controller keys**, what the controller is built from: ``[robot]`` (the robot the controller is
  designed for), ``[model]``, ``[reference]``, ``[design]``, ``[controller]`` and
  ``simulation.duration_s``, ``simulation.control_period_s``. The design (SQS, eqs. 20-26), the
  reference sampled at the control ticks and the feedforward (eq. 28) are computed once per distinct
  combination of these: once per campaign when no factor touches them;
* **run keys**, everything else (``[mujoco]``, the physics step, the start offsets, and the
  plant-realism sections of issue 9): the plant and the start state of one sample.

A sample runs exactly what ``wmr-mj run BASE --set ...`` with its values runs: the same controller,
plant and start state (tested), so the command printed for a sample reproduces it alone.

The certificate of each sample (:meth:`CampaignPlan.certificate`) is the nominal design's ``W`` and
``K`` checked on the linearisations (eq. 26) of the *sample's* plant at the design's nominal points,
``lambda_max(W A_cl,i^T + A_cl,i W)`` with ``A_cl,i = A_i - B_i K`` (eqs. 21-23), beside the spectral
radius of the zero-order-hold loop at the sample's control period (the continuous certificate does
not see the hold; docs/control-rate.md).
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from controllers import certify

from wmr_mj.campaign.keys import unflatten
from wmr_mj.engines.setup import ClosedLoopSetup, build_closed_loop
from wmr_mj.model.kinematics import wrap_angle
from wmr_mj.model.linearization import linearise
from wmr_mj.model.params import RobotParams
from wmr_mj.model.reduced_model import ReducedModel
from wmr_mj.scenario import Scenario
from wmr_mj.scenario.loading import deep_merge, validate

__all__ = ["CONTROLLER_SECTIONS", "CONTROLLER_SIM_KEYS", "ControllerParts", "CampaignPlan", "controller_key",
           "is_controller_key", "sample_setup", "plant_robot", "initial_pose"]

CONTROLLER_SECTIONS = ("robot", "model", "reference", "design", "controller")
CONTROLLER_SIM_KEYS = ("duration_s", "control_period_s")
#: Most controllers the client builds before the run; beyond that each worker builds its own (cached).
PREBUILT_MAX = 16


def is_controller_key(key: str) -> bool:
    """Whether the dot-path ``key`` is one the controller is built from (see the module docstring)."""
    section, _, rest = key.partition(".")
    return section in CONTROLLER_SECTIONS or (section == "simulation" and rest in CONTROLLER_SIM_KEYS)


def controller_key(scenario: Scenario) -> str:
    """The controller keys of ``scenario`` as canonical text (equal text: the same controller)."""
    what = {s: getattr(scenario, s) for s in ("reference", "design", "controller")}
    what["robot"] = dataclasses.asdict(scenario.robot)
    what["model"] = scenario.model_variant
    what["simulation"] = {k: scenario.simulation[k] for k in CONTROLLER_SIM_KEYS}
    return json.dumps(what, sort_keys=True, default=lambda a: np.asarray(a).tolist())


@dataclass
class ControllerParts:
    """The controller of one combination of controller keys, computed once (from :func:`build_closed_loop`)."""

    key: str
    setup: ClosedLoopSetup  # its scenario is the first sample that needed it; only its controller parts are used


def plant_robot(scenario: Scenario) -> RobotParams:
    """The parameters of the sample's plant in the reduced model (the robot itself until a ``[plant]``
    section says how the real robot differs)."""
    return scenario.robot


def initial_pose(setup: ClosedLoopSetup, sim: dict) -> np.ndarray:
    """COM pose at t = 0 of a run with the simulation settings ``sim`` (as :func:`build_closed_loop`)."""
    ticks = setup.ticks
    pose0 = ticks.pose[0] + np.array([sim["initial_offset_x_m"], sim["initial_offset_y_m"],
                                      sim["initial_offset_phi_rad"]])
    if sim.get("initial_heading") == "given":
        given0 = float(np.asarray(setup.reference.shape.given_heading(np.array([0.0])))[0])
        pose0[2] = ticks.phi[0] + float(wrap_angle(given0 - ticks.phi[0])) + sim["initial_offset_phi_rad"]
    return pose0


def sample_setup(parts: ControllerParts, scenario: Scenario) -> ClosedLoopSetup:
    """The run set-up of one sample: the shipped controller, the sample's scenario (plant) and start."""
    c = parts.setup
    model = c.model if plant_robot(scenario) == c.model.params and scenario.model_variant == c.model.variant \
        else ReducedModel(plant_robot(scenario), scenario.model_variant)
    return ClosedLoopSetup(scenario=scenario, model=model, reference=c.reference, ticks=c.ticks,
                           control_period_s=c.control_period_s, controller=c.controller, report=c.report,
                           initial_pose=initial_pose(c, scenario.simulation), initial_q2=c.ticks.q2[0].copy(),
                           initial_q2dot=c.ticks.q2dot[0].copy(), heading_check=c.heading_check,
                           warnings=list(c.warnings))


def zoh_spectral_radii(A: np.ndarray, B: np.ndarray, K: np.ndarray, Tc: float) -> np.ndarray:
    """Spectral radius of ``Phi_i - Gamma_i K`` at every point, zero-order hold of period ``Tc`` [s]
    (as :func:`wmr_mj.checks.control_rate.zoh_spectral_radius`, all points in one batched ``expm``)."""
    n = len(A)
    aug = np.zeros((n, 6, 6))
    aug[:, :4, :4], aug[:, :4, 4:] = A * Tc, B * Tc
    E = sla.expm(aug)
    return np.max(np.abs(np.linalg.eigvals(E[:, :4, :4] - E[:, :4, 4:] @ K)), axis=-1)


class CampaignPlan:
    """Everything a worker needs, sent to each worker once: the nominal scenario and the controllers.

    Parameters
    ----------
    nominal : Scenario
        The campaign's nominal scenario (base with ``[set]``).
    controllers : dict
        Controllers built before the run, by :func:`controller_key`.
    """

    def __init__(self, nominal: Scenario, controllers: dict | None = None):
        self.nominal_raw = nominal.raw
        self.nominal_path = nominal.path
        self.nominal_text = nominal.text
        self.controllers: dict[str, ControllerParts] = dict(controllers or {})
        self._certs: dict = {}

    def scenario(self, point: dict) -> Scenario:
        """The validated scenario of a sample with factor values ``point`` ({dot.key: value})."""
        raw = deep_merge(copy.deepcopy(self.nominal_raw), unflatten(point))
        return validate(raw, self.nominal_path, self.nominal_text)

    def controller(self, scenario: Scenario) -> ControllerParts:
        """The controller of ``scenario``'s controller keys (built here once when it was not shipped)."""
        key = controller_key(scenario)
        parts = self.controllers.get(key)
        if parts is None:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                parts = ControllerParts(key, build_closed_loop(scenario, emit_warnings=False))
            self.controllers[key] = parts
        return parts

    def prebuild(self, scenarios) -> int:
        """Build the controllers of ``scenarios`` here when there are at most :data:`PREBUILT_MAX` distinct
        ones (the common case: factors that leave the controller alone give exactly one); returns how many."""
        keys = {}
        for sc in scenarios:
            keys.setdefault(controller_key(sc), sc)
            if len(keys) > PREBUILT_MAX:
                return 0
        for sc in keys.values():
            self.controller(sc)
        return len(keys)

    def certificate(self, parts: ControllerParts, scenario: Scenario) -> dict:
        """The nominal design's certificate on the linearisations of the sample's plant (cached).

        Returns ``{"certified", "cert_max_eig", "zoh_spectral_radius"}``.
        """
        robot = plant_robot(scenario)
        key = (parts.key, json.dumps(dataclasses.asdict(robot), sort_keys=True), scenario.design_variant,
               scenario.simulation["control_period_s"])
        hit = self._certs.get(key)
        if hit is not None:
            return hit
        rep = parts.setup.report
        nom = linearise(ReducedModel(robot, scenario.design_variant), rep.nominal.t, rep.nominal.q2dot)
        cert = certify(rep.design.W, rep.design.K, list(nom.A), list(nom.B))
        rho = zoh_spectral_radii(nom.A, nom.B, rep.design.K, scenario.simulation["control_period_s"])
        out = {"certified": bool(cert.certified), "cert_max_eig": float(cert.max_eig),
               "zoh_spectral_radius": float(np.max(rho)) if len(rho) else math.nan}
        self._certs[key] = out
        return out
