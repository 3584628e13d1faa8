"""Peak memory of ``wmr-mj run`` with and without its recordings, each run in a fresh process.

For each duration, ``wmr-mj run SCENARIO --set simulation.duration_s=T --log-rate-hz RATE`` runs in
a new Python process (``python -m wmr_mj.cli``), once writing ``run.mcap`` and ``run.rrd`` and once
with ``--no-mcap --no-rrd``; the process's peak resident set size is read from the kernel when it
ends (``os.wait4``: ``ru_maxrss`` of that child alone). The difference is what the recordings add
on top of the run itself (setup, engine, time series); streaming recordings keep it flat as the
run grows. Wall times of the same processes are printed beside (one run each, not a timing
benchmark).

The peak of a whole run is often the engine's (its setup holds the per-tick reference), which hides
what the recordings need. A third fresh process therefore runs the scenario through ``wmr_mj.api.run``,
then resets the kernel's peak-RSS mark (``/proc/self/clear_refs``, Linux) and writes both recordings
(``write_run_recordings``): the columns "before" and "rec. phase" are the RSS when the recordings start
and the peak while they are written, "phase add" their difference, the recordings' own working memory
(including the one-time import of rerun, foxglove and pyarrow).

With ``--doc docs/recordings.md`` the table is written into that document's generated section
``recording-memory`` (:mod:`docs.build.sections`); the measured numbers and the verdict on the
400 MB target for 200 s at 1000 Hz (computed from them) depend on the machine and sit in an
``<!-- unchecked -->`` block; the command, the runs and their logged rows are checked. ``--check``
(with ``--doc``) measures and compares instead of writing (exit 1 on a difference).

Usage::

    python benchmarks/recording_memory.py [SCENARIO] [--durations 50,200,1000] [--log-rate-hz 1000]
                                          [--engine analytic] [--json] [--doc docs/recordings.md [--check]]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def peak_rss(argv: list[str], cwd: Path) -> tuple[float, float, int]:
    """Run ``argv`` in a fresh process; its peak RSS [MB], wall time [s] and exit code."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO)] + [p for p in [os.environ.get("PYTHONPATH")] if p])}
    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    err = proc.stderr.read().decode(errors="replace") if proc.stderr else ""
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(argv)} exited {proc.returncode}: {err.strip()[-400:]}")
    return usage.ru_maxrss / 1024.0, wall, proc.returncode  # Linux: ru_maxrss in KiB


def _status_mb(key: str) -> float:
    import re

    with open("/proc/self/status") as f:
        return int(re.search(key + r":\s+(\d+)", f.read()).group(1)) / 1024.0


def _child(scenario: str | None, engine: str, duration_s: float, rate: float) -> None:
    """In a fresh process: run, then measure the peak RSS while the recordings are written (JSON on stdout)."""
    import gc
    import warnings

    import wmr_mj as wm
    from wmr_mj.recording.writer import write_run_recordings

    sc = wm.load_scenario(scenario or "paper_circle", {"simulation.duration_s": duration_s})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = wm.run(sc, engine)
    gc.collect()
    before = _status_mb("VmRSS")
    with open("/proc/self/clear_refs", "w") as f:
        f.write("5")  # the peak-RSS mark (VmHWM) starts again from the current RSS
    with tempfile.TemporaryDirectory() as d:
        write_run_recordings(r.setup, dict(r.timeseries), Path(d), mcap=True, rrd=True, log_rate_hz=rate)
        peak = _status_mb("VmHWM")
    print(json.dumps({"before_mb": before, "peak_mb": peak}))


