"""Composition of one closed-loop run from a scenario: reference, design, controller, start state.

Everything an engine needs is precomputed here, outside the simulation loop: the reference
sampled at every control tick, the SQS gain, the feedforward voltages. Engines only step
a plant and call :meth:`controllers.TrackingController.voltage`.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from controllers import SQSDesign, TrackingController, certify, gain_from_W, linearised_feedforward, sqs_design
from controllers.certificate import Certificate
from controllers.sqs import DesignError

from .errors import ConfigError
from .kinematics import wrap_angle
from .linearization import NominalPoints, linearise
from .params import RobotParams
from .reduced_model import ReducedModel
from .references import HeadingCheck, Reference, ReferenceSamples, check_given_heading, make_shape
from .scenario import Scenario

__all__ = ["ClosedLoopSetup", "build_closed_loop", "design_for", "DesignReport"]


@dataclass(frozen=True)
class DesignReport:
    """The SQS design of a scenario with its certificates.

    Attributes
    ----------
    design : SQSDesign
        Our design (``gamma`` as the scenario asks).
    nominal : NominalPoints
        Linear models on the design model at the nominal points.
    certificate : Certificate
        Of our design on the design model.
    certificates : dict
        ``{"ours"|"paper": {"corrected"|"paper_as_printed": Certificate}}``; "paper" uses the
        paper's printed W and gamma when the scenario gives them.
    gamma_i_by_model : dict
        Range of ``gamma_i`` for our W on each model variant.
    paper_gamma_i_by_model : dict
        Range of ``gamma_i`` for the paper's printed W on each model variant (empty without it).
    paper_K_from_W : ndarray or None
        ``gamma/2 B^T W^{-1}`` from the paper's printed W and gamma.
    Q0_reproducing_paper_W : ndarray or None
        The symmetric ``Q0 = F W1 + W1 F^T`` that the paper's printed ``W1`` satisfies.
    """

    design: SQSDesign
    nominal: NominalPoints
    certificate: Certificate
    certificates: dict
    gamma_i_by_model: dict
    paper_gamma_i_by_model: dict
    paper_K_from_W: np.ndarray | None
    Q0_reproducing_paper_W: np.ndarray | None


def nominal_times(scenario: Scenario) -> np.ndarray:
    """Nominal points: ``design.n_points`` times spread evenly over the run [s]."""
    n = scenario.design["n_points"]
    T = scenario.simulation["duration_s"]
    return np.linspace(0.0, T, n) if n > 1 else np.array([0.0])


def build_reference(scenario: Scenario) -> Reference:
    """The feasible reference of a scenario."""
    shape = make_shape(scenario.reference["shape"], **scenario.shape_kwargs)
    return Reference(shape, scenario.robot, scenario.simulation["duration_s"], scenario.reference["warmup_s"])


def design_for(scenario: Scenario, reference: Reference | None = None) -> DesignReport:
    """Run the SQS design of ``scenario`` and certify it on both model variants."""
    ref = reference or build_reference(scenario)
    tn = nominal_times(scenario)
    samples = ref.sample(tn)
    des = scenario.design
    models = {v: ReducedModel(scenario.robot, v) for v in ("corrected", "paper_as_printed")}
    nominal_by = {v: linearise(m, tn, samples.q2dot) for v, m in models.items()}
    nominal = nominal_by[scenario.design_variant]
    gamma = None if des["gamma"] == "computed" else float(des["gamma"])
    try:
        design = sqs_design(des["F"], des["Q0"], des["R"], list(nominal.A), list(nominal.E), gamma=gamma,
                            gamma_factor=des["gamma_factor"])
    except DesignError as e:
        raise ConfigError(f"design.{e}") from None
    certs: dict = {"ours": {}, "paper": {}}
    gamma_range = {}
    from controllers.sqs import gamma_bounds
    for v, nom in nominal_by.items():
        certs["ours"][v] = certify(design.W, design.K, list(nom.A), list(nom.B))
        gi = gamma_bounds(design.W, list(nom.A), list(nom.E), 2)
        gamma_range[v] = (float(gi.min()), float(gi.max()))
    paper = scenario.paper
    Kp = None
    Q0p = None
    paper_range = {}
    if "W" in paper and "gamma" in paper:
        Wp = paper["W"]
        Kp = gain_from_W(Wp, paper["gamma"], design.B)
        for v, nom in nominal_by.items():
            certs["paper"][v] = certify(Wp, Kp, list(nom.A), list(nom.B))
            gi = gamma_bounds(Wp, list(nom.A), list(nom.E), 2)
            paper_range[v] = (float(gi.min()), float(gi.max()))
        W1 = Wp[:2, :2]
        Q0p = des["F"] @ W1 + W1 @ des["F"].T
    return DesignReport(design=design, nominal=nominal, certificate=certs["ours"][scenario.design_variant],
                        certificates=certs, gamma_i_by_model=gamma_range, paper_gamma_i_by_model=paper_range,
                        paper_K_from_W=Kp,
                        Q0_reproducing_paper_W=Q0p)


@dataclass
class ClosedLoopSetup:
    """Everything an engine needs for one run, precomputed.

    Attributes
    ----------
    scenario : Scenario
    model : ReducedModel
        The model variant the controller (feedforward) and the analytic plant use.
    reference : Reference
    ticks : ReferenceSamples
        The reference at every control tick ``t_k = k T_c``, k = 0..n_ticks.
    control_period_s : float
        Zero-order-hold period [s] (the scenario's; ``ticks`` are its multiples).
    controller : TrackingController
    report : DesignReport
    initial_pose : (3,) COM pose at t = 0 ``(x_c, y_c, phi)`` [m, m, rad]
    initial_q2, initial_q2dot : (2,) wheel angles [rad] and rates [rad/s] at t = 0
    heading_check : HeadingCheck or None
    warnings : list of str
    """

    scenario: Scenario
    model: ReducedModel
    reference: Reference
    ticks: ReferenceSamples
    control_period_s: float
    controller: TrackingController
    report: DesignReport
    initial_pose: np.ndarray
    initial_q2: np.ndarray
    initial_q2dot: np.ndarray
    heading_check: HeadingCheck | None
    warnings: list = field(default_factory=list)

    @property
    def params(self) -> RobotParams:
        """The robot's parameters (the scenario's)."""
        return self.scenario.robot

    @property
    def physics_timestep_s(self) -> float:
        """Physics (integration) step [s], from the scenario."""
        return self.scenario.simulation["physics_timestep_s"]

    @property
    def duration_s(self) -> float:
        """Simulated time of the run [s]: ``n_ticks`` control periods."""
        return self.n_ticks * self.control_period_s

    @property
    def n_ticks(self) -> int:
        """Number of control intervals (rows of the time series minus one)."""
        return len(self.ticks.t) - 1

    @property
    def substeps(self) -> int:
        """Physics steps per control period."""
        return int(round(self.control_period_s / self.physics_timestep_s))


def feedforward_voltages(model: ReducedModel, kind: str, ticks: ReferenceSamples) -> np.ndarray:
    """Feedforward ``V_ff`` [V] at each tick: eq. (28) (``"linearised"``) or ``M_R q2'' + C_R(q2')``."""
    if kind == "linearised":
        return linearised_feedforward(model.M_R, model.N1(ticks.q2dot), model.N0(ticks.q2dot),
                                      ticks.q2, ticks.q2dot, ticks.q2ddot)
    return model.inverse_dynamics(ticks.q2dot, ticks.q2ddot)


def build_closed_loop(scenario: Scenario, emit_warnings: bool = True) -> ClosedLoopSetup:
    """Precompute the reference, the design and the controller of ``scenario``."""
    sim = scenario.simulation
    Tc, T = sim["control_period_s"], sim["duration_s"]
    n = int(math.floor(T / Tc + 1e-9))
    reference = build_reference(scenario)
    ticks = reference.sample(np.arange(n + 1) * Tc)
    msgs = []
    hc = None
    if scenario.reference["given_heading"] == "paper":
        hc = check_given_heading(reference.shape, ticks)
        if hc is not None and not hc.agrees:
            msgs.append(f"reference: {hc.message}")
    report = design_for(scenario, reference)
    model = ReducedModel(scenario.robot, scenario.model_variant)
    v_ff = feedforward_voltages(model, scenario.controller["feedforward"], ticks)
    controller = TrackingController(report.design.K, ticks.q2, ticks.q2dot, v_ff,
                                    scenario.controller.get("supply_voltage_v"))
    pose0 = ticks.pose[0] + np.array([sim["initial_offset_x_m"], sim["initial_offset_y_m"], sim["initial_offset_phi_rad"]])
    if sim.get("initial_heading") == "given":
        # the printed heading at t = 0 instead of the feasible one (same branch: they differ by < pi/2)
        given0 = float(np.asarray(reference.shape.given_heading(np.array([0.0])))[0])
        pose0[2] = ticks.phi[0] + float(wrap_angle(given0 - ticks.phi[0])) + sim["initial_offset_phi_rad"]
    if emit_warnings:
        for m in msgs:
            warnings.warn(m, stacklevel=2)
    return ClosedLoopSetup(scenario=scenario, model=model, reference=reference, ticks=ticks, control_period_s=Tc,
                           controller=controller, report=report, initial_pose=pose0, initial_q2=ticks.q2[0].copy(),
                           initial_q2dot=ticks.q2dot[0].copy(), heading_check=hc, warnings=msgs)
