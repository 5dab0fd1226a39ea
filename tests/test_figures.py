"""Every figure the command line and the examples write, rendered and checked with matplotlib's
renderer: no two texts overlap, every axis is labelled, with a unit in brackets."""

from __future__ import annotations

import itertools
import os

import numpy as np
import pytest

import pemtrack as pt
from pemtrack.testing import reduced_case

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")
from matplotlib.colorbar import Colorbar  # noqa: E402

from pemtrack import assess, plotting  # noqa: E402

pytestmark = pytest.mark.filterwarnings("ignore:German")


@pytest.fixture(scope="module")
def runs():
    case = reduced_case(n_freq=12, f_max=60.0)
    res = pt.pem(case)
    mc = pt.monte_carlo(case, n_samples=8, seed=1, keep=["wheel_rail_force_1"])
    table = pt.study(case, "track.cam.youngs_modulus", [200e6, 400e6, 600e6], outputs=list(plotting.KEY_OUTPUTS))
    return res, mc, table


def _hidden_ticks(fig):
    """Tick labels the renderer does not draw: those outside their axis' view interval."""
    hidden = set()
    for ax in fig.axes:
        for axis, i in ((ax.xaxis, 0), (ax.yaxis, 1)):
            lo, hi = sorted(axis.get_view_interval())
            span = (hi - lo) * 1e-9
            for t in axis.get_ticklabels(which="both"):
                if not lo - span <= t.get_position()[i] <= hi + span:
                    hidden.add(id(t))
    return hidden


def _texts(fig):
    renderer = fig.canvas.get_renderer()
    hidden = _hidden_ticks(fig)
    out = []
    for t in fig.findobj(matplotlib.text.Text):
        if t.get_visible() and t.get_text().strip() and id(t) not in hidden:
            ax = t.axes
            if ax is not None and not ax.get_visible():
                continue
            out.append((t, t.get_window_extent(renderer)))
    return out


def check_figure(fig):
    """No two visible texts overlap (by more than a pixel); every visible 2-D axes has an x and y
    label with a unit in brackets; every colour bar a label with a unit."""
    fig.canvas.draw()
    texts = _texts(fig)
    for (a, ba), (b, bb) in itertools.combinations(texts, 2):
        if ba.width == 0 or bb.width == 0:
            continue
        overlap_x = min(ba.x1, bb.x1) - max(ba.x0, bb.x0)
        overlap_y = min(ba.y1, bb.y1) - max(ba.y0, bb.y0)
        assert not (overlap_x > 1 and overlap_y > 1), f"{a.get_text()!r} overlaps {b.get_text()!r}"
    colorbar_axes = {
        id(o.colorbar.ax) for o in fig.findobj(lambda o: isinstance(getattr(o, "colorbar", None), Colorbar))
    }
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        if ax.get_label() == "<colorbar>" or id(ax) in colorbar_axes:
            assert "[" in ax.get_ylabel() + ax.get_xlabel(), "colour bar without a unit"
            continue
        assert ax.get_title(), "an axes without a title"
        ylabel = ax.get_ylabel()
        assert "[" in ylabel and ylabel.endswith("]"), f"y label {ylabel!r} of {ax.get_title()!r} has no unit"
        shared = ax.get_shared_x_axes().get_siblings(ax)
        xlabel = ax.get_xlabel() or next((s.get_xlabel() for s in shared if s.get_xlabel()), "")
        assert "[" in xlabel, f"x label {xlabel!r} of {ax.get_title()!r} has no unit"
        for axis in (ax.xaxis, ax.yaxis):  # plain numbers: no offset text like 1e-7+3.95e-3
            assert not axis.get_offset_text().get_text(), f"offset on {ax.get_title()!r}"


def test_the_overview(runs):
    check_figure(plotting.base_case_figure(runs[0]))


@pytest.mark.parametrize("name", plotting.KEY_OUTPUTS)
def test_the_psd_figures(runs, name):
    fig = plotting.psd_figure(runs[0], name)
    check_figure(fig)
    mesh = fig.axes[0].collections[0]
    lo, hi = mesh.norm.vmin, mesh.norm.vmax
    assert hi == pytest.approx(runs[0].psd(name).max(), rel=1e-12)
    assert hi / lo == pytest.approx(10.0**plotting.MAP_DECADES, rel=1e-9)
    assert fig.axes[0].get_yscale() == ("log" if name.startswith(("car_body", "bogie")) else "linear")


def test_the_monte_carlo_comparison_shows_the_sampling_band(runs):
    res, mc, _ = runs
    fig = plotting.sd_comparison_figure(res, mc, names=["wheel_rail_force_1", "rail_acceleration"])
    check_figure(fig)
    ax = fig.axes[0]
    band = ax.collections[0].get_paths()[0].vertices[:, 1]
    k = 1 / np.sqrt(2 * mc.n_samples)
    sd = res.sd("wheel_rail_force_1") / 1e3  # drawn in kN
    assert band.max() == pytest.approx(sd.max() * (1 + k), rel=1e-9)
    assert band.min() == pytest.approx(sd.min() * (1 - k), rel=1e-9)
    assert ax.get_ylim()[0] == 0


