"""The analyses: :func:`pem` and :func:`monte_carlo`.

Both validate the case, plan the run, refuse it if its results would exceed ``memory_limit``,
and march in the Rust core with the GIL released, on ``threads`` threads (``None``: all cores,
or ``RAYON_NUM_THREADS``). Results are bitwise the same for any thread count. Ctrl-C stops a
run within a fraction of a second (``KeyboardInterrupt``).

With ``executor=`` (any :class:`concurrent.futures.Executor`: a process pool, a Dask
``distributed`` client's ``get_executor()``) the run's blocks of frequencies or samples go out
as ``tasks`` tasks (:mod:`pemtrack.executor`), each on ``threads`` threads of its worker, and
the results are bitwise those of the run in this process.
"""

from __future__ import annotations

import numbers
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Executor
from typing import TypeVar

import numpy as np

from . import _core
from .executor import check_executor, check_tasks, monte_carlo_on, pem_on
from .model import Case
from .plan import RunPlan, plan
from .results import MonteCarloResult, PemResult
from .validation import far_from_defaults

T = TypeVar("T")

#: Default ceiling on the memory of a run's results and its set-up's contact influence vectors, bytes.
DEFAULT_MEMORY_LIMIT = 4 * 1024**3

ProgressCallback = Callable[[int, int], object]


#: Most worker threads a run may ask for: threads beyond the cores only cost (a pool of 4096
#: threads took 43 s to start and stop on a run of 0.3 s).
MAX_THREADS = 256


