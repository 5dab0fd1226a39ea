"""Reliability: no panic reaches Python as an abort, numerical breakdown is an error,
long runs release the GIL and stop on Ctrl-C, a memory estimate refuses oversized runs before
allocating, and results are bitwise the same for any thread count or work split.

The defects found outside the validation (a diverging march returned as a result, overflowing
results, the Monte Carlo memory guard, memory_limit and bare-string arguments) are fixed; their
tests below keep them fixed.
"""

from __future__ import annotations

import _thread
import dataclasses
import math
import resource
import signal
import threading
import time
import warnings

import numpy as np
import pytest

import pemtrack as pt
from pemtrack import _core
from pemtrack.testing import reduced_case

pytestmark = pytest.mark.filterwarnings("ignore:German")

OUTPUTS = ["wheel_rail_force_1", "car_body_acceleration", "rail_acceleration", "pad_force"]


def light_case(**analysis) -> pt.Case:
    """A 30 m track, one frequency: ~0.1 s a run."""
    return reduced_case(n_freq=analysis.pop("n_freq", 3), n_slabs=6, **analysis)


def _rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


# ----------------------------------------------------------------------------
# panics and numerical breakdown
# ----------------------------------------------------------------------------


@pytest.mark.parametrize("threads", [1, 2])
def test_a_panic_in_the_core_is_a_runtime_error_and_the_interpreter_survives(threads):
    with pytest.raises(RuntimeError, match="deliberate test panic"):
        _core._panic_for_test(threads)
    res = pt.pem(light_case(), outputs=OUTPUTS, threads=threads)
    assert np.isfinite(res.data).all()


def test_numerical_error_is_an_arithmetic_error_exported_by_the_package():
    assert pt.NumericalError is _core.NumericalError
    assert issubclass(pt.NumericalError, ArithmeticError)


@pytest.mark.parametrize(
    "path, value",
    [
        ("track.rail.mass_per_length", 1e300),
        ("track.slab.width", 1e-300),
    ],
)
def test_numerical_breakdown_is_a_numerical_error_with_advice(path, value):
    # (the vehicle's fields that broke down here are bounded now: tests/test_hostile_inputs.py)
    with pytest.raises(pt.NumericalError, match="not positive definite .*check"):
        pt.pem(light_case().replace(path, value), outputs=OUTPUTS, threads=1)


@pytest.mark.parametrize("layer", ["slab", "roadbed"])
@pytest.mark.parametrize("value", [1e300, 1e-300])
def test_a_beam_section_that_overflows_is_refused_by_name(layer, value):
    with pytest.raises(ValueError, match=rf"track\.{layer}\.height: the beam's E·I"):
        pt.pem(light_case().replace(f"track.{layer}.height", value), outputs=OUTPUTS, threads=1)


def _float_fields(obj, prefix=""):
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        path = f"{prefix}.{f.name}" if prefix else f.name
        if dataclasses.is_dataclass(v) and not isinstance(v, pt.spectra.Spectrum):
            yield from _float_fields(v, path)
        elif f.metadata and f.type in ("float", "float | None") and not f.metadata.get("choices"):
            yield path, dict(f.metadata)


def _allowed(v: float, meta: dict) -> bool:
    return (
        (meta["gt"] is None or v > meta["gt"])
        and (meta["ge"] is None or v >= meta["ge"])
        and (meta["lt"] is None or v < meta["lt"])
        and (meta["le"] is None or v <= meta["le"])
    )


def _extremes():
    """Every float field at 1e300 and 1e-300 where its declared range allows it."""
    out = []
    for path, meta in _float_fields(pt.Case.paper()):
        for v in (1e300, 1e-300):
            if not _allowed(v, meta):
                continue
            if path == "contact.g_coefficient" and v == 1e300:
                continue  # k_h ~ 1e-300: correct but slow (subnormal arithmetic), covered at 1e30 below
            out.append((path, v))
    return out + [("contact.g_coefficient", 1e30), ("contact.g_coefficient", 1e-30)]


@pytest.mark.parametrize("path, value", _extremes(), ids=lambda x: x if isinstance(x, str) else f"{x:g}")
def test_extreme_valid_inputs_give_an_error_or_finite_results_never_a_silent_nan(path, value):
    case = light_case().replace(path, value)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = pt.pem(case, outputs=OUTPUTS, threads=1)
    except (ValueError, TypeError) as e:  # refused by the validation: names a field
        assert str(e).split(":")[0].replace("[", ".").split(".")[0] in (
            "vehicle",
            "track",
            "contact",
            "analysis",
            "irregularity",
        ), e
        return
    except pt.NumericalError as e:
        assert "check" in str(e)
        return
    assert np.isfinite(res.data).all()
    for name in res.outputs:
        assert np.isfinite(res.psd(name)).all() and (res.psd(name) >= 0).all(), name
        assert np.isfinite(res.sd(name)).all(), name


