"""``wmr-mj league SCENARIO... [--controllers a,b] [--engine analytic|mujoco|both] [--out DIR] [--workers N] [--json]``.

Every controller on every scenario and engine; writes ``DIR/league.json`` (``{"results": [...]}``),
``DIR/league.md`` (a table per scenario), ``DIR/figures/<metric>.png`` and each run's ``metrics.json`` and
recordings under ``DIR/runs/<scenario>/<controller>/``. ``--workers N`` runs the entries (a scenario and a
controller each) on the campaign executor's Dask ``LocalCluster`` of N processes; 0, the default, one after
another in this process (cheapest for small leagues: no cluster to start). ``--doc FILE`` runs the league of ``docs/league.md``
(:data:`wmr_mj.league.doc.DOC_SCENARIOS`) and writes that document (``--force`` to replace it) or, with
``--check``, exits 1 when it differs from a fresh league.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from wmr_mj.errors import ConfigError
from wmr_mj.output import jsonable, prepare_out_dir, progress_enabled, write_json_atomic

__all__ = ["add_league_parser", "cmd_league", "parse_controllers", "check_kinds"]

EXIT_INTERRUPTED = 130


def add_league_parser(sub, add_set) -> None:
    """The ``league`` subcommand on the CLI's subparsers (``add_set`` adds ``--set``)."""
    p = sub.add_parser("league", help="every controller on every scenario and engine: tables, figures, recordings")
    p.add_argument("scenarios", nargs="*", metavar="SCENARIO", help="scenario .toml files or packaged names "
                   "(default with --doc: the scenarios of docs/league.md)")
    p.add_argument("--controllers", metavar="A,B,...", default=None,
                   help="controller kinds (default: sqs,sqs_pose,lqr,kanayama,pid_wheels)")
    p.add_argument("--engine", choices=["analytic", "mujoco", "both"], default="both")
    p.add_argument("--out", metavar="DIR", help="output folder (default: runs/league-<time>)")
    p.add_argument("--force", action="store_true", help="write into a folder that holds files / replace --doc FILE")
    p.add_argument("--json", action="store_true", help="print one JSON object {\"results\": [...]}")
    p.add_argument("--no-recordings", action="store_true", help="do not write run.mcap / run.rrd of each run")
    p.add_argument("--workers", type=int, default=0, metavar="N",
                   help="run the entries on a Dask LocalCluster of N worker processes (the campaign executor; "
                        "needs the campaign extra); 0 (default): one after another in this process")
    p.add_argument("--doc", metavar="FILE", help="run the league of docs/league.md and write FILE")
    p.add_argument("--check", action="store_true", help="with --doc: exit 1 when FILE differs from a fresh league")
    add_set(p)
    p.set_defaults(func=cmd_league)


def parse_controllers(text: str | None) -> list[str]:
    """The kinds of ``--controllers a,b,...`` (default: every shipped controller), checked by :func:`check_kinds`."""
    from wmr_mj.league.runner import LEAGUE_CONTROLLERS

    if text is None:
        return list(LEAGUE_CONTROLLERS)
    return check_kinds([k.strip() for k in text.split(",") if k.strip()], "--controllers")


def check_kinds(kinds: list[str], key: str = "--controllers") -> list[str]:
    """``kinds`` when each is a shipped name, ``module.path:ClassName`` or ``file:path.py:ClassName`` and none is
    given twice; else a one-line :class:`~wmr_mj.errors.ConfigError` naming ``key``."""
    from wmr_mj.league.runner import kind_label
    from wmr_mj.scenario.controller_section import kind_form

    kinds = [str(k) for k in kinds]
    if not kinds:
        raise ConfigError("give at least one controller kind", key=key)
    seen: dict[str, str] = {}
    for k in kinds:
        try:
            kind_form(k)
        except ValueError as e:
            raise ConfigError(str(e), key=key) from None
        if kind_label(k) in seen:
            raise ConfigError(f"{k!r} is given twice" if seen[kind_label(k)] == k else
                              f"{k!r} and {seen[kind_label(k)]!r} would share the folder and robot name "
                              f"{kind_label(k)!r}; give one of them", key=key)
        seen[kind_label(k)] = k
    return kinds


def _scenarios(args) -> list:
    from wmr_mj.league.doc import DOC_SCENARIOS
    from wmr_mj.scenario import apply_overrides, load_scenario

    engines = ["analytic", "mujoco"] if args.engine == "both" else [args.engine]
    if args.doc and not args.scenarios:
        return [(apply_overrides(load_scenario(n), args.set), list(e)) for n, e in DOC_SCENARIOS]
    if not args.scenarios:
        raise ConfigError("SCENARIO: give at least one scenario (or --doc FILE)")
    return [(apply_overrides(load_scenario(s), args.set), engines) for s in args.scenarios]


def cmd_league(args) -> int:
    from wmr_mj.league.runner import LeagueInterrupted, run_league
    from wmr_mj.league.table import league_json, markdown_table, write_figures

    if args.check and not args.doc:
        raise ConfigError("--check: only with --doc FILE")
    if args.workers < 0:
        raise ConfigError(f"--workers: must be 0 (in this process) or a number of worker processes, got {args.workers}")
    kinds = parse_controllers(args.controllers)
    scenarios = _scenarios(args)
    if args.doc and not args.check and Path(args.doc).exists() and not args.force:
        raise ConfigError(f"--doc: {args.doc} exists; pass --force to replace it")
    from wmr_mj.league.runner import league_entries

    league_entries(scenarios, kinds)  # every controller's class found and checked before any folder
    out = None
    if not args.check:
        out = prepare_out_dir(args.out, "league", args.engine, args.force)
    progress = progress_enabled(args)
    interrupted = False
    try:
        rows = run_league(scenarios, kinds, out=out, record=not args.no_recordings and out is not None,
                          progress=progress, workers=args.workers)
    except LeagueInterrupted as e:
        rows, interrupted = e.rows, True
    result = league_json(rows)
    if out is not None:
        write_json_atomic(out / "league.json", result)
        text = "".join(f"## {s}\n\n{markdown_table(rows, s)}\n" for s in dict.fromkeys(r["scenario"] for r in rows))
        (out / "league.md").write_text("# League\n\n" + text, encoding="utf-8")
        write_figures(rows, out / "figures")
    if args.doc and not interrupted:
        from wmr_mj.league.doc import write_league_doc

        if write_league_doc(rows, Path(args.doc), check=args.check, quiet=args.json) != 0:
            return 1
    if args.json:
        print(json.dumps(jsonable(result), indent=2))
    elif not args.check:
        for s in dict.fromkeys(r["scenario"] for r in rows):
            print(f"{s}\n{markdown_table(rows, s)}")
        if out is not None:
            print(f"results: {out / 'league.json'}")
    if interrupted:
        print("wmr-mj: interrupted (the entries that finished are written)", file=sys.stderr)
        return EXIT_INTERRUPTED
    return 0
