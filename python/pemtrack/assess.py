"""Ride comfort and running safety from the evolutionary spectra (docs/assess.md).

Every function takes a :class:`~pemtrack.PemResult` or a :class:`~pemtrack.MonteCarloResult`
and an output name. From PEM the statistics follow from the pseudo responses without samples;
from Monte Carlo the same quantity is estimated from the kept sample histories (``keep=`` in
:func:`pemtrack.monte_carlo`), so that the two are compared with one call each.

Besides the stored outputs (:func:`pemtrack.available_outputs`) every function accepts the
*derived outputs*:

* ``car_body_floor_acceleration@A`` and ``car_body_floor_displacement@A``: the vertical motion
  of the car body floor at the distance ``A`` (m, forward positive) from the car body centre,
  ``z_c + A β_c`` (displacements positive downward, pitch nose-down); ``@8.75`` is above the
  front bogie centre of the paper's car. It needs ``car_body_<q>`` and ``car_body_pitch_<q>``.
* ``car_body_floor_velocity@A``, likewise from ``car_body_velocity`` and
  ``car_body_pitch_velocity``.
* ``<name>_rate``: the time derivative of any output above, in its unit per second. It is exact
  (the Newmark states) wherever the result holds the next derivative: a displacement's rate is
  the stored ``..._velocity``, a velocity's the stored ``..._acceleration``, a track force's the
  stored ``<force>_rate`` (``k Δu̇ + c Δü``); otherwise (accelerations, wheel–rail forces, or
  the derivative not stored) differences on the output grid give it, to the accuracy stated in
  :func:`pseudo`.

Assumptions, stated where they are used: the responses are zero-mean Gaussian (a linear
system under a Gaussian irregularity); crossings of high levels are rare events in time
(Poisson), or clumped as Vanmarcke's envelope model describes.
"""

from __future__ import annotations

import importlib
import math
import re
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .model import cars_of
from .plan import car_suffix
from .results import MonteCarloResult, PemResult

Result = PemResult | MonteCarloResult

__all__ = [
    "UNLOADING_RATIOS",
    "WEIGHTINGS",
    "EN12299_FACTOR",
    "SPERLING_EXPONENT",
    "SPERLING_SCALE",
    "ComfortContribution",
    "ExpectedMaximum",
    "RideIndex",
    "WeightedRMS",
    "correlation",
    "coherence",
    "comfort_safety_rows",
    "crossing_rate",
    "en12299_vertical",
    "exact_rate",
    "exceedance_probability",
    "expected_maximum",
    "floor_point",
    "pseudo",
    "samples",
    "sd",
    "sperling",
    "spectral_moments",
    "unit",
    "weighted_rms",
    "weighting",
    "wheel_unloading",
]

_FLOOR = "car_body_floor_"
_RATE = "_rate"


# --------------------------------------------------------------------------- derived outputs


def _check_result(res: Any, what: str = "result") -> None:
    if not isinstance(res, (PemResult, MonteCarloResult)):
        raise TypeError(f"{what}: must be a PemResult or a MonteCarloResult, got {type(res).__name__}")


def _check_name(name: Any) -> str:
    if not isinstance(name, str) or not name:
        raise TypeError(f"name: must be an output name (str), got {name!r}")
    return name


_FLOOR_QUANTITIES = ("displacement", "velocity", "acceleration")

#: The unit of the rate of an output in a unit (beyond these: ``<unit>/s``).
_RATE_UNITS = {"m": "m/s", "m/s": "m/s²", "rad": "rad/s", "rad/s": "rad/s²", "N": "N/s"}

#: A quantity and the stored output that is its exact time derivative.
_NEXT = {"_displacement": "_velocity", "_velocity": "_acceleration"}


def floor_point(distance: float, quantity: str = "acceleration", car: int = 1) -> str:
    """Name of the car body floor point ``distance`` m forward of the car body centre
    (``quantity``: 'acceleration', 'velocity' or 'displacement') of car ``car`` of a train (1
    from the front), e.g. ``car_body_floor_acceleration@8.75``, ``..._acceleration@8.75@car2``."""
    if quantity not in _FLOOR_QUANTITIES:
        raise ValueError(f"quantity: must be one of {_FLOOR_QUANTITIES}, got {quantity!r}")
    if isinstance(distance, bool) or not isinstance(distance, (int, float)) or not math.isfinite(distance):
        raise ValueError(f"distance: must be a finite number of metres, got {distance!r}")
    if isinstance(car, bool) or not isinstance(car, (int, np.integer)) or car < 1:
        raise ValueError(f"car: must be an integer >= 1 (1: the leading car), got {car!r}")
    return f"{_FLOOR}{quantity}@{float(distance):g}{car_suffix(int(car))}"


def _floor_parts(res: Result, name: str) -> tuple[str, str, float]:
    head, sep, tail = name[len(_FLOOR) :].partition("@")
    if head not in _FLOOR_QUANTITIES or not sep:
        raise KeyError(f"{name!r}: a floor point is 'car_body_floor_<q>@A', q one of {_FLOOR_QUANTITIES}, A in m")
    tail, at, car = tail.partition("@")
    if at and not re.fullmatch(r"car[1-9][0-9]*", car):
        raise KeyError(f"{name!r}: after the distance only a car may follow, '@car<k>', got {'@' + car!r}")
    suffix = at + car if car != "car1" else ""
    try:
        a = float(tail)
    except ValueError:
        raise KeyError(f"{name!r}: the distance after '@' must be a number of metres, got {tail!r}") from None
    if not math.isfinite(a):
        raise KeyError(f"{name!r}: the distance must be a finite number of metres")
    return f"car_body_{head}{suffix}", f"car_body_pitch_{head}{suffix}", a


def _dt_out(res: Result) -> float:
    t = res.time
    if len(t) < 7:
        raise ValueError("a rate needs at least 7 stored output times")
    return float(t[1] - t[0])


def _ddt(x: np.ndarray, dt: float) -> np.ndarray:
    """Time derivative along axis 0: sixth-order central differences inside, fourth and second
    order one and two steps from the ends, second-order one-sided at the ends."""
    d = np.empty_like(x)
    d[3:-3] = (45 * (x[4:-2] - x[2:-4]) - 9 * (x[5:-1] - x[1:-5]) + (x[6:] - x[:-6])) / (60 * dt)
    d[2] = (8 * (x[3] - x[1]) - (x[4] - x[0])) / (12 * dt)
    d[-3] = (8 * (x[-2] - x[-4]) - (x[-1] - x[-5])) / (12 * dt)
    d[1] = (x[2] - x[0]) / (2 * dt)
    d[-2] = (x[-1] - x[-3]) / (2 * dt)
    d[0] = (-3 * x[0] + 4 * x[1] - x[2]) / (2 * dt)
    d[-1] = (3 * x[-1] - 4 * x[-2] + x[-3]) / (2 * dt)
    return d


