"""The controllers package on small systems whose answers are known by hand: the SQS algorithm's blocks,
gamma_i, the certificate and the runtime law (sign, saturation, per-tick reference)."""

from __future__ import annotations

import numpy as np
import pytest

from controllers import TrackingController, certify, gain_from_W, sqs_design
from controllers.sqs import DesignError, gamma_bounds


def _plant(a: float, c: float = 0.0) -> np.ndarray:
    """A_i = [[0, I], [-c I, -a I]] (2 wheels, decoupled)."""
    return np.block([[np.zeros((2, 2)), np.eye(2)], [-c * np.eye(2), -a * np.eye(2)]])


def test_sqs_blocks_on_a_diagonal_design_by_hand():
    """F = -2 I, Q0 = -4 I: W1 = I (F W1 + W1 F^T = -4 I), W2 = (F W1)^T = -2 I, W3 = R + W2^T W1^-1 W2 = 5 I."""
    d = sqs_design(-2 * np.eye(2), -4 * np.eye(2), np.eye(2), [_plant(1.0)], gamma=10.0)
    np.testing.assert_allclose(d.W1, np.eye(2), atol=1e-14)
    np.testing.assert_allclose(d.W2, -2 * np.eye(2), atol=1e-14)
    np.testing.assert_allclose(d.W3, 5 * np.eye(2), atol=1e-13)
    np.testing.assert_allclose(d.W, np.block([[np.eye(2), -2 * np.eye(2)], [-2 * np.eye(2), 5 * np.eye(2)]]),
                               atol=1e-13)
    # K = gamma/2 B^T W^-1 = 5 [-R^-1 F, R^-1] = [[10, 0, 5, 0], [0, 10, 0, 5]]
    np.testing.assert_allclose(d.K, [[10, 0, 5, 0], [0, 10, 0, 5]], atol=1e-12)
    np.testing.assert_array_equal(d.B, np.vstack([np.zeros((2, 2)), np.eye(2)]))
    assert d.gamma == 10.0 and d.gamma_source == "given"
    assert d.Q0_asymmetry == 0.0
    np.testing.assert_array_equal(d.F, -2 * np.eye(2))
    np.testing.assert_array_equal(d.R, np.eye(2))


def test_gamma_i_by_hand():
    """Per wheel W = [[1, -2], [-2, 5]], A = [[0, 1], [0, -a]], E = e: W A^T + A W = [[-4, 5 + 2a], [5 + 2a, -10a]],
    so gamma_i = (-10 a + (5 + 2a)^2 / 4) / e (Schur complement, step 4)."""
    W = np.kron(np.array([[1.0, -2.0], [-2.0, 5.0]]), np.eye(2))
    for a, e, by_hand in ((1.0, 1.0, 2.25), (3.0, 0.5, 0.5), (-0.5, 2.0, 4.5)):
        g = gamma_bounds(W, [_plant(a)], [e * np.eye(2)], 2)
        assert g[0] == pytest.approx(by_hand, rel=1e-12)
    # vectorised over points, in order
    np.testing.assert_allclose(gamma_bounds(W, [_plant(1.0), _plant(-0.5)], [np.eye(2), 2 * np.eye(2)], 2), [2.25, 4.5])
    # a wheel-coupled E: the largest generalised eigenvalue of (9 I, E), 9 / lambda_min(E)
    E = np.array([[2.0, 0.5], [0.5, 1.0]])
    g = gamma_bounds(W, [_plant(-0.5)], [E], 2)[0]
    assert g == pytest.approx(9.0 / ((3 - np.sqrt(2)) / 2), rel=1e-12)


