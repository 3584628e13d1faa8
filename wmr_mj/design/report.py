"""The controller design of a scenario: reference, nominal points, SQS design and its certificates.

:func:`design_for` runs the SQS design (Section III-C) on the linearisations of the scenario's design
model at its nominal points (eqs. 25-26) and certifies the result, and the paper's printed ``W`` and
``gamma`` when the scenario gives them, on both model variants (eqs. 20-23).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers import SQSDesign, certify, gain_from_W, sqs_design
from controllers.certificate import Certificate
from controllers.sqs import DesignError, gamma_bounds

from wmr_mj.design.nominal import build_reference, nominal_times
from wmr_mj.errors import ConfigError
from wmr_mj.model.linearization import NominalPoints, linearise
from wmr_mj.model.reduced_model import ReducedModel
from wmr_mj.model.references import Reference
from wmr_mj.scenario import Scenario

__all__ = ["DesignReport", "design_for", "nominal_times", "build_reference"]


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
    method : str
        ``design.method``: ``"sqs"`` (the gain is ``design.K``) or an LMI method
        (:mod:`wmr_mj.design.lmi_design`; the gain is ``lmi.K``).
    lmi : GainSynthesis or None
        The LMI design when ``method`` is not ``"sqs"``.
    """

    design: SQSDesign
    nominal: NominalPoints
    certificate: Certificate
    certificates: dict
    gamma_i_by_model: dict
    paper_gamma_i_by_model: dict
    paper_K_from_W: np.ndarray | None
    Q0_reproducing_paper_W: np.ndarray | None
    method: str = "sqs"
    lmi: object = None

    @property
    def K(self) -> np.ndarray:
        """The gain the controller runs: the SQS gain, or the LMI gain of ``method``."""
        return self.design.K if self.lmi is None else self.lmi.K


def design_for(scenario: Scenario, reference: Reference | None = None) -> DesignReport:
    """Run the SQS design of ``scenario`` and certify it on both model variants."""
    ref = reference or build_reference(scenario)
    tn = nominal_times(scenario)
    samples = ref.sample(tn)
    des = scenario.design
    F, Q0, R = (np.asarray(m, float) for m in (des.F, des.Q0, des.R))
    models = {v: ReducedModel(scenario.robot, v) for v in ("corrected", "paper_as_printed")}
    nominal_by = {v: linearise(m, tn, samples.q2dot) for v, m in models.items()}
    nominal = nominal_by[scenario.design_variant]
    gamma = None if des.gamma == "computed" else float(des.gamma)
    try:
        design = sqs_design(F, Q0, R, list(nominal.A), list(nominal.E), gamma=gamma, gamma_factor=des.gamma_factor)
    except DesignError as e:
        raise ConfigError(f"design.{e}") from None
    certs: dict = {"ours": {}, "paper": {}}
    gamma_range = {}
    for v, nom in nominal_by.items():
        certs["ours"][v] = certify(design.W, design.K, list(nom.A), list(nom.B))
        gi = gamma_bounds(design.W, list(nom.A), list(nom.E), 2)
        gamma_range[v] = (float(gi.min()), float(gi.max()))
    paper = scenario.paper
    Kp = None
    Q0p = None
    paper_range = {}
    if paper.W is not None and paper.gamma is not None:
        Wp = np.asarray(paper.W, float)
        Kp = gain_from_W(Wp, paper.gamma, design.B)
        for v, nom in nominal_by.items():
            certs["paper"][v] = certify(Wp, Kp, list(nom.A), list(nom.B))
            gi = gamma_bounds(Wp, list(nom.A), list(nom.E), 2)
            paper_range[v] = (float(gi.min()), float(gi.max()))
        W1 = Wp[:2, :2]
        Q0p = F @ W1 + W1 @ F.T
    method = des.method
    lmi = None
    if method != "sqs":
        from wmr_mj.design.lmi_design import lmi_gain

        lmi = lmi_gain(scenario, method, design.K, ref)
    return DesignReport(design=design, nominal=nominal, certificate=certs["ours"][scenario.design_variant],
                        certificates=certs, gamma_i_by_model=gamma_range, paper_gamma_i_by_model=paper_range,
                        paper_K_from_W=Kp, Q0_reproducing_paper_W=Q0p, method=method, lmi=lmi)
