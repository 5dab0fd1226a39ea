"""Results files: a PEM or Monte Carlo result as a self-describing NetCDF-4 file, and back.

The file follows the CF conventions (``Conventions = "CF-1.10"``) and needs the ``io`` extra
(``pip install 'pemtrack[io]'``: netCDF4). Layout version :data:`FORMAT_VERSION`:

* dimensions ``time``, ``frequency`` (PEM), ``sample`` and ``step`` (Monte Carlo), each with a
  coordinate variable: ``time`` (s), ``frequency`` (Hz), ``sample`` (the sample index), ``step``
  (the time step index, with ``step_time`` in s); ``position`` (m, the leading wheel's) along
  ``time``; ``frequency_weight`` (Hz, PEM) the quadrature weight of each frequency point,
  ``sd² = Σ_k psd_k w_k``; ``output`` and ``output_unit`` list the outputs in run order;
* one variable per output and quantity, named ``<quantity>_<output>`` (``@x`` becomes ``_at_x``,
  a decimal point ``p``), with a UDUNITS ``units`` string, a ``long_name`` in words and the
  pemtrack name in ``output``:

  - PEM: ``psd_<output>`` ``(time, frequency)``, the one-sided evolutionary PSD per Hz in
    float32 (relative rounding error at most 2⁻²⁴ ≈ 6e-8, stated in its ``comment``);
    ``sd_<output>`` ``(time,)`` in float64; with ``pseudo=True`` also ``pseudo_real_<output>``
    and ``pseudo_imag_<output>`` ``(time, frequency)``, the complex pseudo response in float64
    (exact round trip, cross-PSDs);
  - Monte Carlo: ``sum_<output>``, ``sum_sq_<output>``, ``sd_<output>`` ``(time,)``, the kept
    ``samples_<output>`` ``(time, sample)``, and the loss-of-contact counts ``exceed_steps``
    ``(sample,)`` and ``exceed_per_step`` ``(step,)``;

* optionally (``pemtrack run`` writes it into ``pem.nc``) the comfort and safety table along the
  dimension ``assessment``: ``assessment`` (the quantity in words), ``assessment_value`` and
  ``assessment_unit`` (:func:`load_assessment`);

* every array compressed (zlib, shuffle) with HDF5 chunk checksums (fletcher32), so that a
  flipped byte is found when the file is read;
* global attributes: ``title``, ``source`` (pemtrack version), ``history``, ``date_created``,
  ``references``, ``pemtrack_format``, ``result_kind``, ``case_toml`` (the whole case as a case
  file: how :func:`load_result` rebuilds the run), every case parameter as ``case.<path>``, the
  observation window, ``d_omega`` (the spacing of the frequency points), the run's
  ``wall_time`` and ``pemtrack_sha256``, a SHA-256 checksum over the case and every array with
  its name (and the assessment).

:func:`save_result` writes a temporary file in the target folder and renames it when complete:
an interrupted or failed write leaves nothing behind. :func:`load_result` checks the layout
version, the names, shapes and finiteness of the arrays, the case against the axes and the
checksum, and raises :class:`ResultFileError` (a ``ValueError``) naming the file and what is
wrong.
"""

from __future__ import annotations

import contextlib
import datetime
import hashlib
import os
import signal
import subprocess
import sys
import tempfile
import threading
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any

import numpy as np

from ._fields import leaves
from .case_file import case_from_toml, case_text
from .model import Case
from .plan import RunPlan, plan_validated
from .results import MonteCarloResult, PemResult

__all__ = [
    "FORMAT_VERSION",
    "ResultFileError",
    "load_assessment",
    "load_result",
    "save_result",
    "variable_name",
    "udunits",
]

#: Version of the file layout, stored as the ``pemtrack_format`` attribute.
FORMAT_VERSION = 3

#: Layout versions :func:`load_result` reads: 2 lacks ``frequency_weight``, the assessment and
#: the case attribute ``case.analysis.quadrature`` (its points carried the spacing, the default).
READABLE_VERSIONS = (2, 3)

#: Case attributes a version-2 file lacks, with the value its case then has.
_NEW_IN_3 = {"case.analysis.quadrature": "spacing"}

#: What the ``comment`` of a float32 PSD says about its precision.
PSD_PRECISION = "stored as float32: relative rounding error at most 2^-24 = 6.0e-8 of each value"

