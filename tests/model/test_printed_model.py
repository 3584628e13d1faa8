"""The ``paper_as_printed`` variant against an independent transcription of eq. (17) and (19) as printed
(``tests/printed_eq17.py``, typed term by term from the paper): a sign flipped in one term, in every code
path at once, must fail."""

from __future__ import annotations

import numpy as np
import pytest

import printed_eq17 as pe
from wmr_mj.model.params import PAPER_PARAMS
from wmr_mj.model.reduced_model import ReducedModel
from wmr_mj.model.scalar_model import c_r

RNG = np.random.default_rng(2024)
# rates where every printed term is present and of a different size: turning and driving, both signs
RATES = np.vstack([RNG.uniform(-25, 25, (40, 2)), [[2.0, 1.0], [6.27, 6.81], [-3.0, 5.0], [4.0, -4.0]]])


@pytest.fixture(scope="module")
def printed():
    return ReducedModel(PAPER_PARAMS, "paper_as_printed")


def test_transcription_uses_the_printed_numbers():
    assert pe.m == pytest.approx(PAPER_PARAMS.m_kg, rel=1e-15)
    assert pe.K_r == pytest.approx(PAPER_PARAMS.K_r_kgm, rel=1e-14)
    assert pe.h == pytest.approx(PAPER_PARAMS.h, rel=1e-15)
    assert pe.K_m1 == pytest.approx(PAPER_PARAMS.K_m1_NmV, rel=1e-15)


def test_printed_C_is_the_transcription(printed):
    for w in RATES:
        np.testing.assert_allclose(printed.coriolis_torque(w), pe.printed_C(w), rtol=1e-12, atol=1e-14)
    # vectorised over states
    np.testing.assert_allclose(printed.coriolis_torque(RATES), np.array([pe.printed_C(w) for w in RATES]),
                               rtol=1e-12, atol=1e-14)


def test_each_printed_term_with_its_sign(printed):
    """At (2, 1) rad/s every term is 1 x its coefficient times a small integer, so each term's sign and size
    shows: C_1 = a - 3 c + e, C_2 = a + 3 c - 2 e with a = (K_r/2) r h^3, c = K_r h^3 b, e = 2 m h^3 b d."""
    h3 = pe.h**3
    a, c, e = pe.K_r / 2 * pe.r * h3, pe.K_r * h3 * pe.b, 2 * pe.m * h3 * pe.b * pe.d
    np.testing.assert_allclose(printed.coriolis_torque(np.array([2.0, 1.0])), [a - 3 * c + e, a + 3 * c - 2 * e],
                               rtol=1e-13)
    # spinning on the spot (wr = -wl = 1): the square term vanishes, the cubic is 8 a, the last +-2 e
    np.testing.assert_allclose(printed.coriolis_torque(np.array([1.0, -1.0])), [8 * a - 2 * e, 8 * a - 2 * e],
                               rtol=1e-13)
    # straight (wr = wl): every printed term vanishes
    np.testing.assert_allclose(printed.coriolis_torque(np.array([3.0, 3.0])), [0.0, 0.0], atol=1e-15)
    # the printed terms really differ in size here (so a flipped one cannot hide)
    assert min(abs(a), abs(c), abs(e)) > 1e-4 * max(abs(a), abs(c), abs(e))


