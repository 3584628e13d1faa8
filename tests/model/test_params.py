"""Parameters of Section IV and their derived quantities, recomputed by hand."""

from __future__ import annotations

import dataclasses

import pytest

from wmr_mj.errors import ConfigError
from wmr_mj.model.params import PAPER_PARAMS, RobotParams


def test_derived_quantities():
    p = PAPER_PARAMS
    assert p.m_kg == pytest.approx(34.648 + 2 * 1.556)
    assert p.K_r_kgm == pytest.approx(2 * 1.556 * 0.116 - 34.648 * 0.05)
    assert p.h == pytest.approx(0.096 / 0.414)
    assert p.K_m1_NmV == pytest.approx(91 * 0.0758 / 4.75)
    assert p.K_m2_Nms == pytest.approx(91**2 * 0.0758 / 13.1947 / 4.75)
    # I_p backed out of the printed I = 5.716, and I recomputed from it
    assert p.I_p_kgm2 == pytest.approx(5.716 - 34.648 * 0.05**2 - 2 * 1.556 * (0.207**2 + 0.116**2) - 2 * 0.0354)
    assert p.I_kgm2 == pytest.approx(5.716, rel=1e-14)


def test_back_emf_constant_is_in_V_s_per_rad():
    """In SI units K_b [V s/rad] equals K_T [N m/A]; the printed 1/13.1947 'rad/V-sec' is that, inverted units."""
    assert PAPER_PARAMS.K_b_Vs == pytest.approx(PAPER_PARAMS.K_T_NmA, rel=2e-3)


def test_reference_point_is_not_the_centre_of_mass():
    """With the printed numbers the first moment of mass about S is -K_r != 0: S is not the COM."""
    p = PAPER_PARAMS
    first_moment_about_S = p.m_p_kg * p.delta_m + 2 * p.m_w_kg * (-p.d_m)
    assert first_moment_about_S == pytest.approx(-p.K_r_kgm)
    assert p.com_ahead_of_axle_m == pytest.approx(p.d_m + first_moment_about_S / p.m_kg)
    assert p.com_ahead_of_axle_m - p.d_m == pytest.approx(0.03632, abs=1e-4)
    # S would be the COM if Delta were 2 m_w d / m_p
    q = dataclasses.replace(p, delta_m=2 * p.m_w_kg * p.d_m / p.m_p_kg)
    assert q.K_r_kgm == pytest.approx(0.0, abs=1e-15)


def test_overrides_and_bad_values():
    p = PAPER_PARAMS.with_overrides({"m_p_kg": 30.0})
    assert p.m_p_kg == 30.0 and p.m_kg == pytest.approx(30 + 2 * 1.556)
    with pytest.raises(ConfigError, match="robot.mass"):
        PAPER_PARAMS.with_overrides({"mass": 3.0})
    with pytest.raises(ConfigError, match="robot.r_m"):
        RobotParams(r_m=-0.1)
    with pytest.raises(ConfigError, match="I_total_kgm2"):
        RobotParams(I_total_kgm2=0.1)


def test_parameters_are_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        PAPER_PARAMS.r_m = 0.1


@pytest.mark.parametrize("field, value", [("b_m", True), ("r_m", float("nan")), ("m_w_kg", float("inf")),
                                          ("N", "91"), ("K_T_NmA", None)])
def test_non_numbers_are_rejected(field, value):
    with pytest.raises(ConfigError, match=rf"^robot\.{field}: must be a finite number"):
        RobotParams(**{field: value})


def test_zero_is_rejected_except_for_the_offsets():
    for field in ("b_m", "r_m", "m_p_kg", "m_w_kg", "I_m_kgm2", "I_w_kgm2", "N", "K_T_NmA", "K_b_Vs", "R_a_ohm", "L_m"):
        with pytest.raises(ConfigError, match=rf"^robot\.{field}: must be > 0, got 0"):
            RobotParams(**{field: 0.0})
    # S on the axle and P behind S are geometries, not errors
    assert RobotParams(d_m=0.0).d_m == 0.0 and RobotParams(delta_m=-0.02).delta_m == -0.02
    assert RobotParams(d_m=-0.05).com_ahead_of_axle_m == pytest.approx(-0.05 - RobotParams(d_m=-0.05).K_r_kgm / 37.76)


def test_platform_inertia_must_stay_positive():
    """Binary-exact numbers: m_p Delta^2 = 0.25, 2 m_w (b^2 + d^2) = 1, 2 I_m = 0.5, so I = 1.75 leaves I_p = 0."""
    parts = dict(m_p_kg=1.0, delta_m=0.5, m_w_kg=1.0, b_m=0.5, d_m=0.5, I_m_kgm2=0.25)
    with pytest.raises(ConfigError, match=r"^robot\.I_total_kgm2: 1\.75 leaves a non-positive platform inertia I_p = 0 "):
        RobotParams(I_total_kgm2=1.75, **parts)
    assert RobotParams(I_total_kgm2=2.25, **parts).I_p_kgm2 == 0.5


def test_overrides_take_numbers_only():
    p = PAPER_PARAMS.with_overrides({"N": 50})
    assert p.N == 50.0 and isinstance(p.N, float)
    for bad in (True, "3", [1.0]):
        with pytest.raises(ConfigError, match=r"^robot\.N: must be a number"):
            PAPER_PARAMS.with_overrides({"N": bad})
    with pytest.raises(ConfigError, match=r"^design\.robot_x: unknown key; allowed: I_m_kgm2, "):
        PAPER_PARAMS.with_overrides({"robot_x": 1.0}, where="design")
    assert PAPER_PARAMS.with_overrides({}) == PAPER_PARAMS
