"""Local worker pools: one start-up for every run inside ``local_pool``."""

import os

import pytest

from cotbench.executors import local_pool, run_jobs


def test_runs_inside_a_local_pool_share_its_workers_and_others_start_their_own():
    def pids() -> set[int]:
        return {result() for result in run_jobs(_pid, range(8), workers=2)}

    with local_pool(2):
        inside = pids() | pids()
    assert len(inside) <= 2  # both runs were served by the pool's two processes (either may take every job)
    assert pids().isdisjoint(inside)  # outside: a fresh pool (the shared one has shut down)


def _pid(_: int) -> int:
    return os.getpid()


def _interrupted(job):
    raise KeyboardInterrupt


def test_an_interrupt_inside_a_shared_pool_stops_it_once_and_stays_an_interrupt():
    with pytest.raises(KeyboardInterrupt):
        with local_pool(1):
            for result in run_jobs(_interrupted, [0], 1):
                result()


def test_a_scheduler_without_workers_is_waited_for_with_a_message_then_given_up(capsys):
    distributed = pytest.importorskip("distributed")
    from cotbench.executors import ClusterError, Scheduler

    with distributed.LocalCluster(n_workers=0, processes=False, dashboard_address=None) as cluster:
        with pytest.raises(ClusterError, match=r"no worker joined .* within 1 s"):
            list(run_jobs(_pid, [0], scheduler=Scheduler(cluster.scheduler_address, 1.0)))
    assert "waiting for a worker" in capsys.readouterr().err
