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
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from typing import Any, Callable

__all__ = ["Task", "TaskPool", "run_tasks", "default_workers"]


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


class TaskPool:
    """A pool of ``workers`` processes for :class:`Task` s (``with TaskPool(n) as pool``), kept for several
    rounds of tasks; with ``workers`` 0 or 1 every task runs in this process as it is submitted.

    :meth:`submit` returns a :class:`concurrent.futures.Future` (so a task can be submitted as soon as the
    one it needs has finished: :func:`concurrent.futures.as_completed`); :meth:`run` runs a list of tasks
    and returns their results in order.
    """

    def __init__(self, workers: int | None = None):
        self.workers = default_workers() if workers is None else int(workers)
        self._pool = None

    def __enter__(self) -> "TaskPool":
        if self.workers > 1:
            self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=multiprocessing.get_context("spawn"),
                                             initializer=_one_blas_thread)
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=exc_type is not None)
            self._pool = None

    def submit(self, task: Task) -> Future:
        """Start ``task`` (in this process: run it now)."""
        if self._pool is not None:
            return self._pool.submit(task.fn, *task.args, **task.kwargs)
        f: Future = Future()
        try:
            f.set_result(task.fn(*task.args, **task.kwargs))
        except Exception as e:  # the caller sees it from f.result(), as from a worker
            f.set_exception(e)
        return f

    def run(self, tasks: list[Task], progress=None) -> list[Any]:
        """The result of every task, in the order of ``tasks``; on the pool the most expensive start first."""
        order = sorted(range(len(tasks)), key=lambda i: -tasks[i].cost) if self._pool is not None else range(len(tasks))
        futures = {}
        for i in order:
            if progress and self._pool is None:
                progress(tasks[i].label)
            futures[self.submit(tasks[i])] = i
        if self._pool is not None:
            for n, f in enumerate(as_completed(futures)):
                if progress:
                    progress(f"{tasks[futures[f]].label} ({n + 1}/{len(tasks)} done)")
        results = {i: f.result() for f, i in futures.items()}
        return [results[i] for i in range(len(tasks))]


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
    with TaskPool(min(workers, len(tasks)) if len(tasks) > 1 else 0) as pool:
        return pool.run(tasks, progress)
