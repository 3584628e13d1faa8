"""The league's entries on the campaign executor: an embedded Dask ``LocalCluster`` of N single-threaded
worker processes (:class:`wmr_mj.campaign.executor.DaskRunner`: started and stopped here, the workers'
wmr-mj source and library versions checked, the compiled loop warmed up), one task per entry
(:func:`wmr_mj.league.runner.run_entry`: a scenario and a controller on its engines, its files written by the
worker). The rows come back to this process and are put in the league's order; a run is the same run on a
worker as in this process, so the rows are those of ``--workers 0`` but for ``wall_time_s``.
"""

from __future__ import annotations

from typing import Callable, Iterator

from wmr_mj.campaign.executor import DaskRunner
from wmr_mj.output import ProgressBar

__all__ = ["run_entries_on_dask"]


def run_entries_on_dask(run_entry: Callable, entries: list, workers: int,
                        progress: bool = False) -> Iterator[tuple[int, dict]]:
    """Yield ``(entry index, run_entry(entry))`` as the entries (:class:`~wmr_mj.league.runner.LeagueEntry`) finish
    on ``workers`` processes."""
    bar = ProgressBar(f"league: {len(entries)} entries on {workers} workers", progress)
    with DaskRunner(None, workers) as runner:
        bar(0.0)
        for done, (i, res) in enumerate(runner.map_unordered(run_entry, entries), start=1):
            bar(done / len(entries))
            yield entries[i].index, res
