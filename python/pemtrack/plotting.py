"""Figures (matplotlib, optional: ``pip install pemtrack[plot]``). Kept apart from the numerics.

Every figure has titles in words with the observation point, axis labels with units, plain
tick labels (values in a unit with an SI prefix chosen for them: kN, mm, µm, ... instead of an
offset or exponent), and the observation window marked:

* :func:`sd_curves` / :func:`sd_comparison_figure` - SD against position, PEM against Monte Carlo
  with the expected sampling band ``±1/√(2N)`` around PEM;
* :func:`psd_map` (the evolutionary PSD over position or time and frequency, a colour scale of
  ``decades`` below the maximum, a log frequency axis for the car body and bogies) and
  :func:`psd_slices` (PSD against frequency at chosen positions) / :func:`psd_figure` (both);
* :func:`psd_surface` - a 3-D view (log PSD, values below the floor left out, not drawn as walls);
* :func:`study_curves` / :func:`study_figure` - the maximum PSD (or mean SD) against a study
  parameter, with the frequency of each maximum printed at its point;
* :func:`base_case_figure` - the overview of ``python -m pemtrack`` and ``pemtrack run``.

The ``*_figure`` functions return the :class:`matplotlib.figure.Figure` and, given a path,
write it as PNG.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .model import cars_of
from .plan import car_suffix
from .results import MonteCarloResult, PemResult

if TYPE_CHECKING:
    from .study import StudyTable

#: Outputs drawn as PSD maps by :func:`run_figures` when present: the forces and accelerations
#: the paper shows.
KEY_OUTPUTS = (
    "wheel_rail_force_1",
    "car_body_acceleration",
    "bogie_1_acceleration",
    "wheelset_1_acceleration",
    "rail_acceleration",
    "slab_acceleration",
    "roadbed_acceleration",
)

#: Decades of PSD below the maximum that the colour scale of a map shows.
MAP_DECADES = 4

_PREFIXES = ((1e9, "G"), (1e6, "M"), (1e3, "k"), (1.0, ""), (1e-3, "m"), (1e-6, "µ"), (1e-9, "n"), (1e-12, "p"))


def _plt() -> Any:
    try:
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("plotting needs matplotlib: pip install 'pemtrack[plot]'") from e
    return plt


def _save(fig: Any, path: str | os.PathLike[str] | None, dpi: int = 130) -> Any:
    if path is not None:
        fig.savefig(path, dpi=dpi)
        _plt().close(fig)
    return fig


def scaled_unit(peak: float, unit: str) -> tuple[float, str]:
    """``(factor, unit)`` with an SI prefix so that ``peak / factor`` lies in [1, 1000):
    ``(1e3, 'kN')`` for 9960 N, ``(1e-3, 'mm')`` for 0.004 m. Units of rad keep no prefix
    above 1; a zero peak keeps the unit."""
    if not peak > 0 or not math.isfinite(peak):
        return 1.0, unit
    for factor, prefix in _PREFIXES:
        if peak >= factor or factor == _PREFIXES[-1][0]:
            if factor > 1 and unit.startswith("rad"):
                return 1.0, unit
            return factor, prefix + unit
    return 1.0, unit  # pragma: no cover


def _plain(ax: Any) -> None:
    for axis in (ax.xaxis, ax.yaxis):
        fmt = axis.get_major_formatter()
        if hasattr(fmt, "set_useOffset"):
            fmt.set_useOffset(False)
            fmt.set_scientific(False)


def _title(res: PemResult | MonteCarloResult, name: str) -> str:
    words = res.describe(name)
    return words[0].upper() + words[1:]


def _x_axis(res: PemResult | MonteCarloResult, x: str) -> tuple[np.ndarray, str]:
    if x == "position":
        return res.position, "leading wheel position [m]"
    if x == "time":
        return res.time, "time [s]"
    raise ValueError(f"x: must be 'position' or 'time', got {x!r}")


def _window(res: PemResult | MonteCarloResult, x: str) -> tuple[float, float]:
    lo, hi = res.plan.window
    if x == "position":
        return lo, hi
    w = res.window
    return float(res.time[w][0]), float(res.time[w][-1])


def _log_frequency(res: PemResult, name: str) -> bool:
    """Whether low frequencies matter: the car body and bogies (modes near 1 and 5-10 Hz)."""
    return name.startswith(("car_body", "bogie")) and res.frequency[0] > 0


def psd_map(
    res: PemResult,
    name: str,
    ax: Any = None,
    per: str = "Hz",
    x: str = "position",
    decades: float = MAP_DECADES,
    log_frequency: bool | None = None,
) -> Any:
    """Evolutionary PSD of ``name`` over leading-wheel position (or ``x='time'``) and frequency:
    a log colour scale from ``decades`` below the maximum to the maximum (lower values drawn in
    the lowest colour), the observation window between dashed lines; ``log_frequency`` (default:
    for the car body and bogies) draws the frequency axis on a log scale."""
    plt = _plt()
    from matplotlib.colors import LogNorm

    if ax is None:
        _, ax = plt.subplots(figsize=(7, 4), layout="constrained")
    xs, xlabel = _x_axis(res, x)
    s = res.psd(name, per=per)
    vmax = float(s.max()) if s.size and s.max() > 0 else 1.0
    norm = LogNorm(vmin=vmax * 10.0**-decades, vmax=vmax, clip=True)
    m = ax.pcolormesh(xs, res.frequency, s.T, shading="auto", norm=norm, cmap="viridis", rasterized=True)
    ax.figure.colorbar(m, ax=ax, label=f"PSD [{res.psd_unit(name, per)}]", extend="min")
    if log_frequency if log_frequency is not None else _log_frequency(res, name):
        ax.set_yscale("log")
    for edge in _window(res, x):
        ax.axvline(edge, color="w", ls="--", lw=0.9)
    ax.set_xlabel(f"{xlabel} (dashed: observation window)")
    ax.set_ylabel("frequency [Hz]")
    ax.set_title(f"Evolutionary PSD: {res.describe(name)}", fontsize=10)
    return ax


def psd_slices(
    res: PemResult, name: str, ax: Any = None, per: str = "Hz", positions: Sequence[float] | None = None
) -> Any:
    """PSD of ``name`` against frequency at the leading wheel ``positions`` (m; default: the start,
    middle and end of the observation window), log PSD axis, log frequency axis where
    :func:`psd_map` uses one."""
    plt = _plt()
    if ax is None:
        _, ax = plt.subplots(figsize=(5, 4), layout="constrained")
    lo, hi = res.plan.window
    positions = [lo, 0.5 * (lo + hi), hi] if positions is None else list(positions)
    s = res.psd(name, per=per)
    top = float(s.max()) if s.size and s.max() > 0 else 1.0
    for xp in positions:
        i = int(np.argmin(np.abs(res.position - xp)))
        ax.plot(res.frequency, s[i], lw=1.0, label=f"x = {res.position[i]:.1f} m")
    ax.set_yscale("log")
    ax.set_ylim(top * 10.0**-MAP_DECADES, top * 2)
    if _log_frequency(res, name):
        ax.set_xscale("log")
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(f"PSD [{res.psd_unit(name, per)}]")
    ax.set_title("At leading wheel positions", fontsize=10)
    ax.grid(True, which="major", alpha=0.3)
    ax.legend(fontsize=8, title="leading wheel", title_fontsize=8)
    return ax


def psd_surface(
    res: PemResult,
    name: str,
    ax: Any = None,
    per: str = "Hz",
    x: str = "position",
    decades: float = MAP_DECADES,
    max_lines: int = 200,
) -> Any:
    """Evolutionary PSD of ``name`` as a 3-D surface of log10 PSD over position (or time) and
    frequency. Values more than ``decades`` below the maximum are left out (not clipped into
    walls). ``max_lines``: the time axis is thinned to at most this many lines, taking the
    maximum of each group of samples so that no peak is lost."""
    plt = _plt()
    if ax is None:
        fig = plt.figure(figsize=(7.5, 5), layout="constrained")
        ax = fig.add_subplot(projection="3d")
    xs, xlabel = _x_axis(res, x)
    s = res.psd(name, per=per)
    group = max(1, int(np.ceil(len(xs) / max_lines)))
    n = len(xs) // group * group
    if group > 1:
        s = s[:n].reshape(n // group, group, -1).max(axis=1)
        xs = xs[:n].reshape(n // group, group).mean(axis=1)
    top = float(s.max()) if s.size and s.max() > 0 else 1.0
    with np.errstate(divide="ignore"):
        z = np.where(s >= top * 10.0**-decades, np.log10(s), np.nan)
    X, Y = np.meshgrid(xs, res.frequency, indexing="ij")
    ax.plot_surface(X, Y, z, cmap="viridis", linewidth=0, antialiased=False, vmin=np.nanmin(z), vmax=np.nanmax(z))
    ax.set_zlim(math.log10(top) - decades, math.log10(top))
    ax.view_init(elev=30, azim=-120)
    ax.set_xlabel(xlabel, fontsize=8)
    ax.set_ylabel("frequency [Hz]", fontsize=8)
    ax.set_zlabel(f"log₁₀ PSD [{res.psd_unit(name, per)}]", fontsize=8)
    ax.set_title(f"Evolutionary PSD: {res.describe(name)}", fontsize=9)
    ax.tick_params(labelsize=7)
    return ax


def psd_figure(
    res: PemResult, name: str, path: str | os.PathLike[str] | None = None, per: str = "Hz", x: str = "position"
) -> Any:
    """Map of the evolutionary PSD of ``name`` and its slices at the start, middle and end of the
    observation window, side by side (written to ``path`` if given)."""
    plt = _plt()
    fig = plt.figure(figsize=(12, 4.4), layout="constrained")
    gs = fig.add_gridspec(1, 2, width_ratios=[1.6, 1])
    psd_map(res, name, ax=fig.add_subplot(gs[0]), per=per, x=x)
    psd_slices(res, name, ax=fig.add_subplot(gs[1]), per=per)
    return _save(fig, path)


def _sd_axis(ax: Any, curves: Sequence[np.ndarray], unit: str) -> tuple[float, str]:
    """Sets the SD axis from zero to above the largest curve, with a prefixed unit; returns the
    factor the values are divided by and the prefixed unit."""
    peak = max(float(np.max(c)) for c in curves)
    factor, shown = scaled_unit(peak, unit)
    ax.set_ylim(0, 1.15 * peak / factor if peak > 0 else 1.0)
    ax.set_ylabel(f"SD [{shown}]", fontsize=8)
    _plain(ax)
    return factor, shown


def _variation(res: PemResult | MonteCarloResult, name: str, scale: tuple[float, str]) -> str:
    """The SD's window mean and its peak or relative range, in the unit of its axis (`scale`:
    the factor the values are divided by and the prefixed unit)."""
    sd = res.sd(name)[res.window]
    mean = float(sd.mean())
    if not mean > 0:
        return "zero in the window"
    factor, unit = scale
    if sd.max() > 1.2 * sd.min():  # a track output, peaked as the wheels pass
        return f"window mean {mean / factor:.4g} {unit}, peak {sd.max() / factor:.4g} {unit}"
    return f"window mean {mean / factor:.4g} {unit}, range ±{50 * (sd.max() - sd.min()) / mean:.2g} %"


def sd_curves(
    results: Sequence[PemResult | MonteCarloResult],
    names: Sequence[str],
    labels: Sequence[str],
    axes: Any = None,
    band: bool = True,
) -> Any:
    """SD of each output against the leading wheel's position, one panel per output, the SD axis
    from zero; the observation window shaded. With ``band`` and a PEM result last, each Monte Carlo
    run's expected sampling band ``PEM · (1 ± 1/√(2N))`` is shaded in its colour."""
    plt = _plt()
    if axes is None:
        _, axes = plt.subplots(
            len(names), 1, figsize=(7, 2.2 * len(names)), sharex=True, squeeze=False, layout="constrained"
        )
        axes = axes[:, 0]
    ref = results[-1]
    for ax, name in zip(axes, names, strict=False):
        factor, _ = _sd_axis(ax, [r.sd(name) for r in results], results[0].unit(name))
        for r, lab in zip(results, labels, strict=False):
            (line,) = ax.plot(r.position, r.sd(name) / factor, label=lab, lw=1.0)
            if band and isinstance(r, MonteCarloResult) and isinstance(ref, PemResult):
                k = 1 / math.sqrt(2 * r.n_samples)
                pem_sd = ref.sd(name) / factor
                ax.fill_between(
                    ref.position, pem_sd * (1 - k), pem_sd * (1 + k), color=line.get_color(), alpha=0.18, lw=0
                )
        ax.set_title(_title(results[0], name), fontsize=9)
        lo, hi = results[0].plan.window
        ax.axvspan(lo, hi, color="0.92", zorder=0)
        ax.tick_params(labelsize=7)
    return axes


