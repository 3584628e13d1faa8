"""Each path shape against its formula, its derivatives against finite differences of its position, and
the edge cases of the reference (S on the axle, a path that does not move, a heading that is nearly right)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from wmr_mj.errors import ConfigError
from wmr_mj.model.params import PAPER_PARAMS
from wmr_mj.model.references import (SHAPES, Circle, Ellipse, Lemniscate, PathShape, Reference, StraightLine,
                                     check_given_heading, make_shape)

T = np.linspace(-3.0, 47.0, 1001)
SHAPES_BY_HAND = [
    (Circle(radius_m=2.0, period_s=20.0, center_x_m=1.0, center_y_m=-3.0),
     lambda t: (1 + 2 * np.sin(math.pi * t / 10), -3 + 2 * np.cos(math.pi * t / 10))),
    (Circle(radius_m=2.0, period_s=20.0, direction="counterclockwise"),
     lambda t: (-2 * np.sin(math.pi * t / 10), 2 * np.cos(math.pi * t / 10))),
    (Ellipse(semi_axis_x_m=4.0, semi_axis_y_m=7.0, period_s=40.0, center_x_m=-1.0, center_y_m=2.0),
     lambda t: (-1 + 4 * np.sin(math.pi * t / 20), 2 + 7 * np.cos(math.pi * t / 20))),
    (Lemniscate(amplitude_x_m=6.0, amplitude_y_m=3.0, period_s=60.0, center_x_m=0.5, center_y_m=-0.5),
     lambda t: (0.5 + 6 * np.sin(math.pi * t / 30), -0.5 + 3 * np.sin(math.pi * t / 15))),
    (StraightLine(speed_mps=0.7, heading_rad=0.4, start_x_m=1.0, start_y_m=2.0),
     lambda t: (1 + 0.7 * math.cos(0.4) * t, 2 + 0.7 * math.sin(0.4) * t)),
]


@pytest.mark.parametrize("shape, formula", SHAPES_BY_HAND, ids=lambda x: getattr(x, "name", ""))
def test_position_is_the_formula_and_derivatives_are_derivatives(shape, formula):
    x, y = shape.position(T)
    xf, yf = formula(T)
    np.testing.assert_allclose(x, xf, atol=1e-12)
    np.testing.assert_allclose(y, yf, atol=1e-12)
    eps = 1e-5
    for f, df in ((shape.position, shape.velocity), (shape.velocity, shape.acceleration)):
        num = [(a - b) / (2 * eps) for a, b in zip(f(T + eps), f(T - eps))]
        for n, a in zip(num, df(T)):
            np.testing.assert_allclose(a, n, atol=1e-6)
    # scalar times work as well
    assert np.shape(shape.position(1.5)[0]) == ()


def test_shapes_by_name():
    assert set(SHAPES) == {"circle", "ellipse", "lemniscate", "line"}
    assert make_shape("ellipse", semi_axis_x_m=3.0) == Ellipse(semi_axis_x_m=3.0)
    with pytest.raises(ConfigError, match=r"^reference\.shape: 'spiral' is not one of circle, ellipse, lemniscate, line$"):
        make_shape("spiral")
    assert PathShape().given_heading(T) is None and Lemniscate().given_heading(T) is None
    for method in ("position", "velocity", "acceleration"):
        with pytest.raises(NotImplementedError):
            getattr(PathShape(), method)(T)


def test_printed_headings_as_printed():
    t = np.array([0.0, 5.0, 12.0])
    np.testing.assert_allclose(Circle().given_heading(t), math.pi * t / 25)
    np.testing.assert_allclose(Ellipse().given_heading(t), np.arctan(-3 * np.tan(math.pi * t / 25) / 2))


def test_reference_with_S_on_the_axle():
    """d = 0: S is the axle midpoint, the flat output; the heading is the path tangent and the heading
    acceleration its derivative."""
    p = dataclasses.replace(PAPER_PARAMS, d_m=0.0)
    ref = Reference(Ellipse(), p, 50.0)
    t = np.linspace(0.0, 50.0, 2001)
    s = ref.sample(t)
    vx, vy = Ellipse().velocity(t)
    tangent = np.unwrap(np.arctan2(vy, vx))
    np.testing.assert_allclose(s.phi, tangent + (s.phi[0] - tangent[0]), atol=1e-9)
    assert abs(s.phi[0] - tangent[0]) < 1e-12
    np.testing.assert_allclose(s.phidot, np.gradient(s.phi, t, edge_order=2), atol=2e-4)
    # the wheel accelerations differentiate the wheel rates, here through the d = 0 branch
    np.testing.assert_allclose(s.q2ddot[2:-2], np.gradient(s.q2dot, t, axis=0, edge_order=2)[2:-2], atol=2e-3)
    np.testing.assert_allclose(s.v, np.hypot(vx, vy), rtol=1e-9)
    assert np.all(s.q2[0] == 0.0)                          # wheel angles start at 0 here too
    # the heading acceleration on a fine grid (the d = 0 branch differentiates the tangent rate)
    tf = np.linspace(10.0, 10.2, 201)
    sf = ref.sample(tf)
    np.testing.assert_allclose(sf.q2ddot[5:-5], np.gradient(sf.q2dot, tf, axis=0)[5:-5], atol=1e-6)


def test_a_path_that_does_not_move_is_rejected():
    with pytest.raises(ConfigError, match=r"^reference: the path must move at a non-zero speed$"):
        Reference(StraightLine(speed_mps=0.0), PAPER_PARAMS, 10.0)


def test_reference_samples_carry_every_signal():
    ref = Reference(Circle(), PAPER_PARAMS, 10.0)
    s = ref.sample(np.array([0.0, 2.0, 10.0, 11.0]))          # up to t_end + 1 s
    assert s.q2.shape == s.q2dot.shape == s.q2ddot.shape == (4, 2)
    np.testing.assert_allclose(s.pose, np.column_stack([s.x, s.y, s.phi]))
    # on the circle the axle speed is |phi'| sqrt(R^2 - d^2) (by hand) and S's heading rate is -2 pi / 50
    w, speed_s, d = -2 * math.pi / 50, 2 * math.pi / 50 * 5.0, PAPER_PARAMS.d_m
    np.testing.assert_allclose(s.v, abs(w) * math.sqrt(25 - 0.116**2), rtol=1e-9)
    # The heading is integrated (DOP853, rtol = atol = 1e-12): over these 11 s it stays within 1e-9 rad of the
    # exact phi(0) + w t. The heading rate is computed from it through the constraint, phi' = (-x' sin phi +
    # y' cos phi) / d, which turns a heading error dphi into a rate error of up to |S's speed| / d * dphi, i.e.
    # 43 |w| dphi here: the rate is guaranteed to 43e-9 relative, not to the integrator's tolerance.
    dense = ref.sample(np.linspace(0.0, 11.0, 1101))
    assert np.max(np.abs(np.unwrap(dense.phi) - dense.phi[0] - w * dense.t)) < 1e-9
    amplification = speed_s / d / abs(w)
    assert amplification == pytest.approx(43.1, abs=0.05)
    np.testing.assert_allclose(dense.phidot, w, rtol=amplification * 1e-9)
    np.testing.assert_allclose(s.phidot, w, rtol=amplification * 1e-9)
    np.testing.assert_allclose(s.q2ddot, 0.0, atol=1e-9)
    assert np.all(np.diff(s.q2[:, 0]) > 0)
    assert ref.t_end_s == 10.0 and ref.shape == Circle() and ref.params is PAPER_PARAMS
    # a scalar time is a one-row sample
    assert ref.sample(3.0).q2.shape == (1, 2)


class _Offset(Circle):
    """The feasible heading of the paper's circle plus a fixed offset (a printed heading nearly right)."""

    offset = 0.0

    def given_heading(self, t):
        return np.asarray(_FEASIBLE(t)) + self.offset


