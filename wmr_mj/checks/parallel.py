"""Independent runs of a study on a pool of worker processes, their results in the order of the tasks.

The studies behind the generated documents (stress, certificates) are many independent closed-loop runs;
:func:`run_tasks` spreads them over ``workers`` processes (``concurrent.futures`` with the ``spawn`` start
method: a fresh interpreter per worker, so no BLAS or numba thread state is inherited by a fork), each worker
with one BLAS thread (the pool is the parallelism; BLAS threads of two workers on two cores only wait for each
other). Each run is deterministic and computed by the same code in whichever process, so the results do not
depend on ``workers``; ``workers`` 0 or 1 runs the tasks one after another in this process.
"""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any, Callable

__all__ = ["Task", "run_tasks", "default_workers"]


@dataclass(frozen=True)
class Task:
    """One call ``fn(*args, **kwargs)``; ``fn`` a module-level function (it is sent to a worker by name).

    ``cost`` orders the tasks: the most expensive start first, so the last task to finish is a short one.
    ``label`` is what a progress message says.
    """

    fn: Callable
    args: tuple = ()
    kwargs: dict = field(default_factory=dict)
    cost: float = 1.0
    label: str = ""


def default_workers() -> int:
    """One worker per core this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def _one_blas_thread() -> None:
    """Initializer of a worker: one BLAS thread for the rest of its life."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1, user_api="blas")


def run_tasks(tasks: list[Task], workers: int | None = None, progress=None) -> list[Any]:
    """The result of every task, in the order of ``tasks``.

    Parameters
    ----------
    tasks : list of Task
    workers : int or None
        Worker processes; None: :func:`default_workers`; 0 or 1: in this process, one after another.
    progress : callable or None
        Called with a message as each task starts (in this process) or finishes (on the pool).
    """
    workers = default_workers() if workers is None else int(workers)
    if workers <= 1 or len(tasks) <= 1:
        out = []
        for t in tasks:
            if progress:
                progress(t.label)
            out.append(t.fn(*t.args, **t.kwargs))
        return out
    order = sorted(range(len(tasks)), key=lambda i: -tasks[i].cost)
    results: list[Any] = [None] * len(tasks)
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=min(workers, len(tasks)), mp_context=ctx, initializer=_one_blas_thread) as pool:
        futures = {i: pool.submit(tasks[i].fn, *tasks[i].args, **tasks[i].kwargs) for i in order}
        for n, i in enumerate(order):
            results[i] = futures[i].result()
            if progress:
                progress(f"{tasks[i].label} ({n + 1}/{len(tasks)} done)")
    return results
