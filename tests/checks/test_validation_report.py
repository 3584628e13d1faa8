"""The validation report: its verdicts are computed from its numbers, and the committed text is its numbers'.

``docs/validation.json`` holds the numbers ``python -m docs.build validation`` rendered ``docs/validation.md`` from; the
report is a pure function of them, so without rerunning anything these tests check that the committed
report is what its numbers give, and that changing one number flips the verdict beside it.
"""

from __future__ import annotations

import copy
import json
import re
from pathlib import Path


from docs.build import sections as docgen
from docs.build.validation import render_report, render_summary
from wmr_mj.checks.validation_claims import claims, supply_verdict

REPO = Path(__file__).resolve().parents[2]
DATA = json.loads((REPO / "docs/validation.json").read_text(encoding="utf-8"))


def _verdict(data, claim_start: str) -> str:
    (c,) = [c for c in claims(data) if c["claim"].startswith(claim_start)]
    return c["verdict"]


def test_committed_report_is_the_rendering_of_its_numbers():
    committed = (REPO / "docs/validation.md").read_text(encoding="utf-8")
    text = render_report(DATA, REPO / "docs/validation.md", REPO / "docs/figures", [])
    assert docgen.checked_text(text) == docgen.checked_text(committed), "regenerate: python -m docs.build validation"


def test_verdicts_of_the_committed_numbers():
    assert _verdict(DATA, "A single static gain") == "holds on the corrected model; **fails** on the model as printed"
    assert _verdict(DATA, "The printed K").startswith("holds")
    v = _verdict(DATA, "Asymptotic")
    assert "**does not hold** with the linearised feedforward" in v and "holds with the exact inverse" in v
    assert "**does not converge**" in v
    v = _verdict(DATA, "Tracking errors")
    assert "circle's are reproduced" in v and "ellipse's are **not reproduced**" in v
    v = _verdict(DATA, "The robot's real parameters")
    assert "on 48 V it still tracks" in v and "on 48 V it **cannot be driven**" in v


def test_certificate_verdict_follows_the_eigenvalues():
    d = copy.deepcopy(DATA)
    d["scenarios"]["paper_circle"]["certificate_paper_W"]["corrected"] = 0.01
    assert "holds on the corrected model for 1 of 2 paths only" in _verdict(d, "A single static gain")
    for n in d["scenarios"]:
        d["scenarios"][n]["certificate_paper_W"]["paper_as_printed"] = -0.5
        d["scenarios"][n]["certificate_paper_W"]["corrected"] = -0.5
    assert _verdict(d, "A single static gain") == "holds on the corrected model; holds on the model as printed"
    assert "| claimed | certified, max eig -0.5 |" in render_summary(d).replace("**not** ", "")


def test_gain_verdict_follows_the_difference_from_the_printed_K():
    d = copy.deepcopy(DATA)
    d["scenarios"]["paper_ellipse"]["K_rel_ours"] = 0.02
    assert _verdict(d, "The printed K").startswith("**fails**")


def test_asymptotic_tracking_verdict_follows_the_final_errors():
    d = copy.deepcopy(DATA)
    c = d["scenarios"]["paper_circle"]
    c["wheel_error"]["linearised"]["final_rad"] = 1e-9
    c["wheel_error"]["inverse_dynamics"]["final_rad"] = 1e-3
    lr = d["long_run"]
    lr["mujoco_mean_dist_first_quarter_m"], lr["mujoco_mean_dist_last_quarter_m"] = (
        lr["mujoco_mean_dist_last_quarter_m"], lr["mujoco_mean_dist_first_quarter_m"])
    v = _verdict(d, "Asymptotic")
    assert "holds with the linearised" in v and "**does not hold** with the exact inverse" in v
    assert "the COM converges" in v


def test_reproduced_verdict_follows_the_printed_start_run():
    d = copy.deepcopy(DATA)
    e = d["scenarios"]["paper_ellipse"]
    e["given_start"].update({k: e["paper"][k] * 1.01 for k in ("max_abs_ex_m", "max_abs_ey_m", "max_dist_m")})
    c = d["scenarios"]["paper_circle"]
    c["given_start"]["max_abs_ex_m"] = c["paper"]["max_abs_ex_m"] * 1.2
    v = _verdict(d, "Tracking errors")
    assert "circle's are **not reproduced**" in v and "ellipse's are reproduced" in v
    assert "Its ellipse figures are reproduced" in render_summary(d)
    assert "Its circle figures are not reproduced" in render_summary(d)


def test_supply_verdict_follows_the_limited_supply_run():
    d = copy.deepcopy(DATA)
    e = d["scenarios"]["paper_ellipse"]
    for eng in ("analytic", "mujoco"):
        e["supply_48v"][eng]["max_dist_m"] = 2 * e["closed_loop"][eng]["max_dist_m"]
    assert "on 48 V it still tracks" in _verdict(d, "The robot's real parameters").split("the ellipse")[1]
    assert "max distance error: tracks" in render_summary(d)
    assert supply_verdict(1.0, 0.001, 40.0) == "degraded" and supply_verdict(1.0, 0.001, 50.0) == "cannot be driven"


def test_paper_ratio_is_computed_from_the_numbers():
    d = copy.deepcopy(DATA)
    assert "124 to 1500 times ours on the ellipse" in render_summary(d)   # 0.0811 / 0.000655 ... 0.3797 / 0.000253
    d["scenarios"]["paper_ellipse"]["closed_loop"]["analytic"]["max_abs_ex_m"] = 0.0811 / 600
    d["scenarios"]["paper_ellipse"]["closed_loop"]["analytic"]["max_dist_m"] = 0.38 / 700
    assert "600 to 1500 times ours on the ellipse" in render_summary(d)


def test_readme_peak_voltage_of_the_ellipse_is_the_reports():
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    v = DATA["scenarios"]["paper_ellipse"]["closed_loop"]["analytic"]["max_abs_voltage_v"]
    (claimed,) = re.findall(r"needs (\d+) V: unlimited supply", readme)
    assert int(claimed) == round(v)


def test_committed_report_links_a_png_per_figure_with_an_engines_curve():
    """``--figures`` draws, per paper scenario, the XY path, the errors over time and the voltages of both
    engines (the paper's kind of figures) beside the divergence plots; the committed report links each, each
    file is a PNG image of real size, and each shows an engine's curve: the analytic (blue) or MuJoCo (orange)
    colour over at least 200 pixels (measured 676 to 29040 for the better-drawn engine; a figure's legend
    alone shows at most 14). Where the engines agree the MuJoCo curve, drawn last, covers the analytic one."""
    import matplotlib.image as mpimg
    import numpy as np

    from wmr_mj.checks.compare import FIGURE_NAMES as DIVERGENCE
    from wmr_mj.recording.figures import FIGURE_NAMES as TRACKING
    from wmr_mj.recording.style import engine_colour

    text = (REPO / "docs" / "validation.md").read_text(encoding="utf-8")
    for n in ("paper_circle", "paper_ellipse"):
        for f in (*TRACKING, *DIVERGENCE):
            assert f"](figures/{n}/{f})" in text, f
            path = REPO / "docs" / "figures" / n / f
            data = path.read_bytes()
            assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, f
            img = mpimg.imread(path)[..., :3]
            ink = []
            for e in ("analytic", "mujoco"):
                c = engine_colour(e)
                rgb = np.array([(c >> 16) & 255, (c >> 8) & 255, c & 255]) / 255.0
                ink.append(int((np.abs(img - rgb).sum(axis=-1) < 0.25).sum()))
            assert max(ink) >= 200, (n, f, ink)