_REF = Reference(Circle(), PAPER_PARAMS, 50.0)
_FEASIBLE = lambda t: _REF.sample(t).phi  # noqa: E731


@pytest.mark.parametrize("offset, agrees", [(0.0, True), (0.05, True), (0.5, False), (math.pi, False)])
def test_given_heading_tolerance(offset, agrees):
    shape = _Offset()
    object.__setattr__(shape, "offset", offset)
    t = np.linspace(0.0, 50.0, 501)
    hc = check_given_heading(shape, _REF.sample(t))
    assert hc.agrees is agrees
    assert hc.max_error_rad == pytest.approx(abs(math.remainder(offset, 2 * math.pi)), abs=1e-9)
    if agrees:
        assert hc.message.startswith("given heading agrees with the path (max difference")
    assert check_given_heading(shape, _REF.sample(t), tol_rad=0.6).agrees is (offset < 0.6)
    # pi off is the same line traversed backwards: it agrees once unwrapped by pi
    assert hc.agrees_mod_pi is (offset in (0.0, 0.05, math.pi))
    if offset == math.pi:
        assert "only after unwrapping its arctan branches by pi" in hc.message
    if offset == 0.5:
        assert hc.message.startswith("given heading disagrees with the direction of travel by up to 0.500 rad")
        assert "it turns clockwise while the path is travelled clockwise" in hc.message