def test_computed_gamma_and_its_factor():
    """W = [[1, -2], [-2, 5]] per wheel (as above), so gamma_i = -10 a + (5 + 2a)^2 / 4 = 2.25, 0.25, 9 for
    a = 1, 3, -0.5; gamma_min = 9, gamma = 1.5 * 9 = 13.5 and K = gamma/2 [-R^-1 F, R^-1] = 6.75 [[2, 0, 1, 0],
    [0, 2, 0, 1]]."""
    A = [_plant(1.0), _plant(3.0), _plant(-0.5)]
    d = sqs_design(-2 * np.eye(2), -4 * np.eye(2), np.eye(2), A, gamma_factor=1.5)
    np.testing.assert_allclose(d.gamma_i, [2.25, 0.25, 9.0], rtol=1e-12)
    assert d.gamma_min == pytest.approx(9.0, rel=1e-12) and d.gamma_min == d.gamma_i[2]  # the least damped plant
    assert d.gamma == pytest.approx(13.5, rel=1e-12) and d.gamma_source == "computed"
    np.testing.assert_allclose(d.K, 6.75 * np.array([[2.0, 0.0, 1.0, 0.0], [0.0, 2.0, 0.0, 1.0]]), rtol=1e-12)
    # the certificate holds with a margin and fails just below gamma_min
    assert certify(d.W, d.K, A, [d.B] * 3).certified
    K_low = gain_from_W(d.W, 0.99 * d.gamma_min, d.B)
    assert not certify(d.W, K_low, A, [d.B] * 3).certified
    # no feedback needed (gamma_i = 4c - 10a + (5 - c + 2a)^2 / 4 = -0.75 for a = 2.5, c = 1): the computed
    # gamma is the factor itself, still positive
    d2 = sqs_design(-2 * np.eye(2), -4 * np.eye(2), np.eye(2), [_plant(2.5, 1.0)], gamma_factor=1.2)
    assert d2.gamma_i[0] == pytest.approx(-0.75, rel=1e-12) and d2.gamma == 1.2


def test_non_symmetric_Q0_uses_its_symmetric_part():
    Q0 = np.array([[-4.0, 1.0], [-1.0, -4.0]])
    d = sqs_design(-2 * np.eye(2), Q0, np.eye(2), [_plant(1.0)], gamma=1.0)
    np.testing.assert_array_equal(d.Q0, -4 * np.eye(2))
    np.testing.assert_array_equal(d.Q0_given, Q0)
    assert d.Q0_asymmetry == 1.0
    np.testing.assert_allclose(d.W1, np.eye(2), atol=1e-14)


@pytest.mark.parametrize("kwargs, needle", [
    ({"F": np.eye(2)}, "F: A11 \\+ A12 F must be Hurwitz"),
    ({"F": np.zeros((2, 2))}, "Hurwitz"),                       # eigenvalue 0 is not stable
    ({"Q0": np.zeros((2, 2))}, "Q0: its symmetric part must be negative definite"),
    ({"Q0": np.diag([-1.0, 0.0])}, "Q0"),
    ({"R": np.diag([1.0, 0.0])}, "R: must be symmetric positive definite"),
    ({"R": np.array([[1.0, 0.1], [0.0, 1.0]])}, "R: must be symmetric"),
    ({"F": np.eye(3)}, "F: must be 2x2"),
    ({"Q0": np.full((2, 2), np.nan)}, "Q0: must be finite"),
    ({"gamma": 0.0}, "gamma: must be a finite positive number"),
    ({"gamma": np.inf}, "gamma"),
    ({"gamma_factor": 1.0}, "gamma_factor: must be > 1"),
    ({"A_list": []}, "at least one nominal point"),
    ({"A_list": [np.eye(3)]}, "one even size"),
    ({"A_list": [_plant(1.0), np.eye(6)]}, "one even size"),
    ({"A_list": [_plant(1.0), _plant(1.0) + np.eye(4)]}, "A11 and A12 must be the same"),
])
def test_design_errors(kwargs, needle):
    args = {"F": -2 * np.eye(2), "Q0": -4 * np.eye(2), "R": np.eye(2), "A_list": [_plant(1.0)]}
    args.update(kwargs)
    with pytest.raises(DesignError, match=needle):
        sqs_design(args.pop("F"), args.pop("Q0"), args.pop("R"), args.pop("A_list"), **args)


def test_certificate_by_hand():
    """W = I, A_cl = diag(-1, -2, -3, 3 - k): W A^T + A W = 2 A_cl; max eig 2 max(-1, 3 - k)."""
    W = np.eye(4)
    A = [np.diag([-1.0, -2.0, -3.0, 3.0]), np.diag([-5.0, -2.0, -3.0, 0.5])]
    Bm = [np.eye(4)[:, 2:], 2 * np.eye(4)[:, 2:]]
    K = np.array([[0.0, 0, 0, 0], [0, 0, 0, 5.0]])
    c = certify(W, K, A, Bm)
    # point 0: diag(-1, -2, -3, -2) -> -1; point 1: diag(-5, -2, -3, -9.5) -> -2
    np.testing.assert_allclose(c.eig_per_point, [-2.0, -4.0])
    assert c.max_eig == -2.0 and c.certified and c.worst_point == 0 and c.n_points == 2
    assert c.max_closed_loop_real == -1.0
    assert c.closed_loop_eigs.shape == (2, 4)
    c2 = certify(W, 0.5 * K, A, Bm)                    # point 0: 3 - 2.5 = 0.5 > 0
    assert not c2.certified and c2.max_eig == pytest.approx(1.0) and c2.worst_point == 0
    assert c2.max_closed_loop_real == pytest.approx(0.5)
    c3 = certify(W, np.zeros((2, 4)), [A[1]], [Bm[1]])
    assert c3.max_eig == pytest.approx(1.0) and not c3.certified        # exactly 0 would not be certified either
    c4 = certify(W, K * 0.6, A, Bm)                      # point 0: 3 - 3 = 0: not < 0
    assert c4.max_eig == pytest.approx(0.0, abs=1e-12) and not c4.certified


