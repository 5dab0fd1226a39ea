"""The model: plain frozen dataclasses with the paper's defaults, SI units.

A :class:`Case` bundles the vehicle, the track, the contact, the irregularity spectrum and the
analysis settings; ``Case.paper()`` is the base case of Zhang et al. (2013), Proc. IMechE F
227(3) 203-216. Every number is a field: change it with :func:`dataclasses.replace`, or with
:meth:`Case.replace` by dotted path::

    case = pt.Case.paper().replace("track.rail_pad.stiffness", 4.0e7)

Displacements are positive downward. The track model carries **one rail** and the share
``track.rail_share`` (one half) of the slab, CAM, roadbed and FSL under it; the vehicle is the
matching half car (see ``rust/vehicle.rs``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from ._fields import Entry, field_at, param, split_index
from .spectra import German, Spectrum
from .tracks import AnyTrack, Track


@dataclass(frozen=True)
class Vehicle:
    """The full car's parameters (the solver uses the half car on one rail).

    The upper bounds are far beyond any rail vehicle (a 1000 t car body, a 10 GN/m spring):
    they only keep the march's matrices within floating point reach, and name the field that
    leaves them."""

    car_body_mass: float = param(39600.0, "kg", "car body mass M_c", gt=0, le=1e6)
    car_body_pitch_inertia: float = param(1.9404e6, "kg·m²", "car body pitch inertia J_c", gt=0, le=1e9)
    bogie_mass: float = param(3200.0, "kg", "mass of one bogie M_t", gt=0, le=1e5)
    bogie_pitch_inertia: float = param(1752.0, "kg·m²", "pitch inertia of one bogie J_t", gt=0, le=1e6)
    wheelset_mass: float = param(2000.0, "kg", "mass of one wheelset M_w", gt=0, le=1e5)
    primary_stiffness: float = param(2.352e6, "N/m", "primary suspension stiffness per axle box k_p", gt=0, le=1e10)
    primary_damping: float = param(3.92e4, "N·s/m", "primary suspension damping per axle box c_p", ge=0, le=1e8)
    secondary_stiffness: float = param(
        4.11e5, "N/m", "secondary suspension stiffness per air spring k_s", gt=0, le=1e10
    )
    secondary_damping: float = param(1.96e4, "N·s/m", "secondary suspension damping per air spring c_s", ge=0, le=1e8)
    bogie_centre_distance: float = param(17.5, "m", "distance between bogie centres 2 l_c", gt=0, le=100)
    axle_distance: float = param(2.5, "m", "axle distance in a bogie 2 l_t", gt=0, le=20)
    wheel_radius: float = param(0.43, "m", "wheel rolling radius R", gt=0, le=2)

    @property
    def total_mass(self) -> float:
        """Mass of the full car, kg."""
        return self.car_body_mass + 2 * self.bogie_mass + 4 * self.wheelset_mass

    @property
    def wheel_offsets(self) -> tuple[float, float, float, float]:
        """Distance of each wheel behind wheel 1, m: ``(0, 2l_t, 2l_c, 2l_c + 2l_t)``."""
        c, t = self.bogie_centre_distance, self.axle_distance
        return (0.0, t, c, c + t)


#: Most cars a train may have (a 16-car train of the paper's car is about 400 m).
MAX_CARS = 64


@dataclass(frozen=True)
class Train:
    """Cars one behind the other, numbered from the front; each car is a :class:`Vehicle`.

    ``gaps[k]`` is the distance (m) from the rear wheel of car ``k + 1`` to the leading wheel of
    car ``k + 2`` (a coupled pair of 25 m cars whose wheels span 20 m: 5 m). The wheels are
    numbered from the front of the train (``wheel_rail_force_1`` … ``wheel_rail_force_{4N}``);
    the vehicle outputs of car ``k >= 2`` carry the suffix ``@car{k}``. A one-car train is the
    :class:`Vehicle` case, bit for bit."""

    cars: tuple[Vehicle, ...] = param((Vehicle(),), "", "the cars, from the front", max_len=MAX_CARS)
    gaps: tuple[float, ...] = param(
        (), "m", "distance from the rear wheel of each car to the leading wheel of the next", gt=0, min_len=0
    )

    @classmethod
    def of(cls, car: Vehicle, n_cars: int, gap: float) -> Train:
        """``n_cars`` cars ``car`` with the same ``gap`` (m) between them."""
        return cls(cars=(car,) * n_cars, gaps=(gap,) * (n_cars - 1))

    @property
    def lead_distances(self) -> tuple[float, ...]:
        """Distance of each car's leading wheel behind the train's leading wheel, m."""
        out, d = [0.0], 0.0
        for car, gap in zip(self.cars, self.gaps, strict=False):
            d += car.wheel_offsets[-1] + gap
            out.append(d)
        return tuple(out)

    @property
    def wheel_offsets(self) -> tuple[float, ...]:
        """Distance of each wheel behind the leading wheel, m, from the front."""
        leads = self.lead_distances
        return tuple(lead + o for lead, car in zip(leads, self.cars, strict=True) for o in car.wheel_offsets)

    @property
    def total_mass(self) -> float:
        """Mass of the whole train, kg."""
        return sum(car.total_mass for car in self.cars)


def cars_of(vehicle: Vehicle | Train) -> tuple[Vehicle, ...]:
    """The cars of a case's vehicle: a :class:`Train`'s, or the one :class:`Vehicle`."""
    return vehicle.cars if isinstance(vehicle, Train) else (vehicle,)


AnyVehicle = Vehicle | Train


@dataclass(frozen=True)
class Contact:
    """Linearised Hertz contact ``k_h = 3/(2G) · P0^(1/3)``, ``G = g_coefficient · R^g_exponent``."""

    g_coefficient: float = param(3.86e-8, "m/N^(2/3)", "Hertz coefficient of G (worn profile)", gt=0)
    g_exponent: float = param(-0.115, "", "exponent of the wheel radius in G", ge=-5, le=5)
    static_wheel_load: float | None = param(
        None, "N", "static wheel load P0; None: total vehicle weight / 8", gt=0, optional=True
    )
    gravity: float = param(9.81, "m/s²", "gravitational acceleration", gt=0)

    def wheel_load(self, car: Vehicle) -> float:
        """Static wheel load P0 of a car, N (a train's wheels: :meth:`wheel_loads`)."""
        if self.static_wheel_load is not None:
            return self.static_wheel_load
        return car.total_mass * self.gravity / 8.0

    def wheel_loads(self, vehicle: Vehicle | Train) -> tuple[float, ...]:
        """Static load P0 of every wheel on the rail, N, from the front."""
        return tuple(self.wheel_load(car) for car in cars_of(vehicle) for _ in car.wheel_offsets)

    def stiffness(self, vehicle: Vehicle | Train) -> float | tuple[float, ...]:
        """Linearised Hertz stiffness k_h, N/m: of a car's wheels; of a train, one per wheel
        from the front (cars differ in load and wheel radius)."""
        if isinstance(vehicle, Train):
            return tuple(self._car_stiffness(car) for car in vehicle.cars for _ in car.wheel_offsets)
        return self._car_stiffness(vehicle)

    def _car_stiffness(self, car: Vehicle) -> float:
        from . import _core

        return _core.hertz_contact_stiffness(
            self.wheel_load(car), car.wheel_radius, self.g_coefficient, self.g_exponent
        )


@dataclass(frozen=True)
class Analysis:
    """Speed, frequency band, time step, start-up and what is observed."""

    speed_kmh: float = param(200.0, "km/h", "train speed", gt=0, le=1000)
    f_min: float = param(0.5, "Hz", "lowest frequency", gt=0)
    f_max: float = param(100.0, "Hz", "highest frequency", gt=0)
    n_freq: int = param(
        200,
        "",
        "number of equally spaced frequency points, f_min and f_max included (their weights: analysis.quadrature)",
        ge=3,
        le=100000,
    )
    quadrature: str = param(
        "spacing",
        "",
        "weights of the frequency points in σ² = Σ_k S(ω_k) w_k: spacing (the paper's rule): every point "
        "Δω = 2π (f_max - f_min)/(n_freq - 1), together n_freq/(n_freq - 1) times the band; trapezoid: the end "
        "points Δω/2, together exactly the band",
        choices=("spacing", "trapezoid"),
    )
    dt: float = param(2.5e-4, "s", "Newmark time step", gt=0, le=0.1)
    start: str = param(
        "steady",
        "",
        "rest: zero initial state; ramp: excitation faded in over ramp_time; "
        "steady: harmonic steady state with the contacts frozen at t = 0",
        choices=("rest", "ramp", "steady"),
    )
    ramp_time: float = param(0.5, "s", "duration of the ramp-in (start = 'ramp')", gt=0)
    start_clearance: float = param(0.5, "m", "distance of the rear wheel from the left rail end at t = 0", ge=0)
    end_clearance: float = param(2.0, "m", "distance of the leading wheel from the right rail end at the end", ge=0)
    observation_points: tuple[float, ...] = param(
        (61.875,), "m", "positions of the track outputs (the first one gives the unsuffixed names)", max_len=10000
    )
    window_before: float = param(
        10.0,
        "m",
        "observation window starts when the leading wheel is this far before the first observation point",
        ge=0,
    )
    window_after: float = param(
        30.0, "m", "observation window ends when the leading wheel is this far past the first observation point", ge=0
    )
    output_every: int = param(4, "", "store outputs every this many time steps", ge=1)
    influence_tolerance: float = param(
        1e-14,
        "",
        "relative cut-off of the contact influence vectors (0: keep all; round-off level below 1e-12)",
        ge=0,
        lt=1e-6,
    )
    extrapolate_spectrum: bool = param(
        False,
        "",
        "the analysis band may leave the irregularity spectrum's validity band on purpose (no warning); "
        "the paper's case does (0.5 Hz at 200 km/h is a 111 m wavelength, the German spectrum's band ends at 80 m)",
    )

    def __post_init__(self) -> None:
        # a list (or array) given for the points is kept as a tuple: the case stays hashable
        # and equal to its case-file round trip
        points: Any = self.observation_points
        if isinstance(points, list):
            object.__setattr__(self, "observation_points", tuple(points))
        elif type(points).__name__ == "ndarray":
            object.__setattr__(self, "observation_points", tuple(points.tolist()))

    @property
    def speed(self) -> float:
        """Speed, m/s."""
        return self.speed_kmh / 3.6


@dataclass(frozen=True)
class Case:
    """Everything a run needs. ``Case.paper()`` is the paper's base case; ``Case()`` has the same
    numbers but warns where the analysis band leaves the spectrum's validity band (the paper's
    case declares that it extrapolates on purpose: ``analysis.extrapolate_spectrum``)."""

    vehicle: AnyVehicle = field(default_factory=Vehicle)
    track: AnyTrack = field(default_factory=Track)
    contact: Contact = field(default_factory=Contact)
    irregularity: Spectrum = field(default_factory=lambda: German("low"))
    analysis: Analysis = field(default_factory=Analysis)

    @classmethod
    def paper(cls) -> Case:
        """The base case of Zhang et al. (2013): 200 km/h, German low-interference spectrum, used
        beyond its validity band as the paper does (``analysis.extrapolate_spectrum = True``)."""
        return cls(analysis=Analysis(extrapolate_spectrum=True))

    def replace(self, path: str, value: Any) -> Case:
        """A copy with the field at dotted ``path`` (e.g. ``'track.cam.youngs_modulus'``) set."""
        if not isinstance(path, str):
            raise TypeError(f"path: must be a dotted field path such as 'track.rail_pad.stiffness', got {path!r}")
        head, _, rest = path.partition(".")
        names = {f.name for f in dataclasses.fields(self)}
        if head not in names:
            raise ValueError(f"{path}: no field {head!r} in Case (fields: {', '.join(sorted(names))})")
        return dataclasses.replace(self, **{head: _replace_in(getattr(self, head), rest, value, head)})

    def field(self, path: str) -> Entry:
        """The parameter at dotted ``path``: its value, unit, meaning and allowed range
        (``.value``, ``.meta['unit']``, ``.meta['doc']``) and type (``.hint``)."""
        return field_at(self, path)

    def get(self, path: str) -> Any:
        """The value at dotted ``path``."""
        obj: Any = self
        for part in path.split("."):
            name, index = split_index(part)
            if not dataclasses.is_dataclass(obj) or name not in {f.name for f in dataclasses.fields(obj)}:
                raise ValueError(f"{path}: no field {name!r}")
            obj = getattr(obj, name)
            if index is not None:
                if not isinstance(obj, tuple) or index >= len(obj):
                    raise ValueError(f"{path}: {name} has no item {index}")
                obj = obj[index]
        return obj


def _replace_in(obj: Any, path: str, value: Any, where: str) -> Any:
    if not path:
        return value
    if not dataclasses.is_dataclass(obj):
        raise ValueError(f"{where}.{path}: {where} has no sub-fields")
    head, _, rest = path.partition(".")
    head, index = split_index(head)
    names = {f.name for f in dataclasses.fields(obj)}
    if head not in names:
        raise ValueError(f"{where}.{head}: no such field (fields: {', '.join(sorted(names))})")
    current = getattr(obj, head)
    if index is None:
        changed = _replace_in(current, rest, value, f"{where}.{head}")
    else:  # one item of a tuple of sections (a train's car)
        if not isinstance(current, tuple) or index >= len(current):
            raise ValueError(f"{where}.{head}[{index}]: {head} has no item {index}")
        item = _replace_in(current[index], rest, value, f"{where}.{head}[{index}]")
        changed = current[:index] + (item,) + current[index + 1 :]
    return dataclasses.replace(obj, **{head: changed})  # type: ignore[type-var]
