"""Where long work runs: processes on the local cores, or a Dask cluster.

``run_jobs(fn, jobs, workers=..., scheduler=...)`` yields one callable per job that
returns the job's result (or raises its error), in job order or as jobs finish. Locally
the workers are spawned processes (MuJoCo and OpenGL state stay out of the parent);
with ``scheduler`` the jobs go to the Dask cluster at that address (``cotbench[dask]``),
whose workers must see the same files (a shared filesystem).
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any


class ClusterError(RuntimeError):
    """The Dask scheduler cannot be used; the message says why in one line."""


def run_jobs(fn: Callable[[Any], Any], jobs: Sequence[Any], workers: int | None = None, scheduler: str | None = None,
             initializer: Callable[[], None] | None = None, ordered: bool = True) -> Iterator[Callable[[], Any]]:
    """``fn(job)`` for every job: locally on ``workers`` processes (default: every core),
    or on the Dask cluster at ``scheduler``; ``initializer`` runs once per worker first."""
    if scheduler is not None:
        yield from _dask(fn, jobs, scheduler, initializer, ordered)
        return
    with ProcessPoolExecutor(workers or os.cpu_count() or 1, mp_context=multiprocessing.get_context("spawn"),
                             initializer=initializer) as pool:
        futures = [pool.submit(fn, job) for job in jobs]
        for future in futures if ordered else as_completed(futures):
            yield future.result


def _dask(fn: Callable[[Any], Any], jobs: Sequence[Any], scheduler: str, initializer: Callable[[], None] | None,
          ordered: bool) -> Iterable[Callable[[], Any]]:
    try:
        from distributed import Client, as_completed as dask_completed
    except ImportError:
        raise ClusterError("--scheduler needs Dask: pip install 'cotbench[dask]'") from None
    try:
        client = Client(scheduler, timeout="10s")
    except OSError as exc:
        raise ClusterError(f"cannot reach the Dask scheduler at {scheduler} ({exc})") from None
    with client:
        if initializer is not None:
            client.run(initializer)
        futures = client.map(fn, list(jobs), pure=False)
        for future in futures if ordered else dask_completed(futures):
            yield future.result
