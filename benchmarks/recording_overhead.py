"""Overhead of the recordings (run.mcap + run.rrd) against the run they record, in one process.

For each engine: build the closed loop of the scenario, run the engine (timed), then write both
recordings at the logging rate (timed) into a temporary folder, side by side in the same process;
the overhead is ``recording wall time / engine wall time``. Repeated ``--repeat`` times, the
median is printed; ``both`` runs the two engines one after the other and records them into one
file pair, as ``wmr-mj run --engine both`` does. The closed-loop setup (reference, design, feedforward) is timed too, and the overhead is also given
against setup plus run, the work one ``wmr-mj run`` does besides importing. The one-time import of the recording libraries
(rerun, foxglove, pyarrow), which a fresh
``wmr-mj run`` process also pays, is timed before everything else and printed apart, with the
overhead it adds to one run. The PNG figures ``wmr-mj run`` also draws (``figures/*.png``, needs
matplotlib; its import is timed apart too) are timed in their own column, not counted in the
recordings' overhead.

Usage::

    python benchmarks/recording_overhead.py [SCENARIO] [--engines analytic,mujoco,both] [--log-rate-hz 100]
                                            [--repeat 3] [--json]

Target: at most 25 % of the run's wall time at the default rate (100 Hz).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", nargs="?", default=None, help="scenario .toml (default: the packaged paper_circle)")
    ap.add_argument("--engines", default="analytic,mujoco,both", help="comma-separated engines to measure")
    ap.add_argument("--log-rate-hz", type=float, default=None, help="logging rate (default: the scenario's, 100 Hz)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)

    t0 = time.perf_counter()
    import foxglove  # noqa: F401
    import pyarrow.compute  # noqa: F401
    import rerun  # noqa: F401
    import_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    try:
        import matplotlib.figure  # noqa: F401
        import_mpl_s = time.perf_counter() - t0
    except ImportError:
        import_mpl_s = None

    from wmr_mj.engines.setup import build_closed_loop
    from wmr_mj.engines import get_engine
    from wmr_mj.errors import ConfigError
    from wmr_mj.recording.figures import run_figures
    from wmr_mj.recording.writer import resolve_log_rate, write_run_recordings
    from wmr_mj.scenario.loading import load_scenario

    sc = load_scenario(args.scenario)
    setups = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        setup = build_closed_loop(sc, emit_warnings=False)
        setups.append(time.perf_counter() - t0)
    setup_s = statistics.median(setups)
    rate = resolve_log_rate(setup, args.log_rate_hz)
    results = {}
    for name in [e.strip() for e in args.engines.split(",") if e.strip()]:
        members = ["analytic", "mujoco"] if name == "both" else [name]
        try:
            engs = [get_engine(m) for m in members]
        except ConfigError as e:
            print(f"skipping {name}: {e}", file=sys.stderr)
            continue
        runs, recs, mcaps, rrds, figs = [], [], [], [], []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            series = {m: eng.run(setup) for m, eng in zip(members, engs)}
            runs.append(time.perf_counter() - t0)
            for store, mc, rd in ((recs, True, True), (mcaps, True, False), (rrds, False, True)):
                with tempfile.TemporaryDirectory() as d:
                    t0 = time.perf_counter()
                    write_run_recordings(setup, series, Path(d), mcap=mc, rrd=rd, log_rate_hz=rate)
                    store.append(time.perf_counter() - t0)
            if import_mpl_s is not None:
                with tempfile.TemporaryDirectory() as d:
                    t0 = time.perf_counter()
                    run_figures(series, Path(d), sc.name)
                    figs.append(time.perf_counter() - t0)
        ts = series[members[0]]
        run_s, rec_s = statistics.median(runs), statistics.median(recs)
        results[name] = {
            "sim_time_s": float(ts.t[-1]), "ticks": len(ts), "log_rate_hz": rate,
            "run_wall_s": run_s, "recording_wall_s": rec_s, "mcap_only_s": statistics.median(mcaps),
            "rrd_only_s": statistics.median(rrds), "overhead": rec_s / run_s,
            "figures_s": statistics.median(figs) if figs else None,
            "overhead_with_imports": (rec_s + import_s) / run_s, "meets_25_percent": rec_s / run_s <= 0.25,
            "setup_wall_s": setup_s, "overhead_vs_setup_and_run": rec_s / (setup_s + run_s),
        }
    out = {"scenario": sc.name, "repeat": args.repeat, "import_recording_libraries_s": import_s,
           "import_matplotlib_s": import_mpl_s, "engines": results}
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    print(f"{sc.name}: recording run.mcap + run.rrd at {rate:g} Hz, median of {args.repeat} "
          f"(one-time import of rerun, foxglove, pyarrow: {import_s:.3f} s)")
    print(f"{'engine':10s} {'sim [s]':>8s} {'run [s]':>9s} {'record [s]':>11s} {'mcap [s]':>9s} {'rrd [s]':>8s} "
          f"{'overhead':>9s} {'+imports':>9s}  <= 25 %  {'vs setup+run':>12s} {'figures [s]':>11s}")
    for name, r in results.items():
        print(f"{name:10s} {r['sim_time_s']:8.1f} {r['run_wall_s']:9.3f} {r['recording_wall_s']:11.3f} "
              f"{r['mcap_only_s']:9.3f} {r['rrd_only_s']:8.3f} {100 * r['overhead']:8.1f}% "
              f"{100 * r['overhead_with_imports']:8.1f}%  {'yes' if r['meets_25_percent'] else 'NO':7s} "
              f"{100 * r['overhead_vs_setup_and_run']:11.1f}% "
              + (f"{r['figures_s']:11.3f}" if r["figures_s"] is not None else f"{'-':>11s}"))
    print(f"setup (reference, design, feedforward; shared by the engines): {setup_s:.3f} s. 'overhead' is the "
          f"recording time over the engine's run time; 'vs setup+run' over the whole work of one 'wmr-mj run'.")
    if import_mpl_s is not None:
        print(f"figures: the PNGs 'wmr-mj run' draws besides (not in 'record'); one-time import of matplotlib: "
              f"{import_mpl_s:.3f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
