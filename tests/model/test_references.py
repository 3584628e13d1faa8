"""Feasible references: the nonholonomic constraint, the paper's paths, headings and wheel angles."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wmr_mj.model.kinematics import S1
from wmr_mj.model.params import PAPER_PARAMS
from wmr_mj.model.references import Circle, Ellipse, Lemniscate, Reference, StraightLine, check_given_heading

P = PAPER_PARAMS
T = np.linspace(0.0, 50.0, 2001)
SHAPES = [Circle(), Ellipse(), Lemniscate(), StraightLine(speed_mps=0.7, heading_rad=0.4),
          Circle(radius_m=2.0, period_s=30.0, direction="counterclockwise")]


@pytest.fixture(scope="module", params=SHAPES, ids=lambda s: f"{s.name}")
def ref(request):
    return Reference(request.param, P, 50.0)


def test_constraint_residual(ref):
    """S_1(phi) q2' (eq. 16) reproduces the path's analytic velocity and the heading rate;
    the lateral velocity of the axle midpoint is zero."""
    s = ref.sample(T)
    vx, vy = ref.shape.velocity(T)
    worst = 0.0
    for i in range(len(T)):
        q1dot = S1(s.phi[i], P) @ s.q2dot[i]
        worst = max(worst, abs(q1dot[0] - vx[i]), abs(q1dot[1] - vy[i]), abs(q1dot[2] - s.phidot[i]))
    assert worst <= 1e-9
    # axle midpoint O1 = S - d e_phi moves along e_phi only
    lat = -(vx + P.d_m * np.sin(s.phi) * s.phidot) * np.sin(s.phi) + (vy - P.d_m * np.cos(s.phi) * s.phidot) * np.cos(s.phi)
    assert np.max(np.abs(lat)) <= 1e-9


def test_heading_rate_and_wheel_angles_are_integrals(ref):
    """phi' is the derivative of the sampled phi; wheel angles integrate the wheel rates; q2'' differentiates q2'."""
    t = np.linspace(0.0, 50.0, 50001)
    s = ref.sample(t)
    dt = t[1] - t[0]
    dphi = np.gradient(s.phi, dt, edge_order=2)
    assert np.max(np.abs(dphi - s.phidot)[2:-2]) < 1e-6
    q2_int = s.q2[0] + np.concatenate([[[0.0, 0.0]], np.cumsum(0.5 * dt * (s.q2dot[1:] + s.q2dot[:-1]), axis=0)])
    assert np.max(np.abs(q2_int - s.q2)) < 1e-5
    dq2 = np.gradient(s.q2dot, dt, axis=0, edge_order=2)
    assert np.max(np.abs(dq2 - s.q2ddot)[2:-2]) < 1e-5
    assert np.all(s.q2[0] == 0.0)


def test_paper_circle_path_and_heading_offset():
    ref = Reference(Circle(), P, 50.0)
    s = ref.sample(T)
    assert np.max(np.abs(s.x - 5 * np.sin(np.pi * T / 25))) < 1e-12
    assert np.max(np.abs(s.y - 5 * np.cos(np.pi * T / 25))) < 1e-12
    # clockwise travel: the tangent is -pi t/25; S ahead of the axle turns the heading outward by asin(d/R)
    tangent = -np.pi * T / 25
    assert np.max(np.abs(s.phi - (tangent + math.asin(P.d_m / 5.0)))) < 1e-9
    # axle speed and yaw rate are constant on the circle
    assert np.ptp(s.q2dot[:, 0]) < 1e-7 and np.ptp(s.q2dot[:, 1]) < 1e-7


def test_paper_circle_printed_heading_is_detected_as_wrong():
    ref = Reference(Circle(), P, 50.0)
    hc = check_given_heading(ref.shape, ref.sample(T))
    assert not hc.agrees and not hc.agrees_mod_pi
    assert hc.max_error_rad > 3.0
    assert "counterclockwise" in hc.message and "clockwise" in hc.message


def test_paper_ellipse_printed_heading_agrees_only_modulo_pi_and_is_unwrapped():
    ref = Reference(Ellipse(), P, 50.0)
    s = ref.sample(T)
    assert np.max(np.abs(s.x - 10 * np.sin(np.pi * T / 25))) < 1e-12
    assert np.max(np.abs(s.y - 15 * np.cos(np.pi * T / 25))) < 1e-12
    hc = check_given_heading(ref.shape, s)
    assert not hc.agrees and hc.agrees_mod_pi
    assert hc.max_error_mod_pi_rad < 0.03  # only the offset d of S remains
    # our heading is continuous (unwrapped): no jumps of pi
    assert np.max(np.abs(np.diff(s.phi))) < 0.01
    assert s.phi[-1] - s.phi[0] == pytest.approx(-2 * np.pi, abs=1e-6)


def test_periodic_start():
    """The warm-up puts the heading on its periodic solution: phi(T) = phi(0) - 2 pi on the ellipse."""
    ref = Reference(Ellipse(), P, 50.0)
    s = ref.sample(np.array([0.0, 50.0]))
    assert s.phi[1] - s.phi[0] == pytest.approx(-2 * np.pi, abs=1e-9)
    assert np.allclose(s.q2dot[0], s.q2dot[1], atol=1e-9)
