"""``DIR/campaign.rrd``: every sample's path in one view over the reference, coloured by outcome, with the
distance error over simulation time and the metrics over the sample id as plots.

Entity paths (``E`` the engine, ``O`` the outcome ``tracked``/``failed``/``diverged``/``error``):

=====================================  ===========================================================
``world/reference``                    the nominal reference path of S (static)
``world/E/O/sample_N``                 the path of S of sample N (static line strip, coloured by O)
``plots/dist/E/sample_N``              distance error [m] over ``sim_time``
``metrics/E/METRIC``                   the campaign's metric per sample (a bar chart over the sample id)
``metrics/E/cert_max_eig``             the certificate's max eigenvalue per sample (bar chart)
``report``                             the counts and the worst samples as text
=====================================  ===========================================================

A reviewer hides the tracked paths in the viewer's tree to see the failures, and clicks one to see its
sample id; ``wmr-mj run`` reproduces it (the report lists the commands).
"""

from __future__ import annotations

import os
import uuid
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from wmr_mj.recording.rerun_blueprint import application_id

__all__ = ["write_overview", "OUTCOME_COLOURS"]

OUTCOME_COLOURS = {"tracked": 0x2CA02CFF, "failed": 0xFF7F0EFF, "diverged": 0xD62728FF, "error": 0x7F7F7FFF}
_TIME = "sim_time"


def _blueprint(engines: list[str], metric: str, ref: np.ndarray) -> rrb.Blueprint:
    (x0, y0), (x1, y1) = ref.min(axis=0), ref.max(axis=0)
    cx, cy, span = 0.5 * (x0 + x1), 0.5 * (y0 + y1), max(x1 - x0, y1 - y0, 1.0)
    eye = rrb.EyeControls3D(position=[cx, cy - 0.6 * span, 1.2 * span], look_target=[cx, cy, 0.0], eye_up=[0.0, 0.0, 1.0])
    paths = rrb.Spatial3DView(name="every sample's path (world, z up)", origin="world", eye_controls=eye)
    plots = [rrb.TimeSeriesView(name=f"distance error [m], {e}", origin=f"plots/dist/{e}") for e in engines]
    metrics = [rrb.BarChartView(name=f"{key} per sample, {e}", origin=f"metrics/{e}/{key}")
               for e in engines for key in (metric, "cert_max_eig")]
    return rrb.Blueprint(rrb.Horizontal(rrb.Vertical(paths, rrb.TextDocumentView(name="campaign", origin="report")),
                                        rrb.Vertical(*plots, *metrics), column_shares=[3, 2]), collapse_panels=False)


def _reference_xy(campaign) -> np.ndarray:
    from wmr_mj.design import build_reference

    sc = campaign.nominal
    T = sc.simulation.duration_s
    return build_reference(sc).sample(np.linspace(0.0, T, 2001)).pose[:, :2]


def write_overview(path: Path, campaign, nums: dict) -> Path:
    """Write the overview of a campaign (``nums``: :func:`wmr_mj.campaign.report.report_numbers`)."""
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.partial{path.suffix}")
    rid = uuid.uuid4()
    # an application id of its own (as every run recording has), so that the viewer keeps this layout for it
    rec = rr.RecordingStream(application_id(f"campaign_{campaign.name}", ["overview"], rid.hex), recording_id=rid)
    ref = _reference_xy(campaign)
    rec.save(str(tmp))
    try:
        rec.send_blueprint(_blueprint(list(nums), campaign.metric, ref), make_active=True, make_default=True)
        rec.send_recording_name(f"campaign {campaign.name}")
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        rec.log("world/reference", rr.LineStrips3D([np.column_stack([ref, np.zeros(len(ref))])], colors=[0x1F77B4FF],
                                                   radii=[0.02]), static=True)
        lines = [f"# campaign {campaign.name}", "", "Colours: tracked green, failed orange, diverged red, error grey.", ""]
        for e, n in nums.items():
            lines.append(f"**{e}**: " + ", ".join(f"{o} {c}" for o, c in n["outcomes"].items()))
            for r in n["all"]:
                o, sid = r["outcome"], r["sample_id"]
                if r["path_x_m"]:
                    xyz = np.column_stack([r["path_x_m"], r["path_y_m"], np.full(len(r["path_x_m"]), 0.01)])
                    rec.log(f"world/{e}/{o}/sample_{sid}", rr.LineStrips3D([xyz], colors=[OUTCOME_COLOURS[o]],
                                                                           radii=[0.01], labels=[f"sample {sid}"]),
                            static=True)
                    rec.log(f"plots/dist/{e}/sample_{sid}", rr.SeriesLines(colors=[OUTCOME_COLOURS[o]], widths=1.0,
                                                                           names=f"sample {sid}"), static=True)
                    rec.send_columns(f"plots/dist/{e}/sample_{sid}",
                                     indexes=[rr.TimeColumn(_TIME, duration=np.round(np.asarray(r["path_t_s"]) * 1e9)
                                                            .astype("int64").astype("timedelta64[ns]"))],
                                     columns=rr.Scalars.columns(scalars=np.asarray(r["path_dist_m"], float)))
            rs = sorted(n["all"], key=lambda r: r["sample_id"])
            for key in (campaign.metric, "cert_max_eig"):  # one bar per sample id (0, 1, ...), NaN for errors
                vals = np.array([r[key] for r in rs], float)
                rec.log(f"metrics/{e}/{key}", rr.BarChart(np.nan_to_num(vals, nan=0.0), color=0x1F77B4FF,
                                                          abscissa=np.array([r["sample_id"] for r in rs], float)),
                        static=True)
            lines.append("worst: " + ", ".join(f"sample {r['sample_id']} ({r['status']}, {campaign.metric} "
                                               f"{r[campaign.metric]:.4g})" for r in n["worst"]))
            lines.append("")
        rec.log("report", rr.TextDocument("\n".join(lines), media_type=rr.MediaType.MARKDOWN), static=True)
    finally:
        rec.flush()
        rec.disconnect()
        os.replace(tmp, path)
    return path