_REFERENCE = (
    "Zhang, Zhao, Zhang, Jin, Zhong, Williams, Kennedy (2013), Non-stationary random vibration of a coupled "
    "vehicle-slab track system using a parallel algorithm based on the pseudo excitation method, "
    "Proc. IMechE F 227(3) 203-216"
)

#: The pemtrack units and their UDUNITS spelling.
_UDUNITS = {
    "N": "N",
    "N/s": "N s-1",
    "m": "m",
    "m/s": "m s-1",
    "m/s²": "m s-2",
    "rad": "rad",
    "rad/s": "rad s-1",
    "rad/s²": "rad s-2",
}
_SQUARED = {
    "N": "N2",
    "N s-1": "N2 s-2",
    "m": "m2",
    "m s-1": "m2 s-2",
    "m s-2": "m2 s-4",
    "rad": "rad2",
    "rad s-1": "rad2 s-2",
    "rad s-2": "rad2 s-4",
}


class ResultFileError(ValueError):
    """A file :func:`load_result` cannot read as a pemtrack result: not one (foreign, empty,
    not NetCDF), of another layout version, truncated, damaged or edited. The message names the
    file and what is wrong."""


def _nc() -> Any:
    try:
        import netCDF4
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("results files need netCDF4: pip install 'pemtrack[io]'") from e
    return netCDF4


def udunits(unit: str, psd: bool = False) -> str:
    """The UDUNITS string of a pemtrack unit (``'m/s²'`` -> ``'m s-2'``), or of its PSD per Hz
    (``psd=True``: ``'m2 s-4 Hz-1'``)."""
    u = _UDUNITS[unit]
    return f"{_SQUARED[u]} Hz-1" if psd else u


def variable_name(quantity: str, output: str) -> str:
    """The NetCDF variable of ``quantity`` of ``output``: ``sd_rail_acceleration_at_33p75``."""
    return f"{quantity}_" + output.replace("@", "_at_").replace(".", "p").replace("-", "m")


# ----------------------------------------------------------------------------
# writing
# ----------------------------------------------------------------------------


def _case_attrs(case: Case) -> dict[str, Any]:
    """Every parameter of ``case`` as an attribute ``case.<path>`` (numbers, strings and 1-D
    arrays: bools become 0/1, a spectrum its name, None is left out)."""
    out: dict[str, Any] = {}
    for e in leaves(case, "case"):
        v = e.value
        if e.is_spectrum:
            out[e.path] = v.name
        elif v is None:
            continue
        elif isinstance(v, bool):
            out[e.path] = int(v)
        elif isinstance(v, tuple):
            out[e.path] = np.asarray(v, dtype=float)
        else:
            out[e.path] = v
    return out


def _digest(h: Any, name: str, values: np.ndarray) -> None:
    h.update(name.encode())
    h.update(str(values.dtype).encode() + str(values.shape).encode())
    h.update(np.ascontiguousarray(values).astype(values.dtype.newbyteorder("<"), copy=False).tobytes())


