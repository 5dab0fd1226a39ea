"""One run spread over processes: PEM and Monte Carlo through executors, bitwise equal to the run
in one process (a process pool, a Dask LocalCluster of two workers), and the task split."""

from __future__ import annotations

import pickle
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pytest

import pemtrack as pt
from pemtrack.executor import DEFAULT_MAX_TASKS, block_ranges
from pemtrack.testing import reduced_case

OUTPUTS = ["wheel_rail_force_1", "wheel_rail_force_4", "car_body_acceleration", "rail_acceleration"]


@pytest.fixture(scope="module")
def case() -> pt.Case:
    # 40 frequencies: blocks of 16 frequencies are 16 + 16 + 8, so the last task is narrower
    return reduced_case(n_freq=40, f_max=60.0)


@pytest.fixture(scope="module")
def pem_here(case) -> pt.PemResult:
    return pt.pem(case, outputs=OUTPUTS, threads=2)


@pytest.fixture(scope="module")
def mc_here(case) -> pt.MonteCarloResult:
    # 70 samples: blocks of 32 are 32 + 32 + 6
    return pt.monte_carlo(case, 70, seed=7, outputs=OUTPUTS, keep=["wheel_rail_force_1"], threads=2)


def assert_same_pem(a: pt.PemResult, b: pt.PemResult) -> None:
    assert a.data.shape == b.data.shape
    # bitwise: the same bytes of every real and imaginary part
    assert np.ascontiguousarray(a.data).tobytes() == np.ascontiguousarray(b.data).tobytes()


def assert_same_ensemble(a: pt.MonteCarloResult, b: pt.MonteCarloResult) -> None:
    for name in ("sum", "sum_sq", "kept_samples", "exceed_steps", "exceed_per_step"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.shape == y.shape and x.dtype == y.dtype, name
        # bitwise: the same bytes, not merely equal values
        assert x.tobytes() == y.tobytes(), name


def test_tasks_are_whole_blocks_covering_every_item_once():
    for n, block, tasks in [(40, 16, None), (40, 16, 2), (70, 32, 3), (1, 16, 5), (1000, 16, 7), (10**5, 32, None)]:
        ranges = block_ranges(n, block, tasks)
        firsts = [a for a, _ in ranges]
        assert all(a % block == 0 for a in firsts)
        assert sum(c for _, c in ranges) == n and firsts == sorted(firsts)
        assert all(a + c == b for (a, c), (b, _) in zip(ranges, ranges[1:], strict=False))
        n_blocks = -(-n // block)
        assert len(ranges) == min(n_blocks, DEFAULT_MAX_TASKS if tasks is None else tasks)
        # as even as whole blocks allow: task sizes in blocks differ by at most one
        sizes = [-(-c // block) for _, c in ranges]
        assert max(sizes) - min(sizes) <= 1


def test_a_planned_run_pickles_for_a_worker(case):
    p = pt.plan(case, OUTPUTS)
    q = pickle.loads(pickle.dumps(p))
    assert q.case == p.case and np.array_equal(q.frequency, p.frequency)


@pytest.mark.parametrize("tasks", [None, 2])
def test_pem_through_a_thread_pool_is_bitwise_the_run_here(case, pem_here, tasks):
    calls = []
    with ThreadPoolExecutor(2) as ex:
        r = pt.pem(
            case, outputs=OUTPUTS, threads=1, executor=ex, tasks=tasks, progress=lambda d, t: calls.append((d, t))
        )
    assert_same_pem(pem_here, r)
    # one task a block of the march: 16 frequencies on AVX-512, 12 on AVX2, 8 on the generic path
    block = min(pt.plan(case, OUTPUTS).block_columns, pt.build_info()["march_columns"]) // 2
    n_tasks = -(-case.analysis.n_freq // block) if tasks is None else 2
    assert calls == [(k, n_tasks) for k in range(1, n_tasks + 1)]


@pytest.mark.parametrize("tasks", [None, 2])
def test_monte_carlo_through_a_thread_pool_is_bitwise_the_run_here(case, mc_here, tasks):
    with ThreadPoolExecutor(2) as ex:
        r = pt.monte_carlo(
            case, 70, seed=7, outputs=OUTPUTS, keep=["wheel_rail_force_1"], threads=1, executor=ex, tasks=tasks
        )
    assert_same_ensemble(mc_here, r)
    # and the statistics are those of the ensemble, not of a part of it
    assert r.n_samples == 70 and r.kept_samples.shape[-1] == 70


@pytest.mark.subprocess
def test_pem_and_monte_carlo_through_a_process_pool_are_bitwise_the_run_here(case, pem_here, mc_here):
    with ProcessPoolExecutor(2) as ex:
        r = pt.pem(case, outputs=OUTPUTS, threads=1, executor=ex)
        m = pt.monte_carlo(case, 70, seed=7, outputs=OUTPUTS, keep=["wheel_rail_force_1"], threads=1, executor=ex)
    assert_same_pem(pem_here, r)
    assert_same_ensemble(mc_here, m)


@pytest.mark.subprocess
def test_pem_and_monte_carlo_through_a_dask_local_cluster_are_bitwise_the_run_here(case, pem_here, mc_here):
    distributed = pytest.importorskip("distributed")
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):
        ex = client.get_executor()
        r = pt.pem(case, outputs=OUTPUTS, threads=1, executor=ex, tasks=3)
        m = pt.monte_carlo(case, 70, seed=7, outputs=OUTPUTS, keep=["wheel_rail_force_1"], threads=1, executor=ex)
    assert_same_pem(pem_here, r)
    assert_same_ensemble(mc_here, m)


@pytest.mark.subprocess
def test_cli_run_on_a_dask_scheduler_writes_the_same_summary(case, tmp_path):
    distributed = pytest.importorskip("distributed")
    from pemtrack import cli

    path = tmp_path / "case.toml"
    pt.save_case(case, path)
    args = [str(path), "--threads", "1", "--mc", "40", "--no-figures", "--outputs", *OUTPUTS]
    assert cli.main(["run", *args, "--out", str(tmp_path / "here")]) == 0
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        assert cli.main(["run", *args, "--out", str(tmp_path / "there"), "--scheduler", cluster.scheduler_address]) == 0
    here, there = ((tmp_path / d / "summary.txt").read_text(encoding="utf-8") for d in ("here", "there"))
    assert "Monte Carlo" in here and here == there


def test_bad_executor_and_tasks_are_refused_by_name(case):
    with pytest.raises(TypeError, match="executor"):
        pt.pem(case, outputs=OUTPUTS, executor="tcp://localhost:8786")  # type: ignore[arg-type]
    for bad in (0, -1, 2.5, True):
        with ThreadPoolExecutor(1) as ex, pytest.raises(ValueError, match="tasks"):
            pt.monte_carlo(case, 4, executor=ex, tasks=bad)  # type: ignore[arg-type]


def test_a_failing_task_raises_here(case):
    class Failing(ThreadPoolExecutor):
        """Runs every task but the second, which fails as a lost worker would."""

        n = 0

        def submit(self, fn, /, *args, **kwargs):  # type: ignore[no-untyped-def,override]
            self.n += 1
            return super().submit(_boom) if self.n == 2 else super().submit(fn, *args, **kwargs)

    with Failing(1) as ex, pytest.raises(RuntimeError, match="worker lost"):
        pt.pem(case, outputs=OUTPUTS, threads=1, executor=ex)


def _boom() -> None:
    raise RuntimeError("worker lost")
