"""The verdicts of the validation report, computed from the numbers beside them.

Each verdict function takes numbers and returns words; the thresholds are the constants below,
so a changed number changes the verdict (``tests/checks/test_validation_report.py`` flips each one).
:func:`claims` applies them to the data of :func:`wmr_mj.checks.validation_report.collect`.
"""

from __future__ import annotations

import math

from wmr_mj.number_text import sig, tiny

__all__ = ["K_REL_TOL", "CONVERGED_WHEEL_ERROR_RAD", "TRACKING_WHEEL_ERROR_RAD", "REPRODUCED_REL_TOL",
           "DRIVABLE_FACTOR", "SUPPLY_V", "certificate_verdict", "lyapunov_verdict", "gain_verdict",
           "converges", "reproduced", "supply_verdict", "error_ratios", "claims", "sig", "tiny", "ratio_range"]

#: The printed K "is" gamma/2 B^T W^-1 when ours matches every printed entry to this relative difference
#: (the printed K has 5 significant digits; 0.1 % leaves room for the rounding of gamma).
K_REL_TOL = 1e-3
#: Wheel errors "converge" (asymptotic tracking) when the final wheel-angle error is below this [rad].
CONVERGED_WHEEL_ERROR_RAD = 1e-6
#: MuJoCo's wheels "track" when their largest wheel-angle error stays below this [rad].
TRACKING_WHEEL_ERROR_RAD = 1e-3
#: A printed tracking figure is "reproduced" when ours is within this relative difference of it.
REPRODUCED_REL_TOL = 0.05
#: A path "can be driven" on the limited supply when its max distance error is at most this many times
#: the unlimited supply's.
DRIVABLE_FACTOR = 10.0
#: The limited supply of the report's supply check [V].
SUPPLY_V = 48.0






def certificate_verdict(max_eig: float) -> bool:
    """Certified: ``W Acl^T + Acl W`` negative definite at every nominal point (largest eigenvalue < 0)."""
    return float(max_eig) < 0.0


def lyapunov_verdict(max_eigs: dict) -> str:
    """Verdict on the common quadratic Lyapunov function from ``{model: [max_eig per scenario]}``."""
    parts = []
    for model, eigs in max_eigs.items():
        ok = [certificate_verdict(e) for e in eigs]
        name = "the corrected model" if model == "corrected" else "the model as printed"
        if all(ok):
            parts.append(f"holds on {name}")
        elif not any(ok):
            parts.append(f"**fails** on {name}")
        else:
            parts.append(f"holds on {name} for {sum(ok)} of {len(ok)} paths only")
    return "; ".join(parts)


def gain_verdict(k_rel: float) -> str:
    """Verdict on "the printed K is gamma/2 B^T W^-1" from our K's largest relative difference."""
    if k_rel <= K_REL_TOL:
        return "holds, with the common B = [0; I] (errata E7)"
    return f"**fails**: our gamma/2 B^T W^-1 differs from the printed K by {sig(k_rel, 2)} (more than {K_REL_TOL:g})"


def converges(final_wheel_error_rad: float) -> bool:
    """Asymptotic tracking of the wheels: the final wheel-angle error is below the threshold."""
    return float(final_wheel_error_rad) < CONVERGED_WHEEL_ERROR_RAD


def reproduced(ours: list, printed: list) -> bool:
    """Every printed figure is matched by ours within :data:`REPRODUCED_REL_TOL`."""
    return all(abs(o - p) <= REPRODUCED_REL_TOL * abs(p) for o, p in zip(ours, printed))


def supply_verdict(max_dist_limited_m: float, max_dist_unlimited_m: float, peak_voltage_v: float) -> str:
    """``"tracks"`` or ``"cannot be driven"`` (or ``"degraded"``) on the limited supply."""
    if max_dist_limited_m <= DRIVABLE_FACTOR * max_dist_unlimited_m:
        return "tracks"
    return "cannot be driven" if peak_voltage_v > SUPPLY_V else "degraded"