def _arrays(
    res: PemResult | MonteCarloResult, pseudo: bool
) -> list[tuple[str, tuple[str, ...], np.ndarray, dict[str, Any]]]:
    """(variable, dimensions, values, attributes) of every data array of the file."""
    out: list[tuple[str, tuple[str, ...], np.ndarray, dict[str, Any]]] = []
    for name in res.outputs:
        unit = udunits(res.unit(name))
        words = res.describe(name)
        tag = {"output": name}
        if isinstance(res, PemResult):
            out.append(
                (
                    variable_name("psd", name),
                    ("time", "frequency"),
                    res.psd(name).astype(np.float32),
                    {
                        **tag,
                        "units": udunits(res.unit(name), psd=True),
                        "long_name": f"evolutionary PSD of the {words}, one-sided, per Hz",
                        "comment": PSD_PRECISION,
                    },
                )
            )
            out.append(
                (
                    variable_name("sd", name),
                    ("time",),
                    res.sd(name),
                    {**tag, "units": unit, "long_name": f"standard deviation of the {words}"},
                )
            )
            if pseudo:
                z = res.pseudo(name)
                for part, values in (("real", z.real), ("imag", z.imag)):
                    out.append(
                        (
                            variable_name(f"pseudo_{part}", name),
                            ("time", "frequency"),
                            np.ascontiguousarray(values),
                            {
                                **tag,
                                "units": unit,
                                "long_name": f"pseudo response of the {words}, {part} part "
                                "(PSD per rad/s = real² + imag², per Hz 2π times that)",
                            },
                        )
                    )
        else:
            i = res.outputs.index(name)
            out.append(
                (
                    variable_name("sum", name),
                    ("time",),
                    np.ascontiguousarray(res.sum[:, i]),
                    {**tag, "units": unit, "long_name": f"sum over the samples of the {words}"},
                )
            )
            out.append(
                (
                    variable_name("sum_sq", name),
                    ("time",),
                    np.ascontiguousarray(res.sum_sq[:, i]),
                    {**tag, "units": _SQUARED[unit], "long_name": f"sum over the samples of the square of the {words}"},
                )
            )
            out.append(
                (
                    variable_name("sd", name),
                    ("time",),
                    res.sd(name),
                    {
                        **tag,
                        "units": unit,
                        "long_name": f"ensemble standard deviation of the {words} about the zero mean",
                    },
                )
            )
            if name in res.kept:
                out.append(
                    (
                        variable_name("samples", name),
                        ("time", "sample"),
                        np.ascontiguousarray(res.samples(name)),
                        {**tag, "units": unit, "long_name": f"sample histories of the {words}"},
                    )
                )
    if isinstance(res, MonteCarloResult):
        out.append(
            (
                "exceed_steps",
                ("sample",),
                np.asarray(res.exceed_steps),
                {"units": "1", "long_name": "steps with |P_j| > P0 (loss of contact), per sample"},
            )
        )
        out.append(
            (
                "exceed_per_step",
                ("step",),
                np.asarray(res.exceed_per_step),
                {"units": "1", "long_name": "samples with |P_j| > P0 (loss of contact), per time step"},
            )
        )
    return out


def _axes(res: PemResult | MonteCarloResult) -> list[tuple[str, tuple[str, ...], np.ndarray, dict[str, Any]]]:
    p = res.plan
    axes: list[tuple[str, tuple[str, ...], np.ndarray, dict[str, Any]]] = [
        ("time", ("time",), p.time, {"units": "s", "long_name": "time from the start of the run", "axis": "T"}),
        (
            "position",
            ("time",),
            p.position,
            {"units": "m", "long_name": "position of the leading wheel along the track"},
        ),
    ]
    if isinstance(res, PemResult):
        axes.append(("frequency", ("frequency",), p.frequency, {"units": "Hz", "long_name": "frequency"}))
        axes.append(
            (
                "frequency_weight",
                ("frequency",),
                p.weights / (2 * np.pi),
                {"units": "Hz", "long_name": "quadrature weight of each frequency point: sd² = Σ_k psd_k w_k"},
            )
        )
    else:
        axes.append(
            (
                "sample",
                ("sample",),
                np.arange(res.n_samples, dtype=np.int64),
                {"units": "1", "long_name": "sample index"},
            )
        )
        n_steps = len(np.asarray(res.exceed_per_step))
        axes.append(
            ("step", ("step",), np.arange(n_steps, dtype=np.int64), {"units": "1", "long_name": "time step index"})
        )
        axes.append(
            (
                "step_time",
                ("step",),
                np.arange(n_steps) * p.case.analysis.dt,
                {"units": "s", "long_name": "time of each time step (0: the start)"},
            )
        )
    return axes


def _global_attrs(res: PemResult | MonteCarloResult, digest: str) -> dict[str, Any]:
    from . import __version__

    p = res.plan
    kind = "PEM" if isinstance(res, PemResult) else "Monte Carlo"
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    attrs: dict[str, Any] = {
        "Conventions": "CF-1.10",
        "title": f"pemtrack {kind} result: non-stationary random vibration of a vehicle on a slab track",
        "source": f"pemtrack {__version__} (Rust core)",
        "history": f"{now} written by pemtrack {__version__} save_result",
        "date_created": now,
        "references": _REFERENCE,
        "pemtrack_format": np.int32(FORMAT_VERSION),
        "result_kind": type(res).__name__,
        "case_toml": case_text(p.case),
        "wall_time": float(res.wall_time),
        "window_start": float(p.window[0]),
        "window_end": float(p.window[1]),
        "window_note": "observation window: leading wheel position from window_start to window_end, m",
        "pemtrack_sha256": digest,
    }
    if isinstance(res, PemResult):
        attrs["d_omega"] = float(p.d_omega)
        attrs["d_omega_note"] = (
            "spacing of the frequency points, rad/s; each point's quadrature weight is the variable frequency_weight "
            "(case.analysis.quadrature)"
        )
    else:
        attrs["n_samples"] = np.int64(res.n_samples)
        attrs["seed"] = str(res.seed)  # up to 2**64 - 1
    attrs.update(_case_attrs(p.case))
    return attrs