def _ctrl(supply=None):
    K = np.array([[1.0, 2.0, 3.0, 4.0], [5.0, 6.0, 7.0, 8.0]])
    q2_ref = np.array([[1.0, 2.0], [3.0, 4.0]])
    q2dot_ref = np.array([[0.5, -0.5], [1.0, 2.0]])
    v_ff = np.array([[10.0, 20.0], [30.0, 40.0]])
    return TrackingController(K, q2_ref, q2dot_ref, v_ff, supply)


def test_tracking_law_by_hand():
    """V = V_ff + K [q2_ref - q2, q2'_ref - q2'] at the tick's own reference (eqs. 27-30, sign +K)."""
    c = _ctrl()
    # tick 1: e = (3 - 1, 4 - 1) = (2, 3), e' = (1 - 0, 2 - 1) = (1, 1)
    # V_r = 30 + 1*2 + 2*3 + 3*1 + 4*1 = 45; V_l = 40 + 5*2 + 6*3 + 7*1 + 8*1 = 83
    assert c.voltage(1, 1.0, 1.0, 0.0, 1.0) == (45.0, 83.0)
    # tick 0 on the reference: V = V_ff
    assert c.voltage(0, 1.0, 2.0, 0.5, -0.5) == (10.0, 20.0)
    assert c.n_ticks == 2
    fb = c.feedback(np.array([[1.0, 1.0], [3.0, 4.0]]), np.array([[0.0, 1.0], [1.0, 2.0]]))
    # tick 0: e = (0, 1), e' = (0.5, -1.5): [2 + 1.5 - 6, 6 + 3.5 - 12] = [-2.5, -2.5]; tick 1: on the reference
    np.testing.assert_allclose(fb, [[-2.5, -2.5], [0.0, 0.0]])
    np.testing.assert_allclose(c.feedback(np.array([[3.0, 4.0]]), np.array([[1.0, 2.0]]), ticks=np.array([1])),
                               [[0.0, 0.0]])


def test_tracking_saturation():
    c = _ctrl(supply=42.0)
    assert c.voltage(1, 1.0, 1.0, 0.0, 1.0) == (42.0, 42.0)
    assert c.voltage(0, 1.0, 2.0, 0.5, -0.5) == (10.0, 20.0)        # inside the supply: untouched
    assert c.voltage(0, 100.0, 2.0, 0.5, -0.5) == (-42.0, -42.0)    # V_r = 10 - 99, V_l = 20 - 495
    c2 = _ctrl(supply=40.0)
    assert c2.voltage(1, 3.0, 4.0, 1.0, 2.0) == (30.0, 40.0)         # exactly at the supply
    assert c2.supply_voltage_v == 40.0 and _ctrl().supply_voltage_v is None


@pytest.mark.parametrize("kwargs, needle", [
    ({"K": np.ones((2, 3))}, "K: must be a finite 2x4"),
    ({"K": np.full((2, 4), np.nan)}, "K: must be a finite 2x4"),
    ({"v_ff": np.ones((3, 2))}, "must all have shape"),
    ({"q2dot_ref": np.ones((2, 3))}, "must all have shape"),
    ({"supply_voltage_v": 0.0}, "supply_voltage_v"),
    ({"supply_voltage_v": -5.0}, "supply_voltage_v"),
    ({"supply_voltage_v": np.inf}, "supply_voltage_v"),
])
def test_tracking_controller_rejects_bad_input(kwargs, needle):
    args = {"K": np.ones((2, 4)), "q2_ref": np.zeros((2, 2)), "q2dot_ref": np.zeros((2, 2)), "v_ff": np.zeros((2, 2)),
            "supply_voltage_v": None}
    args.update(kwargs)
    with pytest.raises(ValueError, match=needle):
        TrackingController(**args)


