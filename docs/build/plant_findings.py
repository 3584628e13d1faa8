"""The findings of the plant campaigns (payload, motor constants, wheel radii: ``[plant]`` of issue 9), as
paragraphs computed from their rows (never typed), beside predictions computed here from the design
alone: the inertial share of the feedforward voltage (payload), the motors' input gains ``K_m1`` (motor
constants) and the path that rolling without slip gives when the wheels follow the design's wheel
references exactly (wheel radii).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import integrate, optimize, stats

from docs.build.numbers import maybe
from docs.build.robustness_findings import cert_sentence, factor_split

__all__ = ["FINDINGS", "payload", "motor_constants", "wheel_radii", "rolling_drift", "inertial_voltage",
           "back_emf_voltage"]

#: A supply the paper's motors are commonly run from [V] (the circle needs 47.1 V at its peak).
SUPPLY_V = 48.0


def _ref(campaign, n: int = 20001):
    from wmr_mj.design import build_reference

    sc = campaign.nominal
    t = np.linspace(0.0, sc.simulation.duration_s, n)
    return sc, build_reference(sc).sample(t)


def inertial_voltage(campaign) -> tuple[float, float]:
    """``(max |M_R q2''|, max |V_ff|)`` [V] along the nominal reference on the design robot (eq. 19:
    the inertial part of the feedforward and the whole of it, ``M_R q2'' + C_R(q2')``)."""
    from wmr_mj.model.reduced_model import ReducedModel

    sc, s = _ref(campaign)
    m = ReducedModel(sc.robot, sc.model_variant)
    inertial = s.q2ddot @ m.M_R.T
    return float(np.abs(inertial).max()), float(np.abs(inertial + m.C_R(s.q2dot)).max())


def rolling_drift(campaign, r_right_m: float, r_left_m: float, ref=None) -> tuple[float, float]:
    """``(max, final)`` distance [m] of S from its reference when wheels of radii ``r_right_m``,
    ``r_left_m`` roll without slip through the design's wheel references exactly (the odometry drift
    of the mismatch alone; the design's track ``b`` and ``d``). ``ref``: ``_ref(campaign)``, reused."""
    sc, s = ref if ref is not None else _ref(campaign)
    p = sc.robot
    dq = s.q2 - s.q2[0]
    phi = s.phi[0] + (r_right_m * dq[:, 0] - r_left_m * dq[:, 1]) / (2.0 * p.b_m)
    v = 0.5 * (r_right_m * s.q2dot[:, 0] + r_left_m * s.q2dot[:, 1])
    xa = s.x[0] - p.d_m * math.cos(s.phi[0]) + integrate.cumulative_trapezoid(v * np.cos(phi), x=s.t, initial=0.0)
    ya = s.y[0] - p.d_m * math.sin(s.phi[0]) + integrate.cumulative_trapezoid(v * np.sin(phi), x=s.t, initial=0.0)
    dist = np.hypot(xa + p.d_m * np.cos(phi) - s.x, ya + p.d_m * np.sin(phi) - s.y)
    return float(dist.max()), float(dist[-1])


def _ok(rs):
    return [r for r in rs if r["status"] == "ok"]


def payload(campaign, nums: dict) -> str:
    key = "plant.payload_kg"
    inert, peak = inertial_voltage(campaign)
    out = [f"Along the reference the design's feedforward peaks at {peak:.3g} V, of which at most {inert:.3g} V is "
           f"inertial (`M_R q2''`, eq. 19)" + (": the wheels hardly accelerate, the voltage is back-EMF and the "
                                               "Coriolis term, so the payload's mass shows only through them."
                                               if inert < 0.05 * peak else ".")]
    for e, n in nums.items():
        rs = _ok(n["all"])
        sp = factor_split(n["all"], key)
        if not rs:
            out.append(f"**{e}**: no run completed.")
            continue
        heavy = max(rs, key=lambda r: r[key])
        light = min(rs, key=lambda r: r[key])
        rho = stats.spearmanr([r[key] for r in rs], [r[campaign.metric] for r in rs])[0] if len(rs) > 2 else math.nan
        eig = [r["cert_max_eig"] for r in n["all"] if r["cert_max_eig"] == r["cert_max_eig"]]
        s = (f"**{e}**: {n['outcomes']['tracked']} of {n['rows']} samples tracked within "
             f"{campaign.success_threshold * 100:g} cm; `{campaign.metric}` {maybe(light[campaign.metric], ' m')} at "
             f"{light[key]:.3g} kg and {maybe(heavy[campaign.metric], ' m')} at {heavy[key]:.3g} kg (rank correlation "
             f"with the payload {rho:+.2f}), peak voltage {light['max_abs_voltage_v']:.4g} V and "
             f"{heavy['max_abs_voltage_v']:.4g} V.")
        if sp["n_failed"]:
            s += f" Failures from {maybe(sp['failed_min'], ' kg')} up."
        if eig:
            s += f" Certificate value from {min(eig):.3g} to {max(eig):.3g}."
        out.append(s + " " + cert_sentence(n))
    return " ".join(out) + (" The certificate is evaluated on the plant's own reduced model (mass, centre and "
                            "inertia of the payload, docs/plant-model.md), so it sees the payload.")


def _km1(r: dict) -> tuple[float, float]:
    """Input gains ``K_m1`` of the right and left motor relative to the design's (``K_T`` factor / ``R_a`` factor)."""
    return (r["plant.K_T_factor_right"] / r["plant.R_a_factor_right"],
            r["plant.K_T_factor_left"] / r["plant.R_a_factor_left"])


def back_emf_voltage(campaign) -> float:
    """``max N K_b |theta'|`` [V] along the nominal reference: the back-EMF part of the feedforward (eq. 18)."""
    sc, s = _ref(campaign)
    return float(sc.robot.N * sc.robot.K_b_Vs * np.abs(s.q2dot).max())


def motor_constants(campaign, nums: dict) -> str:
    emf = back_emf_voltage(campaign)
    rows = [r for n in nums.values() for r in n["all"]]
    out = ["`K_m1 = N K_T / R_a` scales each column of the input matrix (eq. 24: `B_i = B E_i`); here from "
           f"{min(min(_km1(r)) for r in rows):.3g} to {max(max(_km1(r)) for r in rows):.3g} times the design's. "
           f"The feedforward's back-EMF part is up to {emf:.3g} V a side (`N K_b theta'`, eq. 18): a torque "
           f"constant off by a factor f (K_b with it) leaves (f - 1) times that to the feedback, and unequal "
           f"errors of the two sides turn the robot."]
    for e, n in nums.items():
        rs = n["all"]
        ok = _ok(rs)
        s = f"**{e}**: {n['outcomes']['tracked']} of {n['rows']} samples tracked within {campaign.success_threshold * 100:g} cm"
        if ok:
            m = [r[campaign.metric] for r in ok]
            dkt = np.array([abs(r["plant.K_T_factor_right"] - r["plant.K_T_factor_left"]) for r in ok])
            asym = [abs(math.log(_km1(r)[0] / _km1(r)[1])) for r in ok]
            good = np.array([bool(r["success"]) for r in ok])
            over = sum(r["max_abs_voltage_v"] > SUPPLY_V for r in ok)
            s += (f"; `{campaign.metric}` {min(m):.3g} to {max(m):.3g} m, rank correlation "
                  f"{stats.spearmanr(dkt, m)[0]:+.2f} with the difference of the two torque-constant factors "
                  f"`|f_KT,R - f_KT,L|` and {stats.spearmanr(asym, m)[0]:+.2f} with the mismatch of the input gains "
                  f"`|ln(K_m1,R / K_m1,L)|`")
            if good.any() and (~good).any():
                s += (f"; the samples that tracked had `|f_KT,R - f_KT,L|` up to {dkt[good].max():.3g}, those that "
                      f"failed from {dkt[~good].min():.3g}")
            s += (f". Peak voltage {min(r['max_abs_voltage_v'] for r in ok):.4g} to "
                  f"{max(r['max_abs_voltage_v'] for r in ok):.4g} V: {over} of {len(ok)} runs exceed a "
                  f"{SUPPLY_V:g} V supply (unlimited here, as in the paper).")
        else:
            s += "."
        eig = [(r, r["cert_max_eig"]) for r in rs if r["cert_max_eig"] == r["cert_max_eig"]]
        unc = [r for r in rs if r["certified"] is False]
        if unc and len(eig) > 2:
            side = max((0, 1), key=lambda i: abs(stats.spearmanr([_km1(r)[i] for r, _ in eig], [v for _, v in eig])[0]))
            rho = stats.spearmanr([_km1(r)[side] for r, _ in eig], [v for _, v in eig])[0]
            cert = [_km1(r)[side] for r in rs if r["certified"]]
            bad = [_km1(r)[side] for r in unc]
            name = ("right", "left")[side]
            s += (f" The nominal certificate fails on {len(unc)} samples; its value follows the {name} motor's input "
                  f"gain most (rank correlation {rho:+.2f}): that `K_m1` factor is {min(bad):.3g} to {max(bad):.3g} "
                  f"where it fails, {maybe(min(cert) if cert else None)} to {maybe(max(cert) if cert else None)} where it "
                  f"holds.")
        out.append(s + " " + cert_sentence(n))
    tail = []
    if any(n["cert"]["uncertified_tracked"] for n in nums.values()):
        tail.append("Where a sample the certificate rejects tracked, the certificate (sufficient, not necessary) "
                    "is conservative.")
    if any(n["cert"]["certified_failed"] for n in nums.values()):
        tail.append("Where a certified sample failed, the error is the feedforward's mismatch with the plant (a "
                    "forcing term), which a stability certificate does not bound.")
    return " ".join(out + tail)


def wheel_radii(campaign, nums: dict) -> str:
    kr, kl = "plant.wheel_radius_right_m", "plant.wheel_radius_left_m"
    r0 = campaign.nominal.robot.r_m
    out = ["The controller makes the wheels follow the design robot's wheel angles, so a wheel of another radius "
           "drives another path; rolling without slip through the design's wheel references exactly gives the "
           "drift of the radii alone (computed here for each sample, no simulation)."]
    ref = _ref(campaign)
    for e, n in nums.items():
        ok = _ok(n["all"])
        s = f"**{e}**: {n['outcomes']['tracked']} of {n['rows']} samples tracked within {campaign.success_threshold * 100:g} cm"
        if ok:
            pred = np.array([rolling_drift(campaign, r[kr], r[kl], ref) for r in ok])
            got = np.array([[r["max_dist_m"], r["final_dist_m"]] for r in ok])
            mism = np.array([abs(r[kr] - r[kl]) / r0 for r in ok])
            mean = np.array([abs(0.5 * (r[kr] + r[kl]) - r0) / r0 for r in ok])
            big = pred[:, 0] > 0.01
            err = np.abs(got[:, 0] - pred[:, 0])
            good = np.array([bool(r["success"]) for r in ok])
            s += (f"; `max_dist_m` {got[:, 0].min():.3g} to {got[:, 0].max():.3g} m, the rolling prediction "
                  f"{pred[:, 0].min():.3g} to {pred[:, 0].max():.3g} m; physics minus prediction at most "
                  f"{err.max():.3g} m" + (f" ({(err[big] / pred[big, 0]).max() * 100:.2g} % where the prediction "
                                          f"exceeds 1 cm)" if big.any() else "") +
                  f". Rank correlation of `max_dist_m` with the mismatch of the two radii `|r_R - r_L| / r` "
                  f"{stats.spearmanr(mism, got[:, 0])[0]:+.2f}, with the error of their mean `|(r_R + r_L)/2 - r| / r` "
                  f"{stats.spearmanr(mean, got[:, 0])[0]:+.2f}.")
            if good.any():
                s += (f" The samples that tracked had a mismatch of at most {mism[good].max() * 100:.2g} % and a mean "
                      f"error of at most {mean[good].max() * 100:.2g} %.")
            else:
                s += (f" None tracked: the smallest drift, {got[:, 0].min():.3g} m, came with a mismatch of "
                      f"{mism[got[:, 0].argmin()] * 100:.2g} % and a mean error of {mean[got[:, 0].argmin()] * 100:.2g} %.")
        else:
            s += "."
        out.append(s + " " + cert_sentence(n))
    if campaign.success_threshold is not None:
        def excess(x, mean_only):
            rr, rl = (r0 * (1 + x), r0 * (1 + x)) if mean_only else (r0 * (1 + 0.5 * x), r0 * (1 - 0.5 * x))
            return rolling_drift(campaign, rr, rl, ref)[0] - campaign.success_threshold
        tol = []
        for mean_only in (False, True):
            try:
                tol.append(optimize.brentq(excess, 1e-9, 0.04, args=(mean_only,), xtol=1e-9))
            except ValueError:
                tol.append(math.nan)
        out.append(f"By the rolling prediction a mismatch `|r_R - r_L| / r` of {tol[0] * 100:.2g} % alone, or both "
                   f"wheels {tol[1] * 100:.2g} % large, drifts {campaign.success_threshold * 100:g} cm over this "
                   f"reference.")
    allc = all(n["cert"]["uncertified_tracked"] + n["cert"]["uncertified_failed"] == 0 for n in nums.values())
    tail = (" The certificate is evaluated on the plant's linearisations with unequal wheels (their asymmetric "
            "mass matrix, docs/plant-model.md)" + (", and holds on every sample: it is right about the wheel-angle "
                                                  "errors and says nothing about the drift, which the wheel-only "
                                                  "feedback (eqs. 27-30) never measures." if allc else "."))
    return " ".join(out) + tail


FINDINGS = {"payload_circle": payload, "motor_constants": motor_constants, "wheel_radii": wheel_radii}
