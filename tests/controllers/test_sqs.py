"""SQS design (Section III-C) and its certificate, recomputed independently."""

from __future__ import annotations

import numpy as np
import pytest

from controllers import sqs_design
from controllers.sqs import DesignError
from wmr_mj.design import design_for

PAPER_K = {
    "circle": np.array([[4240.4, -199.55, 249.437, 0], [2494.4, 2993.2, 0, 249.437]]),
    "ellipse": np.array([[5321.1, -250.40, 313.01, 0], [3130.1, 3756.1, 0, 313.01]]),
}


@pytest.fixture(scope="module")
def circle_report(circle_scenario):
    return design_for(circle_scenario)


@pytest.fixture(scope="module")
def ellipse_report(ellipse_scenario):
    return design_for(ellipse_scenario)


@pytest.mark.parametrize("which", ["circle", "ellipse"])
def test_K_reproduces_paper_within_005_percent(which, circle_report, ellipse_report):
    rep = circle_report if which == "circle" else ellipse_report
    K, Kp = rep.design.K, PAPER_K[which]
    nz = Kp != 0
    rel = np.abs(K[nz] - Kp[nz]) / np.abs(Kp[nz])
    assert rel.max() < 5e-4
    assert np.max(np.abs(K[~nz])) < 1e-9 * np.max(np.abs(K))


def test_W_structural_identities(circle_report, circle_scenario):
    d = circle_report.design
    F, R = np.asarray(circle_scenario.design.F), np.asarray(circle_scenario.design.R)
    # Lyapunov equation with the symmetric part of the printed Q0
    Q0 = np.asarray(circle_scenario.design.Q0)
    Q0s = 0.5 * (Q0 + Q0.T)
    assert np.allclose(F @ d.W1 + d.W1 @ F.T, Q0s, atol=1e-12)
    assert np.allclose(d.W2, (F @ d.W1).T, atol=1e-12)
    assert np.allclose(d.W3 - d.W2.T @ np.linalg.solve(d.W1, d.W2), R, atol=1e-10)
    assert np.allclose(d.W, d.W.T)
    assert np.min(np.linalg.eigvalsh(d.W)) > 0
    # K = gamma/2 [-R^{-1} F, R^{-1}] follows from the block inverse of W (B = [0; I])
    assert np.allclose(d.K, 0.5 * d.gamma * np.hstack([-np.linalg.solve(R, F), np.linalg.inv(R)]), rtol=1e-10)


def test_symmetric_Q0_that_reproduces_paper_W(circle_report, circle_scenario):
    """The printed W1 satisfies the Lyapunov equation for Q0* = F W1 + W1 F^T, not for the printed Q0;
    designing with Q0* reproduces the printed W to its printed precision."""
    Wp = np.asarray(circle_scenario.paper.W)
    Q0star = circle_report.Q0_reproducing_paper_W
    assert np.allclose(Q0star, Q0star.T, atol=2e-3)
    assert Q0star[0, 1] == pytest.approx(16.33, abs=0.01)
    assert Q0star[0, 0] == pytest.approx(-20.0, abs=0.01) and Q0star[1, 1] == pytest.approx(-20.0, abs=0.01)
    nom = circle_report.nominal
    d = sqs_design(np.asarray(circle_scenario.design.F), Q0star, np.eye(2), list(nom.A), list(nom.E), gamma=498.8749)
    assert np.max(np.abs(d.W - Wp) / np.maximum(np.abs(Wp), 1.0)) < 2e-3
    # the symmetric part of the printed Q0 gives a different W1
    assert np.max(np.abs(circle_report.design.W1 - Wp[:2, :2])) > 0.05


def _gamma_by_bisection(W, A, E):
    """Smallest gamma with lambda_max(W A^T + A W - gamma B E B^T) < 0, found on the full 4x4 LMI."""
    B = np.vstack([np.zeros((2, 2)), np.eye(2)])
    lo, hi = 0.0, 1e6

    def ok(g):
        L = W @ A.T + A @ W - g * B @ E @ B.T
        return np.linalg.eigvalsh(L)[-1] < 0

    assert ok(hi)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return hi


def test_gamma_i_equals_full_lmi_bound(ellipse_report):
    d, nom = ellipse_report.design, ellipse_report.nominal
    for i in range(0, len(nom), 50):
        g = _gamma_by_bisection(d.W, nom.A[i], nom.E[i])
        assert d.gamma_i[i] == pytest.approx(g, rel=1e-8)


