"""``wmr-mj sweep CAMPAIGN [--out DIR] [--workers N] [--scheduler ADDRESS] [--resume] [--json]``.

Validates the campaign and every sample, claims ``DIR``, designs the controller once on the nominal
robot, runs every sample on every engine of the campaign (serially, on the embedded LocalCluster or
on ``--scheduler``), appends the rows of each finished batch to ``DIR/results.parquet``, keeps
``DIR/summary.json`` current and, when every sample is done, writes the report
(:mod:`wmr_mj.campaign.report`). Ctrl-C or SIGTERM stop it with everything finished kept (exit 130);
``--resume`` continues a stopped campaign without running a finished sample again.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import time
from pathlib import Path

from wmr_mj.campaign.executor import DaskRunner, make_batches, run_serial
from wmr_mj.campaign.plan import CampaignPlan, is_controller_key
from wmr_mj.campaign.spec import Campaign, load_campaign
from wmr_mj.campaign.store import ResultStore, open_store, read_results, success_of
from wmr_mj.campaign.worker import Item
from wmr_mj.errors import ConfigError
from wmr_mj.output import jsonable, progress_enabled, write_json_atomic

__all__ = ["cmd_sweep", "run_sweep", "SweepProgress", "summary_of"]

EXIT_INTERRUPTED = 130


class SweepProgress:
    """``sweep NAME [####.....]  37/128 samples  2 failed  ETA 1m20s`` on stderr (silent when disabled)."""

    def __init__(self, name: str, total: int, enabled: bool):
        self.name, self.total, self.enabled = name, total, enabled
        self.done = self.failed = 0
        self.t0 = time.perf_counter()

    def update(self, rows: list[dict]) -> None:
        self.done += len(rows)
        self.failed += sum(r["status"] != "ok" for r in rows)
        if not self.enabled:
            return
        frac = self.done / self.total if self.total else 1.0
        el = time.perf_counter() - self.t0
        eta = el / frac - el if frac > 0 else float("nan")
        eta_t = "--" if eta != eta else (f"{int(eta // 60)}m{int(eta % 60):02d}s" if eta >= 60 else f"{eta:.0f}s")
        n = int(frac * 25)
        sys.stderr.write(f"\rsweep {self.name} [{'#' * n}{'.' * (25 - n)}] {self.done}/{self.total} rows  "
                         f"{self.failed} failed  ETA {eta_t}   ")
        if self.done >= self.total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def summary_of(out: Path, campaign: Campaign, elapsed_s: float, steps_now: int, extra: dict) -> dict:
    """The object of ``--json`` and ``DIR/summary.json``: counts over every row written so far."""
    try:
        t = read_results(out, columns=["sample_id", "status", "robot_steps", campaign.metric])
        status = t.column("status").to_pylist()
        ids = set(t.column("sample_id").to_pylist())
        steps = int(sum(t.column("robot_steps").to_pylist()))
        success = sum(success_of(r, campaign) for r in t.to_pylist())
    except ConfigError:
        status, ids, steps, success = [], set(), 0, 0
    expected = campaign.samples * len(campaign.engines)
    return {"out": str(out), "campaign": campaign.name, "samples": campaign.samples, "engines": list(campaign.engines),
            "rows": len(status), "rows_expected": expected, "samples_with_rows": len(ids),
            "ok": status.count("ok"), "diverged": status.count("diverged"), "error": status.count("error"),
            "success": success, "complete": len(status) == expected, "elapsed_s": elapsed_s, "robot_steps": steps,
            "robot_steps_this_run": steps_now,
            "robot_steps_per_s": steps_now / elapsed_s if elapsed_s > 0 else 0.0, **extra}


def _plan(campaign: Campaign, items: list[Item]) -> CampaignPlan:
    plan = CampaignPlan(campaign.nominal)
    firsts: dict = {}
    for it in items:
        firsts.setdefault(tuple(sorted((k, repr(v)) for k, v in it.point.items() if is_controller_key(k))), it)
    plan.prebuild(campaign.sample_scenario(it.sample_id) for it in list(firsts.values())[:17])
    return plan


def run_sweep(campaign: Campaign, out: Path, workers: int, scheduler: str | None, resume: bool,
              progress: bool) -> tuple[dict, bool]:
    """Run (or resume) ``campaign`` into ``out``; returns the summary and whether it was interrupted."""
    mode = {"mode": "serial" if workers == 0 and scheduler is None else ("scheduler" if scheduler else "local_cluster"),
            "workers": workers, "scheduler": scheduler}
    store: ResultStore = open_store(out, campaign, resume, mode)
    done = store.done()
    items = [Item(i, e, campaign.points[i]) for i in range(campaign.samples) for e in campaign.engines
             if (i, e) not in done]
    plan = _plan(campaign, items)
    bar = SweepProgress(campaign.name, len(items), progress)
    interrupted = False
    steps_now = 0
    t_run = time.perf_counter()
    info: dict = {}

    def consume(rows_iter):
        nonlocal steps_now
        for rows in rows_iter:
            store.append(rows)
            steps_now += sum(int(r["robot_steps"]) for r in rows)
            bar.update(rows)
            write_json_atomic(out / "summary.json", summary_of(out, campaign, time.perf_counter() - t_run, steps_now,
                                                               {"interrupted": False, **mode, **info}))

    prev = signal.getsignal(signal.SIGTERM)

    def on_term(signum, frame):  # SIGTERM stops like Ctrl-C: finished batches are on disk already
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, on_term)
    try:
        if items and mode["mode"] == "serial":
            consume(run_serial(plan, make_batches(campaign, items, 1)))
        elif items:
            n = workers if workers > 0 else (os.cpu_count() or 1)
            with DaskRunner(scheduler, n) as runner:
                info = dict(runner.info)
                batches = make_batches(campaign, items, runner.info.get("workers", n))
                t_run = time.perf_counter()  # time running samples, after the cluster is up
                consume(runner.run(plan, batches))
    except KeyboardInterrupt:
        interrupted = True
    finally:
        signal.signal(signal.SIGTERM, prev)
    elapsed = time.perf_counter() - t_run
    summary = summary_of(out, campaign, elapsed, steps_now, {"interrupted": interrupted, **mode, **info})
    write_json_atomic(out / "summary.json", summary)
    return summary, interrupted


