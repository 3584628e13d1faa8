"""The paper's controller as an implementation of :mod:`controllers.interface` (eqs. 27-30).

``V_k = sat(V_ff,k + K eta_k)``, ``eta = [q2_ref - q2, q2'_ref - q2']``, one static gain ``K`` from the SQS
design (Section III-C, :mod:`controllers.sqs`). The scalar law is :class:`controllers.tracking.TrackingController`
as it is (so a run through the interface gives the scalar law's results bit for bit: the fingerprints of
``tests/engines/test_default_runs_unchanged.py``); it is a linear law, so
engines may run it compiled (:meth:`SQSController.linear_law`).
"""

from __future__ import annotations

import numpy as np

from .certificate import certify
from .interface import Controller, ControllerContext, LinearLaw, Measurement
from .sampled import sampled_spectral_radius
from .tracking import TrackingController

__all__ = ["SQSController"]


class SQSController(Controller):
    """The SQS tracking law with the gain ``K`` (and ``W`` for the certificate) of the scenario's design.

    Parameters
    ----------
    context : ControllerContext
    K : (2, 4) array_like, optional
        ``[K_p, K_v]`` [V/rad, V s/rad]; default ``context.design["sqs_K"]``.
    W : (4, 4) array_like, optional
        The Lyapunov matrix of the design (certificate ``W A_cl^T + A_cl W < 0``); default
        ``context.design["sqs_W"]`` when present.
    """

    kind = "sqs"
    needs_pose = False
    clamps_to_supply = True

    def __init__(self, context: ControllerContext, K=None, W=None):
        super().__init__(context)
        design = context.design or {}
        K = design.get("sqs_K") if K is None else K
        if K is None:
            raise ValueError("K: the SQS gain is needed (context.design['sqs_K'] or K=...)")
        W = design.get("sqs_W") if W is None else W
        self.K = np.asarray(K, float)
        self.W = None if W is None else np.asarray(W, float)
        self._law = TrackingController(self.K, context.ref_q2, context.ref_q2dot, context.v_ff,
                                       context.supply_voltage_v)
        # the engines' hot call is the scalar law itself (no Measurement, no extra frame)
        self.encoder_voltage = self._law.voltage

    @property
    def tracking(self) -> TrackingController:
        """The scalar law (eqs. 27-30)."""
        return self._law

    def voltage(self, m: Measurement) -> tuple[float, float]:
        return self._law.voltage(m.k, m.q_r_rad, m.q_l_rad, m.w_r_rad_s, m.w_l_rad_s)

    def linear_law(self) -> LinearLaw:
        c = self.context
        return LinearLaw(v0=self._law.v_ff, gain=self.K[None, :, :].copy(),
                         reference=np.hstack([self._law.q2_ref, self._law.q2dot_ref]),
                         supply_voltage_v=c.supply_voltage_v)

    def feedback(self, q2: np.ndarray, q2dot: np.ndarray, rows: slice) -> np.ndarray:
        """``K eta`` [V] before saturation (as :meth:`TrackingController.feedback`)."""
        return self._law.feedback(q2, q2dot, rows)

    def params(self) -> dict:
        return {"K": self.K.tolist()}

    def certificate(self) -> dict:
        """``lambda_max(W A_cl,i^T + A_cl,i W)`` over the nominal points (eqs. 20-23), the closed-loop
        eigenvalues and the spectral radius of the sampled loop at the control period."""
        c = self.context
        K = np.broadcast_to(self.K, (len(c.A), 2, 4))
        out = {"kind": "sqs_common_lyapunov" if self.W is not None else "closed_loop_eigenvalues",
               "max_closed_loop_real": float(np.linalg.eigvals(c.A - c.B @ K).real.max()),
               "max_sampled_spectral_radius": float(sampled_spectral_radius(c.A, c.B, K, c.control_period_s).max())}
        if self.W is not None:
            cert = certify(self.W, self.K, list(c.A), list(c.B))
            out.update({"W": self.W.tolist(), "max_eig": cert.max_eig, "certified": cert.certified})
        else:
            out["certified"] = bool(out["max_closed_loop_real"] < 0)
        return out