def test_a_shape_without_a_printed_heading_is_not_checked():
    ref = Reference(Lemniscate(), PAPER_PARAMS, 5.0)
    assert check_given_heading(ref.shape, ref.sample(np.array([0.0, 1.0]))) is None


def test_shape_defaults_are_the_documented_ones():
    """README, scenario table: circle 5 m / 50 s clockwise, ellipse 10 x 15 m / 50 s, lemniscate 6 x 3 m / 60 s,
    line 0.5 m/s along x from the origin."""
    assert dataclasses.astuple(Circle()) == (5.0, 50.0, 0.0, 0.0, "clockwise")
    assert dataclasses.astuple(Ellipse()) == (10.0, 15.0, 50.0, 0.0, 0.0)
    assert dataclasses.astuple(Lemniscate()) == (6.0, 3.0, 60.0, 0.0, 0.0)
    assert dataclasses.astuple(StraightLine()) == (0.5, 0.0, 0.0, 0.0)
    for shape in (Circle(), Ellipse(), Lemniscate(), StraightLine()):
        with pytest.raises(dataclasses.FrozenInstanceError):
            shape.period_s = 1.0


@pytest.mark.parametrize("shape", [Circle(), Circle(radius_m=2.0, period_s=30.0, direction="counterclockwise")],
                         ids=["clockwise", "counterclockwise"])
def test_warm_up_starts_on_the_steady_heading(shape):
    """On a circle the start guess psi - asin(d psi' / |v|) is the steady heading itself: with (almost) no
    warm-up the heading at t = 0 is already tangent -+ asin(d / R)."""
    ref = Reference(shape, PAPER_PARAMS, 1.0, warmup_s=1e-9)
    s = ref.sample(np.array([0.0]))
    vx, vy = shape.velocity(0.0)
    sign = 1.0 if shape.direction == "clockwise" else -1.0
    steady = math.atan2(vy, vx) + sign * math.asin(0.116 / shape.radius_m)
    assert math.remainder(s.phi[0] - steady, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)


def test_the_message_says_where_and_which_way():
    """The paper's circle: the printed heading turns counterclockwise, the path clockwise, and the largest
    difference (near pi) is at t = 12.6 s on a 0.1 s grid (2 pi t / 25 - asin(d/R) = pi at t = 12.59 s)."""
    t = np.linspace(0.0, 50.0, 501)
    hc = check_given_heading(Circle(), _REF.sample(t))
    assert "(at t = 12.60 s): it turns counterclockwise while the path is travelled clockwise" in hc.message


class _LemniscateOffset(Lemniscate):
    def given_heading(self, t):
        return Reference(Lemniscate(), PAPER_PARAMS, 10.0).sample(t).phi + 0.5


def test_turn_sense_is_from_start_to_end():
    """The first 10 s of the figure-eight first turn counterclockwise, then clockwise for longer: the sense
    reported is the net one (start to end), for the printed heading and for the path."""
    s = Reference(Lemniscate(), PAPER_PARAMS, 10.0).sample(np.linspace(0.0, 10.0, 101))
    assert s.phi[1] > s.phi[0] and s.phi[-1] < s.phi[0]
    hc = check_given_heading(_LemniscateOffset(), s)
    assert "it turns clockwise while the path is travelled clockwise" in hc.message


def test_tolerance_is_inclusive():
    t = np.linspace(0.0, 50.0, 501)
    s = Reference(Ellipse(), PAPER_PARAMS, 50.0).sample(t)
    hc = check_given_heading(Ellipse(), s)
    exact = check_given_heading(Ellipse(), s, tol_rad=hc.max_error_mod_pi_rad)
    assert exact.agrees_mod_pi and not exact.agrees
    shape = _Offset()
    object.__setattr__(shape, "offset", 0.25)
    hc2 = check_given_heading(shape, _REF.sample(t))
    assert check_given_heading(shape, _REF.sample(t), tol_rad=hc2.max_error_rad).agrees