def cmd_sweep(args) -> int:
    """The ``wmr-mj sweep`` command."""
    campaign = load_campaign(args.campaign)
    if args.workers is not None and args.workers < 0:
        raise ConfigError(f"--workers: must be 0 (in this process) or a number of worker processes, got {args.workers}")
    if args.scheduler is not None and args.workers not in (None,):
        raise ConfigError("--workers: not with --scheduler (the cluster has its own workers)")
    if args.scheduler is not None and "://" not in args.scheduler:
        raise ConfigError(f"--scheduler: must be an address like tcp://HOST:PORT, got {args.scheduler!r}")
    workers = (os.cpu_count() or 1) if args.workers is None else args.workers
    out = Path(args.out) if args.out else Path("runs") / f"campaign-{campaign.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    summary, interrupted = run_sweep(campaign, out, workers, args.scheduler, args.resume, progress_enabled(args))
    if summary["complete"] and not interrupted and not getattr(args, "no_report", False):
        from wmr_mj.campaign.report import write_report

        summary["report"] = str(write_report(out, quiet=args.json))
    if args.json:
        keys = ("out", "samples", "rows", "ok", "diverged", "error", "elapsed_s", "robot_steps", "robot_steps_per_s")
        print(json.dumps(jsonable({**{k: summary[k] for k in keys}, "interrupted": interrupted,
                                   "complete": summary["complete"], "mode": summary["mode"]})))
    else:
        print(f"{campaign.name}: {summary['rows']}/{summary['rows_expected']} rows ({summary['ok']} ok, "
              f"{summary['diverged']} diverged, {summary['error']} error) in {out}; "
              f"{summary['robot_steps_per_s']:.0f} robot-steps/s over {summary['elapsed_s']:.1f} s")
        if "report" in summary:
            print(f"  report: {summary['report']}")
    if interrupted:
        print(f"wmr-mj: interrupted; finished rows are in {out / 'results.parquet'}; continue with "
              f"'wmr-mj sweep {args.campaign} --out {out} --resume'", file=sys.stderr)
        return EXIT_INTERRUPTED
    return 0