@contextlib.contextmanager
def _sigint_deferred() -> Iterator[None]:
    """Holds back SIGINT (Ctrl-C) on the main thread for the few calls that must not be cut
    short (closing and renaming or removing the file); a Ctrl-C meanwhile is delivered after."""
    block = hasattr(signal, "pthread_sigmask") and threading.current_thread() is threading.main_thread()
    if block:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        if block:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)


@contextlib.contextmanager
def _ctrl_c_kept() -> Iterator[Callable[[], None]]:
    """Keeps a Ctrl-C from being lost inside the NetCDF library: netCDF4 runs some of its Python
    code (the attribute encoding) under a bare ``except:``, which swallows the KeyboardInterrupt
    a Ctrl-C raises there, and the write would go on. While the block runs (on the main thread,
    with Python's default SIGINT handler) the handler also notes the Ctrl-C, and the yielded
    ``check()``, called between the library's calls, raises it again."""
    previous = signal.getsignal(signal.SIGINT)
    watch = threading.current_thread() is threading.main_thread() and previous is signal.default_int_handler
    seen = False

    def noted(signum: int, frame: Any) -> None:
        nonlocal seen
        seen = True
        signal.default_int_handler(signum, frame)

    def check() -> None:
        if seen:
            raise KeyboardInterrupt

    if watch:
        signal.signal(signal.SIGINT, noted)
    try:
        yield check
    finally:
        if watch:
            signal.signal(signal.SIGINT, previous)


def _assessment_rows(rows: Sequence[Mapping[str, Any]] | None) -> tuple[list[str], np.ndarray, list[str]] | None:
    """``(quantities, values, units)`` of assessment rows, checked."""
    if rows is None:
        return None
    if isinstance(rows, (str, bytes, Mapping)) or not isinstance(rows, Sequence):
        raise TypeError(
            f"assessment: must be a sequence of rows {{'quantity', 'value', 'unit'}}, got {type(rows).__name__}"
        )
    if not rows:
        return None  # nothing to store
    quantities, values, units = [], [], []
    for i, row in enumerate(rows):
        if not isinstance(row, Mapping) or not {"quantity", "value", "unit"} <= set(row):
            raise TypeError(f"assessment[{i}]: must be a mapping with 'quantity', 'value' and 'unit', got {row!r}")
        value = row["value"]
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
            raise TypeError(f"assessment[{i}].value: must be a number, got {value!r}")
        if not np.isfinite(value):
            raise ValueError(f"assessment[{i}].value: must be finite, got {value!r} for {row['quantity']!r}")
        quantities.append(str(row["quantity"]))
        values.append(float(value))
        units.append(str(row["unit"]))
    return quantities, np.asarray(values, dtype=float), units


def _digest_assessment(h: Any, quantities: list[str], values: np.ndarray, units: list[str]) -> None:
    h.update("\n".join(quantities).encode() + b"\0" + "\n".join(units).encode())
    _digest(h, "assessment_value", values)


