"""``wmr-mj inspect FILE [--against OTHER.mcap] [--json]``: a recording's channels and metrics, or two compared."""

from __future__ import annotations

import json

from wmr_mj.errors import ConfigError

__all__ = ["cmd_inspect"]


def cmd_inspect(args) -> int:
    from wmr_mj.api.recordings import regular_file

    regular_file(args.file, "FILE", "an .mcap file")
    if not getattr(args, "against", None):
        from wmr_mj.recording.inspect import cmd_inspect as impl

        return impl(args)
    from wmr_mj.recording.compare_recordings import recording_diff
    from wmr_mj.recording.reader import read_recording

    regular_file(args.against, "--against", "an .mcap file")
    a = read_recording(args.file)
    try:
        b = read_recording(args.against)
    except ConfigError as e:
        raise e.relabelled("--against") from None
    res = recording_diff(a, b)
    if not res["pairs"]:
        raise ConfigError(f"no engine of {b.path} ({', '.join(b.series) or 'none'}) matches one of {a.path} "
                          f"({', '.join(a.series) or 'none'})", key="--against")
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    keys = ("max_abs_ex_m", "max_abs_ey_m", "max_dist_m", "rms_dist_m", "final_dist_m", "max_abs_voltage_v",
            "max_abs_wheel_rate_rad_s", "sim_time_s")
    print(f"A = {a.path}\nB = {b.path}")
    for p in res["pairs"]:
        print(f"\n{'metric':26s} {'A: ' + p['a_engine']:>18s} {'B: ' + p['b_engine']:>18s} {'B - A':>14s}")
        for k in keys:
            if k in p["metrics_a"] and k in p["metrics_b"]:
                va, vb = p["metrics_a"][k], p["metrics_b"][k]
                print(f"{k:26s} {va:18.6g} {vb:18.6g} {vb - va:14.4g}")
        d = p["diff"]
        print(f"series compared on {d['common_samples']} samples of A"
              + (f", {d['common_span_s'][0]:.3f} .. {d['common_span_s'][1]:.3f} s" if d["common_span_s"] else ""))
        for k, v in d.items():
            if k.startswith("max_abs_diff_"):
                print(f"  {k:32s} {v:14.6g}")
    return 0
