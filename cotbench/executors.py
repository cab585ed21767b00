"""Where long work runs: processes on the local cores, or a Dask cluster.

``run_jobs(fn, jobs, workers=..., scheduler=...)`` yields one callable per job that
returns the job's result (or raises its error), in job order or as jobs finish. Locally
the workers are spawned processes (MuJoCo and OpenGL state stay out of the parent);
with ``scheduler`` the jobs go to the Dask cluster at that address (``cotbench[dask]``),
whose workers must see the same files (a shared filesystem). A scheduler with no worker
is waited for, with a message, for up to ``Scheduler.timeout_s``; then the run ends with
one line, and so does a worker that computes with other versions or other arithmetic than
the run (:func:`cotbench.versions.numeric_versions`: another numpy, BLAS kernels or SIMD
loops would give other numbers under the run's record). A task timeout holds on both: a local worker interrupts its task by SIGALRM; a
Dask worker, which runs tasks in threads that no signal reaches, runs the task in a thread
of its own and gives it up at the deadline, whatever the task is blocked in.

Local workers never outlive the run: each watches its parent and exits as soon as the
parent is gone (killed, even by SIGKILL), and an interrupt or error in the parent
terminates them before it propagates. Workers ignore SIGINT (Ctrl-C reaches the whole
process group; the parent alone decides what stops).
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any

import sim
from cotbench.versions import numeric_versions

PARENT_POLL_S = 0.5  # how often a worker checks that its parent is alive
SCHEDULER_TIMEOUT_S = 60.0  # how long a run waits for a Dask worker to join, by default
SCHEDULER_TIMEOUT_RANGE_S = (1.0, 86_400.0)  # what it may be told: a second at least, a day at most
WORKERS = (1, 1024)  # local worker processes a run may be given


@dataclass(frozen=True)
class Scheduler:
    """A Dask scheduler's address and how long to wait for its first worker (s)."""

    address: str
    timeout_s: float = SCHEDULER_TIMEOUT_S

    def __str__(self) -> str:
        return self.address


class ClusterError(RuntimeError):
    """The Dask scheduler cannot be used; the message says why in one line."""


class TaskTimeout(BaseException):
    """A task ran past its time; the message names it. Like ``KeyboardInterrupt`` it is
    no error of the task's own code, so no ``except Exception`` on the way wraps it."""


class _Expired(Exception):
    """A Dask task given up at its deadline; the client raises it as :class:`TaskTimeout`
    (an ordinary exception crosses the cluster as the task's error, a ``BaseException`` may
    take the worker's thread down with it)."""


def run_jobs(fn: Callable[[Any], Any], jobs: Sequence[Any], workers: int | None = None,
             scheduler: str | Scheduler | None = None,
             initializer: Callable[[], None] | None = None, ordered: bool = True,
             timeout_s: float | None = None, describe: Callable[[Any], str] = repr) -> Iterator[Callable[[], Any]]:
    """``fn(job)`` for every job: locally on ``workers`` processes (default: every core),
    or on the Dask cluster at ``scheduler``; ``initializer`` runs once per worker first.
    ``timeout_s``: a task running longer raises :class:`TaskTimeout`, naming the job as
    ``describe`` (a module-level function) says."""
    if timeout_s is not None:
        fn = functools.partial(_within if scheduler is None else _within_a_thread, fn, timeout_s, describe)
    if scheduler is not None:
        yield from _dask(fn, jobs, scheduler, initializer, ordered)
        return
    workers = workers or os.cpu_count() or 1
    key = _shared.get("key")  # a local_pool() of as many workers, started the way this asks, serves
    shared = _shared["pool"] if key and key[0] == workers and initializer in (None, key[1]) else None
    pool = shared or _new_pool(workers, initializer)
    try:
        futures = [pool.submit(fn, job) for job in jobs]
        for future in futures if ordered else as_completed(futures):
            yield future.result
    except BaseException:  # an interrupt, an error, or the consumer gone: no worker may go on
        _terminate(pool)
        raise
    if shared is None:
        pool.shutdown(wait=True)


_shared: dict[str, Any] = {}  # the pool of the active local_pool(): "pool", "key" (workers, initializer)


@contextlib.contextmanager
def local_pool(workers: int | None = None, initializer: Callable[[], None] | None = None) -> Iterator[None]:
    """One set of local workers for every :func:`run_jobs` inside that asks for as many
    workers (and no other initializer): their start-up (~2 s: spawn, imports) is paid once."""
    if _shared:  # already inside one
        yield
        return
    workers = workers or os.cpu_count() or 1
    pool = _new_pool(workers, initializer)
    _shared.update(pool=pool, key=(workers, initializer))
    try:
        yield
    except BaseException:
        _terminate(pool)
        raise
    finally:
        _shared.clear()
    pool.shutdown(wait=True)


def _new_pool(workers: int, initializer: Callable[[], None] | None) -> ProcessPoolExecutor:
    return ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"),
                               initializer=functools.partial(_worker_start, os.getpid(), initializer))


def _worker_start(parent_pid: int, initializer: Callable[[], None] | None) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_exit_with_parent, args=(parent_pid,), daemon=True).start()
    if initializer is not None:
        initializer()


def _exit_with_parent(parent_pid: int) -> None:
    while os.getppid() == parent_pid:
        time.sleep(PARENT_POLL_S)
    os._exit(1)