def _holds(res: Result, name: str, held: set[str]) -> bool:
    """Whether ``name`` is among ``held``, a floor point counting when both of its parts are."""
    if name.startswith(_FLOOR):
        try:
            bounce, pitch, _ = _floor_parts(res, name)
        except KeyError:
            return False
        return bounce in held and pitch in held
    return name in held


def exact_rate(res: Result, name: str) -> str | None:
    """The held output that is exactly the time derivative of ``name`` (from the Newmark
    velocities and accelerations), or None: ``rail_displacement`` → ``rail_velocity``,
    ``car_body_floor_velocity@8.75`` → ``car_body_floor_acceleration@8.75``, a track force →
    its stored ``..._rate``."""
    _check_result(res)
    return _exact_rate(res, _check_name(name), set(res.outputs if isinstance(res, PemResult) else res.kept))


def _exact_rate(res: Result, name: str, held: set[str]) -> str | None:
    """:func:`exact_rate` among the names ``held`` (PEM's outputs, or Monte Carlo's kept or
    computed ones)."""
    if _holds(res, name + _RATE, held):
        return name + _RATE
    for q, dq in _NEXT.items():
        if q in name:
            head, _, tail = name.rpartition(q)
            if _holds(res, head + dq + tail, held):
                return head + dq + tail
    if name.endswith(_RATE) and name not in held:  # a rate of a rate: the rate of the base's exact rate
        inner = _exact_rate(res, name[: -len(_RATE)], held)
        if inner is not None and inner != name:
            return _exact_rate(res, inner, held)
    return None


def pseudo(res: PemResult, name: str) -> np.ndarray:
    """Complex pseudo response of a stored or derived output, shape ``(n_time, n_freq)``.

    A rate is the held exact derivative where there is one (:func:`exact_rate`); otherwise
    ``iω ũ + e^{iωt} D[ũ e^{-iωt}]``: the carrier is differentiated exactly, the envelope (the
    time variation the moving contact brings) by the differences of ``_ddt`` on the output
    grid, relative error about ``(Ω Δt)⁶/140`` for envelope content at the circular frequency
    Ω (second order at the first and last two output times).
    """
    if not isinstance(res, PemResult):
        raise TypeError(f"result: must be a PemResult, got {type(res).__name__}")
    name = _check_name(name)
    if name in res.outputs:
        return res.pseudo(name)
    if name.endswith(_RATE):
        exact = exact_rate(res, name[: -len(_RATE)])
        if exact is not None:
            return pseudo(res, exact)
        base = pseudo(res, name[: -len(_RATE)])
        dt = _dt_out(res)
        e = np.exp(-1j * np.outer(res.time, res.omega))
        out: np.ndarray = 1j * res.omega * base + _ddt(base * e, dt) * np.conj(e)
        return out
    if name.startswith(_FLOOR):
        bounce, pitch, a = _floor_parts(res, name)
        combined: np.ndarray = res.pseudo(bounce) + a * res.pseudo(pitch)
        return combined
    return res.pseudo(name)


def samples(res: MonteCarloResult, name: str) -> np.ndarray:
    """Monte Carlo sample histories of a stored or derived output, shape ``(n_time, n_samples)``;
    a rate is the kept exact derivative where there is one (:func:`exact_rate`), otherwise the
    differences of ``_ddt`` (relative error about ``(ω Δt)⁶/140`` at ω, 0.05 % at 100 Hz with
    the default 1 ms output step)."""
    if not isinstance(res, MonteCarloResult):
        raise TypeError(f"result: must be a MonteCarloResult, got {type(res).__name__}")
    name = _check_name(name)
    if name in res.kept:
        return res.samples(name)
    if name.endswith(_RATE):
        exact = exact_rate(res, name[: -len(_RATE)])
        if exact is not None:
            return samples(res, exact)
        return _ddt(samples(res, name[: -len(_RATE)]), _dt_out(res))
    if name.startswith(_FLOOR):
        bounce, pitch, a = _floor_parts(res, name)
        combined: np.ndarray = res.samples(bounce) + a * res.samples(pitch)
        return combined
    return res.samples(name)


def unit(res: Result, name: str) -> str:
    """SI unit of a stored or derived output."""
    _check_result(res)
    name = _check_name(name)
    if name in res.outputs:
        return res.unit(name)
    if name.endswith(_RATE):
        exact = exact_rate(res, name[: -len(_RATE)])
        if exact is not None:
            return unit(res, exact)
        base = unit(res, name[: -len(_RATE)])
        return _RATE_UNITS.get(base, f"{base}/s")
    if name.startswith(_FLOOR):
        return res.unit(_floor_parts(res, name)[0])
    return res.unit(name)


def _var(res: Result, name: str) -> np.ndarray:
    if isinstance(res, PemResult):
        v: np.ndarray = res.plan.integrate(np.abs(pseudo(res, name)) ** 2)
        return v
    if name.endswith(_RATE) and name not in res.kept:
        # an exact rate the run computed but did not keep: its ensemble SD
        exact = _exact_rate(res, name[: -len(_RATE)], set(res.outputs))
        if exact in res.outputs and exact not in res.kept:
            name = exact
    if name in res.outputs and name not in res.kept:
        return res.sd(name) ** 2
    s = samples(res, name)
    out: np.ndarray = np.mean(s * s, axis=1)
    return out


def sd(res: Result, name: str) -> np.ndarray:
    """Standard deviation σ(t) of a stored or derived output, shape ``(n_time,)``: from PEM
    ``sqrt(Σ_k |ũ_k|² w_k)``, from Monte Carlo the ensemble SD about the zero mean."""
    _check_result(res)
    out: np.ndarray = np.sqrt(_var(res, _check_name(name)))
    return out


def _cov(res: Result, a: str, b: str) -> np.ndarray:
    if isinstance(res, PemResult):
        c: np.ndarray = res.plan.integrate(np.real(np.conj(pseudo(res, a)) * pseudo(res, b)))
        return c
    out: np.ndarray = np.mean(samples(res, a) * samples(res, b), axis=1)
    return out


