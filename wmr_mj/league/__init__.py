"""The controller league: every controller on every scenario and engine, the same plant, limits and metrics.

May import: layers 0-8 (:mod:`wmr_mj.engines`, :mod:`wmr_mj.recording`, the campaign executor, ...).
:mod:`~wmr_mj.league.runner` runs the entries, :mod:`~wmr_mj.league.parallel` on the campaign executor's Dask
cluster (``--workers N``), :mod:`~wmr_mj.league.table` makes the tables and figures, :mod:`~wmr_mj.league.doc` the
generated ``docs/league.md``, :mod:`~wmr_mj.league.command` the ``wmr-mj league`` command.
"""

from wmr_mj.league.runner import LEAGUE_CONTROLLERS, league_scenario, run_league

__all__ = ["LEAGUE_CONTROLLERS", "league_scenario", "run_league"]