def sd_comparison_figure(
    pem_res: PemResult,
    mc_res: MonteCarloResult | Sequence[MonteCarloResult],
    path: str | os.PathLike[str] | None = None,
    names: Sequence[str] | None = None,
) -> Any:
    """SD against position, PEM and one or more Monte Carlo runs (e.g. the paper's 10, 100 and 500
    samples) with their expected sampling bands, one panel per output (written to ``path`` if
    given)."""
    mcs = [mc_res] if isinstance(mc_res, MonteCarloResult) else list(mc_res)
    plt = _plt()
    names = list(pem_res.outputs if names is None else names)
    cols = min(3, len(names))
    rows = int(np.ceil(len(names) / cols))
    fig, grid = plt.subplots(
        rows, cols, figsize=(4.6 * cols, 2.4 * rows + 0.8), squeeze=False, sharex=True, layout="constrained"
    )
    for a in grid.flat[len(names) :]:
        a.set_visible(False)
    # Monte Carlo first, PEM last: drawn on top
    axes = sd_curves(
        [*mcs, pem_res],
        names,
        [*(f"Monte Carlo, N = {m.n_samples}" for m in mcs), "PEM"],
        axes=list(grid.flat[: len(names)]),
    )
    for a in grid.flat[max(0, len(names) - cols) : len(names)]:
        a.set_xlabel("leading wheel position [m]", fontsize=8)
    handles, labels = axes[0].get_legend_handles_labels()
    from matplotlib.patches import Patch

    handles.append(Patch(color="C0", alpha=0.18))
    labels.append("PEM × (1 ± 1/√(2N)): expected sampling error")
    fig.legend(handles, labels, loc="outside lower center", ncol=min(4, len(labels)), fontsize=8)
    fig.suptitle("SD of PEM against Monte Carlo (grey: observation window)", fontsize=10)
    return _save(fig, path, dpi=110)