def error_ratios(paper: dict, ours: dict) -> list[float]:
    """The paper's three tracking figures over ours (max |ex|, max |ey|, max distance)."""
    return [paper[k] / ours[k] for k in ("max_abs_ex_m", "max_abs_ey_m", "max_dist_m") if k in paper and ours[k] > 0]


def ratio_range(r: list[float]) -> str:
    """``"a to b"`` of ratios, three significant digits."""
    lo, hi = min(r), max(r)
    return f"{float(sig(lo)):g} to {float(sig(hi)):g}"


def _three(m: dict, unit_scale: float = 1.0, fmt: str = ".3f") -> str:
    return " / ".join(format(m[k] * unit_scale, fmt) for k in ("max_abs_ex_m", "max_abs_ey_m", "max_dist_m"))


def claims(data: dict) -> list[dict]:
    """The paper's claims, each with its computed verdict and the evidence (numbers) for it."""
    S = data["scenarios"]
    c, e = S["paper_circle"], S["paper_ellipse"]
    n_pts = c["n_points"]
    out = []
    eigs = {m: [S[n]["certificate_paper_W"][m] for n in S] for m in ("corrected", "paper_as_printed")}
    out.append({
        "claim": "A single static gain K gives a common quadratic Lyapunov function `x^T W^-1 x` (Section III)",
        "verdict": lyapunov_verdict(eigs),
        "evidence": (f"max eig of `W Acl^T + Acl W`, paper's W and gamma, {n_pts} points: corrected "
                     f"{eigs['corrected'][0]:+.3f} (circle), {eigs['corrected'][1]:+.3f} (ellipse); as printed "
                     f"{eigs['paper_as_printed'][0]:+.3f}, {eigs['paper_as_printed'][1]:+.3f} (`wmr-mj design`)")})
    k_ours = max(S[n]["K_rel_ours"] for n in S)
    k_w = max(S[n]["K_rel_from_printed_W"] for n in S)
    out.append({
        "claim": "The printed K is gamma/2 B^T W^-1 (eq. 22)",
        "verdict": gain_verdict(k_ours),
        "evidence": (f"largest relative difference from the printed K: {k_ours:.1e} with our W (exact block "
                     f"structure); {k_w:.2f} from the printed W, whose 4-5 printed digits do not survive the inverse "
                     f"(condition number {c['W_condition_number']:.0f})")})
    wl, wi = c["wheel_error"]["linearised"], c["wheel_error"]["inverse_dynamics"]
    long_ = data["long_run"]
    grows = long_["mujoco_mean_dist_last_quarter_m"] > long_["mujoco_mean_dist_first_quarter_m"]
    tracks = c["closed_loop"]["physics_added"]["max_wheel_angle_error_rad"] < TRACKING_WHEEL_ERROR_RAD
    lin = ("holds" if converges(wl["final_rad"]) else "**does not hold**") + " with the linearised feedforward (eq. 28)"
    inv = ("holds" if converges(wi["final_rad"]) else "**does not hold**") + " with the exact inverse-dynamics feedforward"
    verdict = (f"on the model: {lin}, the wheel errors settle at {tiny(wl['final_rad'], 1e-8)} rad"
               + (" (the feedforward counts the velocity products twice: a constant forcing, errata E7b)"
                  if not converges(wl["final_rad"]) else "")
               + f"; it {inv} (largest wheel error {tiny(wi['max_rad'], 1e-8)} rad, COM error "
               f"{tiny(wi['max_dist_m'], 1e-8)} m, circle). On MuJoCo the wheels {'track' if tracks else '**do not track**'} (max wheel-angle error "
               f"{sig(c['closed_loop']['physics_added']['max_wheel_angle_error_rad'])} rad) but the COM "
               + ("**does not converge**: its mean error over the last quarter of the "
                  if grows else "converges: its mean error over the last quarter of the ")
               + f"{data['long_run_s']:g} s run is {sig(long_['mujoco_mean_dist_last_quarter_m'])} m against "
               f"{sig(long_['mujoco_mean_dist_first_quarter_m'])} m over the first")
    out.append({"claim": "Asymptotic tracking (eq. 30, eta -> 0)", "verdict": verdict,
                "evidence": (f"final COM error on MuJoCo {sig(c['closed_loop']['mujoco']['final_dist_m'])} m (50 s); "
                             f"odometry drift {sig(long_['physics_added']['final_odometry_drift_m'])} m after "
                             f"{data['long_run_s']:g} s; sections 1 and 4")})
    words = []
    for n, label in (("paper_circle", "circle"), ("paper_ellipse", "ellipse")):
        g, p = S[n]["given_start"], S[n]["paper"]
        keys = ("max_abs_ex_m", "max_abs_ey_m", "max_dist_m")
        ok = reproduced([g[k] for k in keys], [p[k] for k in keys])
        words.append(f"the {label}'s are {'reproduced' if ok else '**not reproduced**'} by starting on the printed "
                     f"heading (which ignores the offset d of S): {_three(g)} m" if not words else
                     f"the {label}'s are {'reproduced' if ok else '**not reproduced**'} that way: {_three(g)} m")
    printed = " and ".join(f"{_three(S[n]['paper'], fmt='g')} m ({lab})"
                           for n, lab in (("paper_circle", "circle"), ("paper_ellipse", "ellipse")))
    ratios = "; ".join(f"{ratio_range(error_ratios(S[n]['paper'], S[n]['closed_loop']['analytic']))} times ours on "
                       f"the {lab}" for n, lab in (("paper_circle", "circle"), ("paper_ellipse", "ellipse")))
    out.append({"claim": f"Tracking errors {printed}",
                "verdict": (f"not what the model gives from a feasible start: {c['closed_loop']['analytic']['max_dist_m']:.2e} m "
                            f"and {e['closed_loop']['analytic']['max_dist_m']:.2e} m (the paper's are {ratios}). "
                            + "; ".join(words)[:1].upper() + "; ".join(words)[1:]),
                "evidence": "section 1, `--set simulation.initial_heading=given`"})
    parts = []
    for n, label in (("paper_circle", "circle"), ("paper_ellipse", "ellipse")):
        cl, s48 = S[n]["closed_loop"], S[n]["supply_48v"]
        v = {eng: supply_verdict(s48[eng]["max_dist_m"], cl[eng]["max_dist_m"], cl[eng]["max_abs_voltage_v"])
             for eng in ("analytic", "mujoco")}
        verdict = v["analytic"] if v["analytic"] == v["mujoco"] else f"{v['analytic']} (analytic), {v['mujoco']} (MuJoCo)"
        if "tracks" in verdict:
            verdict = f"still {verdict}" if verdict == "tracks" else verdict
        parts.append(f"the {label} needs {cl['analytic']['max_abs_voltage_v']:.0f} V and "
                     f"{cl['analytic']['max_abs_wheel_rate_rad_s']:.1f} rad/s at the wheel "
                     f"({cl['analytic']['max_abs_wheel_rate_rad_s'] * S[n]['gear_ratio'] * 60 / (2 * math.pi):.0f} rpm "
                     f"at the motor); on {SUPPLY_V:g} V it {'**' + verdict + '**' if 'cannot' in verdict else verdict} "
                     f"(max distance error {sig(s48['analytic']['max_dist_m'])} m analytic, "
                     f"{sig(s48['mujoco']['max_dist_m'])} m MuJoCo)")
    out.append({"claim": "The robot's real parameters drive the paths",
                "verdict": "; ".join(parts),
                "evidence": f"section 1, `--set controller.supply_voltage_v={SUPPLY_V:g}`"})
    return out
