"""Quantities derived from a case, each worked out in exactly one place.

:func:`pemtrack.plan` builds a run from these, :mod:`pemtrack.validation` checks their limits
with the same functions, and the Rust core receives their values (it never derives them again).
All are plain floats where a value can be astronomically large or infinite (an invalid case is
judged on them before any integer or array is built from it).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from . import _core

#: Largest ``ω Δt`` the Newmark-discrete steady state accepts (``tan(ωΔt/2)`` must stay well
#: below its pole at ``ωΔt = π``); the core's limit, read from the core.
MAX_OMEGA_DT: float = _core.MAX_OMEGA_DT

#: Most degrees of freedom of a track mesh (the longest declared track, 10 000 slabs with the
#: default mesh, has about 0.72 million); the core's limit, read from the core.
MAX_TRACK_DOF: float = _core.MAX_TRACK_DOF


def lead_start(case: Any) -> float:
    """Position of the leading wheel at t = 0, m: the rear wheel ``start_clearance`` from the
    left rail end."""
    return float(case.analysis.start_clearance + case.vehicle.wheel_offsets[-1])


def travel(case: Any) -> float:
    """Distance the leading wheel runs, m: to ``end_clearance`` before the right rail end."""
    return float(case.track.length - case.analysis.end_clearance - lead_start(case))


def n_steps(case: Any) -> float:
    """Newmark steps of the run, ``⌊travel / (v Δt)⌋`` (a float: may be huge or infinite)."""
    a = case.analysis
    step_length = a.speed * a.dt
    if step_length == 0:  # speed_kmh / 3.6, or its product with dt, underflows for subnormals
        return math.inf
    steps = travel(case) / step_length
    return float(math.floor(steps + 1e-9)) if math.isfinite(steps) else steps


def output_positions(case: Any) -> tuple[np.ndarray, np.ndarray]:
    """The output times, s (every ``output_every`` steps from 0), and the leading wheel's
    position at each, m. Only for a case whose step count :func:`pemtrack.validate` has
    accepted."""
    a = case.analysis
    steps = int(n_steps(case))
    times = np.arange(steps // a.output_every + 1) * (a.output_every * a.dt)
    return times, lead_start(case) + a.speed * times


def observation_window(case: Any) -> tuple[float, float]:
    """Leading-wheel positions, m, between which the observation window lies: from
    ``window_before`` before to ``window_after`` past the first observation point."""
    a = case.analysis
    x = float(a.observation_points[0])
    return x - a.window_before, x + a.window_after


def window_has_outputs(case: Any) -> bool:
    """Whether an output time falls inside the observation window (the leading wheel at
    ``lead_start + v·k·output_every·Δt`` for ``k = 0 .. n_steps // output_every``)."""
    a = case.analysis
    lo, hi = observation_window(case)
    step = a.speed * a.output_every * a.dt
    last = n_steps(case) // a.output_every
    if not (step > 0 and math.isfinite(last)):
        return False
    lead = lead_start(case)
    # clamped before rounding: a huge window overflows the step counts to ±inf
    k_lo = math.ceil(max(0.0, (lo - lead) / step - 1e-9))
    k_hi = math.floor(min(last, (hi - lead) / step + 1e-9))
    return bool(k_lo <= k_hi)


def frequency_points(analysis: Any) -> tuple[np.ndarray, float]:
    """The frequency points, Hz, equally spaced over ``f_min..f_max``, and their spacing, Hz."""
    a = analysis
    freq = np.linspace(a.f_min, a.f_max, a.n_freq)
    df = (a.f_max - a.f_min) / (a.n_freq - 1) if a.n_freq > 1 else a.f_max - a.f_min
    return freq, float(df)


def frequency_weights(analysis: Any) -> np.ndarray:
    """The quadrature weight of each frequency point, rad/s (``σ² = Σ_k S(ω_k) w_k``, S per
    rad/s): the spacing ``Δω`` everywhere (``quadrature = 'spacing'``, the paper's rule, together
    ``n/(n − 1)`` times the band), or ``Δω/2`` at the two ends (``'trapezoid'``: together exactly
    ``2π (f_max − f_min)``, for every ``n ≥ 2``)."""
    _, df = frequency_points(analysis)
    w = np.full(analysis.n_freq, 2 * math.pi * df)
    if analysis.quadrature == "trapezoid":
        w[[0, -1]] /= 2
    return w


def mesh_estimate(track: Any) -> dict[str, float]:
    """The track mesh before it is built, from the core's closed form: ``pads_per_slab``,
    ``dofs`` (rail, slab and roadbed nodes, two DOFs each, a slight over-estimate), and the
    ``shortest_rail_element`` and ``shortest_slab_element``, m. Floats: they overflow to
    infinity for meshes far too large to build, so such a mesh is refused before it exists."""
    return dict(_core.mesh_estimate(track))


def pads_per_slab(track: Any) -> float:
    """Pads on one slab, as the core counts them (a float: may be astronomically large)."""
    return float(mesh_estimate(track)["pads_per_slab"])


def estimate_track_dofs(track: Any) -> float:
    """Degrees of freedom of the track mesh, as the core builds it, to within a few per cent (a
    slight over-estimate), for any track kind."""
    if track.kind == "unit_slab":
        return float(mesh_estimate(track)["dofs"])
    return float(_core.layout_dof_estimate(track.layout()))


def shortest_elements(track: Any) -> tuple[float, float]:
    """Shortest (rail, slab) element of the mesh, m, as the core builds it (intervals of at most
    1e-12 m are merged with their neighbour)."""
    e = mesh_estimate(track)
    return float(e["shortest_rail_element"]), float(e["shortest_slab_element"])


def contact_resonance(case: Any, hertz_stiffness: float) -> float:
    """Frequency of the half wheelset on the contact spring over a rigid rail, Hz (a train:
    the highest of its cars', with the stiffness ``hertz_stiffness`` under every wheel)."""
    from .model import cars_of

    half = 0.5 * min(car.wheelset_mass for car in cars_of(case.vehicle))
    return math.sqrt(hertz_stiffness / half) / (2 * math.pi) if half > 0 else math.inf


def steady_start_min_frequency(case: Any) -> float:
    """Lowest frequency, Hz, at which the steady start's harmonic vehicle solve is well posed.

    Without the contact springs the vehicle floats freely, so ``K − ω² M`` tends to a singular
    matrix as ``ω → 0``: its smallest pivot, about ``ω² M`` (half-car mass), must stay above round-off
    of its largest entry, about ``2 k_max``. The solve breaks down near ``ω² M / 2 k_max ≈ 1e-12``;
    this limit asks for ``1e-10``."""
    from .model import cars_of

    def limit(v: Any) -> float:  # the cars of a train float freely each on its own
        k_max = max(v.primary_stiffness, v.secondary_stiffness)
        half_mass = 0.5 * v.total_mass
        return math.sqrt(1e-10 * 2 * k_max / half_mass) / (2 * math.pi) if half_mass > 0 else math.inf

    return max(limit(v) for v in cars_of(case.vehicle))