@pytest.mark.parametrize("which", ["circle", "ellipse"])
def test_certificate_recomputed_from_first_principles(which, circle_report, ellipse_report):
    """V = x^T W^{-1} x: A_cl^T P + P A_cl < 0 with P = W^{-1} at every nominal point (Cholesky), and the
    reported max eigenvalue equals our own loop."""
    rep = circle_report if which == "circle" else ellipse_report
    d, nom = rep.design, rep.nominal
    P = np.linalg.inv(d.W)
    worst = -np.inf
    for A, B in zip(nom.A, nom.B):
        Acl = A - B @ d.K
        np.linalg.cholesky(-(Acl.T @ P + P @ Acl))  # raises unless negative definite
        worst = max(worst, np.max(np.linalg.eigvalsh(d.W @ Acl.T + Acl @ d.W)))
        assert np.max(np.linalg.eigvals(Acl).real) < 0
    assert rep.certificate.certified
    assert rep.certificate.max_eig == pytest.approx(worst, rel=1e-12)
    # the paper's gamma is above our max gamma_i, so the strict inequality holds
    assert d.gamma > d.gamma_min


def test_paper_W_and_gamma_fail_on_printed_model(circle_report):
    """On the model as printed (no back-EMF in eq. 19) the paper's own W and gamma do not certify."""
    c = circle_report.certificates["paper"]
    assert c["corrected"].certified and c["corrected"].max_eig < 0
    assert not c["paper_as_printed"].certified and c["paper_as_printed"].max_eig > 0


def test_printed_feedback_sign_is_destabilising(circle_report):
    """Eq. (30) with V_fb = -K eta as printed gives A_i + B_i K: unstable."""
    d, nom = circle_report.design, circle_report.nominal
    eig = np.linalg.eigvals(nom.A[0] + nom.B[0] @ d.K)
    assert np.max(eig.real) > 100.0


def test_computed_gamma(circle_scenario):
    sc = circle_scenario.with_overrides(design={"gamma": "computed", "gamma_factor": 1.01})
    rep = design_for(sc)
    assert rep.design.gamma == pytest.approx(1.01 * rep.design.gamma_min)
    assert rep.certificate.certified
    sc2 = circle_scenario.with_overrides(design={"gamma": 0.9 * rep.design.gamma_min})
    assert not design_for(sc2).certificate.certified


def test_design_rejects_impossible_inputs():
    A = [np.block([[np.zeros((2, 2)), np.eye(2)], [np.zeros((2, 2)), -np.eye(2)]])]
    with pytest.raises(DesignError, match="F"):
        sqs_design(np.eye(2), -np.eye(2), np.eye(2), A)
    with pytest.raises(DesignError, match="Q0"):
        sqs_design(-np.eye(2), np.eye(2), np.eye(2), A)
    with pytest.raises(DesignError, match="R"):
        sqs_design(-np.eye(2), -np.eye(2), -np.eye(2), A)
    with pytest.raises(DesignError, match="gamma"):
        sqs_design(-np.eye(2), -np.eye(2), np.eye(2), A, gamma=-1.0)


def test_linear_models_equal_finite_differences_of_the_nonlinear_plant(circle_scenario, ellipse_report):
    """A_i, B_i (eq. 26) against central differences of q2'' = M_R^{-1} (V - C_R(q2')), and the
    certificate recomputed on those independent matrices."""
    from wmr_mj.model.reduced_model import ReducedModel

    model = ReducedModel(circle_scenario.robot)
    nom, d = ellipse_report.nominal, ellipse_report.design

    def f(x, V):
        return np.concatenate([x[2:], model.wheel_acceleration(x[2:], V)])

    worst_cert = -np.inf
    for i in range(0, len(nom), 25):
        x0 = np.concatenate([[0.3, -0.2], nom.q2dot[i]])
        V0 = model.inverse_dynamics(nom.q2dot[i], np.zeros(2))
        eps = 1e-6
        A = np.column_stack([(f(x0 + eps * e, V0) - f(x0 - eps * e, V0)) / (2 * eps) for e in np.eye(4)])
        B = np.column_stack([(f(x0, V0 + eps * e) - f(x0, V0 - eps * e)) / (2 * eps) for e in np.eye(2)])
        assert np.max(np.abs(A - nom.A[i])) < 1e-6 * max(1.0, np.max(np.abs(A)))
        assert np.max(np.abs(B - nom.B[i])) < 1e-6 * np.max(np.abs(B))
        Acl = A - B @ d.K
        worst_cert = max(worst_cert, np.max(np.linalg.eigvalsh(d.W @ Acl.T + Acl @ d.W)))
    assert worst_cert < 0
    assert worst_cert <= ellipse_report.certificate.max_eig + 1e-6