def test_half_a_lap_of_the_ellipse_agrees_modulo_pi():
    """The branch offset (a multiple of pi) is taken at t = 0, not at the end of the run."""
    t = np.linspace(0.0, 25.0, 251)
    hc = check_given_heading(Ellipse(), Reference(Ellipse(), PAPER_PARAMS, 25.0).sample(t))
    assert hc.agrees_mod_pi and hc.max_error_mod_pi_rad < 0.03


@pytest.mark.parametrize("direction", ["clockwise", "counterclockwise"])
def test_a_path_tighter_than_d_still_has_a_reference(direction):
    """A circle of radius 0.1 m < d: the start guess asin(d psi'/|v|) is clipped to a quarter turn, phi(-10 s) =
    psi -/+ pi/2 (the path's tangent less a quarter turn towards the turn). The heading is that of the constraint
    ODE phi' = (-x_S' sin phi + y_S' cos phi) / d integrated here from that start, and the samples satisfy the
    constraint S_1(phi) q2' = (x_S', y_S', phi') (eq. 16)."""
    from scipy.integrate import solve_ivp

    from wmr_mj.model.kinematics import S1

    shape = Circle(radius_m=0.1, period_s=20.0, direction=direction)
    t = np.linspace(0.0, 5.0, 11)
    s = Reference(shape, PAPER_PARAMS, 5.0).sample(t)
    d = PAPER_PARAMS.d_m

    def rhs(tt, z):
        vx, vy = (float(a) for a in shape.velocity(tt))
        return [(-vx * np.sin(z[0]) + vy * np.cos(z[0])) / d]

    vx0, vy0 = (float(a) for a in shape.velocity(-10.0))  # the reference's warm-up starts at -10 s
    turn = 1.0 if direction == "counterclockwise" else -1.0
    start = np.arctan2(vy0, vx0) - turn * np.pi / 2
    own = solve_ivp(rhs, (-10.0, 5.0), [start], method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    # measured 1.7e-11 and 1.9e-11 rad; a start 0.1 rad off the quarter turn gives 0.38 to 0.68 rad
    np.testing.assert_allclose(s.phi, own.sol(t)[0], rtol=0, atol=1e-10)
    vx, vy = shape.velocity(t)
    residual = [S1(s.phi[i], PAPER_PARAMS) @ s.q2dot[i] - [vx[i], vy[i], s.phidot[i]] for i in range(len(t))]
    assert np.max(np.abs(residual)) < 1e-12  # measured 5.6e-17


def test_samples_and_checks_are_frozen():
    s = _REF.sample(np.array([0.0]))
    hc = check_given_heading(Circle(), _REF.sample(np.array([0.0, 1.0])))
    for obj, field in ((s, "phi"), (hc, "agrees")):
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(obj, field, None)


_REF60 = Reference(Lemniscate(), PAPER_PARAMS, 60.0)


class _Lemniscate60Offset(Lemniscate):
    def given_heading(self, t):
        return _REF60.sample(t).phi + 0.5


@pytest.mark.parametrize("times", [[0.0, 0.1, 45.0], [0.0, 30.1, 45.0]])
def test_turn_sense_uses_the_first_and_the_last_sample(times):
    """On the figure-eight the heading first rises, falls to -4.71 rad at 30.1 s and is back to -1.6 rad at
    45 s: the net turn from 0 to 45 s is clockwise, though the first step (0 to 0.1 s) and the last one
    (30.1 to 45 s) turn counterclockwise."""
    s = _REF60.sample(np.array(times))
    assert s.phi[-1] < s.phi[0] and (s.phi[1] > s.phi[0] or s.phi[-1] > s.phi[1])
    hc = check_given_heading(_Lemniscate60Offset(), s)
    assert "it turns clockwise while the path is travelled clockwise" in hc.message


def test_reference_with_S_on_the_axle_starts_on_the_tangent():
    p = dataclasses.replace(PAPER_PARAMS, d_m=0.0)
    s = Reference(StraightLine(speed_mps=0.7, heading_rad=0.4), p, 5.0).sample(np.array([0.0, 5.0]))
    np.testing.assert_allclose(s.phi, 0.4, atol=1e-12)
    assert np.all(s.q2[0] == 0.0)
