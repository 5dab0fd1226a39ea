"""The weights of the frequency points (``analysis.quadrature``): the paper's spacing rule and the
trapezoid rule that covers exactly the band, in PEM, in Monte Carlo and in the results file."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import pemtrack as pt
from pemtrack import derived
from pemtrack.plan import plan
from pemtrack.testing import assert_within_sampling_error, reduced_case


@pytest.mark.parametrize("n", [3, 4, 17, 200])
def test_the_trapezoid_weights_cover_exactly_the_band(n: int) -> None:
    a = pt.Case.paper().replace("analysis.n_freq", n).analysis
    band = 2 * math.pi * (a.f_max - a.f_min)
    spacing = derived.frequency_weights(a)
    assert spacing.sum() == pytest.approx(band * n / (n - 1), rel=1e-14)  # the paper's rule
    np.testing.assert_allclose(spacing, band / (n - 1), rtol=1e-15)
    case = pt.Case.paper().replace("analysis.n_freq", n).replace("analysis.quadrature", "trapezoid")
    trap = derived.frequency_weights(case.analysis)
    assert trap.sum() == pytest.approx(band, rel=1e-14)
    assert trap[0] == trap[-1] == pytest.approx(band / (n - 1) / 2, rel=1e-15)


def test_the_trapezoid_rule_converges_at_second_order() -> None:
    # a synthetic PSD S(ω) = e^{-ω/ω0} (per rad/s) on the band: its integral in closed form. The
    # spacing rule's error is about (S(a) + S(b)) Δω/2 (first order), the trapezoid's
    # (Δω²/12) |S'(b) − S'(a)| (second order)
    w0 = 2 * math.pi * 5.0
    errors: dict[str, list[float]] = {"spacing": [], "trapezoid": []}
    for n in (25, 49, 97):  # the spacing halves
        for rule in errors:
            case = reduced_case(n_freq=n).replace("analysis.quadrature", rule)
            p = plan(case, ["car_body_acceleration"])
            u = np.sqrt(np.exp(-p.omega / w0))[None, None, :] * np.ones((1, len(p.time), 1))
            res = pt.PemResult(plan=p, data=u.astype(complex))
            lo, hi = p.omega[0], p.omega[-1]
            exact = w0 * (math.exp(-lo / w0) - math.exp(-hi / w0))
            errors[rule].append(abs(float(res.sd("car_body_acceleration")[0]) ** 2 / exact - 1))
    spacing, trap = np.array(errors["spacing"]), np.array(errors["trapezoid"])
    # halving the spacing halves the one error and quarters the other
    np.testing.assert_allclose(spacing[:-1] / spacing[1:], 2.0, rtol=0.1)
    np.testing.assert_allclose(trap[:-1] / trap[1:], 4.0, rtol=0.05)
    assert (trap < spacing / 5).all()  # measured 8x, 16x, 30x smaller


def test_monte_carlo_follows_the_weights() -> None:
    # the car body displacement is where the rule matters: the PSD is largest at f_min
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the band's longest wavelength beyond the spectrum's
        base = reduced_case(n_freq=24)
        outs = ["car_body_displacement", "wheel_rail_force_1"]
        pem = {r: pt.pem(base.replace("analysis.quadrature", r), outputs=outs) for r in ("spacing", "trapezoid")}
        mc = pt.monte_carlo(base.replace("analysis.quadrature", "trapezoid"), 400, seed=3, outputs=outs)
    w = mc.window
    sd_spacing, sd_trap = (float(pem[r].sd("car_body_displacement")[w].mean()) for r in ("spacing", "trapezoid"))
    assert sd_trap < 0.8 * sd_spacing  # the lowest point carries most of the variance
    assert_within_sampling_error(pem["trapezoid"], mc, outs)


def test_the_weights_are_in_the_results_file(tmp_path) -> None:
    pytest.importorskip("netCDF4")
    case = reduced_case(n_freq=6, f_max=20.0).replace("analysis.quadrature", "trapezoid")
    res = pt.pem(case, outputs=["wheel_rail_force_1"])
    pt.save_result(res, tmp_path / "r.nc")
    back = pt.load_result(tmp_path / "r.nc")
    assert back.case.analysis.quadrature == "trapezoid"
    np.testing.assert_allclose(back.sd("wheel_rail_force_1"), res.sd("wheel_rail_force_1"), rtol=0)
    netCDF4 = pytest.importorskip("netCDF4")
    with netCDF4.Dataset(tmp_path / "r.nc") as ds:
        stored = np.asarray(ds["frequency_weight"][:])
    np.testing.assert_allclose(stored, res.plan.weights / (2 * np.pi), rtol=1e-15)
    assert stored.sum() == pytest.approx(case.analysis.f_max - case.analysis.f_min, rel=1e-14)


def test_an_unknown_rule_is_refused() -> None:
    with pytest.raises(ValueError, match=r"analysis\.quadrature"):
        pt.validate(pt.Case.paper().replace("analysis.quadrature", "simpson"))
