"""Local worker pools: one start-up for every run inside ``local_pool``."""

import os
import time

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


def _stuck(seconds: float) -> float:
    time.sleep(seconds)  # blocked in C: no signal handler or thread exception runs before it returns
    return seconds


def _spins(seconds: float) -> float:
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        pass
    return seconds


@pytest.mark.parametrize("task", [_stuck, _spins])
def test_a_task_timeout_holds_on_a_dask_cluster_and_names_the_task(task):
    """A Dask worker runs tasks in threads, which no alarm reaches: the task is given up at
    its deadline, blocked in C or spinning in Python, the job named; one in time returns."""
    distributed = pytest.importorskip("distributed")
    from cotbench.executors import TaskTimeout

    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as c:
        started = time.monotonic()
        with pytest.raises(TaskTimeout, match=r"^job 30.0: ran past the task timeout of 0.5 s$"):
            for result in run_jobs(task, [30.0], scheduler=c.scheduler_address, timeout_s=0.5, describe=_named):
                result()
        assert time.monotonic() - started < 10
        assert [r() for r in run_jobs(task, [0.01, 0.02], scheduler=c.scheduler_address, timeout_s=5,
                                      describe=_named)] == [0.01, 0.02]


def _named(job: float) -> str:
    return f"job {job}"


def test_a_dask_worker_with_other_arithmetic_is_refused_in_one_line(monkeypatch, tmp_path):
    """A worker whose OpenBLAS runs other kernels than this process's would compute other
    numbers under this run's record: the run ends naming it, before any task, and a
    generation before it writes a file."""
    distributed = pytest.importorskip("distributed")
    import sim
    from cotbench.data.generate import GenerateError, generate
    from cotbench.data.recipe import load_recipe
    from cotbench.executors import ClusterError

    if not sim.BLAS_PINNED:
        pytest.skip("no x86-64 with AVX2: no kernels are pinned here")
    monkeypatch.setenv("OPENBLAS_CORETYPE", "Prescott")  # what the worker's shell says (it loads numpy at once)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        monkeypatch.setenv("OPENBLAS_CORETYPE", sim.BLAS_CORE)  # this process's, as the message names it
        with pytest.raises(ClusterError, match=r"^the Dask worker tcp://\S+ computes with blas \w+ "
                                               r"\(here Haswell\): .*OPENBLAS_CORETYPE=\"Haswell\""):
            list(run_jobs(_pid, [0], scheduler=cluster.scheduler_address))
        (tmp_path / "r.toml").write_text('[dataset]\nname = "r"\nseed = 0\n[[walk]]\nterrain = "flat"\n'
                                         'distance_m = 0.3\n')
        with pytest.raises(GenerateError, match=r"^the Dask worker tcp://\S+ computes with blas"):
            generate(load_recipe(tmp_path / "r.toml"), tmp_path / "d", scheduler=cluster.scheduler_address,
                     progress=False)
        assert not (tmp_path / "d").exists()