def _integer(value: object, name: str, lo: int, hi: int, hi_text: str) -> int:
    """``value`` as an int if it is an integer (Python's or numpy's, not a bool) in ``lo..hi``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name}: must be an integer in {lo}..{hi_text}, got {value!r} ({type(value).__name__})")
    v = int(value)
    if not lo <= v <= hi:
        raise ValueError(f"{name}: must be an integer in {lo}..{hi_text}, got {v}")
    return v


def _threads(threads: int | None) -> int:
    if threads is None:
        return 0
    if isinstance(threads, (bool, np.bool_)) or not isinstance(threads, numbers.Integral):
        raise TypeError(f"threads: must be None (all cores) or an integer in 1..{MAX_THREADS}, got {threads!r}")
    if not 1 <= int(threads) <= MAX_THREADS:
        raise ValueError(f"threads: must be None (all cores) or an integer in 1..{MAX_THREADS}, got {threads!r}")
    return int(threads)


def _names(value: object, name: str) -> tuple[str, ...] | None:
    """A sequence of output names as a tuple (``None`` stays ``None``)."""
    if value is None:
        return None
    if isinstance(value, str):
        raise TypeError(f"{name}: give a list of names, e.g. [{value!r}], not a string")
    if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) for v in value):
        raise TypeError(f"{name}: must be a list of output names, e.g. ['wheel_rail_force_1'], got {value!r}")
    return tuple(value)


def _check_common(outputs: Sequence[str] | None, progress: ProgressCallback | None, memory_limit: float) -> None:
    _names(outputs, "outputs")
    if progress is not None and not callable(progress):
        raise TypeError(f"progress: must be None or a callable progress(done, total), got {progress!r}")
    if (
        isinstance(memory_limit, bool)
        or not isinstance(memory_limit, (int, float))
        or not memory_limit > 0
        or memory_limit != memory_limit
    ):
        raise ValueError(f"memory_limit: must be a number of bytes > 0, got {memory_limit!r}")


def _check_finite(values: np.ndarray, what: str) -> None:
    # |ũ|² or Σu² overflowing is as bad as a NaN: say so instead of returning inf. Real and
    # imaginary parts by max and min (no temporary, NaN propagates): |z|² ≤ 2 max(|Re|, |Im|)².
    parts = values.view(np.float64) if np.iscomplexobj(values) else values
    peak = max(float(parts.max()), -float(parts.min())) if values.size else 0.0
    scale = 2.0 if np.iscomplexobj(values) else 1.0
    if not np.isfinite(peak) or not np.isfinite(scale * peak * peak):
        raise _core.NumericalError(
            f"{what} is not finite (largest magnitude {peak:.3e}): the inputs produce responses beyond "
            "floating point range; check the irregularity spectrum's level and units"
        )


def _naming_suspects(case: Case, run: Callable[[], T]) -> T:
    """``run()``; a :class:`NumericalError` it raises is raised again with the parameters of
    ``case`` furthest from their defaults (:func:`pemtrack.validation.far_from_defaults`)."""
    try:
        return run()
    except _core.NumericalError as e:
        suspects = far_from_defaults(case)
        if not suspects:
            raise
        raise _core.NumericalError(f"{e}. Parameters far from their defaults: {'; '.join(suspects)}") from e


def _guard(nbytes: int, memory_limit: float, advice: str) -> None:
    if nbytes > memory_limit:
        raise MemoryError(
            f"this run's results need {nbytes / 2**20:.0f} MiB, over memory_limit = {memory_limit / 2**20:.0f} MiB: "
            f"{advice}, or raise memory_limit"
        )


def pem(
    case: Case,
    outputs: Sequence[str] | None = None,
    *,
    threads: int | None = None,
    progress: ProgressCallback | None = None,
    memory_limit: float = DEFAULT_MEMORY_LIMIT,
    executor: Executor | None = None,
    tasks: int | None = None,
) -> PemResult:
    """Non-stationary PEM (docs/model.md, Pseudo excitation method): the evolutionary PSD of every output.

    Parameters
    ----------
    case : the model and analysis settings.
    outputs : output names (default :data:`pemtrack.plan.DEFAULT_OUTPUTS`).
    threads : worker threads (``None``: all cores); with an executor, threads of each task.
    progress : called as ``progress(done, total)`` a few times a second from the calling thread
        (with an executor: after each finished task, ``total`` = number of tasks).
    memory_limit : bytes; a run whose results would need more is refused before it starts, and
        one whose set-up (the contact influence vectors) would need more than the rest stops
        with a ``MemoryError`` while it sets up; what is then left holds the table of the steps'
        contact coupling where it fits (else each block works it out: the same numbers).
    executor : a :class:`concurrent.futures.Executor` to run the frequency blocks on
        (``None``: here).
    tasks : number of tasks the frequencies are split into with an executor (whole blocks of
        ``min(block_columns, march_columns) / 2`` frequencies, ``march_columns`` of
        :func:`pemtrack.build_info`; ``None``: one a block, at most 64).
    """
    _check_common(outputs, progress, memory_limit)
    _threads(threads)  # refused before the planning, not after
    return run_pem(
        plan(case, None if outputs is None else tuple(outputs)),
        threads=threads,
        progress=progress,
        memory_limit=memory_limit,
        executor=executor,
        tasks=tasks,
    )


def run_pem(
    p: RunPlan,
    *,
    threads: int | None = None,
    progress: ProgressCallback | None = None,
    memory_limit: float = DEFAULT_MEMORY_LIMIT,
    executor: Executor | None = None,
    tasks: int | None = None,
) -> PemResult:
    """:func:`pem` of a run already planned (and so validated) by :func:`pemtrack.plan`."""
    case = p.case
    check_executor(executor)
    tasks = check_tasks(tasks)
    _guard(
        p.pem_bytes(),
        memory_limit,
        "store fewer outputs (outputs=...), raise analysis.output_every, or use fewer analysis.n_freq",
    )
    amplitudes = np.sqrt(case.irregularity.temporal_psd(p.omega, p.speed)).astype(np.float64)
    # what the limit leaves after the results, for the set-up's contact influence vectors
    setup = float(memory_limit - p.pem_bytes())
    t0 = time.perf_counter()
    if executor is None:
        flat = _naming_suspects(
            case,
            lambda: _core.pem(
                p,
                np.ascontiguousarray(p.omega),
                np.ascontiguousarray(amplitudes),
                _threads(threads),
                progress,
                setup_memory_limit=setup,
            ),
        )
    else:
        flat = _naming_suspects(
            case, lambda: pem_on(executor, p, amplitudes, _threads(threads), tasks, progress, setup)
        )
    wall = time.perf_counter() - t0
    _check_finite(flat, "the pseudo response")
    # the core writes each frequency block's slice in place, [frequency][output][time]: a view
    # in [output][time][frequency] order, no copy
    data = flat.reshape(len(p.frequency), len(p.outputs), len(p.time)).transpose(1, 2, 0)
    return PemResult(plan=p, data=data, wall_time=wall)


def monte_carlo(
    case: Case,
    n_samples: int = 500,
    seed: int = 0,
    *,
    outputs: Sequence[str] | None = None,
    keep: Sequence[str] = (),
    threads: int | None = None,
    progress: ProgressCallback | None = None,
    memory_limit: float = DEFAULT_MEMORY_LIMIT,
    executor: Executor | None = None,
    tasks: int | None = None,
) -> MonteCarloResult:
    """Monte Carlo simulation (docs/model.md, Monte Carlo) with the same model, band and start as :func:`pem`.

    Samples ``r(x) = Σ_k sqrt(2 S(Ω_k) ΔΩ) cos(Ω_k x + φ_k)`` over the PEM frequency points, with
    independent uniform phases from ``seed``, are run through the same time march, evaluated at
    each wheel's position. ``keep`` names outputs whose sample histories are returned.
    ``threads``, ``progress``, ``memory_limit`` as for :func:`pem`; ``executor`` runs the
    blocks of ``block_columns`` samples as ``tasks`` tasks (``None``: one a block, at most 64),
    with bitwise the same statistics.
    """
    n_samples = _integer(n_samples, "n_samples", 1, 10**7, "10000000")
    seed = _integer(seed, "seed", 0, 2**64 - 1, "2**64-1")
    _check_common(outputs, progress, memory_limit)
    if keep is None:
        raise TypeError("keep: must be a list of output names (() keeps none), got None")
    keep = _names(keep, "keep") or ()
    _threads(threads)  # refused before the planning, not after
    p: RunPlan = plan(case, None if outputs is None else tuple(outputs))
    return run_monte_carlo(
        p,
        n_samples,
        seed,
        keep=keep,
        threads=threads,
        progress=progress,
        memory_limit=memory_limit,
        executor=executor,
        tasks=tasks,
    )


def run_monte_carlo(
    p: RunPlan,
    n_samples: int = 500,
    seed: int = 0,
    *,
    keep: Sequence[str] = (),
    threads: int | None = None,
    progress: ProgressCallback | None = None,
    memory_limit: float = DEFAULT_MEMORY_LIMIT,
    executor: Executor | None = None,
    tasks: int | None = None,
) -> MonteCarloResult:
    """:func:`monte_carlo` of a run already planned (and so validated) by :func:`pemtrack.plan`."""
    case = p.case
    check_executor(executor)
    tasks = check_tasks(tasks)
    names = [o.name for o in p.outputs]
    missing = [k for k in keep if k not in names]
    if missing:
        raise ValueError(f"keep: {missing} not among the outputs {names}")
    _guard(
        p.monte_carlo_bytes(n_samples, len(keep), p.block_columns),
        memory_limit,
        "use fewer samples a run, keep the samples of fewer outputs, or raise analysis.output_every",
    )
    n_t = len(p.time)
    amplitudes = np.sqrt(2 * case.irregularity.temporal_psd(p.omega, p.speed) * p.weights).astype(np.float64)
    setup = float(memory_limit - p.monte_carlo_bytes(n_samples, len(keep), p.block_columns))
    t0 = time.perf_counter()
    kept = [names.index(k) for k in keep]
    limit = list(case.contact.wheel_loads(case.vehicle))
    if executor is None:
        raw = _naming_suspects(
            case,
            lambda: _core.monte_carlo(
                p,
                np.ascontiguousarray(p.omega),
                np.ascontiguousarray(amplitudes),
                n_samples,
                seed,
                kept,
                limit,
                _threads(threads),
                progress,
                setup_memory_limit=setup,
            ),
        )
    else:
        raw = _naming_suspects(
            case,
            lambda: monte_carlo_on(
                executor,
                p,
                np.ascontiguousarray(amplitudes),
                n_samples,
                seed,
                kept,
                limit,
                _threads(threads),
                tasks,
                progress,
                setup,
            ),
        )
    wall = time.perf_counter() - t0
    _check_finite(raw["sum_sq"], "the Monte Carlo sum of squares")
    return MonteCarloResult(
        plan=p,
        n_samples=n_samples,
        seed=seed,
        sum=raw["sum"].reshape(n_t, len(names)),
        sum_sq=raw["sum_sq"].reshape(n_t, len(names)),
        kept=tuple(keep),
        kept_samples=raw["samples"].reshape(len(keep), n_t, n_samples),
        exceed_steps=raw["exceed_steps"],
        exceed_per_step=raw["exceed_per_step"],
        wall_time=wall,
    )
