"""One run spread over processes or machines through a :class:`concurrent.futures.Executor`.

The unit of work is the core's block: ``min(block_columns, march_columns) / 2`` frequencies of a
PEM run (a frequency's cos and sin columns march together; ``march_columns`` of
:func:`pemtrack.build_info`: 16 frequencies on AVX-512, 12 on AVX2) or ``block_columns``
samples of a Monte Carlo ensemble. A task is a run of the core on a range of whole blocks; what
it ships is the planned run (the case and a few arrays, kilobytes) and what it returns is its
blocks' results.

Why the results are bitwise those of the run in one process:

* PEM: every frequency is marched on its own columns, so its pseudo response does not depend on
  which frequencies share its run; the tasks' responses are put side by side in frequency order.
* Monte Carlo: sample ``s`` draws its phases from ``(seed, s)`` whatever run it is in, and a
  task returns the sums of each of its blocks separately; they are added here block after block,
  in the order the core adds them in one process (IEEE addition of the same numbers in the same
  order gives the same bits).

Every task sets up the march again (factorisation, contact influence vectors), so a task should
hold several blocks when the set-up is a noticeable part of a block's march.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Executor, Future
from typing import TypeVar

import numpy as np

from . import _core
from .plan import RunPlan

#: Most tasks a run is split into when ``tasks`` is not given (each task repeats the set-up).
DEFAULT_MAX_TASKS = 64

T = TypeVar("T")


def block_ranges(n_items: int, block: int, tasks: int | None) -> list[tuple[int, int]]:
    """``(first, count)`` of each task: ``n_items`` split into runs of whole blocks of ``block``
    items, as even as blocks allow, at most ``tasks`` of them (``None``: one a block, at most
    :data:`DEFAULT_MAX_TASKS`)."""
    n_blocks = -(-n_items // block)
    n_tasks = min(n_blocks, DEFAULT_MAX_TASKS if tasks is None else tasks)
    ranges, first_block = [], 0
    for t in range(n_tasks):
        blocks = n_blocks // n_tasks + (t < n_blocks % n_tasks)
        first = first_block * block
        ranges.append((first, min(blocks * block, n_items - first)))
        first_block += blocks
    return ranges


def check_tasks(tasks: object) -> int | None:
    """``tasks`` as given, if ``None`` or an integer ≥ 1."""
    if tasks is None:
        return None
    if isinstance(tasks, bool) or not isinstance(tasks, (int, np.integer)) or tasks < 1:
        raise ValueError(
            f"tasks: must be None (one a block, at most {DEFAULT_MAX_TASKS}) or an integer >= 1, got {tasks!r}"
        )
    return int(tasks)


def check_executor(executor: object) -> None:
    if executor is not None and not callable(getattr(executor, "submit", None)):
        raise TypeError(f"executor: must be None or a concurrent.futures.Executor (with .submit), got {executor!r}")


def _in_order(futures: Sequence[Future[T]], progress: Callable[[int, int], object] | None) -> Iterator[T]:
    """Each future's result in submission order (``progress(done, total)`` after each); on any
    failure or Ctrl-C the tasks not yet started are cancelled."""
    try:
        for i, fut in enumerate(futures):
            yield fut.result()
            if progress is not None:
                progress(i + 1, len(futures))
    except BaseException:
        for fut in futures:
            fut.cancel()
        raise


def _pem_task(p: RunPlan, omega: np.ndarray, amplitudes: np.ndarray, threads: int, setup: float) -> np.ndarray:
    """The flat ``[frequency][output][time]`` pseudo responses of ``omega`` (module level, so
    that an executor can pickle it)."""
    return _core.pem(p, omega, amplitudes, threads, None, setup_memory_limit=setup)


def pem_on(
    executor: Executor,
    p: RunPlan,
    amplitudes: np.ndarray,
    threads: int,
    tasks: int | None,
    progress: Callable[[int, int], object] | None,
    setup: float = float("inf"),
) -> np.ndarray:
    """:func:`pemtrack._core.pem` of the whole plan, its frequency blocks run as tasks of
    ``executor``: the same flat array."""
    omega = np.ascontiguousarray(p.omega)
    # tasks of whole march blocks: a task of 16 frequencies would march as 24 + 8 columns on
    # AVX2, whose one-lane rows cost 0.55 of three-lane ones
    block = _core.march_columns(p.block_columns) // 2
    ranges = block_ranges(len(omega), block, tasks)
    futures = [
        executor.submit(
            _pem_task,
            p,
            np.ascontiguousarray(omega[a : a + n]),
            np.ascontiguousarray(amplitudes[a : a + n]),
            threads,
            setup,
        )
        for a, n in ranges
    ]
    return np.concatenate(list(_in_order(futures, progress)))


def _monte_carlo_task(
    p: RunPlan,
    omega: np.ndarray,
    amplitudes: np.ndarray,
    first: int,
    count: int,
    seed: int,
    keep: list[int],
    contact_limit: list[float],
    threads: int,
    setup: float,
) -> list[dict[str, np.ndarray]]:
    """The blocks of samples ``first .. first + count`` (module level, so that an executor can
    pickle it)."""
    return _core.monte_carlo_blocks(
        p, omega, amplitudes, first, count, seed, keep, contact_limit, threads, None, setup_memory_limit=setup
    )


def monte_carlo_on(
    executor: Executor,
    p: RunPlan,
    amplitudes: np.ndarray,
    n_samples: int,
    seed: int,
    keep: list[int],
    contact_limit: list[float],
    threads: int,
    tasks: int | None,
    progress: Callable[[int, int], object] | None,
    setup: float = float("inf"),
) -> dict[str, np.ndarray]:
    """:func:`pemtrack._core.monte_carlo` of the whole ensemble, its sample blocks run as tasks
    of ``executor``: the same dict, bitwise."""
    omega = np.ascontiguousarray(p.omega)
    ranges = block_ranges(n_samples, p.block_columns, tasks)
    futures = [
        executor.submit(_monte_carlo_task, p, omega, amplitudes, a, n, seed, keep, contact_limit, threads, setup)
        for a, n in ranges
    ]
    n_t, n_out, n_keep = len(p.time), len(p.outputs), len(keep)
    total: dict[str, np.ndarray] = {
        "sum": np.zeros(n_t * n_out),
        "sum_sq": np.zeros(n_t * n_out),
        "samples": np.empty((n_keep, n_t, n_samples)),
        "exceed_steps": np.empty(n_samples, dtype=np.uint32),
        "exceed_per_step": np.zeros(p.n_steps + 1, dtype=np.uint32),
    }
    first = 0
    for blocks in _in_order(futures, progress):
        for b in blocks:  # in block order, as the core adds them in one process
            count = len(b["exceed_steps"])
            total["sum"] += b["sum"]
            total["sum_sq"] += b["sum_sq"]
            total["samples"][:, :, first : first + count] = b["samples"].reshape(n_keep, n_t, count)
            total["exceed_steps"][first : first + count] = b["exceed_steps"]
            total["exceed_per_step"] += b["exceed_per_step"]
            first += count
    total["samples"] = total["samples"].reshape(-1)
    return total