def correlation(res: Result, a: str, b: str) -> np.ndarray:
    """Correlation coefficient ``ρ_ab(t) = E[a b] / (σ_a σ_b)`` of two outputs at the same
    instant, shape ``(n_time,)``. With ``b = a + '_rate'`` it is the ρ of Rice's formula."""
    _check_result(res)
    c = _cov(res, _check_name(a), _check_name(b))
    with np.errstate(invalid="ignore", divide="ignore"):
        out: np.ndarray = c / np.sqrt(_var(res, a) * _var(res, b))
    return out


def spectral_moments(res: Result, name: str) -> dict[str, np.ndarray]:
    """Spectral moments of the one-sided evolutionary PSD over time, ``λ_i(t) = Σ_k ω_k^i
    S(ω_k, t) w_k`` (ω in rad/s, ``w_k`` the quadrature weights) for i = 0, 1, 2, and
    Vanmarcke's bandwidth ``q = sqrt(1 − λ1²/(λ0 λ2))`` (0 for a single frequency, 1 in the
    broad-band limit).

    From Monte Carlo, the ensemble moments that equal them for a process whose spectrum varies
    slowly in time: ``λ0 = E[y²]``, ``λ1 = E[y ĥ̇]``, ``λ2 = E[ẏ²]``, ``ĥ`` the Hilbert transform of
    each sample along the whole run (``y = A cos(ωt + φ)`` has ``ĥ = A sin(ωt + φ)``, so
    ``E[y ĥ̇] = ω A²/2``). The Hilbert transform treats the record as periodic and needs it to span
    many periods of the response: ``λ1`` of a response slower than the run (the car body on a
    short track) is not meaningful, nor are values near the ends of the run; where the
    moving contact modulates the response, ``E[ẏ²]`` also holds the envelope's rate (as
    ``sd(res, name + '_rate')²`` from PEM does), which ``Σ_k ω_k² S w_k`` leaves out.
    """
    _check_result(res)
    name = _check_name(name)
    if isinstance(res, MonteCarloResult):
        y = samples(res, name)
        signal = _signal()
        h = np.imag(signal.hilbert(y, axis=0))
        lam0 = np.mean(y * y, axis=1)
        lam1 = np.mean(y * _ddt(h, _dt_out(res)), axis=1)
        yd = samples(res, name + _RATE)
        lam2 = np.mean(yd * yd, axis=1)
    else:
        s = np.abs(pseudo(res, name)) ** 2 * res.plan.weights
        w = res.omega
        lam0, lam1, lam2 = s.sum(axis=1), s @ w, s @ (w * w)
    with np.errstate(invalid="ignore", divide="ignore"):
        q = np.sqrt(np.clip(1 - lam1**2 / (lam0 * lam2), 0.0, 1.0))
    return {"lambda0": lam0, "lambda1": lam1, "lambda2": lam2, "q": q}


def _window_transform(res: Result, x: np.ndarray) -> np.ndarray:
    """``Y(ω_k) = Σ_t h(t) x(t) e^{-iω_k t} Δt`` over the observation window, ``h`` a Hann taper,
    at the plan's frequencies: shape ``(n_freq, *x.shape[1:])``."""
    w = np.flatnonzero(res.window)
    t = res.time[w]
    h = np.hanning(len(w) + 2)[1:-1]  # no zero weights at the window's first and last points
    kernel = np.exp(-1j * np.outer(res.plan.omega, t)) * (h * _dt_out(res))
    out: np.ndarray = kernel @ x[w]
    return out