def _leading_wheel_force(car: int) -> str:
    """The wheel–rail force output of car ``car``'s leading wheel (a car has four wheels,
    numbered from the front of the train)."""
    return f"wheel_rail_force_{4 * (car - 1) + 1}"


def comfort_safety_figure(
    res: PemResult,
    mc: MonteCarloResult | None = None,
    path: str | os.PathLike[str] | None = None,
    force: str | None = None,
    car: int = 1,
) -> Any:
    """Ride comfort and running safety of a run (:mod:`pemtrack.assess`) for car ``car`` (1: a
    train's leading car): the Wk and Wb weighted RMS along the run on the car body floor above
    each bogie centre and at the centre (left), Sperling's ride index Wz at the same points
    (middle), and the probability that ``|force|`` exceeds a level in the observation window
    against the level (right; PEM as a curve, Monte Carlo, where its samples of ``force`` were
    kept, as points with binomial standard errors). ``force`` defaults to the wheel–rail force of
    the car's leading wheel."""
    from . import assess

    cars = cars_of(res.case.vehicle)
    if isinstance(car, bool) or not isinstance(car, (int, np.integer)) or not 1 <= car <= len(cars):
        raise ValueError(f"car: must be an integer from 1 to {len(cars)} (1: the leading car), got {car!r}")
    if force is None:
        force = _leading_wheel_force(car)
    of_car = f", car {car}" if len(cars) > 1 else ""
    plt = _plt()
    fig, (left, middle, right) = plt.subplots(1, 3, figsize=(15, 4.2), layout="constrained")
    x, xlabel = _x_axis(res, "position")
    half = cars[car - 1].bogie_centre_distance / 2
    peak, peak_wz = 0.0, 0.0
    lo, hi = _window(res, "position")
    for i, (a, where) in enumerate(((half, "front bogie"), (0.0, "centre"), (-half, "rear bogie"))):
        point = assess.floor_point(a, car=car)
        for wname, style in (("Wk", "-"), ("Wb", "--")):
            v = assess.weighted_rms(res, point, wname).value
            peak = max(peak, float(np.nanmax(v)))
            left.plot(x, v, style, color=f"C{i}", lw=1.1, label=f"{wname}, floor above {where} ({a:+g} m)")
        wz = assess.sperling(res, point)
        peak_wz = max(peak_wz, float(np.nanmax(wz.value)))
        middle.plot(x, wz.value, color=f"C{i}", lw=1.1, label=f"above {where} ({a:+g} m): window {wz.window:.2f}")
    for ax in (left, middle):
        ax.axvspan(lo, hi, color="0.9", zorder=0)
        ax.set_xlabel(xlabel)
        _plain(ax)
    left.set_ylim(0, 1.1 * peak if peak > 0 else 1)
    left.set_ylabel("weighted RMS acceleration [m/s²]")
    left.set_title(f"Ride comfort{of_car}: frequency-weighted RMS (grey: window)", fontsize=10)
    left.legend(fontsize=7, loc="lower right")
    middle.set_ylim(0, 1.15 * peak_wz if peak_wz > 0 else 1)
    middle.set_ylabel("Sperling's ride index Wz [-]")
    middle.set_title(f"Ride comfort{of_car}: Sperling's Wz, car body floor (grey: window)", fontsize=10)
    middle.legend(fontsize=7, loc="lower right")
    sigma = float(res.sd(force)[res.window].max())
    levels = np.linspace(1.0, 4.5, 36) * sigma
    factor, unit = scaled_unit(float(levels[-1]), res.unit(force))
    p = assess.exceedance_probability(res, force, levels)
    right.semilogy(levels / factor, p, color="C0", label="PEM (Vanmarcke)")
    if mc is not None and force in mc.kept:
        marks = np.linspace(1.5, 4.0, 6) * sigma
        q = assess.exceedance_probability(mc, force, marks)
        err = np.sqrt(q * (1 - q) / mc.n_samples)
        right.errorbar(
            marks / factor,
            np.maximum(q, 1e-300),
            yerr=err,
            fmt="o",
            color="C3",
            ms=4,
            capsize=2,
            label=f"Monte Carlo, N = {mc.n_samples} (± binomial standard error)",
        )
    right.set_ylim(max(1e-6, float(np.nanmin(p[p > 0])) / 2) if (p > 0).any() else 1e-6, 1.05)
    right.set_xlabel(f"level of |{res.describe(force)}| [{unit}]")
    right.set_ylabel("probability of exceedance in the window [-]")
    right.set_title(f"Running safety{of_car}: exceedance of the wheel–rail force", fontsize=10)
    right.legend(fontsize=7, loc="lower left")
    return _save(fig, path, dpi=110)


