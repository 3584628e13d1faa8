"""The parser of ``wmr-mj league SCENARIO... [--controllers a,b] [--engine analytic|mujoco|both] [--out DIR] [--json]``
(the command itself is :mod:`wmr_mj.cli.campaigns`, over ``wmr_mj.league``).

Every controller on every scenario and engine; writes ``DIR/league.json`` (``{"results": [...]}``),
``DIR/league.md`` (a table per scenario), ``DIR/figures/<metric>.png`` and each run's ``metrics.json`` and
recordings under ``DIR/runs/<scenario>/<controller>/``. ``--doc FILE`` runs the league of ``docs/league.md``
(:data:`wmr_mj.league.doc.DOC_SCENARIOS`) and writes that document (``--force`` to replace it) or, with
``--check``, exits 1 when it differs from a fresh league.
"""

from __future__ import annotations


__all__ = ["add_league_parser"]


def add_league_parser(sub, add_set, func) -> None:
    """The ``league`` subcommand on the CLI's subparsers (``add_set`` adds ``--set``; ``func(args)`` runs it)."""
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
    p.add_argument("--doc", metavar="FILE", help="run the league of docs/league.md and write FILE")
    p.add_argument("--check", action="store_true", help="with --doc: exit 1 when FILE differs from a fresh league")
    add_set(p)
    p.set_defaults(func=func)
