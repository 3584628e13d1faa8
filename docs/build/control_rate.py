"""``docs/control-rate.md``, generated: ``python -m docs.build control-rate`` writes it, ``--check`` checks it.

Every number and every verdict of the document is computed here from the runs of
:func:`wmr_mj.checks.control_rate_study.study` with the fixed settings :data:`DOC_CASES`; the prose only
connects them. The runs are deterministic, so ``--check`` compares the text exactly (no wall times).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from docs.build.numbers import hz as _hz, ms as _ms, words as _words
from docs.build.sections import section_text, update_copies, update_document
from wmr_mj.checks.control_rate_study import STABLE_WHEEL_ERROR_RAD, TABLE_HEADER, format_row, study

__all__ = ["DOC_CASES", "DOC_TIMESTEPS_MS", "DOC_DURATION_S", "collect", "render", "build", "summary", "headline",
           "COMMAND", "DOCUMENT"]

#: (packaged scenario, label, control periods [ms]) of the document.
DOC_CASES = (
    ("paper_circle", "circle (paper IV-A)", (0.5, 1, 1.3, 1.4, 1.5, 2)),
    ("paper_ellipse", "ellipse (paper IV-B)", (0.5, 0.8, 1, 1.05, 1.1, 1.2, 1.5)),
)
DOC_TIMESTEPS_MS = (0.25,)
DOC_DURATION_S = 10.0
COMMAND = "python -m docs.build control-rate"
DOCUMENT = Path("docs/control-rate.md")
_EPS = 1e-12


def collect(progress=None) -> dict:
    """Run the study of every case of :data:`DOC_CASES`; also the wheels' contact time constant."""
    from wmr_mj.plant import build_model
    from wmr_mj.scenario.loading import load_scenario, packaged_scenario

    out = {"cases": []}
    for i, (name, label, periods) in enumerate(DOC_CASES):
        sc = load_scenario(packaged_scenario(name))
        sub = (lambda f, i=i: progress((i + f) / len(DOC_CASES))) if progress else None
        res = study(sc, [p * 1e-3 for p in periods], [s * 1e-3 for s in DOC_TIMESTEPS_MS], DOC_DURATION_S, sub)
        res["label"] = label
        res["periods_ms"] = list(periods)
        out["cases"].append(res)
        if i == 0:
            m = build_model(sc)
            out["wheel_solref_timeconst_s"] = float(m.geom("wheel_right_collision").solref[0])
    return out


def summary(case: dict) -> dict:
    """The computed findings of one case: slowest stable and first unstable period per engine, agreement."""
    rows = case["rows"]
    ana = {r["control_period_s"]: r["stable"] for r in rows if r["engine"] == "analytic"}
    conv = {r["control_period_s"]: r for r in rows
            if r["engine"] == "mujoco" and abs(r["physics_timestep_s"] - r["control_period_s"] / 4) < _EPS}
    T_lin = case["linear_limit_s"]

    def slowest(d):
        ok = [T for T, s in d.items() if s]
        return max(ok) if ok else None

    def first_bad(d):
        bad = [T for T, s in d.items() if not s]
        return min(bad) if bad else None

    a_ok, a_bad = slowest(ana), first_bad(ana)
    m_ok = slowest({T: r["stable"] for T, r in conv.items()})
    m_bad = first_bad({T: r["stable"] for T, r in conv.items()})
    agree = all(x is not None for x in (a_ok, a_bad, m_ok, m_bad)) and a_ok <= T_lin < a_bad and m_ok <= T_lin < m_bad
    # MuJoCo's verdict at dt = T_c / j against the linear one, per j
    wrong = {}
    for j in (1, 2, 4):
        wrong[j] = sorted(r["control_period_s"] for r in rows if r["engine"] == "mujoco"
                          and abs(r["physics_timestep_s"] - r["control_period_s"] / j) < _EPS
                          and r["stable"] != (r["linear_rho"] < 1.0))
    Td = case["default_control_period_s"]
    at_default = [r for r in rows if abs(r["control_period_s"] - Td) < _EPS]
    return {"analytic_slowest_stable_s": a_ok, "analytic_first_unstable_s": a_bad,
            "mujoco_slowest_stable_s": m_ok, "mujoco_first_unstable_s": m_bad,
            "mujoco_dt_at_slowest_s": m_ok / 4 if m_ok else None, "agree_with_linear": agree,
            "mujoco_wrong_by_divisor": wrong,
            "default_stable": bool(at_default) and all(r["stable"] for r in at_default),
            "default_rows_agree": len({r["stable"] for r in at_default}) == 1,
            "default_margin": T_lin / Td}


def _rate(case) -> int:
    """The linear limit as a control rate, rounded to 10 Hz (the slowest rate the gains allow)."""
    return int(10 * round(0.1 / case["linear_limit_s"]))