def parameter_label(table: StudyTable) -> str:
    """The study parameter in words with its unit: ``'CAM Young's modulus [Pa]'``."""
    from ._fields import field_at
    from .model import Case

    parts = table.parameter.split(".")
    try:
        doc = str(field_at(Case.paper(), table.parameter).meta.get("doc", ""))
    except ValueError:
        doc = ""
    doc = re.sub(r"\s*\(.*?\)", "", doc).strip() or parts[-1].replace("_", " ")
    section = {"cam": "CAM", "fsl": "FSL", "rail_pad": "rail pad"}.get(parts[-2] if len(parts) > 1 else "", "")
    if section and section.lower() not in doc.lower():
        doc = f"{section} {doc}"
    doc = doc[0].upper() + doc[1:]
    return f"{doc} [{table.unit}]" if table.unit else doc


def study_curves(
    table: StudyTable,
    names: Sequence[str] | None = None,
    key: str = "max_psd",
    axes: Any = None,
    annotate: bool | None = None,
) -> Any:
    """``key`` (``'max_psd'`` or ``'mean_sd'``) of each output against the study parameter, one
    panel per output; with ``annotate`` (default for ``max_psd``) the frequency of each maximum
    is printed at its point."""
    plt = _plt()
    if key not in ("max_psd", "mean_sd"):
        raise ValueError(f"key: must be 'max_psd' or 'mean_sd', got {key!r}")
    names = list(table.outputs if names is None else names)
    annotate = key == "max_psd" if annotate is None else annotate
    if axes is None:
        cols = min(3, len(names))
        rows = int(np.ceil(len(names) / cols))
        _, grid = plt.subplots(rows, cols, figsize=(4.4 * cols, 3.0 * rows + 0.4), squeeze=False, layout="constrained")
        for a in grid.flat[len(names) :]:
            a.set_visible(False)
        axes = grid.flat[: len(names)]
    values = np.asarray(table.values, dtype=float)
    vfactor, vunit = scaled_unit(float(np.max(np.abs(values))), table.unit) if table.unit else (1.0, "")
    label = parameter_label(table)
    if vfactor != 1.0:
        label = label.replace(f"[{table.unit}]", f"[{vunit}]")
    from .model import Case
    from .plan import available_outputs

    specs = available_outputs(Case.paper())
    for ax, name in zip(axes, names, strict=False):
        y = table.series(name, key)
        row = next(r for r in table.rows if r["output"] == name)
        if key == "max_psd":
            ax.plot(values / vfactor, y, "o-", lw=1.0, ms=4)
            ax.set_yscale("log")
            ax.set_ylabel(f"max PSD [{row['psd_unit']}]", fontsize=8)
        else:
            factor, unit = scaled_unit(float(y.max()), row["unit"])
            ax.plot(values / vfactor, y / factor, "o-", lw=1.0, ms=4)
            ax.set_ylim(0, 1.2 * y.max() / factor)
            ax.set_ylabel(f"mean SD [{unit}]", fontsize=8)
        ax.set_xlabel(label, fontsize=8)
        words = _words(specs, name)
        ax.set_title(words, fontsize=9)
        ax.tick_params(which="both", labelsize=7)
        if key == "mean_sd":
            _plain(ax)
        else:
            ax.xaxis.get_major_formatter().set_useOffset(False)
        if annotate:
            for i, (xv, yv, f) in enumerate(zip(values / vfactor, y, table.series(name, "frequency"), strict=True)):
                ax.annotate(
                    f"{f:.1f} Hz",
                    (xv, yv),
                    textcoords="offset points",
                    xytext=(0, 6 if i % 2 == 0 else -12),
                    ha="center",
                    fontsize=7,
                )
            lo, hi = float(y.min()), float(y.max())
            ax.set_ylim(lo / 2.5, hi * 2.5)
        span = float(values.max() - values.min()) / vfactor or 1.0
        ax.set_xlim(values.min() / vfactor - 0.12 * span, values.max() / vfactor + 0.12 * span)
    return axes


