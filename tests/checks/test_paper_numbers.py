"""Every number of the paper's Section IV pinned to the printed value, derived numbers recomputed by hand,
and the headline design numbers (gamma_min, certificates, K) recomputed without the project's design code.

The values below are typed here from the paper (Section IV), a transcription independent of
``RobotParams``, of ``wmr_mj.checks.paper_numbers.PRINTED`` and of the scenario files. When the paper's
text is at hand (``shared/paper/sqs-wmr-paper.md`` beside the repository, or ``WMR_MJ_PAPER``) each
printed snippet is also found in it.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np
import pytest

from hand_design import (B, hand_mass_matrix, circle_wheel_rates, gamma_by_bisection, hand_linear_model, hand_W,
                         max_certificate)
from printed_eq17 import printed_C_R
from wmr_mj.checks.paper_numbers import PRINTED
from wmr_mj.design import design_for
from wmr_mj.model.params import PAPER_PARAMS, RobotParams
from wmr_mj.model.reduced_model import ReducedModel
from requirements_of_ci import skip_unless_ci_provides

REPO = Path(__file__).resolve().parents[2]

#: Section IV as printed, converted to SI by hand: RobotParams field -> (PRINTED key, value).
SECTION_IV = {
    "L_m": ("L", 0.694),
    "b_m": ("b", 0.207),
    "r_m": ("r", 0.096),
    "d_m": ("d", 0.116),
    "delta_m": ("Delta", 0.05),
    "m_p_kg": ("m_p", 34.648),
    "m_w_kg": ("m_w", 1.556),
    "N": ("N", 91.0),
    "I_m_kgm2": ("I_m", 0.0354),
    "I_w_kgm2": ("I_w", 0.0708),
    "I_total_kgm2": ("I", 5.716),
    "K_T_NmA": ("K_T", 0.0758),          # 75.8 mNm/A
    "K_b_Vs": ("K_b", 1 / 13.1947),      # printed "(1/13.1947) rad/V-sec": V s/rad (errata E2)
    "R_a_ohm": ("R_a", 4.75),
}

# Section IV-A, design matrices and results as printed
F = np.array([[-17, 0.8], [-10, -12]])
Q0 = np.array([[-20, 15], [13, -20]])
W_PRINTED = np.array([[0.5546, -0.7150, -10.000, 3.0345], [-0.7150, 1.4292, 13.2989, -10.000],
                      [-10.000, 13.2989, 181.6391, -59.5862], [3.0345, -10.000, -59.5862, 90.6552]])
GAMMA_CIRCLE, GAMMA_ELLIPSE = 498.8749, 626.0146
K_CIRCLE = np.array([[4240.4, -199.55, 249.437, 0], [2494.4, 2993.2, 0, 249.437]])
K_ELLIPSE = np.array([[5321.1, -250.40, 313.01, 0], [3130.1, 3756.1, 0, 313.01]])


def _paper_text() -> str | None:
    candidates = [os.environ.get("WMR_MJ_PAPER")] + [str(p / "shared/paper/sqs-wmr-paper.md")
                                                     for p in (REPO.parent, REPO.parent.parent)]
    for c in candidates:
        if c and Path(c).is_file():
            return Path(c).read_text()
    return None


# ------------------------------------------------------------------ primary numbers
def test_every_robot_parameter_is_the_printed_number():
    fields = {f.name for f in dataclasses.fields(RobotParams)}
    assert fields == set(SECTION_IV), "a RobotParams field without a printed number here (or the reverse)"
    for name, (_, value) in SECTION_IV.items():
        assert getattr(PAPER_PARAMS, name) == pytest.approx(value, rel=1e-15), name
        assert getattr(RobotParams(), name) == pytest.approx(value, rel=1e-15), name


def test_the_checks_transcription_is_the_same():
    """``PRINTED`` (used by ``wmr-mj compare`` to check the compiled model) agrees with this one."""
    assert set(PRINTED) == {k for k, _ in SECTION_IV.values()}
    for key, value in SECTION_IV.values():
        assert PRINTED[key][0] == pytest.approx(value, rel=1e-15), key


def test_printed_snippets_are_in_the_paper():
    text = _paper_text()
    if text is None:
        skip_unless_ci_provides("paper", "the paper's text is not beside the repository (set WMR_MJ_PAPER to its path)")
    section = text[text.index("IV. SIMULATION"):text.index("A. Circular Trajectory")]
    for key, (_, snippet) in PRINTED.items():
        assert snippet in section, key
    # and the numbers of the design section
    for s in ("-17 & 0.8", "-10 & -12", "-20 & 15", "13 & -20", "498.8749", "626.0146", "4240.4 & -199.55",
              "2494.4 & 2993.2", "5321.1 & -250.40", "3130.1 & 3756.1", "181.6391", "90.6552"):
        assert s in text, s


@pytest.mark.parametrize("name", ["paper_circle", "paper_ellipse"])
def test_paper_scenarios_use_the_printed_robot_and_design(name):
    from wmr_mj.scenario import load_scenario

    sc = load_scenario(REPO / "scenarios" / f"{name}.toml")
    assert sc.robot == RobotParams()
    np.testing.assert_array_equal(sc.design.F, F)
    np.testing.assert_array_equal(sc.design.Q0, Q0)
    np.testing.assert_array_equal(sc.design.R, np.eye(2))
    np.testing.assert_array_equal(sc.paper.W, W_PRINTED)
    gamma, K = (GAMMA_CIRCLE, K_CIRCLE) if name == "paper_circle" else (GAMMA_ELLIPSE, K_ELLIPSE)
    assert sc.design.gamma == gamma and sc.paper.gamma == gamma
    np.testing.assert_array_equal(sc.paper.K, K)
    assert sc.design.n_points == 500 and sc.simulation.duration_s == 50.0


# ------------------------------------------------------------------ derived numbers, by hand
def test_derived_numbers_by_hand():
    """Worked by hand from the printed numbers (the digits of docs/parameters.md)."""
    p = PAPER_PARAMS
    assert p.m_kg == pytest.approx(37.760, rel=1e-14)                       # 34.648 + 2 * 1.556
    assert p.K_r_kgm == pytest.approx(0.360992 - 1.7324, rel=1e-13)         # 2 m_w d - m_p Delta
    assert p.K_r_kgm == pytest.approx(-1.371408, rel=1e-13)
    assert p.h == pytest.approx(0.096 / 0.414, rel=1e-15)
    assert p.h == pytest.approx(0.2318840580, rel=1e-9)
    assert p.K_m1_NmV == pytest.approx(6.8978 / 4.75, rel=1e-14)            # 91 * 0.0758 / 4.75
    assert p.K_m1_NmV == pytest.approx(1.452168421, rel=1e-9)
    assert p.K_m2_Nms == pytest.approx(627.6998 / (13.1947 * 4.75), rel=1e-13)  # 91^2 * 0.0758 / (13.1947 * 4.75)
    assert p.K_m2_Nms == pytest.approx(10.015182, rel=1e-6)
    # I_p = 5.716 - 34.648 * 0.0025 - 3.112 * (0.042849 + 0.013456) - 0.0708
    assert p.I_p_kgm2 == pytest.approx(5.716 - 0.08662 - 0.17522116 - 0.0708, rel=1e-13)
    assert p.I_p_kgm2 == pytest.approx(5.38335884, rel=1e-12)
    assert p.I_kgm2 == pytest.approx(5.716, rel=1e-14)
    assert p.com_ahead_of_axle_m == pytest.approx(0.116 + 1.371408 / 37.76, rel=1e-13)
    assert p.platform_com_ahead_of_axle_m == pytest.approx(0.166, rel=1e-14)
    # yaw inertia about O1: I + m d^2 - 2 K_r d = 5.716 + 37.76 * 0.013456 + 2 * 1.371408 * 0.116
    assert p.yaw_inertia_axle_kgm2 == pytest.approx(5.716 + 0.50809856 + 0.318166656, rel=1e-13)
    assert p.derived() == {
        "m_kg": p.m_kg, "K_r_kgm": p.K_r_kgm, "I_kgm2": p.I_kgm2, "I_p_kgm2": p.I_p_kgm2, "h": p.h,
        "K_m1_NmV": p.K_m1_NmV, "K_m2_Nms": p.K_m2_Nms, "com_ahead_of_axle_m": p.com_ahead_of_axle_m,
        "yaw_inertia_axle_kgm2": p.yaw_inertia_axle_kgm2}


def test_reduced_model_numbers_by_hand():
    model = ReducedModel(PAPER_PARAMS)
    M = hand_mass_matrix()
    np.testing.assert_allclose(model.mass_matrix_torque, M, rtol=1e-13)
    np.testing.assert_allclose(M, [[0.509578, -0.264780], [-0.264780, 0.509578]], atol=1e-6)
    np.testing.assert_allclose(model.M_R, M / (6.8978 / 4.75), rtol=1e-13)
    np.testing.assert_allclose(model.M_R, [[0.350908, -0.182334], [-0.182334, 0.350908]], atol=1e-6)
    # 2 b h^3 (m d - K_r), the corrected velocity-product coefficient (errata E3)
    k = 2 * 0.207 * (0.096 / 0.414) ** 3 * (37.76 * 0.116 + 1.371408)
    assert model.coriolis_coefficient == pytest.approx(k, rel=1e-13)
    assert k == pytest.approx(0.029689, abs=1e-6)
    # back-EMF damping K_m2 / K_m1 = N K_b = 91 / 13.1947 (errata E4)
    assert model.back_emf_damping == pytest.approx(91 / 13.1947, rel=1e-13)
    assert ReducedModel(PAPER_PARAMS, "paper_as_printed").back_emf_damping == 0.0


# ------------------------------------------------------------------ the design, recomputed independently
@pytest.fixture(scope="module")
def circle_report(circle_scenario):
    return design_for(circle_scenario)


@pytest.fixture(scope="module")
def ellipse_report(ellipse_scenario):
    return design_for(ellipse_scenario)


def test_circle_nominal_wheel_rates_by_hand(circle_report):
    np.testing.assert_allclose(circle_report.nominal.q2dot, np.tile(circle_wheel_rates(), (500, 1)), rtol=1e-9)
    np.testing.assert_allclose(circle_wheel_rates(), [6.2723, 6.8142], atol=1e-4)


def test_W_recomputed_without_the_solver(circle_report):
    np.testing.assert_allclose(circle_report.design.W, hand_W(), rtol=1e-10, atol=1e-12)


def test_circle_gamma_min_recomputed_independently(circle_report):
    """gamma_min on the circle by bisection on the full 4x4 inequality (eq. 23) at the hand-built linear
    model; pinned to 320.0950 (a wrong I_w = 0.0758 gives 313.36)."""
    A, _, E = hand_linear_model(circle_wheel_rates())
    g = float(gamma_by_bisection(hand_W(), A[None], E[None])[0])
    assert circle_report.design.gamma_min == pytest.approx(g, rel=1e-7)
    assert g == pytest.approx(320.0950, rel=1e-6)


def test_circle_K_is_gamma_over_two_times_minus_F_and_identity(circle_report):
    """K = gamma/2 B^T W^-1 = gamma/2 [-R^-1 F, R^-1] (errata E7): with the printed gamma and F, by hand."""
    g2 = 498.8749 / 2
    K = g2 * np.array([[17, -0.8, 1, 0], [10, 12, 0, 1]])
    np.testing.assert_allclose(circle_report.design.K, K, rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(K, K_CIRCLE, rtol=5e-4, atol=1e-12)


def test_circle_certificates_recomputed_independently(circle_report):
    """Max eigenvalue of W A_cl^T + A_cl W at the hand-built linear model: ours (our W, the printed gamma)
    -0.6729, the paper's printed W and gamma -0.4498 on the corrected model and +9.141 on the model as
    printed (README)."""
    A, Bi, _ = hand_linear_model(circle_wheel_rates())
    W = hand_W()
    ours = max_certificate(W, 0.5 * GAMMA_CIRCLE * np.linalg.solve(W, B).T, A, Bi)
    assert circle_report.certificate.max_eig == pytest.approx(ours, rel=1e-7)
    assert ours == pytest.approx(-0.67292, abs=1e-5)
    K_p = 0.5 * GAMMA_CIRCLE * np.linalg.solve(W_PRINTED, B).T
    paper = max_certificate(W_PRINTED, K_p, A, Bi)
    assert circle_report.certificates["paper"]["corrected"].max_eig == pytest.approx(paper, rel=1e-7)
    assert paper == pytest.approx(-0.4498, abs=1e-4)
    Ap, Bp, _ = hand_linear_model(circle_wheel_rates(), printed_C_R)
    printed = max_certificate(W_PRINTED, K_p, Ap, Bp)
    assert circle_report.certificates["paper"]["paper_as_printed"].max_eig == pytest.approx(printed, rel=1e-7)
    assert printed == pytest.approx(9.1406, abs=1e-3)


def test_ellipse_gamma_min_and_certificate_recomputed_independently(ellipse_report):
    """On the ellipse the nominal rates change along the path: the hand-built linear model at each of the
    500 nominal points (rates from the reference), gamma_i by bisection; gamma_min pinned to 346.627."""
    nom = ellipse_report.nominal
    lin = [hand_linear_model(w) for w in nom.q2dot]
    A = np.array([x[0] for x in lin])
    Bi = np.array([x[1] for x in lin])
    E = np.array([x[2] for x in lin])
    g = gamma_by_bisection(hand_W(), A, E)
    np.testing.assert_allclose(ellipse_report.design.gamma_i, g, rtol=1e-7)
    assert float(g.max()) == pytest.approx(346.6271, rel=1e-6)
    W = hand_W()
    cert = max_certificate(W, 0.5 * GAMMA_ELLIPSE * np.linalg.solve(W, B).T, A, Bi)
    assert ellipse_report.certificate.max_eig == pytest.approx(cert, rel=1e-6)
    assert cert == pytest.approx(-0.98608, abs=1e-4)


def test_ellipse_K_and_the_papers_certificates(ellipse_report):
    """K from the printed gamma 626.0146 (by hand, errata E7) against the printed K; the printed W and gamma
    certified on the corrected model (-0.6214) and not on the model as printed (+2.898), recomputed on
    hand-built linear models at the 500 nominal points."""
    K = 626.0146 / 2 * np.array([[17, -0.8, 1, 0], [10, 12, 0, 1]])
    np.testing.assert_allclose(ellipse_report.design.K, K, rtol=1e-10, atol=1e-9)
    np.testing.assert_allclose(K, K_ELLIPSE, rtol=5e-4, atol=1e-12)
    K_p = 0.5 * GAMMA_ELLIPSE * np.linalg.solve(W_PRINTED, B).T
    for variant, C_R, value in (("corrected", None, -0.6214), ("paper_as_printed", printed_C_R, 2.8978)):
        lin = [hand_linear_model(w) if C_R is None else hand_linear_model(w, C_R) for w in ellipse_report.nominal.q2dot]
        cert = max_certificate(W_PRINTED, K_p, np.array([x[0] for x in lin]), np.array([x[1] for x in lin]))
        assert ellipse_report.certificates["paper"][variant].max_eig == pytest.approx(cert, rel=1e-6)
        assert cert == pytest.approx(value, abs=1e-4)
