"""The reduced model (eqs. 14-19) against an independent symbolic derivation from eqs. (6)-(10),
an energy test, a units (time-scaling) test and finite-difference Jacobians."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from hand_design import hand_mass_matrix
from scipy.integrate import solve_ivp

from wmr_mj.model.params import PAPER_PARAMS, RobotParams
from wmr_mj.model.reduced_model import ReducedModel
from wmr_mj.model.scalar_model import c_r

RNG = np.random.default_rng(12345)


def symbolic_reduced_model():
    """Project eqs. (6)-(10), read as M(q) q'' + V(q, q') = B tau - A^T lambda, onto S(q) (eq. 16).

    Returns lambdified functions of (params..., phi, wr, wl) for S^T M S and S^T (M S' q2' + V).
    """
    m, Kr, I, Iw, b, r, d, phi, wr, wl = sp.symbols("m K_r I I_w b r d phi w_r w_l", real=True)
    s, c = sp.sin(phi), sp.cos(phi)
    # eqs. (6)-(10): inertia terms and velocity terms, coordinates (x_c, y_c, phi, theta_r, theta_l)
    M = sp.Matrix([[m, 0, Kr * s, 0, 0], [0, m, -Kr * c, 0, 0], [Kr * s, -Kr * c, I, 0, 0],
                   [0, 0, 0, Iw, 0], [0, 0, 0, 0, Iw]])
    phid = sp.Symbol("phid")
    V = sp.Matrix([Kr * phid**2 * c, Kr * phid**2 * s, 0, 0, 0])
    h = r / (2 * b)
    S = sp.Matrix([[h * (b * c - d * s), h * (b * c + d * s)], [h * (b * s + d * c), h * (b * s - d * c)],
                   [h, -h], [1, 0], [0, 1]])
    # constraint matrix read off the lambda terms of (6)-(10); A S = 0 must hold
    A = sp.Matrix([[-s, c, -d, 0, 0], [-c, -s, -b, r, 0], [-c, -s, b, 0, r]])
    assert sp.simplify(A * S) == sp.zeros(3, 2)
    q2d = sp.Matrix([wr, wl])
    phidot = h * (wr - wl)
    Sdot = S.diff(phi) * phidot
    MR = sp.simplify(S.T * M * S)
    CR = sp.simplify(S.T * (M * Sdot * q2d + V.subs(phid, phidot)))
    args = (m, Kr, I, Iw, b, r, d, phi, wr, wl)
    return sp.lambdify(args, MR, "numpy"), sp.lambdify(args, CR, "numpy")


@pytest.fixture(scope="module")
def symbolic():
    return symbolic_reduced_model()


def _args(p: RobotParams, phi, wr, wl):
    return (p.m_kg, p.K_r_kgm, p.I_kgm2, p.I_w_kgm2, p.b_m, p.r_m, p.d_m, phi, wr, wl)


@pytest.mark.slow
def test_mass_matrix_and_coriolis_match_symbolic_projection(symbolic):
    MR_f, CR_f = symbolic
    model = ReducedModel(PAPER_PARAMS, "corrected")
    printed = ReducedModel(PAPER_PARAMS, "paper_as_printed")
    worst_m = worst_c = 0.0
    worst_printed = 0.0
    for _ in range(200):
        phi = RNG.uniform(-np.pi, np.pi)
        wr, wl = RNG.uniform(-25, 25, 2)
        MR = np.array(MR_f(*_args(PAPER_PARAMS, phi, wr, wl)), float)
        CR = np.array(CR_f(*_args(PAPER_PARAMS, phi, wr, wl)), float).ravel()
        worst_m = max(worst_m, np.max(np.abs(MR - model.mass_matrix_torque)) / np.max(np.abs(MR)))
        c = model.coriolis_torque(np.array([wr, wl]))
        worst_c = max(worst_c, np.max(np.abs(CR - c)) / max(np.max(np.abs(CR)), 1e-12))
        cp = printed.coriolis_torque(np.array([wr, wl]))
        worst_printed = max(worst_printed, np.max(np.abs(CR - cp)) / max(np.max(np.abs(CR)), 1e-12))
    assert worst_m < 1e-12
    assert worst_c < 1e-10
    # the printed C_1, C_2 are not the projection: off by more than 100 % somewhere
    assert worst_printed > 1.0


@pytest.mark.parametrize("variant", ["paper_as_printed", "corrected"])
def test_printed_inertia_matrix_is_right(variant):
    """M_11, M_12 of each variant equal eq. (17) as printed, typed out with the printed numbers
    (``hand_design.hand_mass_matrix``), and give the kinetic energy of the body quantities
    T = 1/2 m |v_S|^2 - K_r w v_S,lat + 1/2 I w^2 + 1/2 I_w (w_r^2 + w_l^2)."""
    p = PAPER_PARAMS
    model = ReducedModel(p, variant)
    np.testing.assert_allclose(model.mass_matrix_torque, hand_mass_matrix(), rtol=1e-14, atol=0)  # measured: equal
    wr, wl = 3.0, -1.0
    v, w = 0.5 * p.r_m * (wr + wl), p.h * (wr - wl)
    # kinetic energy from body quantities: translation of S plus rotation about S
    vs_lat = p.d_m * w
    T_body = (0.5 * p.m_kg * (v**2 + vs_lat**2) - p.K_r_kgm * w * vs_lat + 0.5 * p.I_kgm2 * w**2
              + 0.5 * p.I_w_kgm2 * (wr**2 + wl**2))
    assert model.kinetic_energy(np.array([wr, wl])) == pytest.approx(T_body, rel=1e-13)


@pytest.mark.parametrize("variant, conserved", [("corrected", True), ("paper_as_printed", False)])
def test_energy_with_zero_torque_and_no_back_emf(variant, conserved):
    """tau = 0, no back-EMF: 1/2 q2'^T M q2' must stay constant along M q2'' + c(q2') = 0."""
    model = ReducedModel(PAPER_PARAMS, variant)
    Minv = np.linalg.inv(model.mass_matrix_torque)

    def rhs(t, w):
        return -Minv @ model.coriolis_torque(w)

    w0 = np.array([8.0, -3.0])
    sol = solve_ivp(rhs, (0, 20.0), w0, method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    ts = np.linspace(0, 20, 401)
    T = model.kinetic_energy(sol.sol(ts).T)
    drift = np.max(np.abs(T - T[0])) / T[0]
    if conserved:
        assert drift < 1e-9
    else:
        assert drift > 1e-2


@pytest.mark.parametrize("variant, homogeneous", [("corrected", True), ("paper_as_printed", False)])
def test_units_coriolis_is_quadratic_in_rates(variant, homogeneous):
    """Units check: a torque from velocity products has units kg m^2 / s^2, so rescaling time by mu
    (all rates / mu) must scale c by 1/mu^2. The printed cubic term (K_r/2) r h^3 (dtheta)^3 has
    units kg m^2/s^3 and breaks this."""
    model = ReducedModel(PAPER_PARAMS, variant)
    w = np.array([6.3, -4.8])  # turning on the spot and driving: every term is present
    for mu in (0.5, 2.0, 10.0):
        lhs = model.coriolis_torque(w / mu)
        rhs = model.coriolis_torque(w) / mu**2
        rel = np.max(np.abs(lhs - rhs)) / np.max(np.abs(rhs))
        if homogeneous:
            assert rel < 1e-12
        else:
            assert rel > 1e-3


@pytest.mark.parametrize("variant", ["corrected", "paper_as_printed"])
def test_N1_jacobian_against_finite_differences(variant):
    model = ReducedModel(PAPER_PARAMS, variant)
    for _ in range(50):
        w = RNG.uniform(-20, 20, 2)
        J = model.N1(w)
        eps = 1e-6
        Jfd = np.column_stack([(model.C_R(w + eps * e) - model.C_R(w - eps * e)) / (2 * eps) for e in np.eye(2)])
        assert np.max(np.abs(J - Jfd)) < 1e-7 * max(1.0, np.max(np.abs(J)))
        # N0 = dC_R/dq2 = 0: C_R does not depend on the wheel angles
        assert np.all(model.N0(w) == 0)


def test_vectorised_forms_agree_with_scalar_forms():
    for variant in ("corrected", "paper_as_printed"):
        model = ReducedModel(PAPER_PARAMS, variant)
        form, cf = model.scalar_coefficients()
        W = RNG.uniform(-20, 20, (20, 2))
        C = model.C_R(W)
        for w, c in zip(W, C):
            assert np.allclose(c_r(form, cf, *w), c, rtol=1e-13, atol=1e-13)


def test_inverse_dynamics_inverts_forward_dynamics():
    model = ReducedModel(PAPER_PARAMS)
    w = RNG.uniform(-10, 10, (30, 2))
    a = RNG.uniform(-50, 50, (30, 2))
    V = model.inverse_dynamics(w, a)
    assert np.allclose(model.wheel_acceleration(w, V), a, rtol=1e-10, atol=1e-9)


def test_back_emf_enters_corrected_C_R_only():
    p = PAPER_PARAMS
    w = np.array([5.0, 5.0])  # straight line: no velocity-product torque
    assert np.allclose(ReducedModel(p).coriolis_torque(w), 0.0)
    assert np.allclose(ReducedModel(p).C_R(w), p.K_m2_Nms / p.K_m1_NmV * w)
    assert np.allclose(ReducedModel(p, "paper_as_printed").C_R(w), 0.0)