def _words(specs: dict[str, Any], name: str) -> str:
    from .results import describe_output

    spec = specs.get(name)
    if spec is None:
        return name
    words = describe_output(spec)
    if "@" not in name:
        words = re.sub(r" at x = [^ ]+ m$", "", words)  # the observation point of a study's base case
    return words[0].upper() + words[1:]


def study_figure(
    table: StudyTable,
    path: str | os.PathLike[str] | None = None,
    names: Sequence[str] | None = None,
    key: str = "max_psd",
) -> Any:
    """:func:`study_curves` of a study under a title (written to ``path`` if given)."""
    axes = study_curves(table, names, key=key)
    fig = axes[0].figure
    what = (
        "Maximum PSD over the observation window (at each point: its frequency)"
        if key == "max_psd"
        else "Window-mean SD"
    )
    fig.suptitle(f"{what} against {parameter_label(table).split(' [')[0].lower()}", fontsize=10)
    return _save(fig, path, dpi=110)


def run_figures(
    res: PemResult,
    out_dir: str | os.PathLike[str],
    mc: MonteCarloResult | None = None,
    names: Sequence[str] | None = None,
) -> list[str]:
    """The figures of ``pemtrack run`` written into ``out_dir``: the overview, a PSD map with its
    slices for each of ``names`` (default: the :data:`KEY_OUTPUTS` and the track's layer
    accelerations present), with ``mc`` SD of PEM against Monte Carlo, and the comfort and safety
    figure of every car whose car body outputs were computed (``comfort_safety.png`` for the
    leading car, ``comfort_safety_car<k>.png`` for car k of a train). Returns the paths
    written."""
    if names is None:
        track = res.plan.case.track
        layers = () if track.rigid else tuple(f"{layer}_acceleration" for layer in track.layer_outputs)
        names = [n for n in dict.fromkeys((*KEY_OUTPUTS, *layers)) if n in res.outputs]
    names = list(names)
    written = [os.path.join(out_dir, "overview.png")]
    base_case_figure(res, written[0])
    for name in names:
        written.append(os.path.join(out_dir, f"psd_{name}.png"))
        psd_figure(res, name, written[-1])
    if mc is not None:
        written.append(os.path.join(out_dir, "sd_pem_vs_monte_carlo.png"))
        sd_comparison_figure(res, mc, written[-1])
    for car in range(1, len(cars_of(res.case.vehicle)) + 1):
        sfx = car_suffix(car)
        needed = {f"car_body_acceleration{sfx}", f"car_body_pitch_acceleration{sfx}", _leading_wheel_force(car)}
        if needed <= set(res.outputs):
            written.append(os.path.join(out_dir, "comfort_safety.png" if car == 1 else f"comfort_safety_car{car}.png"))
            comfort_safety_figure(res, mc, written[-1], car=car)
    return written