def save_result(
    res: PemResult | MonteCarloResult,
    path: str | os.PathLike[str],
    *,
    pseudo: bool = False,
    complevel: int = 4,
    assessment: Sequence[Mapping[str, Any]] | None = None,
) -> None:
    """Writes ``res`` to a NetCDF-4 file at ``path`` (layout in :mod:`pemtrack.results_io`).

    ``pseudo``: PEM only, also store the complex pseudo response in float64 (an exact round trip
    and cross-PSDs; the base case's file grows from about 14 MB to about 100 MB). ``complevel``:
    zlib level 1-9. ``assessment``: rows ``{"quantity", "value", "unit"}`` to store with the
    result (``pemtrack run`` stores :func:`pemtrack.assess.comfort_safety_rows`), read back by
    :func:`load_assessment`. The file is written under a temporary name in the same folder and renamed
    when complete; an error or Ctrl-C while writing leaves no file behind (an existing file at
    ``path`` stays as it was). A missing folder raises ``FileNotFoundError``.
    """
    if not isinstance(res, (PemResult, MonteCarloResult)):
        raise TypeError(f"res: must be a PemResult or MonteCarloResult, got {type(res).__name__}")
    if isinstance(complevel, bool) or not isinstance(complevel, int) or not 1 <= complevel <= 9:
        raise ValueError(f"complevel: must be an integer in 1..9, got {complevel!r}")
    if pseudo and isinstance(res, PemResult) and not res.has_pseudo:
        raise ValueError("pseudo=True: this result holds no pseudo response (it was read from a file saved without it)")
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise FileNotFoundError(f"{path}: the folder {folder} does not exist")
    rows = _assessment_rows(assessment)
    nc = _nc()
    with_pseudo = bool(pseudo) and isinstance(res, PemResult)
    arrays = _arrays(res, with_pseudo)
    axes = _axes(res)
    h = hashlib.sha256()
    h.update(case_text(res.plan.case).encode())
    for name, _, values, _ in axes + arrays:
        _digest(h, name, values)
    if rows is not None:
        _digest_assessment(h, *rows)
    attrs = _global_attrs(res, h.hexdigest())
    if isinstance(res, PemResult):
        attrs["pseudo"] = np.int32(1 if with_pseudo else 0)
    # a Ctrl-C that the library swallows is raised again at the next check()
    with _ctrl_c_kept() as check:
        fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".part", dir=folder)
        os.close(fd)
        ds: Any = None
        try:
            ds = nc.Dataset(tmp, "w", format="NETCDF4")
            ds.setncatts(attrs)
            check()
            ds.createDimension("time", len(res.plan.time))
            if isinstance(res, PemResult):
                ds.createDimension("frequency", len(res.plan.frequency))
            else:
                ds.createDimension("sample", res.n_samples)
                ds.createDimension("step", len(np.asarray(res.exceed_per_step)))
            names = res.outputs
            ds.createDimension("output", len(names))
            v = ds.createVariable("output", str, ("output",))
            v.long_name = "output name (pemtrack), in run order"
            v[:] = np.asarray(names, dtype=object)
            v = ds.createVariable("output_unit", str, ("output",))
            v.long_name = "SI unit of each output (UDUNITS)"
            v[:] = np.asarray([udunits(res.unit(n)) for n in names], dtype=object)
            check()
            for name, dims, values, a in axes + arrays:
                v = ds.createVariable(
                    name, values.dtype, dims, zlib=True, complevel=complevel, shuffle=True, fletcher32=True
                )
                v.setncatts(a)
                v[...] = values
                check()
            if rows is not None:
                quantities, values, units = rows
                ds.createDimension("assessment", len(values))
                for name, text, long_name in (
                    (
                        "assessment",
                        quantities,
                        "comfort and safety quantity over the observation window (pemtrack.assess)",
                    ),
                    ("assessment_unit", units, "unit of each comfort and safety quantity"),
                ):
                    v = ds.createVariable(name, str, ("assessment",))
                    v.long_name = long_name
                    v[:] = np.asarray(text, dtype=object)
                v = ds.createVariable("assessment_value", "f8", ("assessment",), fletcher32=True)
                v.long_name = "value of each comfort and safety quantity, in assessment_unit"
                v[:] = values
            check()
        except BaseException:
            with _sigint_deferred():
                if ds is not None:
                    with contextlib.suppress(Exception):
                        ds.close()
                with contextlib.suppress(OSError):
                    os.unlink(tmp)
            raise
        with _sigint_deferred():
            try:
                ds.close()
                os.replace(tmp, path)
            except BaseException:
                with contextlib.suppress(OSError):
                    os.unlink(tmp)
                raise


# ----------------------------------------------------------------------------
# reading
# ----------------------------------------------------------------------------