def headline(cases, sums) -> str:
    """The one-paragraph finding that ``README.md`` copies."""
    rates = ", ".join(f"{_rate(c)} Hz on the {c['label'].split(' ')[0]}" for c in cases)
    conf = ("confirmed by both engines to the resolution of the sweep" if all(s["agree_with_linear"] for s in sums)
            else "**not** bracketed by the engines' runs: see the document")
    Td = cases[0]["default_control_period_s"]
    return (f"Slowest stable control rate of the paper's gains (linear ZOH limit, {conf}): {rates}; "
            f"the scenarios use {1 / Td:.0f} Hz.")


def _intro(cases) -> list[str]:
    L = []
    parts = []
    for c in cases:
        K = np.asarray(c["K"])
        parts.append(f"`K_p` up to {np.max(np.abs(K[:, :2])):.0f} V/rad and `K_v` = {K[0, 2]:.1f} V s/rad on the "
                     f"{c['label'].split(' ')[0]} (gamma = {c['gamma']:.2f})")
    c0 = cases[0]
    K0 = np.asarray(c0["K"])
    lam = c0["M_R_eigenvalues"][0]
    fastest = K0[0, 2] / lam
    L.append("# Control-rate study\n")
    L.append(f"Generated by `{COMMAND}` (checked by adding `--check`); do not edit by hand. "
             f"Made with the fixed settings of `docs/build/control_rate.py`.\n")
    L.append(f"The paper's SQS gains are large: {'; '.join(parts)}. The controller acts through a zero-order hold, "
             f"so the loop has a sampling limit well below what a continuous-time design suggests: the fastest "
             f"closed-loop mode is `K_v / M_R` along the eigenvector of the smaller eigenvalue of `M_R` "
             f"({lam:.4f} V s^2/rad on the circle), {K0[0, 2]:.1f} / {lam:.4f} = {fastest:.0f} 1/s, and a hold of "
             f"period `T_c` must keep roughly `T_c` times that below 2, i.e. `T_c < {2 / fastest * 1e3:.2f} ms`.\n")
    return L