def _stiff_contact(n_freq: int):
    """A contact 1000 times stiffer than the default, at a time step the validation refuses (1.4 steps
    a period of its resonance): the case, and the core's PEM on it, called directly, as a function of
    the thread count."""
    case = reduced_case(n_freq=n_freq, f_max=20.0, speed_kmh=350.0, dt=1.2e-4)
    p = pt.plan(case, outputs=["wheel_rail_force_1"])
    stiff = dataclasses.replace(p, hertz_stiffness=1000.0 * p.hertz_stiffness)
    amplitudes = np.sqrt(case.irregularity.temporal_psd(p.omega, p.speed))

    def run(threads: int) -> np.ndarray:
        return _core.pem(stiff, np.ascontiguousarray(p.omega), amplitudes, threads, None)

    return case, run


def test_a_diverging_march_is_reported_not_returned():
    # the core, called directly, shows what it does with a run the validation would refuse
    case, run = _stiff_contact(n_freq=3)
    try:
        flat = run(1)
    except pt.NumericalError:
        return
    p0 = case.contact.wheel_load(case.vehicle)
    assert np.abs(flat).max() < 10 * p0  # a pseudo force of ten times the static wheel load is no result


def test_whether_a_march_diverges_does_not_depend_on_the_thread_count():
    # the same contact with 40 frequencies: 80 columns are split into 32 + 32 + 16 on one thread
    # and 32 + 32 + 8 + 8 on two; the divergence test is per column
    _, run = _stiff_contact(n_freq=40)

    def outcome(threads):
        try:
            flat = run(threads)
        except pt.NumericalError as e:
            return ("error", str(e))
        return ("result", _bits(flat).tobytes())

    assert outcome(1) == outcome(2)


@pytest.mark.filterwarnings("ignore:overflow")
@pytest.mark.parametrize("method", ["pem", "monte_carlo"])
def test_overflowing_results_are_reported_not_returned_as_inf(method):
    huge = pt.spectra.from_callable(lambda w: np.full_like(w, 1e300))
    case = dataclasses.replace(light_case(n_freq=3), irregularity=huge)
    try:
        if method == "pem":
            res = pt.pem(case, outputs=OUTPUTS, threads=1)
            sds = [res.sd(n) for n in res.outputs] + [res.psd(n) for n in res.outputs]
        else:
            mc = pt.monte_carlo(case, n_samples=2, outputs=OUTPUTS, threads=1)
            sds = [mc.sd(n) for n in mc.outputs]
    except (pt.NumericalError, ValueError):
        return
    assert all(np.isfinite(s).all() for s in sds)


# ----------------------------------------------------------------------------
# long runs: the GIL, Ctrl-C, progress
# ----------------------------------------------------------------------------


@pytest.mark.full_track
def test_the_gil_is_released_during_a_run():
    stamps: list[float] = []
    stop = threading.Event()

    def tick():
        while not stop.is_set():
            stamps.append(time.perf_counter())
            sum(range(200))  # pure Python work: needs the GIL

    th = threading.Thread(target=tick)
    th.start()
    try:
        time.sleep(0.05)
        t0 = time.perf_counter()
        pt.pem(pt.Case.paper().replace("analysis.n_freq", 32), outputs=OUTPUTS, threads=1)
        t1 = time.perf_counter()
    finally:
        stop.set()
        th.join()
    during = np.array([s for s in stamps if t0 <= s <= t1])
    assert t1 - t0 > 0.2  # long enough to tell (about 0.9 s on one core of 2026)
    gaps = np.diff(np.concatenate([[t0], during, [t1]]))
    # holding the GIL for the run would stall the other thread for all of it
    assert gaps.max() < 0.5 * (t1 - t0), (gaps.max(), t1 - t0)
    assert len(during) > 100


def _interrupt_after(delay: float, how: str) -> dict[str, float]:
    """Sends Ctrl-C to the main thread after ``delay`` s. The runs it interrupts are many times
    longer than ``delay``: a signal that arrived after the run had ended would interrupt pytest."""
    sent: dict[str, float] = {}

    def fire():
        sent["t"] = time.perf_counter()
        if how == "signal":
            signal.pthread_kill(threading.main_thread().ident, signal.SIGINT)
        else:
            _thread.interrupt_main()

    threading.Timer(delay, fire).start()
    return sent