def test_a_trains_further_car_has_its_own_comfort_and_safety_figure(tmp_path):
    train = pt.Train.of(pt.Vehicle(), 2, 5.0)
    case = reduced_case(n_slabs=36, n_freq=6, f_max=30.0).replace("analysis.observation_points", (150.0,))
    res = pt.pem(case.replace("vehicle", train))
    fig = plotting.comfort_safety_figure(res, car=2)
    check_figure(fig)
    left, middle, right = fig.axes
    assert "car 2" in middle.get_title() and "|wheel–rail force, wheel 5|" in right.get_xlabel()
    # the curves are car 2's floor points, not car 1's
    half = train.cars[1].bogie_centre_distance / 2
    mine = assess.sperling(res, assess.floor_point(half, car=2)).value
    np.testing.assert_allclose(middle.lines[0].get_ydata(), mine, rtol=1e-12)
    assert not np.allclose(mine, assess.sperling(res, assess.floor_point(half)).value, rtol=1e-6)
    for bad in (3, 0, True, 2.0):
        with pytest.raises(ValueError, match=r"car: must be an integer from 1 to 2"):
            plotting.comfort_safety_figure(res, car=bad)
    written = plotting.run_figures(res, tmp_path)
    assert {"comfort_safety.png", "comfort_safety_car2.png"} <= {os.path.basename(p) for p in written}


def test_the_comfort_and_safety_figure(runs):
    res, mc, _ = runs
    fig = plotting.comfort_safety_figure(res, mc)
    check_figure(fig)
    left, middle, right = fig.axes
    assert left.get_ylim()[0] == 0 and len(left.lines) == 6  # Wk and Wb at three floor points
    # Sperling's Wz at the three floor points, the curves those of assess.sperling
    assert middle.get_ylim()[0] == 0 and len(middle.lines) == 3
    np.testing.assert_allclose(
        middle.lines[0].get_ydata(), assess.sperling(res, assess.floor_point(8.75)).value, rtol=1e-12
    )
    assert right.get_yscale() == "log" and right.get_ylim()[1] <= 1.05
    # the PEM curve is the exceedance probability of the plotted levels
    line = right.lines[0]
    levels = line.get_xdata() * 1e3  # drawn in kN
    np.testing.assert_allclose(
        line.get_ydata(), assess.exceedance_probability(res, "wheel_rail_force_1", levels), rtol=1e-12
    )


@pytest.mark.parametrize("key", ["max_psd", "mean_sd"])
def test_the_study_figures(runs, key):
    fig = plotting.study_figure(runs[2], key=key)
    check_figure(fig)
    assert fig.axes[0].get_xlabel() == "CAM Young's modulus [MPa]"


def test_the_sd_axes_start_at_zero_and_say_the_variation(runs):
    fig = plotting.base_case_figure(runs[0])
    ax = next(a for a in fig.axes if a.get_title().startswith("Car body displacement"))
    assert ax.get_ylim()[0] == 0 and ax.get_ylabel() == "SD [mm]"
    assert "range ±" in ax.get_title()


def test_each_sd_title_gives_its_numbers_in_the_unit_of_its_axis(runs):
    fig = plotting.base_case_figure(runs[0])
    panels = [a for a in fig.axes if a.get_ylabel().startswith("SD [")]
    assert len(panels) == len(runs[0].outputs)
    for ax in panels:
        unit = ax.get_ylabel()[len("SD [") : -1]
        said = ax.get_title().split("\n")[1]
        if "zero" not in said:
            assert "window mean " in said and said.split(",")[0].endswith(f" {unit}"), (said, unit)


def test_a_window_mean_below_the_axis_prefix_is_given_in_the_axis_unit():
    # a track output whose window mean (0.8 µm) has a smaller prefix than its peak (2 µm)
    import matplotlib.pyplot as plt

    class Peaked:
        window = slice(None)

        def sd(self, name):
            return np.array([0.2e-6, 0.2e-6, 2.0e-6, 0.8e-6])

        def unit(self, name):
            return "m"

    fig, ax = plt.subplots()
    scale = plotting._sd_axis(ax, [Peaked().sd("x")], "m")
    assert ax.get_ylabel() == "SD [µm]"
    assert plotting._variation(Peaked(), "x", scale) == "window mean 0.8 µm, peak 2 µm"
    plt.close(fig)


def test_the_spectra_example(tmp_path):
    import importlib.util
    import pathlib

    path = pathlib.Path(__file__).resolve().parents[1] / "examples" / "plot_spectra.py"
    spec = importlib.util.spec_from_file_location("plot_spectra", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    import matplotlib.pyplot as plt

    mod.main(str(tmp_path / "s.png"))
    assert (tmp_path / "s.png").stat().st_size > 0
    del plt


def test_scaled_units():
    assert plotting.scaled_unit(9960.0, "N") == (1e3, "kN")
    assert plotting.scaled_unit(0.00395, "m") == (1e-3, "mm")
    assert plotting.scaled_unit(0.118, "m/s²") == (1e-3, "mm/s²")
    assert plotting.scaled_unit(2.0, "rad/s²") == (1.0, "rad/s²")
    assert plotting.scaled_unit(0.0, "m") == (1.0, "m")
