"""The eq. (28) feedforward with hand-built numbers: every term, at its own tick, and the setup that feeds it
to the controller."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from controllers import linearised_feedforward
from wmr_mj.engines.setup import feedforward_voltages
from wmr_mj.model.linearization import linearise
from wmr_mj.model.params import PAPER_PARAMS
from wmr_mj.model.reduced_model import ReducedModel
from wmr_mj.model.references import ReferenceSamples

# three ticks, every matrix non-symmetric and different per tick, every signal different per tick
N2 = np.array([[2.0, 1.0], [0.0, 3.0]])
N1 = np.array([[[1.0, 0.0], [0.0, 1.0]], [[0.0, 2.0], [1.0, 0.0]], [[1.0, -1.0], [2.0, 1.0]]])
N0 = np.array([[[0.0, 0.0], [0.0, 0.0]], [[1.0, 0.0], [0.0, 0.0]], [[0.0, 0.0], [0.0, -1.0]]])
Q2 = np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]])
Q2DOT = np.array([[1.0, -1.0], [2.0, 0.0], [0.0, 3.0]])
Q2DDOT = np.array([[10.0, 20.0], [-10.0, 0.0], [0.0, 100.0]])
#: By hand, tick by tick: N2 q2'' + N1 q2' + N0 q2
#:   k=0: [2*10+1*20, 3*20] + [1, -1] + [0, 0]                 = [41, 59]
#:   k=1: [2*-10+0, 0] + [0*2+2*0, 1*2+0] + [1*3, 0]           = [-17, 2]
#:   k=2: [0+100, 300] + [1*0-1*3, 2*0+1*3] + [0, -1*6]        = [97, 297]
EXPECTED = np.array([[41.0, 59.0], [-17.0, 2.0], [97.0, 297.0]])


def test_linearised_feedforward_by_hand():
    V = linearised_feedforward(N2, N1, N0, Q2, Q2DOT, Q2DDOT)
    np.testing.assert_array_equal(V, EXPECTED)
    # N2 given per tick gives the same
    np.testing.assert_array_equal(linearised_feedforward(np.broadcast_to(N2, (3, 2, 2)), N1, N0, Q2, Q2DOT, Q2DDOT),
                                  EXPECTED)


def test_each_term_of_eq_28_counts_at_its_own_tick():
    """Dropping a term or lagging it one tick changes the numbers."""
    V = linearised_feedforward(N2, N1, N0, Q2, Q2DOT, Q2DDOT)
    no_acc = linearised_feedforward(N2, N1, N0, Q2, Q2DOT, 0 * Q2DDOT)
    np.testing.assert_array_equal(V - no_acc, Q2DDOT @ N2.T)     # the N2 q2'' term, tick by tick
    no_rate = linearised_feedforward(N2, N1, N0, Q2, 0 * Q2DOT, Q2DDOT)
    np.testing.assert_array_equal(V - no_rate, np.einsum("nij,nj->ni", N1, Q2DOT))
    no_angle = linearised_feedforward(N2, N1, N0, 0 * Q2, Q2DOT, Q2DDOT)
    np.testing.assert_array_equal(V - no_angle, [[0.0, 0.0], [3.0, 0.0], [0.0, -6.0]])
    lagged = np.vstack([Q2DDOT[:1], Q2DDOT[:-1]])
    assert not np.allclose(linearised_feedforward(N2, N1, N0, Q2, Q2DOT, lagged), V)


def _samples(q2dot, q2ddot, q2=None) -> ReferenceSamples:
    n = len(q2dot)
    z = np.zeros(n)
    return ReferenceSamples(t=np.arange(n) * 0.5, x=z, y=z, phi=z, phidot=z, v=z,
                            q2=np.zeros((n, 2)) if q2 is None else q2, q2dot=np.asarray(q2dot, float),
                            q2ddot=np.asarray(q2ddot, float))


@pytest.mark.parametrize("variant", ["corrected", "paper_as_printed"])
def test_feedforward_voltages_of_the_robot_by_hand(variant):
    """Eq. (28) on the robot: M_R q2'' + N_1(q2') q2' (N_0 = 0), tick by tick, with M_R and C_R typed out from the
    paper (``hand_design``: corrected C_R; ``printed_eq17``: C_R as printed) and N_1 by central differences of
    that C_R; C_R is quadratic plus linear in q2', so N_1 q2' = 2 c / K_m1 + K_m2/K_m1 q2' (Euler) for the
    corrected model: eq. (28) counts c twice."""
    from hand_design import hand_C_R, hand_mass_matrix
    from printed_eq17 import printed_C_R

    model = ReducedModel(PAPER_PARAMS, variant)
    hand_C = hand_C_R if variant == "corrected" else printed_C_R
    M_hand = hand_mass_matrix() / (91 * 0.0758 / 4.75)  # eq. (19): M / K_m1
    q2dot = np.array([[6.0, 7.0], [5.0, -2.0], [0.0, 4.0], [8.0, 8.0]])
    q2ddot = np.array([[1.0, 0.0], [0.0, -3.0], [2.5, 1.0], [-4.0, 0.5]])
    ticks = _samples(q2dot, q2ddot, q2=np.arange(8.0).reshape(4, 2))
    V = feedforward_voltages(model, "linearised", ticks)
    inv = feedforward_voltages(model, "inverse_dynamics", ticks)
    eps = 1e-4
    for k in range(4):
        J = np.column_stack([(hand_C(q2dot[k] + eps * e) - hand_C(q2dot[k] - eps * e)) / (2 * eps) for e in np.eye(2)])
        # measured 2.9e-10 V (corrected) and 3.7e-11 V (printed) off, of |V| up to 56 V; bound 3x the larger
        np.testing.assert_allclose(V[k], M_hand @ q2ddot[k] + J @ q2dot[k], rtol=0, atol=1e-9)
        np.testing.assert_allclose(inv[k], M_hand @ q2ddot[k] + hand_C(q2dot[k]), rtol=0, atol=1e-12)  # 1.4e-14
    if variant == "corrected":
        km1, ke = PAPER_PARAMS.K_m1_NmV, 91 / 13.1947
        c = model.coriolis_torque(q2dot)
        np.testing.assert_allclose(V, q2ddot @ model.M_R.T + 2 * c / km1 + ke * q2dot, rtol=1e-12, atol=1e-12)
    # with either model eq. (28) also differs from the inverse dynamics where c != 0 (measured 0.72 V and 0.98 V)
    c_R = model.coriolis_torque(q2dot) / PAPER_PARAMS.K_m1_NmV
    assert np.max(np.abs(V - inv)) > 0.1 * np.max(np.abs(c_R))


def test_setup_feeds_the_controller_the_feedforward_of_each_tick(circle_setup):
    """The controller's V_ff at tick k is eq. (28) at the reference of tick k (no lag, no other model)."""
    s = circle_setup
    nom = linearise(s.model, s.ticks.t, s.ticks.q2dot)
    expected = np.einsum("nij,nj->ni", nom.N2, s.ticks.q2ddot) + np.einsum("nij,nj->ni", nom.N1, s.ticks.q2dot)
    np.testing.assert_allclose(s.feedforward_v, expected, rtol=1e-12, atol=1e-10)
    assert s.feedforward_v.shape == (s.n_ticks + 1, 2)
    # one tick carved out and recomputed by hand at its own reference
    k = 12345
    one = dataclasses.replace(s.ticks, **{f.name: getattr(s.ticks, f.name)[k:k + 1]
                                          for f in dataclasses.fields(s.ticks)})
    np.testing.assert_allclose(feedforward_voltages(s.model, "linearised", one)[0], s.feedforward_v[k], rtol=1e-13)


def test_linearise_builds_eq_26():
    model = ReducedModel(PAPER_PARAMS)
    q2dot = np.array([[6.0, 7.0], [1.0, -2.0]])
    nom = linearise(model, np.array([0.0, 1.0]), q2dot)
    assert len(nom) == 2
    np.testing.assert_array_equal(nom.t, [0.0, 1.0])
    Minv = np.linalg.inv(model.M_R)
    for i in range(2):
        N1 = model.N1(q2dot[i])
        np.testing.assert_allclose(nom.N2[i], model.M_R, rtol=1e-15)
        np.testing.assert_allclose(nom.N1[i], N1, rtol=1e-15)
        np.testing.assert_array_equal(nom.N0[i], np.zeros((2, 2)))
        np.testing.assert_allclose(nom.A[i], np.block([[np.zeros((2, 2)), np.eye(2)], [np.zeros((2, 2)), -Minv @ N1]]),
                                   rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(nom.B[i], np.vstack([np.zeros((2, 2)), Minv]), rtol=1e-12)
        np.testing.assert_allclose(nom.E[i], Minv, rtol=1e-12)
    # a single point given as a vector
    one = linearise(model, 0.0, np.array([6.0, 7.0]))
    assert one.A.shape == (1, 4, 4) and one.q2dot.shape == (1, 2)
    with pytest.raises(dataclasses.FrozenInstanceError):
        one.t = None


def test_linearise_with_a_nonzero_N0():
    """Eq. (26) in general (the robot's N_0 is 0): a model stand-in whose C_R depends on q2 as well."""

    class Stub:
        M_R = np.array([[2.0, 1.0], [1.0, 3.0]])

        def N1(self, q2dot):
            return np.broadcast_to(np.array([[1.0, 0.5], [0.0, 2.0]]), np.shape(q2dot)[:-1] + (2, 2)).copy()

        def N0(self, q2dot):
            return np.broadcast_to(np.array([[4.0, 0.0], [1.0, 5.0]]), np.shape(q2dot)[:-1] + (2, 2)).copy()

    nom = linearise(Stub(), np.array([0.0]), np.array([[1.0, 2.0]]))
    Minv = np.linalg.inv(Stub.M_R)
    np.testing.assert_allclose(nom.A[0, 2:4, 0:2], -Minv @ Stub().N0(np.zeros(2)), rtol=1e-14)
    np.testing.assert_allclose(nom.A[0, 2:4, 2:4], -Minv @ Stub().N1(np.zeros(2)), rtol=1e-14)
    np.testing.assert_array_equal(nom.A[0, 0:2], [[0, 0, 1, 0], [0, 0, 0, 1]])
    np.testing.assert_array_equal(nom.B[0, 0:2], np.zeros((2, 2)))