@pytest.mark.full_track
@pytest.mark.parametrize(
    "method, how, threads",
    [
        ("pem", "signal", 2),
        ("pem", "interrupt_main", 1),
        ("monte_carlo", "signal", 1),
    ],
)
def test_ctrl_c_stops_a_long_run_within_a_second_and_the_interpreter_stays_usable(method, how, threads):
    # the full paper case (3–5 s of work for PEM, 10–25 s for these samples), stopped after 0.5 s
    case = pt.Case.paper()
    sent = _interrupt_after(0.5, how)
    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        if method == "pem":
            pt.pem(case, threads=threads)
        else:
            pt.monte_carlo(case, n_samples=1024, threads=threads)
    t1 = time.perf_counter()
    assert "t" in sent, "the run ended before the interrupt was sent"
    assert t1 - sent["t"] < 1.5, f"KeyboardInterrupt arrived {t1 - sent['t']:.2f} s after Ctrl-C"
    assert t1 - t0 < 3.0
    # the interpreter, the core and its thread pool are usable afterwards
    res = pt.pem(light_case(), outputs=OUTPUTS, threads=threads)
    assert np.isfinite(res.data).all()
    mc = pt.monte_carlo(light_case(), n_samples=3, outputs=OUTPUTS, threads=threads)
    assert np.isfinite(mc.sum_sq).all()


@pytest.mark.full_track
def test_an_exception_in_the_progress_callback_stops_the_run():
    class Stop(Exception):
        pass

    calls = []

    def progress(done, total):
        calls.append((done, total))
        if len(calls) >= 2:
            raise Stop

    t0 = time.perf_counter()
    with pytest.raises(Stop):
        pt.pem(pt.Case.paper(), threads=1, progress=progress)
    assert time.perf_counter() - t0 < 3.0
    assert all(0 <= d <= t for d, t in calls if t > 0)


def test_progress_reaches_the_total():
    seen = []
    pt.pem(light_case(), outputs=OUTPUTS, threads=1, progress=lambda d, t: seen.append((d, t)))
    assert seen and seen[-1][0] == seen[-1][1] > 0


# ----------------------------------------------------------------------------
# the memory guard
# ----------------------------------------------------------------------------


def test_a_pem_run_over_the_memory_limit_is_refused_before_allocating():
    case = pt.Case.paper().replace("analysis.n_freq", 100_000)  # ~100 GB of results
    rss0, t0 = _rss_mib(), time.perf_counter()
    advice = r"MiB, over memory_limit .*outputs=.*output_every.*n_freq.*memory_limit"
    with pytest.raises(MemoryError, match=advice):
        pt.pem(case)
    assert time.perf_counter() - t0 < 2.0
    assert _rss_mib() - rss0 < 200


def test_the_memory_limit_is_configurable():
    case = light_case(n_freq=4)
    need = pt.plan(case, outputs=OUTPUTS).pem_bytes()
    with pytest.raises(MemoryError, match="results need"):
        pt.pem(case, outputs=OUTPUTS, memory_limit=need - 1)
    # the set-up's contact influence vectors count too: the results' bytes alone are not enough
    with pytest.raises(MemoryError, match="contact influence vectors need"):
        pt.pem(case, outputs=OUTPUTS, memory_limit=need, threads=1)
    res = pt.pem(case, outputs=OUTPUTS, memory_limit=need + 64 * 2**20, threads=1)
    assert res.data.nbytes <= need


def test_a_memory_limit_that_leaves_no_room_for_the_coupling_table_changes_no_number():
    # what the results and the influence vectors leave holds the table of the steps' contact
    # coupling; without room for it each block works the steps out itself, with the same numbers
    # (a table where a run marches more blocks than it has threads: 40 columns on one thread)
    case = light_case(n_freq=20)
    p = pt.plan(case, outputs=OUTPUTS)
    info = _core.system_info(p)
    assert info["coupling_table_bytes"] > 0 and info["influence_bytes"] > 0
    tight = p.pem_bytes() + info["influence_bytes"] + info["coupling_table_bytes"] // 2
    roomy = pt.pem(case, outputs=OUTPUTS, threads=1)
    cramped = pt.pem(case, outputs=OUTPUTS, threads=1, memory_limit=tight)

    # bit for bit (equality alone would take -0.0 for +0.0)
    def bits(a: np.ndarray) -> np.ndarray:
        return np.ascontiguousarray(a).view(np.uint64)

    assert np.array_equal(bits(roomy.data), bits(cramped.data))


def test_a_monte_carlo_run_over_the_memory_limit_is_refused_before_allocating():
    case = pt.Case.paper()
    rss0, t0 = _rss_mib(), time.perf_counter()
    with pytest.raises(MemoryError, match="keep the samples of fewer outputs"):
        pt.monte_carlo(case, n_samples=10**6, keep=["wheel_rail_force_1", "rail_acceleration"])
    with pytest.raises(MemoryError):
        pt.monte_carlo(light_case(), n_samples=1000, keep=["rail_acceleration"], memory_limit=2**20)
    assert time.perf_counter() - t0 < 2.0
    assert _rss_mib() - rss0 < 200


