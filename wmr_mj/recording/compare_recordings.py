"""``wmr-mj inspect A.mcap --against B.mcap``: two recordings side by side.

Each engine of A is paired with the engine of the same name in B (or, when each file holds one
engine, with that one). The series of B are interpolated linearly onto the log times of A inside
their common time span, and the differences B minus A are summarised. Each side says which controller drove
its robot (the metadata's ``controller_kind`` and ``controller_params``), so two controllers' runs of a
scenario compare like two engines' runs.
"""

from __future__ import annotations

import json

import numpy as np

from wmr_mj.errors import ConfigError
from wmr_mj.recording.reader import Recording, read_recording

__all__ = ["recording_diff", "cmd_inspect_against"]

_SERIES = (("ex_m", "max_abs_diff_ex_m"), ("ey_m", "max_abs_diff_ey_m"), ("dist_m", "max_abs_diff_dist_m"),
           ("voltage_v", "max_abs_diff_voltage_v"), ("rate_rad_s", "max_abs_diff_wheel_rate_rad_s"))


def _pairs(a: Recording, b: Recording) -> list[tuple[str, str]]:
    common = [e for e in a.series if e in b.series]
    if common:
        return [(e, e) for e in common]
    if len(a.series) == 1 and len(b.series) == 1:
        return [(next(iter(a.series)), next(iter(b.series)))]
    return []


def _controller(rec: Recording, engine: str) -> dict | None:
    return rec.controllers.get(engine)


def _label(c: dict | None) -> str:
    return "controller unknown" if c is None else c["kind"]


def recording_diff(a: Recording, b: Recording) -> dict:
    """Metrics of both recordings, the controller that drove each engine's robot (``a_controller``,
    ``b_controller``: ``{"kind", "params"}`` from the metadata, ``None`` for files that do not say) and the
    largest differences of their series, per engine pair."""
    out = {"a": str(a.path), "b": str(b.path), "pairs": []}
    for ea, eb in _pairs(a, b):
        sa, sb = a.series[ea], b.series[eb]
        ta, tb = sa["t_s"], sb["t_s"]
        lo, hi = max(ta[0], tb[0]), min(ta[-1], tb[-1])
        sel = (ta >= lo - 1e-12) & (ta <= hi + 1e-12)
        diff = {"common_samples": int(sel.sum()), "common_span_s": [float(lo), float(hi)] if hi >= lo else None}
        for key, name in _SERIES:
            if key not in sa or key not in sb or not sel.any():
                continue
            va, vb = sa[key][sel], sb[key]
            if vb.ndim == 1:
                vbi = np.interp(ta[sel], tb, vb)
            else:
                vbi = np.column_stack([np.interp(ta[sel], tb, vb[:, j]) for j in range(vb.shape[1])])
            diff[name] = float(np.max(np.abs(vbi - va)))
        ca, cb = _controller(a, ea), _controller(b, eb)
        out["pairs"].append({"a_engine": ea, "b_engine": eb, "a_controller": ca, "b_controller": cb,
                             "same_controller": None if ca is None or cb is None else ca == cb,
                             "metrics_a": a.metrics.get(ea, {}), "metrics_b": b.metrics.get(eb, {}), "diff": diff})
    return out


def _params_text(c: dict | None) -> str:
    if c is None:
        return "(the file does not say which controller ran)"
    text = json.dumps(c["params"], sort_keys=True)
    return text if len(text) <= 100 else text[:97] + "..."


def cmd_inspect_against(args) -> int:
    """Print the comparison of ``args.file`` against ``args.against`` (text or ``--json``); a second file that
    cannot be read, or whose engines match none of the first's, is a one-line error naming ``--against``."""
    a = read_recording(args.file)
    try:
        b = read_recording(args.against)
    except ConfigError as e:
        raise e.relabelled("--against") from None
    res = recording_diff(a, b)
    if not res["pairs"]:
        raise ConfigError(f"no engine of {b.path} ({', '.join(b.series) or 'none'}) matches one of {a.path} "
                          f"({', '.join(a.series) or 'none'})", key="--against")
    if getattr(args, "json", False):
        print(json.dumps(res, indent=2))
        return 0
    keys = ("max_abs_ex_m", "max_abs_ey_m", "max_dist_m", "rms_dist_m", "final_dist_m", "max_abs_voltage_v",
            "max_abs_wheel_rate_rad_s", "sim_time_s")
    print(f"A = {a.path}\nB = {b.path}")
    for p in res["pairs"]:
        ca, cb = p["a_controller"], p["b_controller"]
        print(f"\nA: {p['a_engine']}, controller {_label(ca)} {_params_text(ca)}")
        print(f"B: {p['b_engine']}, controller {_label(cb)} {_params_text(cb)}")
        if p["same_controller"] is False:
            print("the two runs have different controllers" if ca["kind"] != cb["kind"] else
                  f"the two runs have the same controller kind ({ca['kind']}) with different parameters")
        la, lb = f"A: {p['a_engine']} {_label(ca)}", f"B: {p['b_engine']} {_label(cb)}"
        w = max(18, len(la), len(lb))
        print(f"\n{'metric':26s} {la:>{w}s} {lb:>{w}s} {'B - A':>14s}")
        for k in keys:
            if k in p["metrics_a"] and k in p["metrics_b"]:
                va, vb = p["metrics_a"][k], p["metrics_b"][k]
                print(f"{k:26s} {va:{w}.6g} {vb:{w}.6g} {vb - va:14.4g}")
        d = p["diff"]
        print(f"series compared on {d['common_samples']} samples of A"
              + (f", {d['common_span_s'][0]:.3f} .. {d['common_span_s'][1]:.3f} s" if d["common_span_s"] else ""))
        for _, name in _SERIES:
            if name in d:
                print(f"  {name:32s} {d[name]:14.6g}")
    return 0