def _plain(value: Any) -> Any:
    """A NetCDF attribute as a Python value, for messages."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value


class _Reader:
    """Reads and checks one file; every problem is a :class:`ResultFileError` naming it."""

    def __init__(self, path: str, ds: Any) -> None:
        self.path = path
        self.ds = ds

    def fail(self, what: str) -> ResultFileError:
        return ResultFileError(f"{self.path}: {what}")

    def attr(self, name: str) -> Any:
        if name not in self.ds.ncattrs():
            raise self.fail(f"damaged or edited pemtrack result file: the global attribute {name!r} is missing")
        return self.ds.getncattr(name)

    def var(self, name: str, dims: tuple[str, ...], shape: tuple[int, ...]) -> np.ndarray:
        if name not in self.ds.variables:
            raise self.fail(f"damaged or edited pemtrack result file: the variable {name!r} is missing")
        v = self.ds.variables[name]
        if tuple(v.dimensions) != dims or tuple(v.shape) != shape:
            raise self.fail(
                f"damaged or edited pemtrack result file: {name} has dimensions {tuple(v.dimensions)} "
                f"{tuple(v.shape)}, expected {dims} {shape}"
            )
        v.set_auto_maskandscale(False)
        try:
            values = np.asarray(v[...])
        except (RuntimeError, OSError, ValueError, IndexError) as e:
            raise self.fail(
                f"damaged pemtrack result file: {name} cannot be read ({e}; a checksum error means changed bytes)"
            ) from e
        if values.dtype.kind == "f" and not np.isfinite(values).all():
            bad = int(np.size(values) - np.count_nonzero(np.isfinite(values)))
            raise self.fail(f"damaged or edited pemtrack result file: {name} holds {bad} NaN or infinite values")
        return values

    def strings(self, name: str, n: int, dim: str = "output") -> list[str]:
        values = self.var(name, (dim,), (n,))
        return [str(s) for s in values.tolist()]


def _check_case_attrs(r: _Reader, case: Case, version: int) -> None:
    for key, want in _case_attrs(case).items():
        if version == 2 and key in _NEW_IN_3 and key not in r.ds.ncattrs() and want == _NEW_IN_3[key]:
            continue
        if key not in r.ds.ncattrs():
            raise r.fail(f"damaged or edited pemtrack result file: the attribute {key!r} is missing")
        got = r.ds.getncattr(key)
        same = (
            np.array_equal(np.asarray(got, dtype=float).ravel(), np.asarray(want, dtype=float).ravel())
            if isinstance(want, (np.ndarray, float, int)) and not isinstance(got, str)
            else str(got) == str(want)
        )
        if not same:
            raise r.fail(
                f"edited pemtrack result file: the attribute {key} = {_plain(got)!r} disagrees with the case the file "
                f"was written from (case_toml: {_plain(want)!r})"
            )


def _read(r: _Reader) -> tuple[PemResult | MonteCarloResult, list[dict[str, Any]]]:
    ds = r.ds
    if "pemtrack_format" not in ds.ncattrs() or "result_kind" not in ds.ncattrs():
        raise r.fail("not a pemtrack result file (it has no pemtrack_format / result_kind attributes)")
    version = ds.getncattr("pemtrack_format")
    if isinstance(version, str) or np.ndim(version) != 0 or int(version) not in READABLE_VERSIONS:
        raise r.fail(
            f"a pemtrack result file of layout version {_plain(version)!r}; this pemtrack ({FORMAT_VERSION}) reads "
            f"versions {', '.join(map(str, READABLE_VERSIONS))}: write it again with this version"
        )
    version = int(version)
    kind = ds.getncattr("result_kind")
    if kind not in ("PemResult", "MonteCarloResult"):
        raise r.fail(f"damaged or edited pemtrack result file: result_kind = {kind!r}")
    text = r.attr("case_toml")
    try:
        case: Case = case_from_toml(str(text))
    except (ValueError, TypeError) as e:
        raise r.fail(f"damaged or edited pemtrack result file: its case_toml is not a valid case: {e}") from e
    _check_case_attrs(r, case, version)
    if "output" not in ds.dimensions:
        raise r.fail("damaged or edited pemtrack result file: the output dimension is missing")
    n_out = len(ds.dimensions["output"])
    names = r.strings("output", n_out)
    if len(set(names)) != len(names):
        raise r.fail(f"damaged or edited pemtrack result file: repeated output names {names}")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the run that wrote the file has reported them already
            p: RunPlan = plan_validated(case, names)  # case_from_toml has validated it
    except (ValueError, TypeError, KeyError) as e:
        raise r.fail(f"damaged or edited pemtrack result file: its outputs do not fit its case: {e}") from e
    units = r.strings("output_unit", n_out)
    want_units = [udunits(o.unit) for o in p.outputs]
    if units != want_units:
        raise r.fail(f"damaged or edited pemtrack result file: output units {units} are not those of {names}")
    n_t = len(p.time)
    h = hashlib.sha256()
    h.update(str(text).encode())

    def read(name: str, dims: tuple[str, ...], shape: tuple[int, ...], output: str | None = None) -> np.ndarray:
        values = r.var(name, dims, shape)
        if output is not None and ds.variables[name].getncattr("output") != output:
            raise r.fail(
                f"damaged or edited pemtrack result file: {name} is labelled {_plain(ds.variables[name].output)!r}"
            )
        _digest(h, name, values)
        return values

    def axis(name: str, dims: tuple[str, ...], want: np.ndarray) -> None:
        got = read(name, dims, want.shape)
        if not np.array_equal(got, want):
            raise r.fail(
                f"damaged or edited pemtrack result file: its {name} axis is not the one of the case in case_toml "
                "(an edited case, or written by another pemtrack version?)"
            )

    axis("time", ("time",), p.time)
    axis("position", ("time",), p.position)
    wall = float(r.attr("wall_time"))
    window = (float(r.attr("window_start")), float(r.attr("window_end")))
    if window != p.window:
        raise r.fail(f"edited pemtrack result file: the observation window {window} is not the case's {p.window}")
    result: PemResult | MonteCarloResult
    if kind == "PemResult":
        n_f = len(p.frequency)
        axis("frequency", ("frequency",), p.frequency)
        if version >= 3:
            axis("frequency_weight", ("frequency",), p.weights / (2 * np.pi))
        with_pseudo = int(r.attr("pseudo")) == 1
        psd = np.empty((n_out, n_t, n_f), np.float32)
        sd = np.empty((n_out, n_t))
        data = np.empty((n_out, n_t, n_f), complex) if with_pseudo else np.zeros((0, 0, 0), complex)
        for i, name in enumerate(names):
            psd[i] = read(variable_name("psd", name), ("time", "frequency"), (n_t, n_f), name)
            sd[i] = read(variable_name("sd", name), ("time",), (n_t,), name)
            if with_pseudo:
                data[i].real = read(variable_name("pseudo_real", name), ("time", "frequency"), (n_t, n_f), name)
                data[i].imag = read(variable_name("pseudo_imag", name), ("time", "frequency"), (n_t, n_f), name)
        if (psd < 0).any() or (sd < 0).any():
            raise r.fail("damaged or edited pemtrack result file: negative PSD or SD values")
        result = (
            PemResult(plan=p, data=data, wall_time=wall)
            if with_pseudo
            else PemResult(plan=p, wall_time=wall, stored_psd=psd, stored_sd=sd)
        )
    else:
        try:
            n_samples = int(r.attr("n_samples"))
            seed = int(str(r.attr("seed")))
        except (TypeError, ValueError) as e:
            raise r.fail(f"damaged or edited pemtrack result file: n_samples / seed: {e}") from e
        if "sample" not in ds.dimensions or len(ds.dimensions["sample"]) != n_samples or "step" not in ds.dimensions:
            raise r.fail("damaged or edited pemtrack result file: the sample / step dimensions do not match n_samples")
        n_steps = p.n_steps + 1  # the start and every step
        read("sample", ("sample",), (n_samples,))
        read("step", ("step",), (n_steps,))
        read("step_time", ("step",), (n_steps,))
        sums = np.empty((n_t, n_out))
        sum_sq = np.empty((n_t, n_out))
        kept: list[str] = []
        samples: list[np.ndarray] = []
        for i, name in enumerate(names):
            sums[:, i] = read(variable_name("sum", name), ("time",), (n_t,), name)
            sum_sq[:, i] = read(variable_name("sum_sq", name), ("time",), (n_t,), name)
            read(variable_name("sd", name), ("time",), (n_t,), name)
            if variable_name("samples", name) in ds.variables:
                kept.append(name)
                samples.append(read(variable_name("samples", name), ("time", "sample"), (n_t, n_samples), name))
        exceed_steps = read("exceed_steps", ("sample",), (n_samples,))
        exceed_per_step = read("exceed_per_step", ("step",), (n_steps,))
        result = MonteCarloResult(
            plan=p,
            n_samples=n_samples,
            seed=seed,
            sum=sums,
            sum_sq=sum_sq,
            kept=tuple(kept),
            kept_samples=np.stack(samples) if samples else np.zeros((0, n_t, n_samples)),
            exceed_steps=exceed_steps,
            exceed_per_step=exceed_per_step,
            wall_time=wall,
        )
    rows: list[dict[str, Any]] = []
    if "assessment" in ds.dimensions:
        n_a = len(ds.dimensions["assessment"])
        quantities = r.strings("assessment", n_a, "assessment")
        units = r.strings("assessment_unit", n_a, "assessment")
        values = r.var("assessment_value", ("assessment",), (n_a,))
        _digest_assessment(h, quantities, values, units)
        rows = [
            {"quantity": q, "value": float(v), "unit": u} for q, v, u in zip(quantities, values, units, strict=True)
        ]
    if h.hexdigest() != str(r.attr("pemtrack_sha256")):
        raise r.fail(
            "edited pemtrack result file: its checksum (pemtrack_sha256) does not match the case and arrays it holds"
        )
    return result, rows


def load_result(path: str | os.PathLike[str]) -> PemResult | MonteCarloResult:
    """Reads a file written by :func:`save_result` back into a ``PemResult`` / ``MonteCarloResult``
    (a PEM file saved without ``pseudo=True`` gives a result with the stored PSD and SD).

    Raises ``FileNotFoundError`` for a missing file and :class:`ResultFileError` (a ``ValueError``)
    naming the file for one that is not a pemtrack result (foreign, empty, not NetCDF), of
    another layout version, truncated, damaged (a checksum error) or edited.
    """
    return _load(path)[0]


def load_assessment(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The comfort and safety rows ``{"quantity", "value", "unit"}`` stored with a result
    (``save_result(..., assessment=...)``, as ``pemtrack run`` writes ``pem.nc``); ``[]`` when
    the file holds none. The whole file is checked as by :func:`load_result`."""
    return _load(path)[1]