class CoreCalled(Exception):
    """The run got past the memory guard."""


def _stub_core(monkeypatch):
    def stub(*args, **kwargs):
        raise CoreCalled

    monkeypatch.setattr(_core, "pem", stub)
    monkeypatch.setattr(_core, "monte_carlo", stub)


def test_the_monte_carlo_guard_counts_the_per_block_buffers(monkeypatch):
    _stub_core(monkeypatch)
    with pytest.raises(MemoryError):
        pt.monte_carlo(reduced_case(n_freq=3), n_samples=10**6, memory_limit=2**30)


def test_the_monte_carlo_guard_counts_the_steady_start_states(monkeypatch):
    _stub_core(monkeypatch)
    case = pt.Case.paper().replace("analysis.n_freq", 100_000)
    with pytest.raises(MemoryError):
        pt.monte_carlo(case, n_samples=1, outputs=["car_body_acceleration"], memory_limit=2**30)


def test_a_nan_memory_limit_is_refused(monkeypatch):
    _stub_core(monkeypatch)
    with pytest.raises((ValueError, TypeError), match="memory_limit"):
        pt.pem(light_case(), memory_limit=math.nan)


# ----------------------------------------------------------------------------
# determinism
# ----------------------------------------------------------------------------


def _bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a).view(np.uint8)


def test_pem_is_bitwise_the_same_for_any_thread_count():
    # 80 columns: blocks of 32, 32, 16 on one thread; on two the 16 become two blocks of 8
    # (schedule::balanced_column_blocks), so this also checks that a column's numbers do not
    # depend on the block it is marched in
    case = reduced_case(n_freq=40)
    runs = [pt.pem(case, outputs=OUTPUTS, threads=t) for t in (1, 2, 1)]
    runs.append(pt.pem(case, outputs=OUTPUTS))  # all cores
    for r in runs[1:]:
        assert np.array_equal(_bits(r.data), _bits(runs[0].data))


MC_OUTPUTS = ["wheel_rail_force_1", "car_body_acceleration", "rail_acceleration"]


@pytest.fixture(scope="module")
def mc40():
    return pt.monte_carlo(reduced_case(n_freq=8), n_samples=40, seed=11, outputs=MC_OUTPUTS, keep=MC_OUTPUTS, threads=1)


def test_monte_carlo_is_bitwise_the_same_for_any_thread_count(mc40):
    other = pt.monte_carlo(
        reduced_case(n_freq=8), n_samples=40, seed=11, outputs=MC_OUTPUTS, keep=MC_OUTPUTS, threads=2
    )  # 2 blocks (32 + 8 samples) on 2 threads
    for field in ("sum", "sum_sq", "kept_samples", "exceed_steps", "exceed_per_step"):
        assert np.array_equal(_bits(getattr(other, field)), _bits(getattr(mc40, field))), field


@pytest.mark.parametrize("n", [10, 33])
def test_monte_carlo_samples_do_not_depend_on_how_the_work_is_split(mc40, n):
    # 10: one partial block instead of a full one; 33: the 33rd sample opens a second block in both
    few = pt.monte_carlo(reduced_case(n_freq=8), n_samples=n, seed=11, outputs=MC_OUTPUTS, keep=MC_OUTPUTS, threads=2)
    assert np.array_equal(_bits(few.kept_samples), _bits(mc40.kept_samples[:, :, :n]))
    assert np.array_equal(few.exceed_steps, mc40.exceed_steps[:n])
    # the ensemble sums are those of the kept samples
    np.testing.assert_allclose(few.sum_sq, (few.kept_samples**2).sum(axis=2).T, rtol=1e-12)


def test_a_different_seed_gives_different_samples(mc40):
    other = pt.monte_carlo(reduced_case(n_freq=8), n_samples=10, seed=12, outputs=MC_OUTPUTS, keep=MC_OUTPUTS)
    assert not np.array_equal(other.kept_samples, mc40.kept_samples[:, :, :10])


def test_a_bare_string_for_outputs_or_keep_is_a_type_error_saying_to_give_a_list(monkeypatch):
    # a string is a sequence of one-letter names: refused before anything runs
    _stub_core(monkeypatch)
    with pytest.raises(TypeError, match=r"outputs: give a list of names, e\.g\. \['rail_acceleration'\]"):
        pt.pem(light_case(), outputs="rail_acceleration", threads=1)
    with pytest.raises(TypeError, match=r"outputs: give a list"):
        pt.monte_carlo(light_case(), n_samples=2, outputs="rail_acceleration")
    with pytest.raises(TypeError, match=r"keep: give a list of names"):
        pt.monte_carlo(light_case(), n_samples=2, outputs=OUTPUTS, keep="rail_acceleration")