def _within(fn: Callable[[Any], Any], timeout_s: float, describe: Callable[[Any], str], job: Any) -> Any:
    """``fn(job)``, interrupted past ``timeout_s`` by SIGALRM (a local worker runs its
    task in its main thread; a task stuck in C code is interrupted when it returns to Python)."""
    timeout = TaskTimeout(f"{describe(job)}: ran past the task timeout of {timeout_s:g} s")
    expired = []

    def expire(signum, frame):
        expired.append(True)
        raise timeout

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, timeout_s)
    try:
        return fn(job)
    except BaseException:
        if expired:  # whatever the task's code made of the interruption (C glue wraps it, say)
            raise timeout from None
        raise
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


def _within_a_thread(fn: Callable[[Any], Any], timeout_s: float, describe: Callable[[Any], str],
                     job: Any) -> Any:
    """``fn(job)`` in a thread of its own, given up past ``timeout_s`` (a Dask worker's task
    thread). The task's thread is then sent :class:`TaskTimeout`, which ends it when it next
    runs Python; the task returns at the deadline either way."""
    outcome: dict[str, Any] = {}

    def run() -> None:
        try:
            outcome["value"] = fn(job)
        except BaseException as exc:  # the task's own error, or the TaskTimeout sent to end it
            outcome["error"] = exc

    thread = threading.Thread(target=run, name=f"cotbench task {describe(job)}", daemon=True)
    thread.start()
    thread.join(timeout_s)
    if thread.is_alive():
        ctypes.pythonapi.PyThreadState_SetAsyncExc(ctypes.c_ulong(thread.ident), ctypes.py_object(TaskTimeout))
        raise _Expired(f"{describe(job)}: ran past the task timeout of {timeout_s:g} s")
    if "error" in outcome:
        raise outcome["error"]
    return outcome["value"]


def _dask_result(future: Any) -> Any:
    try:
        return future.result()
    except _Expired as exc:
        raise TaskTimeout(str(exc)) from None


def _terminate(pool: ProcessPoolExecutor) -> None:
    """Cancel what has not started and kill the workers now (the pool has no public way);
    a pool already shut down (by an inner run) has nothing left to kill."""
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        process.terminate()
    pool.shutdown(wait=False, cancel_futures=True)


def check_cluster(scheduler: str | Scheduler) -> None:
    """Raise :class:`ClusterError` now, before a run writes anything, where the cluster at
    ``scheduler`` cannot serve it: Dask missing, the scheduler unreachable, no worker in
    time, or a worker of other arithmetic (every later :func:`run_jobs` checks again)."""
    with _client(scheduler):
        pass


@contextlib.contextmanager
def _client(scheduler: str | Scheduler) -> Iterator[Any]:
    """A Dask client of the scheduler, once a worker has joined and every worker computes as
    this process does."""
    try:
        from distributed import Client
    except ImportError:
        raise ClusterError("--scheduler needs Dask: pip install 'cotbench[dask]'") from None
    scheduler = scheduler if isinstance(scheduler, Scheduler) else Scheduler(scheduler)
    try:
        client = Client(scheduler.address, timeout="10s")
    except OSError as exc:
        raise ClusterError(f"cannot reach the Dask scheduler at {scheduler} ({exc})") from None
    with client:
        _wait_for_a_worker(client, scheduler)
        _refuse_unlike_workers(client.run(numeric_versions))
        yield client


def _dask(fn: Callable[[Any], Any], jobs: Sequence[Any], scheduler: str | Scheduler,
          initializer: Callable[[], None] | None, ordered: bool) -> Iterable[Callable[[], Any]]:
    with _client(scheduler) as client:
        from distributed import as_completed as dask_completed

        if initializer is not None:
            client.run(initializer)
        futures = client.map(fn, list(jobs), pure=False)
        for future in futures if ordered else dask_completed(futures):
            yield functools.partial(_dask_result, future)


def _refuse_unlike_workers(theirs: dict[str, tuple[tuple[str, str | None], ...]]) -> None:
    """One line naming the first worker (of ``{address: numeric_versions()}``) whose
    versions or arithmetic differ from this process's, and how."""
    ours = dict(numeric_versions())
    for address, versions in sorted(theirs.items()):
        unlike = [f"{name} {have} (here {ours.get(name)})" for name, have in versions if ours.get(name) != have]
        if unlike:
            pins = " ".join(f'{k}="{os.environ[k]}"' for k in sim.PINS if k in os.environ)  # a worker's shell needs them
            raise ClusterError(f"the Dask worker {address} computes with {', '.join(unlike)}: its numbers would "
                               f"not be this run's (install it through the lock"
                               f"{f', and start it with {pins}' if pins else ''})")


def _wait_for_a_worker(client: Any, scheduler: Scheduler) -> None:
    if client.scheduler_info().get("workers"):
        return
    print(f"cotbench: waiting for a worker to join the Dask scheduler at {scheduler} "
          f"(up to {scheduler.timeout_s:g} s)", file=sys.stderr, flush=True)
    try:
        client.wait_for_workers(1, timeout=scheduler.timeout_s)
    except TimeoutError:
        raise ClusterError(f"no worker joined the Dask scheduler at {scheduler} within {scheduler.timeout_s:g} s "
                           f"(start one: dask worker {scheduler}; or wait longer: --scheduler-timeout)") from None