def test_certificate_uses_the_symmetric_part():
    """x^T L x < 0 for all x is a condition on the symmetric part of L = W A^T + A W; a W that is not exactly
    symmetric (a rounded print) makes L non-symmetric, and eigvalsh of L itself would read one triangle only."""
    W = np.eye(4) + np.array([[0, 0.3, 0, 0], [-0.3, 0, 0, 0], [0, 0, 0, 0.2], [0, 0, -0.2, 0]])
    A = np.diag([-1.0, -2.0, -3.0, -4.0]) + np.triu(np.ones((4, 4)), 1)
    L = W @ A.T + A @ W
    assert np.max(np.abs(L - L.T)) > 0.1
    c = certify(W, np.zeros((2, 4)), [A], [np.eye(4)[:, 2:]])
    assert c.max_eig == pytest.approx(np.linalg.eigvalsh(0.5 * (L + L.T))[-1], rel=1e-12)
    assert c.max_eig != pytest.approx(np.linalg.eigvalsh(L)[-1], rel=1e-6)
    with pytest.raises(Exception):
        c.max_eig = 0.0                                    # a frozen result


def test_small_supply_voltages_are_allowed():
    c = _ctrl(supply=0.5)
    assert c.voltage(1, 1.0, 1.0, 0.0, 1.0) == (0.5, 0.5)


def _full_lmi_gamma(W, A, E, m):
    """Smallest gamma with lambda_max(W A^T + A W - gamma B E B^T) < 0, by bisection (B = [0; I])."""
    B = np.vstack([np.zeros((m, m)), np.eye(m)])
    lo, hi = -1e4, 1e4
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if np.linalg.eigvalsh(W @ A.T + A @ W - mid * B @ E @ B.T)[-1] < 0 else (mid, hi)
    return hi


def test_gamma_i_in_general_three_inputs_and_a_non_zero_A11():
    """Step 4 is general (any block size, any common A11, A12): gamma_i against bisection on the full
    inequality for three inputs, A11 = -0.5 I and input matrices E_i that couple the inputs."""
    rng = np.random.default_rng(7)
    m = 3
    A = []
    for _ in range(4):
        A.append(np.block([[-0.5 * np.eye(m), np.eye(m)], [rng.normal(0, 1, (m, m)), rng.normal(-2, 1, (m, m))]]))
    E = [np.eye(m) + 0.3 * (lambda X: X @ X.T)(rng.normal(0, 1, (m, m))) for _ in range(4)]
    d = sqs_design(-2 * np.eye(m), -np.eye(m), np.eye(m), A, E, gamma_factor=1.3)
    for Ai, Ei, gi in zip(A, E, d.gamma_i):
        assert gi == pytest.approx(_full_lmi_gamma(d.W, Ai, Ei, m), rel=1e-9, abs=1e-9)
    assert certify(d.W, d.K, A, [np.vstack([np.zeros((m, m)), np.eye(m)]) @ Ei for Ei in E]).certified


def test_default_gamma_factor_and_small_gamma_i():
    """gamma = 1.05 gamma_min by default; a gamma_min between 0 and 1 is used as it is (not raised to 1).
    With a = 2, c = 1.5 per wheel: gamma_i = 4c - 10a + (5 - c + 2a)^2 / 4 = 6 - 20 + 56.25 / 4 = 0.0625."""
    d = sqs_design(-2 * np.eye(2), -4 * np.eye(2), np.eye(2), [_plant(2.0, 1.5)])
    assert d.gamma_i[0] == pytest.approx(0.0625, rel=1e-12)
    assert d.gamma == pytest.approx(1.05 * 0.0625, rel=1e-12)
    with pytest.raises(Exception):
        d.gamma = 1.0                                      # a frozen result


def test_design_error_messages_give_six_decimals():
    with pytest.raises(DesignError, match=r"its eigenvalues are \[1\.123457, -1\.0\]$"):
        sqs_design(np.diag([1.1234567, -1.0]), -np.eye(2), np.eye(2), [_plant(1.0)])
    with pytest.raises(DesignError, match=r"eigenvalues \[-1\.0, 0\.123457\]$"):
        sqs_design(-np.eye(2), np.diag([0.1234567, -1.0]), np.eye(2), [_plant(1.0)])