def test_printed_C_R_has_no_back_emf(printed):
    """Eq. (19) as printed: C_R = C / K_m1, M_R = M / K_m1, nothing else."""
    for w in RATES:
        np.testing.assert_allclose(printed.C_R(w), pe.printed_C_R(w), rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(printed.M_R, ReducedModel(PAPER_PARAMS).mass_matrix_torque / pe.K_m1, rtol=1e-14)
    form, cf = printed.scalar_coefficients()
    for w in RATES:
        np.testing.assert_allclose(c_r(form, cf, *w), pe.printed_C_R(w), rtol=1e-12, atol=1e-14)


def test_printed_N1_is_the_derivative_of_the_transcription(printed):
    eps = 1e-6
    for w in RATES:
        J = np.column_stack([(pe.printed_C_R(w + eps * u) - pe.printed_C_R(w - eps * u)) / (2 * eps)
                             for u in np.eye(2)])
        np.testing.assert_allclose(printed.N1(w), J, rtol=1e-7, atol=1e-9)
    # vectorised
    np.testing.assert_allclose(printed.N1(RATES)[3], printed.N1(RATES[3]), rtol=1e-15)
    np.testing.assert_allclose(printed.coriolis_torque_jacobian(RATES)[5] / pe.K_m1, printed.N1(RATES[5]), rtol=1e-14)


def test_corrected_and_printed_differ_term_by_term():
    """The corrected c (errata E3) has no cubic and no K_r h^3 b term; its coefficient is 2 b h^3 (m d - K_r)."""
    corr = ReducedModel(PAPER_PARAMS)
    k = 2 * pe.b * pe.h**3 * (pe.m * pe.d - pe.K_r)
    for w in RATES:
        wr, wl = w
        np.testing.assert_allclose(corr.coriolis_torque(w), [k * wl * (wr - wl), -k * wr * (wr - wl)],
                                   rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(corr.C_R(w), np.array([k * wl * (wr - wl), -k * wr * (wr - wl)]) / pe.K_m1
                                   + 91 / 13.1947 * w, rtol=1e-12)
        J = np.array([[k * wl, k * (wr - 2 * wl)], [-k * (2 * wr - wl), k * wr]])
        np.testing.assert_allclose(corr.coriolis_torque_jacobian(w), J, rtol=1e-12, atol=1e-14)


def test_unknown_variant_is_a_config_error():
    from wmr_mj.errors import ConfigError
    from wmr_mj.model.reduced_model import VARIANTS

    assert VARIANTS == ("corrected", "paper_as_printed")
    with pytest.raises(ConfigError, match=r"^model\.variant: 'printed' is not one of corrected, paper_as_printed$"):
        ReducedModel(PAPER_PARAMS, "printed")


def test_inverse_and_forward_dynamics_of_the_printed_model(printed):
    """q2'' = M_R^-1 (V - C_R) with the printed C_R; inverse dynamics gives back V; vectorised over states."""
    acc = RNG.uniform(-30, 30, RATES.shape)
    V = printed.inverse_dynamics(RATES, acc)
    np.testing.assert_allclose(V, acc @ printed.M_R.T + np.array([pe.printed_C_R(w) for w in RATES]), rtol=1e-12,
                               atol=1e-12)
    np.testing.assert_allclose(printed.wheel_acceleration(RATES, V), acc, rtol=1e-9, atol=1e-9)
    w = RATES[7]
    np.testing.assert_allclose(printed.wheel_acceleration(w, V[7]), np.linalg.solve(printed.M_R, V[7] - pe.printed_C_R(w)),
                               rtol=1e-12)
    # kinetic energy 1/2 w^T M w with the (common) printed inertia matrix
    M = ReducedModel(PAPER_PARAMS).mass_matrix_torque
    assert printed.kinetic_energy(w) == pytest.approx(0.5 * w @ M @ w, rel=1e-14)
    np.testing.assert_allclose(printed.kinetic_energy(RATES), 0.5 * np.einsum("ni,ij,nj->n", RATES, M, RATES), rtol=1e-14)


def test_models_are_frozen():
    import dataclasses

    with pytest.raises(dataclasses.FrozenInstanceError):
        ReducedModel(PAPER_PARAMS).variant = "paper_as_printed"


def test_N0_has_the_shape_of_N1():
    model = ReducedModel(PAPER_PARAMS)
    for w in (np.array([1.0, 2.0]), np.ones((3, 2)), np.ones((2, 3, 2))):
        assert model.N0(w).shape == model.N1(w).shape == np.shape(w)[:-1] + (2, 2)