def base_case_figure(res: PemResult, path: str | os.PathLike[str] | None = None) -> Any:
    """The main job's figure: PSD map of wheel–rail force 1 and the SD of every output (each
    SD axis from zero; its window mean and relative range printed under its title)."""
    plt = _plt()
    names = res.outputs
    rows = int(np.ceil(len(names) / 3))
    fig = plt.figure(figsize=(12, 3.6 + 1.55 * rows), layout="constrained")
    gs = fig.add_gridspec(1 + rows, 3, height_ratios=[2.4] + [1] * rows)
    first = "wheel_rail_force_1" if "wheel_rail_force_1" in names else names[0]
    psd_map(res, first, ax=fig.add_subplot(gs[0, :]))
    lo, hi = res.plan.window
    first_sd: Any = None
    for i, name in enumerate(names):
        a = fig.add_subplot(gs[1 + i // 3, i % 3], sharex=first_sd)
        first_sd = a if first_sd is None else first_sd
        scale = _sd_axis(a, [res.sd(name)], res.unit(name))
        a.plot(res.position, res.sd(name) / scale[0], lw=0.8)
        a.axvspan(lo, hi, color="0.92", zorder=0)
        a.set_title(f"{_title(res, name)}\n{_variation(res, name, scale)}", fontsize=7)
        a.tick_params(labelsize=6)
        a.yaxis.label.set_fontsize(7)
        if i // 3 == rows - 1 or i + 3 >= len(names):
            a.set_xlabel("leading wheel position [m]", fontsize=7)
    fig.suptitle("Base case by PEM: SD of every output along the run (grey: observation window)", fontsize=10)
    return _save(fig, path)


def receptance_figure(
    curves: Sequence[Any],
    static_stiffness: float,
    path: str | os.PathLike[str] | None = None,
) -> Any:
    """Magnitude (log–log) and phase of point receptances (:class:`pemtrack.receptance.Receptance`,
    one per site, labelled by ``curve.label``) with the local maxima of each marked and listed,
    and the static stiffness ``1/α(0)`` (N/m) in the title."""
    plt = _plt()
    fig, (am, ap) = plt.subplots(2, 1, figsize=(7.5, 6.4), sharex=True, layout="constrained")
    track = curves[0].track
    for r in curves:
        (line,) = am.loglog(r.frequency, r.magnitude, lw=1.1, label=r.label)
        ap.semilogx(r.frequency, r.phase, lw=1.1, color=line.get_color())
        peaks = r.peaks()
        at = np.isin(r.frequency, peaks)
        am.plot(r.frequency[at], r.magnitude[at], "v", ms=5, color=line.get_color())
        shown = ", ".join(f"{p:.0f}" for p in peaks[:6]) or "none"
        line.set_label(f"{r.label} (x = {r.x:g} m): peaks at {shown} Hz")
    am.set_ylabel("receptance |α| [m/N]")
    am.legend(fontsize=7, loc="lower left")
    am.grid(True, which="both", lw=0.3, color="0.85")
    ap.set_ylabel("phase of α [°]")
    ap.set_xlabel("frequency [Hz]")
    ap.set_ylim(-180, 0)
    ap.set_yticks([-180, -135, -90, -45, 0])
    ap.grid(True, which="both", lw=0.3, color="0.85")
    name = track.kind.replace("_", " ")
    fig.suptitle(
        f"Point receptance of the rail, {name} track (unit vertical force, response at the same point)\n"
        f"static stiffness 1/α(0) = {static_stiffness / 1e6:.1f} MN/m at x = {curves[0].x:g} m",
        fontsize=9,
    )
    return _save(fig, path)


def track_comparison_figure(table: StudyTable, path: str | os.PathLike[str] | None = None) -> Any:
    """A :func:`pemtrack.study.study_tracks` table as bars from zero: for each output (columns)
    the maximum PSD over the observation window (top) and the window-mean SD (bottom), one bar
    per track kind (colours in the legend)."""
    plt = _plt()
    names = table.outputs
    fig, axes = plt.subplots(2, len(names), figsize=(2.5 * len(names), 5.6), layout="constrained", squeeze=False)
    kinds = [str(v) for v in table.values]
    for j, name in enumerate(names):
        rows = {r["value"]: r for r in table.rows if r["output"] == name}
        present = [k for k in kinds if k in rows]
        first = rows[present[0]]
        what = "wheel–rail force 1" if name == "wheel_rail_force_1" else name.replace("_", " ")
        if name == "under_rail_acceleration":
            layers = ", ".join(dict.fromkeys(rows[k]["layer"] for k in present))
            what = f"layer under the rail ({layers}) acceleration"
        psd = np.array([rows[k]["max_psd"] for k in present])
        sd = np.array([rows[k]["mean_sd"] for k in present])
        sd_factor, sd_unit = scaled_unit(float(sd.max()), first["unit"])
        psd_exp = math.floor(math.log10(psd.max())) if psd.max() > 0 else 0
        top, bottom = axes[0, j], axes[1, j]
        pos = np.arange(len(present))
        cols = [f"C{kinds.index(k)}" for k in present]
        top.bar(pos, psd / 10.0**psd_exp, color=cols)
        scale = f"10^{psd_exp} " if psd_exp else ""
        top.set_ylabel(f"max PSD [{scale}{first['psd_unit']}]", fontsize=8)
        top.set_title("\n".join(_wrap(what, 24)), fontsize=8)
        bottom.bar(pos, sd / sd_factor, color=cols)
        bottom.set_ylabel(f"window-mean SD [{sd_unit}]", fontsize=8)
        for a in (top, bottom):
            a.set_xticks([])
            a.set_ylim(0, None)
            a.tick_params(axis="y", labelsize=7)
    handles = [plt.Rectangle((0, 0), 1, 1, color=f"C{i}") for i in range(len(kinds))]
    fig.legend(handles, [k.replace("_", " ") for k in kinds], loc="outside lower center", ncols=len(kinds), fontsize=8)
    fig.suptitle("The same train, spectrum and run on each track: maximum PSD and window-mean SD", fontsize=10)
    return _save(fig, path, dpi=110)


def _wrap(text: str, width: int) -> list[str]:
    lines: list[str] = []
    for word in text.split():
        if lines and len(lines[-1]) + 1 + len(word) <= width:
            lines[-1] += " " + word
        else:
            lines.append(word)
    return lines