def render(data: dict) -> str:
    """The Markdown text of ``docs/control-rate.md`` from :func:`collect`'s data."""
    cases = data["cases"]
    sums = [summary(c) for c in cases]
    L = _intro(cases)
    L.append("## Method\n")
    L.append("`wmr-mj control-rate SCENARIO` (module `wmr_mj/checks/control_rate_study.py`) computes\n")
    L.append(f"- the **linear ZOH limit**: the largest `T_c` at which `Phi_i - Gamma_i K` (ZOH discretisation of the "
             f"linearised error dynamics of eq. 26 at all {cases[0]['n_points']} nominal points, `Phi_i = exp(A_i T_c)`, "
             f"`Gamma_i = int_0^T_c exp(A_i s) ds B_i`) has spectral radius < 1 at every point;")
    L.append(f"- {DOC_DURATION_S:g} s closed-loop runs on the **analytic engine** (RK4, four substeps per period) and "
             f"on the **MuJoCo engine** with physics timesteps `T_c`, `T_c/2`, `T_c/4` (and "
             f"{', '.join(f'{s:g}' for s in DOC_TIMESTEPS_MS)} ms where it divides `T_c`). A run is stable when it "
             f"completes and its wheel-angle error stays below {STABLE_WHEEL_ERROR_RAD:g} rad; an unstable one "
             f"diverges (a wheel faster than 1e4 rad/s, `info[\"stop_reason\"] = \"diverged\"`): the tables give the "
             f"time it diverged at, not its maxima, which only say where the divergence test stopped it.\n")
    L.append("Ad-hoc runs: `wmr-mj control-rate scenarios/paper_ellipse.toml --periods-ms 0.5,0.8,1,1.05,1.1,1.2,1.5` "
             "(`--json` for the numbers, `--set` to change the scenario).\n")
    L.append("## Result\n")
    L.append("| scenario | linear ZOH limit | analytic engine: slowest stable tested | MuJoCo, converged physics "
             "(`dt = T_c/4`): slowest stable tested | first unstable tested (analytic, MuJoCo) |")
    L.append("|---|---|---|---|---|")

    def opt(T, extra=""):
        return f"{_ms(T)} ({_hz(T)}){extra}" if T is not None else "none"

    for c, s in zip(cases, sums):
        T = c["linear_limit_s"]
        dt = f", `dt` {_ms(s['mujoco_dt_at_slowest_s'])}" if s["mujoco_slowest_stable_s"] else ""
        L.append(f"| {c['label']} | {T * 1e3:.4f} ms ({_hz(T)}) | {opt(s['analytic_slowest_stable_s'])} | "
                 f"{opt(s['mujoco_slowest_stable_s'], dt)} | "
                 f"{_ms(s['analytic_first_unstable_s']) if s['analytic_first_unstable_s'] else 'none'}, "
                 f"{_ms(s['mujoco_first_unstable_s']) if s['mujoco_first_unstable_s'] else 'none'} |")
    L.append("")
    L.append(section_text("control-rate-summary", COMMAND, headline(cases, sums)) + "\n")
    rates = " and ".join(f"**{_rate(c)} Hz ({c['label'].split(' ')[0]})**" for c in cases)
    if all(s["agree_with_linear"] for s in sums):
        L.append(f"- The analytic engine and MuJoCo with a converged physics step agree with the linear limit to the "
                 f"resolution of the sweep: the paper's gains need a control rate of at least {rates}.")
    else:
        bad = [c["label"] for c, s in zip(cases, sums) if not s["agree_with_linear"]]
        L.append(f"- The runs do **not** bracket the linear limit for {_words(bad)}: the linear limit alone "
                 f"says the paper's gains need {rates}.")
    for j in (1, 2):
        wrong = {c["label"].split(" ")[0]: s["mujoco_wrong_by_divisor"][j] for c, s in zip(cases, sums)}
        if any(wrong.values()):
            where = "; ".join(f"at {_words([f'{T * 1e3:g}' for T in Ts])} ms on the {n}" for n, Ts in wrong.items() if Ts)
            rhos = [r["linear_rho"] for c, s in zip(cases, sums) for r in c["rows"] if r["engine"] == "mujoco"
                    and abs(r["physics_timestep_s"] - r["control_period_s"] / j) < _EPS
                    and r["control_period_s"] in s["mujoco_wrong_by_divisor"][j]]
            how = ("stable where the sampled plant is unstable" if all(x >= 1 for x in rhos) else
                   "unstable where the sampled plant is stable" if all(x < 1 for x in rhos) else
                   "stable where the sampled plant is unstable and the reverse")
            L.append(f"- **MuJoCo with {'one physics step' if j == 1 else 'two physics steps'} per control period "
                     f"(`dt = {'T_c' if j == 1 else 'T_c/2'}`) gives the wrong verdict** {where}: {how}.")
    ok_j = [j for j in (1, 2, 4) if all(not s["mujoco_wrong_by_divisor"][j] for s in sums)]
    if ok_j and ok_j[0] > 1:
        L.append(f"  The semi-implicit integrator with few steps per hold period misrepresents how the wheels respond "
                 f"within a period; refine `dt` until the verdict stops changing (in these runs it does at "
                 f"`dt <= T_c/{ok_j[0]}`).")
    L.append(_timestep_note(data, cases[0]))
    margins = " and ".join(f"{s['default_margin']:.2f}x ({c['label'].split(' ')[0]})" for c, s in zip(cases, sums))
    Td = cases[0]["default_control_period_s"]
    if all(s["default_stable"] for s in sums):
        L.append(f"- **Scenario defaults** (`control_period_s = physics_timestep_s = {Td:g}`, {1 / Td:.0f} Hz) are "
                 f"stable in both engines, with the linear limit {margins} longer than the period"
                 + ("; every physics step tested at the default period gives the same verdict." if
                    all(s["default_rows_agree"] for s in sums) else "."))
    else:
        L.append(f"- **Scenario defaults** ({1 / Td:.0f} Hz) are **not** stable in every run: see the tables.")
    L.append("")
    L.append("## Tables\n")
    for c in cases:
        T = c["linear_limit_s"]
        L.append(f"### {c['label'].split(' ')[0].capitalize()} (`scenarios/{c['scenario']}.toml`, "
                 f"{c['duration_s']:g} s runs)\n")
        L.append(f"Linear ZOH limit of the control period {T * 1e3:.4f} ms ({1 / T:.1f} Hz) over {c['n_points']} "
                 f"nominal points.\n")
        L.append(TABLE_HEADER)
        L.extend(format_row(r) for r in c["rows"])
        L.append("")
    return "\n".join(L)


def _timestep_note(data, circle) -> str:
    tau = data["wheel_solref_timeconst_s"]
    at1 = sorted((r for r in circle["rows"] if r["engine"] == "mujoco" and abs(r["control_period_s"] - 1e-3) < _EPS
                  and r["stable"]), key=lambda r: r["physics_timestep_s"])
    errs = ", ".join(f"{r['max_dist_m'] * 1e3:.2g} mm at {_ms(r['physics_timestep_s'])}" for r in at1)
    return (f"- The physics timestep is bounded independently by the contacts: the wheels' normal `solref` time "
            f"constant {tau:g} s needs `dt <= {tau / 2 * 1e3:g} ms` (MuJoCo's rule: at least two steps per time "
            f"constant), and the friction rows use `2 dt`, so a coarser `dt` adds side slip"
            + (f" (max distance error over {circle['duration_s']:g} s of the circle at `T_c` = 1 ms: {errs})." if errs
               else "."))


def build(check: bool, progress=None, out: Path = DOCUMENT) -> list:
    """Run the study of :data:`DOC_CASES` and write (or ``check``) the document and ``README.md``'s copy of
    its headline."""
    from wmr_mj.output import ProgressBar

    text = render(collect(ProgressBar("control-rate document", progress is not None)))
    return [update_document(out, text, check=check), *update_copies(text, out, COMMAND, check=check)]