#: Seconds the reader in a separate interpreter gets to parse a file (plus one per 10 MB) before
#: the file is called damaged: the HDF5 library can loop forever, or crash, on corrupt metadata.
READ_TIMEOUT_S = 30.0

#: What that reader runs: every attribute and variable read; exit 3 on an error the library
#: reports (left to the real read to describe).
_PROBE = """
import sys
try:
    import netCDF4
    with netCDF4.Dataset(sys.argv[1], "r") as ds:
        for a in ds.ncattrs():
            ds.getncattr(a)
        for v in ds.variables.values():
            v.set_auto_maskandscale(False)
            v[...]
except Exception:
    sys.exit(3)
"""


def _probe(path: str) -> None:
    """Parses ``path`` in a fresh Python interpreter first, so that a file on which the HDF5
    library hangs or crashes is refused with a :class:`ResultFileError` instead of hanging or
    killing this process (a fresh process: a fork would copy the locks of this one's threads)."""
    timeout = READ_TIMEOUT_S + os.path.getsize(path) / 10e6
    try:
        done = subprocess.run(
            [sys.executable, "-c", _PROBE, path], timeout=timeout, capture_output=True, stdin=subprocess.DEVNULL
        )
    except subprocess.TimeoutExpired:
        raise ResultFileError(
            f"{path}: damaged pemtrack result file: the NetCDF/HDF5 library did not finish reading it in "
            f"{timeout:.0f} s (corrupt file metadata)"
        ) from None
    except OSError:  # no interpreter could be started (out of processes or memory): read directly
        return
    if done.returncode < 0 and done.returncode != -signal.SIGKILL:
        raise ResultFileError(
            f"{path}: damaged pemtrack result file: the NetCDF/HDF5 library crashed reading it "
            f"(signal {-done.returncode}; corrupt file metadata)"
        )


def _load(path: str | os.PathLike[str]) -> tuple[PemResult | MonteCarloResult, list[dict[str, Any]]]:
    nc = _nc()
    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no such file")
    if os.path.isdir(path):
        raise IsADirectoryError(f"{path}: a folder, not a pemtrack result file")
    _probe(path)
    try:
        ds = nc.Dataset(path, "r")
    except (OSError, RuntimeError, ValueError) as e:
        size = os.path.getsize(path)
        raise ResultFileError(
            f"{path}: not a pemtrack result file ({'empty' if size == 0 else f'{size} bytes'}, "
            f"not readable as NetCDF-4: {e}; truncated or damaged?)"
        ) from e
    try:
        r = _Reader(path, ds)
        try:
            return _read(r)
        except ResultFileError:
            raise
        except (RuntimeError, OSError, ValueError, TypeError, KeyError, IndexError, AttributeError, UnicodeError) as e:
            raise r.fail(f"damaged pemtrack result file: {type(e).__name__}: {e}") from e
    finally:
        with contextlib.suppress(Exception):
            ds.close()