def coherence(res: Result, a: str, b: str, window: bool = True, method: str | None = None) -> np.ndarray:
    """Coherence ``γ²_ab(ω) = |S_ab|² / (S_aa S_bb)`` of two outputs at the plan's frequencies.

    ``method='evolutionary'`` (PEM's default) uses the evolutionary spectra. Pointwise in time
    (``window=False``, shape ``(n_time, n_freq)``) the coherence is 1 wherever it is defined: one
    irregularity drives every response, so PEM's pseudo responses are fully coherent. With
    ``window=True`` (shape ``(n_freq,)``) the spectra are first averaged over the observation
    window, and γ² < 1 measures how the non-stationarity (the moving contact) decorrelates the two
    outputs.

    ``method='fourier'`` (the only one for Monte Carlo, and available for PEM) uses the spectra
    of the window's Hann-tapered Fourier transforms ``Y(ω) = Σ_t h(t) y(t) e^{-iωt} Δt``,
    ``S_ab = E[conj(Y_a) Y_b]``. Monte Carlo averages over the samples. PEM gives the expectation
    exactly: ``S_ab = ½ Σ_j w_j (conj(A_aj) A_bj + conj(B_aj) B_bj)``, with ``A_aj`` the transform
    of the pseudo response ``ũ_aj(t)`` and ``B_aj`` that of its conjugate. The resolution is that
    of the window, about ``2/T`` Hz for a window of ``T`` s. Monte Carlo's estimate is biased up
    by about ``(1 − γ²)²/N`` and has a standard error of about ``√2 γ (1 − γ²)/√N`` (N samples).
    """
    _check_result(res)
    a, b = _check_name(a), _check_name(b)
    if method is None:
        method = "evolutionary" if isinstance(res, PemResult) else "fourier"
    if method not in ("evolutionary", "fourier"):
        raise ValueError(f"method: must be 'evolutionary' or 'fourier', got {method!r}")
    if method == "fourier":
        if not window:
            raise ValueError("window: the 'fourier' coherence is over the observation window, window=True")
        if isinstance(res, PemResult):
            ua, ub = pseudo(res, a), pseudo(res, b)
            ta, tb = _window_transform(res, ua), _window_transform(res, ub)
            ca, cb = _window_transform(res, np.conj(ua)), _window_transform(res, np.conj(ub))

            def cross(x: np.ndarray, y: np.ndarray, xc: np.ndarray, yc: np.ndarray) -> np.ndarray:
                out: np.ndarray = res.plan.integrate(np.conj(x) * y + np.conj(xc) * yc) / 2
                return out

            sab, saa, sbb = cross(ta, tb, ca, cb), cross(ta, ta, ca, ca).real, cross(tb, tb, cb, cb).real
        else:
            ya, yb = _window_transform(res, samples(res, a)), _window_transform(res, samples(res, b))
            sab = (np.conj(ya) * yb).mean(axis=1)
            saa, sbb = (np.abs(ya) ** 2).mean(axis=1), (np.abs(yb) ** 2).mean(axis=1)
    else:
        if not isinstance(res, PemResult):
            raise ValueError(
                "method: the 'evolutionary' coherence needs PEM's evolutionary spectra; from Monte Carlo use "
                "method='fourier'"
            )
        ua, ub = pseudo(res, a), pseudo(res, b)
        sab, saa, sbb = np.conj(ua) * ub, np.abs(ua) ** 2, np.abs(ub) ** 2
        if window:
            w = res.window
            sab, saa, sbb = sab[w].mean(axis=0), saa[w].mean(axis=0), sbb[w].mean(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        gamma: np.ndarray = np.abs(sab) ** 2 / (saa * sbb)
    return gamma


# --------------------------------------------------------------------------- comfort


@dataclass(frozen=True)
class _Weighting:
    """Parameters of a frequency weighting as ISO 2631-1:1997 Annex A / ISO 8041 define it:
    band limiting (high pass f1, low pass f2, both Butterworth Q = 1/√2), acceleration–velocity
    transition (f3, f4, Q4), upward step (f5, Q5, f6, Q6), gain K."""

    f1: float
    f2: float
    f3: float
    f4: float
    q4: float
    f5: float
    q5: float
    f6: float
    q6: float
    k: float
    source: str

    def zpk(self) -> tuple[np.ndarray, np.ndarray, float]:
        w = {k: 2 * math.pi * getattr(self, k) for k in ("f1", "f2", "f3", "f4", "f5", "f6")}
        q1 = 1 / math.sqrt(2)
        # H_h = s²/(s² + ω1 s/Q1 + ω1²); H_l = ω2²/(s² + ω2 s/Q1 + ω2²);
        # H_t = (ω4²/ω3)(s + ω3)/(s² + ω4 s/Q4 + ω4²); H_s = (s² + ω5 s/Q5 + ω5²)/(s² + ω6 s/Q6 + ω6²)
        zeros = np.concatenate([[0.0, 0.0, -w["f3"]], np.roots([1, w["f5"] / self.q5, w["f5"] ** 2])])
        poles = np.concatenate(
            [
                np.roots([1, w["f1"] / q1, w["f1"] ** 2]),
                np.roots([1, w["f2"] / q1, w["f2"] ** 2]),
                np.roots([1, w["f4"] / self.q4, w["f4"] ** 2]),
                np.roots([1, w["f6"] / self.q6, w["f6"] ** 2]),
            ]
        )
        gain = self.k * w["f2"] ** 2 * w["f4"] ** 2 / w["f3"]
        return zeros.astype(complex), poles.astype(complex), float(gain)


@dataclass(frozen=True)
class _RationalWeighting:
    """A weighting given as a rational function of ``p = s/(2π)`` (so that ``p = jf``, f in
    Hz): ``W = Σ n_i p^i / Σ d_i p^i``, coefficients in ascending powers."""

    numerator: tuple[float, ...]
    denominator: tuple[float, ...]
    source: str

    def zpk(self) -> tuple[np.ndarray, np.ndarray, float]:
        scale = 2 * math.pi
        # descending powers of s, the leading zeros of the numerator dropped
        num = [c / scale**i for i, c in enumerate(self.numerator)][::-1]
        den = [c / scale**i for i, c in enumerate(self.denominator)][::-1]
        while num and num[0] == 0:
            num.pop(0)
        zeros, poles = np.roots(num), np.roots(den)
        gain = num[0] / den[0]
        return zeros.astype(complex), poles.astype(complex), float(gain)


#: The weightings. ISO ones with the parameters of ISO 8041 (human vibration instrumentation),
#: table of the parameters of the frequency weightings, which restates ISO 2631-1:1997 Table A.1
#: (Wk) and ISO 2631-4:2001 Table A.1 (Wb), Q1 = Q2 = 1/√2 exactly. ``Wb_en12299``: EN 12299's
#: own Wb parameters (those of BS 6841:1987's Wb; docs/assess.md says how they were checked).
#: ``Bs``: Sperling's vertical weighting, the filter that turns a weighted RMS into the ride index
#: ``Wz`` (Förstberg 2000; see :func:`sperling`).
WEIGHTINGS: dict[str, _Weighting | _RationalWeighting] = {
    "Wk": _Weighting(0.4, 100.0, 12.5, 12.5, 0.63, 2.37, 0.91, 3.35, 0.91, 1.0, "ISO 2631-1:1997, vertical, seated"),
    "Wb": _Weighting(0.4, 100.0, 16.0, 16.0, 0.55, 2.5, 0.9, 4.0, 0.95, 1.024, "ISO 2631-4:2001, vertical"),
    # EN 12299 writes the step as K (s²/ω5² + s/(Q5 ω5) + 1)/(s²/ω6² + s/(Q6 ω6) + 1), K = 0.4:
    # the same filter as the form above with k = 0.4 (f6/f5)² = 1.024
    "Wb_en12299": _Weighting(0.4, 100.0, 16.0, 16.0, 0.63, 2.5, 0.8, 4.0, 0.8, 1.024, "EN 12299:2009, vertical"),
    # B_s(f) = 0.588 sqrt[(1.911 f² + (0.25 f²)²) / ((1 − 0.277 f²)² + (1.563 f − 0.0368 f³)²)]
    "Bs": _RationalWeighting(
        (0.0, 0.588 * math.sqrt(1.911), 0.588 * 0.25),
        (1.0, 1.563, 0.277, 0.0368),
        "Sperling's vertical weighting B_s (Förstberg 2000)",
    ),
}


def _weighting_params(name: str) -> _Weighting | _RationalWeighting:
    if not isinstance(name, str) or name not in WEIGHTINGS:
        raise ValueError(f"weighting: must be one of {sorted(WEIGHTINGS)}, got {name!r}")
    return WEIGHTINGS[name]


def _analog_zpk(name: str) -> tuple[np.ndarray, np.ndarray, float]:
    """Zeros, poles (rad/s) and gain of the weighting's analog transfer function ``W(s)``."""
    return _weighting_params(name).zpk()


def weighting(name: str, frequency: np.ndarray | float) -> np.ndarray:
    """Modulus ``|W(f)|`` of the weighting ``name`` (one of :data:`WEIGHTINGS`) at ``frequency``
    (Hz, > 0), from the analog definition (ISO 2631-1:1997 Annex A; parameters as in ISO 8041;
    ``Bs`` as in :func:`sperling`)."""
    f = np.asarray(frequency, dtype=float)
    if not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise ValueError("frequency: must be finite and > 0 Hz")
    z, p, k = _analog_zpk(name)
    s = 2j * math.pi * f
    h = k * np.prod(s[..., None] - z, axis=-1) / np.prod(s[..., None] - p, axis=-1)
    out: np.ndarray = np.abs(h)
    return out


def _signal() -> Any:
    try:
        return importlib.import_module("scipy.signal")
    except ImportError as e:  # pragma: no cover - scipy is in the test extra
        raise ImportError("the time-domain weighting filter needs scipy: pip install scipy") from e


def _digital_sos(name: str, dt: float) -> np.ndarray:
    signal = _signal()
    z, p, k = _analog_zpk(name)
    zd, pd, kd = signal.bilinear_zpk(z, p, k, 1.0 / dt)
    sos: np.ndarray = signal.zpk2sos(zd, pd, kd)
    return sos


def _filter(name: str, x: np.ndarray, dt: float) -> np.ndarray:
    """The weighting as a causal digital filter along axis 0 from rest (bilinear transform of
    the analog ``W(s)``; frequency warping ``f → (1/πΔt) tan(πfΔt)``: 0.8 % at 50 Hz, 3.3 % at
    100 Hz with a 1 ms step)."""
    signal = _signal()
    sos = _digital_sos(name, dt)
    if np.iscomplexobj(x):
        out: np.ndarray = signal.sosfilt(sos, x.real, axis=0) + 1j * signal.sosfilt(sos, x.imag, axis=0)
        return out
    real: np.ndarray = signal.sosfilt(sos, x, axis=0)
    return real


@dataclass(frozen=True)
class WeightedRMS:
    """A frequency-weighted RMS acceleration: ``value`` (m/s², shape ``(n_time,)``) along the run,
    ``window`` its RMS over the observation window, ``sampling_error`` the standard error of a
    Monte Carlo window value (0 for PEM)."""

    weighting: str
    value: np.ndarray
    window: float
    sampling_error: float = 0.0


def _weighted_square(res: Result, name: str, weighting: str, method: str | None) -> np.ndarray:
    """The weighted acceleration squared: from PEM its mean square ``a_w²(t)``, shape
    ``(n_time,)``; from Monte Carlo each filtered sample squared, ``(n_time, n_samples)``."""
    _check_result(res)
    name = _check_name(name)
    _weighting_params(weighting)
    if unit(res, name) != "m/s²":
        raise ValueError(f"name: a weighted RMS needs an acceleration in m/s², {name!r} is in {unit(res, name)}")
    if method is None:
        method = "frequency" if isinstance(res, PemResult) else "time"
    if method not in ("frequency", "time"):
        raise ValueError(f"method: must be 'frequency' or 'time', got {method!r}")
    if isinstance(res, PemResult):
        u = pseudo(res, name)
        if method == "frequency":
            v: np.ndarray = res.plan.integrate(np.abs(u) ** 2 * weighting_sq(weighting, res.frequency))
        else:
            v = res.plan.integrate(np.abs(_filter(weighting, u, _dt_out(res))) ** 2)
        return v
    if method != "time":
        raise ValueError("method: a Monte Carlo result is weighted in the time domain, method='time'")
    y = _filter(weighting, samples(res, name), _dt_out(res))
    out: np.ndarray = y * y
    return out


def weighted_rms(res: Result, name: str, weighting: str = "Wk", method: str | None = None) -> WeightedRMS:
    """Frequency-weighted RMS ``a_w(t)`` of an acceleration output (m/s²), ISO 2631-1 'Wk',
    ISO 2631-4 'Wb', EN 12299's 'Wb_en12299' or Sperling's 'Bs' (:data:`WEIGHTINGS`).

    From PEM with ``method='frequency'`` (the default): ``a_w²(t) = Σ_k |W(f_k)|² S(ω_k, t) w_k``
    with the analog ``|W|`` — the weighting filter in its steady state, as for a stationary
    record. With ``method='time'`` (and always from Monte Carlo) the weighting is the causal
    digital filter started from rest, applied along time to each pseudo response (to each
    sample), so that PEM and Monte Carlo apply the same linear operator; its start-up transient
    lasts a few times ``1/(2π·0.4 Hz)``.

    The window value is ``sqrt(mean of a_w² over the observation window)``.
    """
    sq = _weighted_square(res, name, weighting, method)
    w = res.window
    if sq.ndim == 1:
        return WeightedRMS(weighting, np.sqrt(sq), float(np.sqrt(sq[w].mean())))
    per_sample = sq[w].mean(axis=0)
    win = float(np.sqrt(per_sample.mean()))
    err = float(per_sample.std(ddof=1) / np.sqrt(len(per_sample)) / (2 * win)) if len(per_sample) > 1 else math.nan
    return WeightedRMS(weighting, np.sqrt(sq.mean(axis=1)), win, err)


#: Sperling's ride index from the ``Bs``-weighted RMS ``a_B`` (m/s²): ``Wz = (2·10⁴ a_B²)^0.15``,
#: i.e. ``4.42 a_B^0.3`` — the factor 2 turns the mean square into the squared amplitude of
#: Sperling's harmonic formula, 10⁴ turns m/s² into cm/s².
SPERLING_EXPONENT = 0.15
SPERLING_SCALE = 2e4


@dataclass(frozen=True)
class RideIndex:
    """Sperling's ride index ``Wz``: ``value`` along the run (shape ``(n_time,)``), ``window``
    from the window's ``a_B``, ``sampling_error`` its Monte Carlo standard error (0 for PEM)."""

    value: np.ndarray
    window: float
    sampling_error: float = 0.0


def sperling(res: Result, name: str, method: str | None = None) -> RideIndex:
    """Sperling's ride index ``Wz`` (vertical) of an acceleration output, usually a car body
    floor point (:func:`floor_point`).

    Form: Sperling's index of a harmonic of amplitude ``A`` (cm/s²) at ``f`` (Hz) is
    ``Wz = 0.896 (A³ F(f) / f)^0.1`` with the frequency correction ``F`` (Sperling & Betzhold
    1956; Garg & Dukkipati 1984); for a random response it is computed, as Förstberg (2000)
    gives it, from the RMS ``a_B`` of the acceleration weighted by
    ``B_s(f) = 0.588 sqrt[(1.911 f² + (0.25 f²)²) / ((1 − 0.277 f²)² + (1.563 f − 0.0368 f³)²)]``:
    ``Wz = (2·10⁴ a_B²)^0.15 = 4.42 a_B^0.3`` (a_B in m/s²). For one harmonic the two agree
    within 5.2 % over 0.5–20 Hz (the fit of ``B_s`` to ``(F/f)^(1/3)``; tests/test_assess.py).

    Sperling's scale: 1 very good, 2 good, 3 satisfactory, 4 acceptable for running, 4.5 not
    acceptable for running, 5 dangerous. ``method`` as in :func:`weighted_rms`.
    """
    a = weighted_rms(res, name, "Bs", method)
    index = (SPERLING_SCALE * a.value**2) ** SPERLING_EXPONENT
    window = (SPERLING_SCALE * a.window**2) ** SPERLING_EXPONENT
    # Wz ∝ a_B^0.3: a relative error e of a_B is 0.3 e of Wz
    err = 2 * SPERLING_EXPONENT * window * a.sampling_error / a.window if a.window > 0 else 0.0
    return RideIndex(index, float(window), float(err))


#: EN 12299's factor of the mean comfort index ``N_MV = 6 sqrt(a_XP95² + a_YP95² + a_ZP95²)``.
EN12299_FACTOR = 6.0


@dataclass(frozen=True)
class ComfortContribution:
    """EN 12299's vertical contribution to the mean comfort index, ``value = 6 a_ZP95`` (the
    index is dimensionless; ``a_zp95`` in m/s²), from ``intervals`` intervals of ``interval`` s
    (the interval asked for, rounded to the output step; ``short``: the window is shorter than
    one interval, which is then the window, ``interval`` its length)."""

    value: float
    a_zp95: float
    interval: float
    intervals: int
    short: bool


def en12299_vertical(res: Result, name: str, interval: float = 5.0) -> ComfortContribution:
    """The vertical contribution ``6 a_ZP95`` to EN 12299's mean comfort index (standard method)
    ``N_MV = 6 sqrt(a_XP95^Wd² + a_YP95^Wd² + a_ZP95^Wb²)``, ``a_ZP95`` the 95th percentile of
    the RMS values of the Wb-weighted (``Wb_en12299``) vertical floor acceleration over
    consecutive ``interval``-second intervals (5 s in the standard, over a 5-minute record).

    Only the vertical part: the longitudinal and lateral accelerations (Wd-weighted) need a model
    with lateral and longitudinal motion, which this package does not have, so ``N_MV`` itself is
    not computed. The intervals tile the observation window from its start; a window shorter than
    one interval is taken as one (``short=True``), so the value is then the window's Wb RMS times
    6, and a run long enough for 60 intervals is what the standard means. From PEM an interval's
    RMS is ``sqrt`` of the expected mean square over it: the scatter of single rides' interval
    values about it, which the 95th percentile also reflects, is not in it (for a stationary ride
    the PEM value is ``6 a_w``). From Monte Carlo every sample's intervals enter the percentile.
    """
    if isinstance(interval, bool) or not isinstance(interval, (int, float)) or not 0 < interval < math.inf:
        raise ValueError(f"interval: must be a finite number of seconds > 0, got {interval!r}")
    sq = _weighted_square(res, name, "Wb_en12299", None)
    w = np.flatnonzero(res.window)
    n_per = max(1, int(round(float(interval) / _dt_out(res))))
    short = len(w) < n_per
    n_int = 1 if short else len(w) // n_per
    n_per = len(w) if short else n_per
    blocks = sq[w[: n_int * n_per]].reshape(n_int, n_per, *sq.shape[1:]).mean(axis=1)
    a95 = float(np.percentile(np.sqrt(blocks), 95))
    return ComfortContribution(EN12299_FACTOR * a95, a95, n_per * _dt_out(res), n_int, bool(short))


def weighting_sq(name: str, frequency: np.ndarray) -> np.ndarray:
    """``|W(f)|²`` (see :func:`weighting`)."""
    out: np.ndarray = weighting(name, frequency) ** 2
    return out


# --------------------------------------------------------------------------- extremes


_NR_ERFC = (
    -1.26551223,
    1.00002368,
    0.37409196,
    0.09678418,
    -0.18628806,
    0.27886807,
    -1.13520398,
    1.48851587,
    -0.82215223,
    0.17087277,
)


def _erfc(x: np.ndarray) -> np.ndarray:
    """Complementary error function, fractional error below 1.2e-7 (Chebyshev fit of Press et
    al., Numerical Recipes, erfcc); numpy has none and scipy is optional."""
    z = np.abs(x)
    t = 1.0 / (1.0 + 0.5 * z)
    poly = np.zeros_like(t)
    for c in reversed(_NR_ERFC[1:]):
        poly = c + t * poly
    r: np.ndarray = t * np.exp(-z * z + _NR_ERFC[0] + t * poly)
    out: np.ndarray = np.where(x >= 0, r, 2.0 - r)
    return out


def _ncdf(x: np.ndarray) -> np.ndarray:
    return 0.5 * _erfc(-x / math.sqrt(2))


def _npdf(x: np.ndarray) -> np.ndarray:
    out: np.ndarray = np.exp(-0.5 * x * x) / math.sqrt(2 * math.pi)
    return out


def _check_level(level: Any, name: str = "level") -> np.ndarray:
    b = np.asarray(level, dtype=float)
    if b.ndim > 1 or b.size == 0 or not np.all(np.isfinite(b)) or np.any(b <= 0):
        raise ValueError(f"{name}: must be a finite number > 0 (or a 1-D array of them), got {level!r}")
    return b


@dataclass(frozen=True)
class _Moments:
    sigma: np.ndarray
    sigma_dot: np.ndarray
    rho: np.ndarray
    q: np.ndarray


def _moments(res: PemResult, name: str) -> _Moments:
    u = pseudo(res, name)
    ud = pseudo(res, name + _RATE)
    var = res.plan.integrate(np.abs(u) ** 2)
    vard = res.plan.integrate(np.abs(ud) ** 2)
    cov = res.plan.integrate(np.real(np.conj(u) * ud))
    with np.errstate(invalid="ignore", divide="ignore"):
        rho = np.clip(cov / np.sqrt(var * vard), -1 + 1e-12, 1 - 1e-12)
    q = spectral_moments(res, name)["q"]
    return _Moments(np.sqrt(var), np.sqrt(vard), rho, q)


def _rice_up(m: _Moments, b: np.ndarray) -> np.ndarray:
    """Rice's up-crossing rate of the level(s) b (last axis: time) of a non-stationary Gaussian
    process with σ_y, σ_ẏ and their correlation ρ: ``ν⁺ = φ(b/σ)/σ · (s φ(μ/s) + μ Φ(μ/s))``
    with the conditional mean ``μ = ρ σ_ẏ b/σ`` and SD ``s = σ_ẏ sqrt(1 − ρ²)`` of ẏ given y = b."""
    bb = b[..., None]
    s = m.sigma_dot * np.sqrt(1 - m.rho**2)
    mu = m.rho * m.sigma_dot * bb / m.sigma
    eta = mu / s
    out: np.ndarray = _npdf(bb / m.sigma) / m.sigma * (s * _npdf(eta) + mu * _ncdf(eta))
    return out


def crossing_rate(res: Result, name: str, level: float) -> np.ndarray:
    """Rate of up-crossings of ``level`` (unit of the output) at each output time, 1/s, shape
    ``(n_time,)``.

    PEM: Rice's formula for a non-stationary zero-mean Gaussian process (Rice 1944; e.g. Lutes &
    Sarkani 2004, ch. 7), with σ_y, σ_ẏ and ρ = E[yẏ]/(σ_y σ_ẏ) from the pseudo responses of the
    output and of its rate. Monte Carlo: the share of samples crossing upward between two output
    times, per second, each interval read as the cubic Hermite interpolant of the sample and its
    rate, so that brief excursions above a high level between two output times count.
    """
    _check_result(res)
    name = _check_name(name)
    b = _check_level(level)
    if b.ndim != 0:
        raise ValueError(f"level: must be one number, got {level!r}")
    if isinstance(res, PemResult):
        out: np.ndarray = _rice_up(_moments(res, name), b)
        return out
    y = samples(res, name)
    dt = _dt_out(res)
    top = _interval_max(y, _ddt(y, dt), dt)
    ups = ((y[:-1] < b) & ((y[1:] >= b) | (top > b))).mean(axis=1) / dt
    r = np.empty(len(y))
    r[0], r[-1] = ups[0], ups[-1]
    r[1:-1] = 0.5 * (ups[:-1] + ups[1:])
    return r


def _interval_max(y: np.ndarray, yd: np.ndarray, dt: float) -> np.ndarray:
    """Largest value on each output interval (axis 0) of the cubic Hermite interpolant of the
    samples y and their rates yd, shape ``(n_time − 1, ...)``: the extremum inside an interval
    where the cubic's derivative vanishes, else the larger end value."""
    y0, y1, m0, m1 = y[:-1], y[1:], dt * yd[:-1], dt * yd[1:]
    a = 6 * (y0 - y1) + 3 * (m0 + m1)
    b = -6 * (y0 - y1) - 4 * m0 - 2 * m1
    c = m0
    top = np.maximum(y0, y1)
    with np.errstate(invalid="ignore", divide="ignore"):
        disc = np.sqrt(np.maximum(b * b - 4 * a * c, 0.0))
        roots = [
            np.where(np.abs(a) > 1e-300, (-b + disc) / (2 * a), -c / b),
            np.where(np.abs(a) > 1e-300, (-b - disc) / (2 * a), -c / b),
        ]
    for s in roots:
        s = np.where(np.isfinite(s), np.clip(s, 0.0, 1.0), 0.0)
        h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
        h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
        top = np.maximum(top, h00 * y0 + h10 * m0 + h01 * y1 + h11 * m1)
    out: np.ndarray = top
    return out


def _window_peaks(res: MonteCarloResult, name: str, two_sided: bool, sign: float = 1.0) -> np.ndarray:
    """Each sample's largest value (|value| if ``two_sided``) over the observation window, read
    from the cubic Hermite interpolant between output times."""
    y = sign * samples(res, name)
    dt = _dt_out(res)
    yd = _ddt(y, dt)
    w = res.window
    inside = w[:-1] & w[1:]
    peak = _interval_max(y, yd, dt)[inside].max(axis=0)
    if two_sided:
        peak = np.maximum(peak, _interval_max(-y, -yd, dt)[inside].max(axis=0))
    out: np.ndarray = peak
    return out


_METHODS = ("vanmarcke", "poisson")


def _trapz(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    out: np.ndarray = ((y[..., 1:] + y[..., :-1]) * (0.5 * np.diff(x))).sum(axis=-1)
    return out


def _window_integral(res: Result, f: np.ndarray) -> np.ndarray:
    """∫ f dt over the observation window (trapezoid on the output grid), over the last axis."""
    w = res.window
    out: np.ndarray = _trapz(f[..., w], res.time[w])
    return out


def _pem_exceedance(res: PemResult, name: str, b: np.ndarray, two_sided: bool, method: str) -> np.ndarray:
    m = _moments(res, name)
    nu = _rice_up(m, b) * (2.0 if two_sided else 1.0)
    r = b[..., None] / m.sigma
    first = np.argmax(res.window)
    if method == "poisson":
        hazard = nu
        start_out = (2.0 if two_sided else 1.0) * _ncdf(-r[..., first])
    else:
        c = math.sqrt(math.pi / 2) if two_sided else math.sqrt(2 * math.pi)
        qe = m.q**1.2
        hazard = nu * -np.expm1(-c * qe * r) / -np.expm1(-0.5 * r * r)
        start_out = np.exp(-0.5 * r[..., first] ** 2)
    p: np.ndarray = np.clip(1 - (1 - start_out) * np.exp(-_window_integral(res, hazard)), 0.0, 1.0)
    return p


def exceedance_probability(
    res: Result, name: str, level: Any, two_sided: bool = True, method: str = "vanmarcke"
) -> np.ndarray:
    """Probability that the output exceeds ``level`` (``|y| > level`` if ``two_sided``, else ``y > level``)
    at least once in the observation window; ``level`` a number or a 1-D array (same shape back).

    PEM, ``method='vanmarcke'`` (the default, the more accurate against Monte Carlo on the
    narrow-band wheel–rail forces): Vanmarcke's (1975) approximation, applied at each instant
    with the evolutionary moments: the hazard is Rice's rate ν_b(t) times
    ``(1 − exp(−c q^1.2 r)) / (1 − exp(−r²/2))``, r = b/σ(t), q the bandwidth of
    :func:`spectral_moments`, c = sqrt(π/2) for the double barrier and sqrt(2π) for the single
    one; the window starts with the envelope below the level, probability ``1 − exp(−r0²/2)``.
    It accounts for the clumping of crossings of a narrow-band process. ``method='poisson'``:
    independent crossings, ``P = 1 − (1 − P0) exp(−∫ν_b dt)``, which overestimates P for a
    narrow-band response. Both assume a zero-mean Gaussian response.

    Monte Carlo: the share of samples whose window maximum (read from the cubic Hermite
    interpolant of the sample and its rate between output times) exceeds the level (binomial
    standard error ``sqrt(P(1 − P)/N)``).
    """
    _check_result(res)
    name = _check_name(name)
    b = _check_level(level)
    if method not in _METHODS:
        raise ValueError(f"method: must be one of {_METHODS}, got {method!r}")
    if isinstance(res, PemResult):
        return _pem_exceedance(res, name, b, two_sided, method)
    peak = _window_peaks(res, name, two_sided)
    out: np.ndarray = (peak[None, :] > np.atleast_1d(b)[:, None]).mean(axis=1)
    return out.reshape(b.shape)


@dataclass(frozen=True)
class ExpectedMaximum:
    """The largest ``|y|`` in the observation window: its expected value, fractiles
    ``{p: level}`` and (Monte Carlo) the standard error of the mean; unit of the output."""

    expected: float
    fractiles: dict[float, float]
    sampling_error: float = 0.0


def expected_maximum(
    res: Result, name: str, fractiles: Sequence[float] = (0.5, 0.95, 0.99), method: str = "vanmarcke"
) -> ExpectedMaximum:
    """Expected largest ``|y|`` over the observation window and its fractiles.

    PEM: from the distribution ``F(b) = 1 − P(|y| > b once)`` of :func:`exceedance_probability`
    (``method``) on 600 levels up to 10 max σ: ``E[max] = ∫₀^∞ (1 − F) db``, fractiles by
    interpolation of F. Monte Carlo: the mean and the empirical fractiles of the samples' window
    maxima.
    """
    _check_result(res)
    name = _check_name(name)
    ps = [float(p) for p in fractiles]
    if any(not 0 < p < 1 for p in ps):
        raise ValueError(f"fractiles: must be probabilities in (0, 1), got {list(fractiles)!r}")
    if isinstance(res, PemResult):
        smax = float(sd(res, name)[res.window].max())
        if not smax > 0:
            raise ValueError(f"name: {name!r} is zero over the window")
        levels = np.linspace(smax * 1e-3, 10 * smax, 600)
        pex = _pem_exceedance(res, name, levels, True, method)
        pex = np.minimum.accumulate(pex)  # a distribution: non-increasing in the level
        expected = float(levels[0] + _trapz(pex, levels))
        cdf = 1 - pex
        fr = {p: float(np.interp(p, cdf, levels)) for p in ps}
        return ExpectedMaximum(expected, fr)
    peak = _window_peaks(res, name, True)
    err = float(peak.std(ddof=1) / math.sqrt(len(peak))) if len(peak) > 1 else math.nan
    return ExpectedMaximum(float(peak.mean()), {p: float(np.quantile(peak, p)) for p in ps}, err)


def wheel_unloading(res: Result, wheel: int, ratio: float, method: str = "vanmarcke") -> float:
    """Probability that the dynamic wheel load reduction of ``wheel`` (1..4, a train's wheels
    numbered from the front: 1..4N) exceeds ``ratio`` times its static wheel load P0 at least
    once in the observation window: ``−P_j > ratio P0``
    (contact forces compression positive), a single-barrier exceedance of
    :func:`exceedance_probability`. ``ratio`` ≥ 1 is loss of contact, which the linear contact
    model does not represent: a warning says so and the value is the linear model's.
    """
    _check_result(res)
    loads = res.case.contact.wheel_loads(res.case.vehicle)
    if isinstance(wheel, bool) or not isinstance(wheel, int) or not 1 <= wheel <= len(loads):
        raise ValueError(f"wheel: must be an integer in 1..{len(loads)}, got {wheel!r}")
    if isinstance(ratio, bool) or not isinstance(ratio, (int, float)) or not 0 < ratio < 10:
        raise ValueError(f"ratio: must be a number in (0, 10), got {ratio!r}")
    if ratio >= 1:
        warnings.warn(
            f"ratio = {ratio:g} ≥ 1 is loss of contact, outside the linear (always closed) contact model",
            stacklevel=2,
        )
    p0 = loads[wheel - 1]
    name = f"wheel_rail_force_{wheel}"
    if isinstance(res, PemResult):  # −P has the same Gaussian law as P
        return float(_pem_exceedance(res, name, np.asarray(ratio * p0), False, method))
    return float((_window_peaks(res, name, False, sign=-1.0) > ratio * p0).mean())


# --------------------------------------------------------------------------- the run's table

#: Wheel unloading ratios ΔP/P0 reported by :func:`comfort_safety_rows`.
UNLOADING_RATIOS = (0.6, 0.8)


def comfort_safety_rows(res: Result) -> list[dict[str, Any]]:
    """The comfort and safety table of a run, as rows ``{"quantity", "value", "unit"}``: Wk and Wb
    weighted RMS (window values), Sperling's Wz and EN 12299's vertical contribution ``6 a_ZP95``
    on the car body floor above each bogie centre and at the centre (of every car whose car body
    bounce and pitch accelerations are among the outputs),
    the expected maximum and 99 % fractile of each wheel–rail force, and the probability of
    each wheel's unloading beyond :data:`UNLOADING_RATIOS`; what the result's outputs (or, for
    Monte Carlo, kept samples) allow."""
    _check_result(res)
    have = set(res.outputs if isinstance(res, PemResult) else res.kept)
    rows: list[dict[str, Any]] = []
    for k, car in enumerate(cars_of(res.case.vehicle), 1):
        sfx = car_suffix(k)
        if not {f"car_body_acceleration{sfx}", f"car_body_pitch_acceleration{sfx}"} <= have:
            continue
        lc = car.bogie_centre_distance / 2
        of = "" if k == 1 else f", car {k}"
        for a in (lc, 0.0, -lc):
            point, where = floor_point(a, car=k), f"floor @ {a:+g} m{of}"
            for wname, words in (("Wk", "Wk (ISO 2631-1)"), ("Wb", "Wb (ISO 2631-4)")):
                v = weighted_rms(res, point, wname).window
                rows.append({"quantity": f"{words} RMS, {where}", "value": v, "unit": "m/s²"})
            wz = sperling(res, point).window
            rows.append({"quantity": f"Wz (Sperling), {where}", "value": wz, "unit": "-"})
            en = en12299_vertical(res, point)
            # a window shorter than the standard's 5 s interval: 6 times the window's RMS
            what = "6·a_w (window < 5 s)" if en.short else "6·a_ZP95"
            rows.append({"quantity": f"EN 12299 {what}, {where}", "value": en.value, "unit": "-"})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for j in range(1, len(res.case.contact.wheel_loads(res.case.vehicle)) + 1):
            n = f"wheel_rail_force_{j}"
            if n not in have:
                continue
            em = expected_maximum(res, n, fractiles=(0.99,))
            rows.append({"quantity": f"E[max |P{j}|]", "value": em.expected, "unit": "N"})
            rows.append({"quantity": f"99 % max |P{j}|", "value": em.fractiles[0.99], "unit": "N"})
            for ratio in UNLOADING_RATIOS:
                p = wheel_unloading(res, j, ratio)
                rows.append({"quantity": f"P(ΔP{j}/P0 > {ratio:g})", "value": p, "unit": "-"})
    return rows
