"""``docs/foxglove-layout.json``: the Foxglove layout (:func:`wmr_mj.recording.foxglove_layout.layout_json`) of
the packaged paper circle on one engine, framed by its reference path: ``python -m docs.build foxglove-layout``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from docs.build.sections import update_document

__all__ = ["build", "layout_text", "COMMAND", "DOCUMENT"]

COMMAND = "python -m docs.build foxglove-layout"
DOCUMENT = Path("docs/foxglove-layout.json")


def layout_text() -> str:
    """The layout of the packaged paper circle on the analytic engine, its camera framing the reference path
    with 1 m to spare on every side."""
    from wmr_mj.design.report import build_reference
    from wmr_mj.recording.foxglove_layout import layout_json
    from wmr_mj.scenario import load_scenario

    sc = load_scenario(None)
    ref = build_reference(sc).sample(np.linspace(0.0, sc.simulation.duration_s, 2001))
    xy = np.asarray(ref.pose, float)[:, :2]
    return layout_json(["analytic"], (tuple(xy.min(axis=0) - 1.0), tuple(xy.max(axis=0) + 1.0)))


def build(check: bool, progress=None, out: Path = DOCUMENT) -> list:
    """Write the layout, or (``check``) compare the file with it."""
    return [update_document(out, layout_text(), check=check, what="foxglove-layout")]