def recording_phase(scenario: str | None, engine: str, duration_s: float, rate: float, cwd: Path) -> dict:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO)] + [p for p in [os.environ.get("PYTHONPATH")] if p])}
    out = subprocess.run([sys.executable, __file__, "--child", scenario or "", engine, repr(duration_s), repr(rate)],
                         cwd=cwd, env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


#: Peak RSS the 200 s run at 1000 Hz must stay under [MB] (the target of docs/recordings.md).
TARGET_MB = 400.0
#: Name of the generated section in the document.
SECTION = "recording-memory"


def _machine() -> str:
    import platform
    from importlib.metadata import version

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next((line.split(":", 1)[1].strip() for line in f if line.startswith("model name")), cpu)
    except OSError:
        pass
    vers = ", ".join(f"{p} {version(p)}" for p in ("numpy", "rerun-sdk", "foxglove-sdk", "pyarrow", "mujoco"))
    return f"{cpu} ({os.cpu_count()} cores), Python {platform.python_version()}, {vers}"


def doc_section(rows: list[dict], command: str, load: tuple[float, float]) -> str:
    """The body of the ``recording-memory`` section: the runs (checked), the measured table and the verdict on
    the target, computed from the numbers (unchecked: they depend on the machine)."""
    L = [f"Measured by `{command}` (the packaged paper circle on the {rows[0]['engine']} engine at 2 kHz control, "
         f"logged at {rows[0]['log_rate_hz']:g} Hz; each run a fresh `wmr-mj run` process, its peak RSS from the "
         f"kernel, `ru_maxrss`; MB = 2^20 bytes). Runs: "
         + ", ".join(f"{r['duration_s']:g} s ({r['logged_rows']} logged rows)" for r in rows) + ".", "",
         "<!-- unchecked -->",
         f"On {_machine()}; {time.strftime('%Y-%m-%d')}, 1-minute load average {load[0]:.1f} at the start and "
         f"{load[1]:.1f} at the end.", "",
         "| run | peak RSS | no recordings | recordings add | RSS when the recordings start | recording phase adds "
         "| `run.mcap` | `run.rrd` |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        L.append(f"| {r['duration_s']:g} s | {r['peak_rss_mb']:.0f} | {r['peak_rss_without_recordings_mb']:.0f} | "
                 f"{r['recordings_add_mb']:.0f} | {r['rss_before_recordings_mb']:.0f} | "
                 f"{r['recording_phase_adds_mb']:.0f} | {r['mcap_mb']:.0f} MB | {r['rrd_mb']:.0f} MB |")
    L.append("")
    at200 = [r for r in rows if r["duration_s"] == 200.0 and r["log_rate_hz"] == 1000.0]
    if at200:
        p = at200[0]["peak_rss_mb"]
        L.append(f"The 200 s run at 1000 Hz peaks at {p:.0f} MB: {'under' if p < TARGET_MB else 'over'} the "
                 f"{TARGET_MB:.0f} MB target.")
    if len(rows) >= 2:
        a, b = rows[0], rows[-1]
        ticks = (b["duration_s"] - a["duration_s"]) * 2000.0
        growth = b["peak_rss_mb"] - a["peak_rss_mb"]
        L.append(f"From {a['duration_s']:g} s to {b['duration_s']:g} s the peak grows by {growth:.0f} MB, "
                 f"{growth * 2**20 / ticks:.0f} bytes a control tick; the recording phase adds "
                 f"{a['recording_phase_adds_mb']:.0f} MB at {a['duration_s']:g} s and "
                 f"{b['recording_phase_adds_mb']:.0f} MB at {b['duration_s']:g} s.")
    L.append("<!-- end unchecked -->")
    return "\n".join(L) + "\n"


def main(argv=None) -> int:
    if argv is None and len(sys.argv) > 1 and sys.argv[1] == "--child":
        _child(sys.argv[2] or None, sys.argv[3], float(sys.argv[4]), float(sys.argv[5]))
        return 0
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", nargs="?", default=None, help="scenario .toml (default: the packaged paper_circle)")
    ap.add_argument("--durations", default="50,200,1000", help="comma-separated run durations [s]")
    ap.add_argument("--log-rate-hz", type=float, default=1000.0)
    ap.add_argument("--engine", default="analytic", choices=["analytic", "mujoco", "both"])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--doc", metavar="FILE", help=f"write the table into this document's generated section {SECTION}")
    ap.add_argument("--check", action="store_true", help="with --doc: compare with the document instead of writing")
    args = ap.parse_args(argv)
    if args.check and not args.doc:
        ap.error("--check needs --doc")
    load0 = os.getloadavg()[0]

    rows = []
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        for i, dur in enumerate(float(x) for x in args.durations.split(",") if x.strip()):
            base = [sys.executable, "-m", "wmr_mj.cli", "run"] + ([args.scenario] if args.scenario else []) + [
                "--engine", args.engine, "--set", f"simulation.duration_s={dur!r}",
                "--log-rate-hz", repr(args.log_rate_hz), "--json"]
            with_rec, wall_rec, _ = peak_rss(base + ["--out", str(tmp / f"rec{i}")], tmp)
            without, wall_no, _ = peak_rss(base + ["--out", str(tmp / f"norec{i}"), "--no-mcap", "--no-rrd"], tmp)
            sizes = {p.name: p.stat().st_size for p in (tmp / f"rec{i}").iterdir() if p.suffix in (".mcap", ".rrd")}
            logged = _logged_rows(tmp / f"rec{i}" / "run.mcap")
            phase = recording_phase(args.scenario, args.engine, dur, args.log_rate_hz, tmp)
            rows.append({"duration_s": dur, "log_rate_hz": args.log_rate_hz, "engine": args.engine,
                         "peak_rss_mb": with_rec, "peak_rss_without_recordings_mb": without,
                         "recordings_add_mb": with_rec - without, "wall_s": wall_rec,
                         "wall_without_recordings_s": wall_no,
                         "mcap_mb": sizes.get("run.mcap", 0) / 1e6, "rrd_mb": sizes.get("run.rrd", 0) / 1e6,
                         "logged_rows": logged,
                         "rss_before_recordings_mb": phase["before_mb"], "peak_while_recording_mb": phase["peak_mb"],
                         "recording_phase_adds_mb": phase["peak_mb"] - phase["before_mb"]})
            if not args.json:
                r = rows[-1]
                if i == 0:
                    print(f"{'T [s]':>7s} {'rate':>6s} {'peak RSS':>9s} {'no rec.':>9s} {'rec. add':>9s} "
                          f"{'wall':>7s} {'no rec.':>7s} {'mcap':>8s} {'rrd':>8s} {'before':>8s} {'rec. phase':>10s} "
                          f"{'phase add':>9s}   ({args.engine}; MB, s)")
                print(f"{dur:7.0f} {args.log_rate_hz:6.0f} {r['peak_rss_mb']:9.1f} "
                      f"{r['peak_rss_without_recordings_mb']:9.1f} {r['recordings_add_mb']:9.1f} {r['wall_s']:7.2f} "
                      f"{r['wall_without_recordings_s']:7.2f} {r['mcap_mb']:8.1f} {r['rrd_mb']:8.1f} "
                      f"{r['rss_before_recordings_mb']:8.1f} {r['peak_while_recording_mb']:10.1f} "
                      f"{r['recording_phase_adds_mb']:9.1f}", flush=True)
    if args.json:
        print(json.dumps({"runs": rows}, indent=2))
    if args.doc:
        sys.path.insert(0, str(REPO))
        from docs.build.sections import EXIT_CHECK_FAILED, update_sections

        shown = ["python", "benchmarks/recording_memory.py"] + [a for a in (argv if argv is not None else sys.argv[1:])
                                                                if a not in ("--check", "--json")]
        command = " ".join(shown)
        res = update_sections(Path(args.doc), {SECTION: doc_section(rows, command, (load0, os.getloadavg()[0]))},
                              command, check=args.check)
        print(res.summary(), file=sys.stderr)
        if args.check and not res.up_to_date:
            return EXIT_CHECK_FAILED
    return 0


def _logged_rows(mcap_path: Path) -> int:
    """Logged rows of the run's engine, from the MCAP's ``wmr_mj.engine.*`` metadata."""
    from mcap.reader import make_reader

    with open(mcap_path, "rb") as f:
        for m in make_reader(f).iter_metadata():
            if m.name.startswith("wmr_mj.engine."):
                return int(m.metadata["n_logged"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
