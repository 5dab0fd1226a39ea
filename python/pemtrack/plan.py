"""What a run will compute, worked out before it starts: time grid, frequencies, outputs, memory.

:func:`plan` validates a :class:`~pemtrack.model.Case` (once) and turns it into a
:class:`RunPlan`: the frequency points and their quadrature weight, the time and leading-wheel
position of every stored output, the output names with their units, and the derived run
quantities (:mod:`pemtrack.derived`). The Rust core reads the plan and its case directly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import derived
from .model import Case, cars_of
from .tracks import Track
from .validation import validate

#: Columns marched together by one thread: 32 columns keep a block's state in L2 (see benches).
BLOCK_COLUMNS = 32

#: DOFs of a car: car ``k``'s outputs read DOFs ``CAR_DOFS (k - 1) + dof`` of a train.
CAR_DOFS = 10

#: Vehicle DOF of each vehicle output name (0 car body bounce, 1 pitch, 2/4 bogies, 6..9 wheelsets).
VEHICLE_OUTPUTS = {
    "car_body": 0,
    "car_body_pitch": 1,
    "bogie_1": 2,
    "bogie_1_pitch": 3,
    "bogie_2": 4,
    "bogie_2_pitch": 5,
    **{f"wheelset_{j + 1}": 6 + j for j in range(4)},
}

#: The quantities of a vehicle DOF or a track layer; the velocity (the Newmark state) is the
#: exact rate of the displacement (:mod:`pemtrack.assess`).
_UNITS = {"displacement": "m", "velocity": "m/s", "acceleration": "m/s²"}
_PITCH_UNITS = {"displacement": "rad", "velocity": "rad/s", "acceleration": "rad/s²"}

#: Vehicle outputs computed when none are asked for: the wheel–rail forces and accelerations,
#: then displacements (the track's layers and forces are added after each group).
_VEHICLE_ACCELERATIONS = (
    *(f"wheel_rail_force_{j}" for j in range(1, 5)),
    "car_body_acceleration",
    "car_body_pitch_acceleration",
    "bogie_1_acceleration",
    "bogie_2_acceleration",
    *(f"wheelset_{j}_acceleration" for j in range(1, 5)),
)
_VEHICLE_DISPLACEMENTS = ("car_body_displacement", "bogie_1_displacement", "wheelset_1_displacement")


def _defaults(layers: tuple[str, ...], forces: tuple[str, ...]) -> tuple[str, ...]:
    return (
        *_VEHICLE_ACCELERATIONS,
        *(f"{layer}_acceleration" for layer in layers),
        *_VEHICLE_DISPLACEMENTS,
        *(f"{layer}_displacement" for layer in layers),
        *forces,
    )


#: The outputs computed when none are asked for, on the unit slab track (:func:`default_outputs`).
DEFAULT_OUTPUTS: tuple[str, ...] = _defaults(Track.layer_outputs, tuple(Track.force_outputs))


@dataclass(frozen=True)
class OutputSpec:
    """One stored response: its name, unit and what the core computes."""

    name: str
    unit: str
    #: ``contact``, ``vehicle``, ``layer`` (a track layer's deflection) or ``spring`` (a force)
    kind: str
    #: ``displacement``, ``velocity`` or ``acceleration``; for a spring ``""`` (the force) or
    #: ``rate`` (its time derivative)
    quantity: str
    index: int = 0
    x: float = 0.0
    #: the track layer or spring set (``kind`` ``layer`` / ``spring``)
    part: str = ""


def car_suffix(k: int) -> str:
    """Suffix of the vehicle outputs of car ``k`` (1 from the front): none for car 1, ``@car{k}``."""
    return "" if k == 1 else f"@car{k}"


def available_outputs(case: Case) -> dict[str, OutputSpec]:
    """Every output name a case offers: the wheel–rail force of every wheel (numbered from the
    front of the train), the vehicle outputs of every car (car ``k >= 2`` suffixed ``@car{k}``),
    the track outputs at each observation point."""
    out: dict[str, OutputSpec] = {}
    cars = cars_of(case.vehicle)
    for j in range(4 * len(cars)):
        out[f"wheel_rail_force_{j + 1}"] = OutputSpec(f"wheel_rail_force_{j + 1}", "N", "contact", "", j)
    for k in range(1, len(cars) + 1):
        for body, dof in VEHICLE_OUTPUTS.items():
            units = _PITCH_UNITS if "pitch" in body else _UNITS
            for q, u in units.items():
                n = f"{body}_{q}{car_suffix(k)}"
                out[n] = OutputSpec(n, u, "vehicle", q, CAR_DOFS * (k - 1) + dof)
    if not case.track.rigid:
        for i, x in enumerate(case.analysis.observation_points):
            suffix = "" if i == 0 else f"@{x:g}"
            for layer in case.track.layer_outputs:
                for q, u in _UNITS.items():
                    n = f"{layer}_{q}{suffix}"
                    out[n] = OutputSpec(n, u, "layer", q, 0, float(x), layer)
            for name, springs in case.track.force_outputs.items():
                out[name + suffix] = OutputSpec(name + suffix, "N", "spring", "", 0, float(x), springs)
                # the force's rate from the Newmark velocities and accelerations
                rate = f"{name}{suffix}_rate"
                out[rate] = OutputSpec(rate, "N/s", "spring", "rate", 0, float(x), springs)
    return out


def default_outputs(case: Case) -> tuple[str, ...]:
    """The outputs computed when none are asked for: the wheel–rail forces, the vehicle's
    accelerations, the track layers' accelerations, then the car body, bogie, wheelset and
    layer displacements and the track's forces (the unit slab track's: :data:`DEFAULT_OUTPUTS`);
    for a train then the further wheels' forces and each further car's car body bounce and
    pitch accelerations."""
    names = (
        _defaults((), ()) if case.track.rigid else _defaults(case.track.layer_outputs, tuple(case.track.force_outputs))
    )
    # a train: every wheel's force and every car's car body bounce and pitch (its floor's
    # comfort), after the first car's outputs
    n_cars = len(cars_of(case.vehicle))
    further = [
        *(f"wheel_rail_force_{j}" for j in range(5, 4 * n_cars + 1)),
        *(f"car_body{body}_acceleration{car_suffix(k)}" for k in range(2, n_cars + 1) for body in ("", "_pitch")),
    ]
    return (*names, *further)


@dataclass(frozen=True)
class RunPlan:
    """Derived quantities of a run (all SI; frequencies in Hz and rad/s)."""

    case: Case
    outputs: tuple[OutputSpec, ...]
    frequency: np.ndarray
    #: the spacing of the frequency points, rad/s
    d_omega: float
    speed: float
    #: N/m: of every wheel (a car), or one a wheel from the front (a train)
    hertz_stiffness: float | tuple[float, ...]
    lead_start: float
    n_steps: int
    time: np.ndarray
    position: np.ndarray
    window: tuple[float, float]
    #: frequency columns the core marches together on one thread (8, 16 or 32)
    block_columns: int = BLOCK_COLUMNS

    @property
    def omega(self) -> np.ndarray:
        return 2 * np.pi * self.frequency

    @property
    def weights(self) -> np.ndarray:
        """Quadrature weight of each frequency point, rad/s (``analysis.quadrature``)."""
        return derived.frequency_weights(self.case.analysis)

    def integrate(self, spectrum: np.ndarray) -> np.ndarray:
        """``Σ_k spectrum[..., k] w_k`` over the last axis (frequency), ``spectrum`` per rad/s:
        the variance (covariance) of a PSD (cross-PSD)."""
        if self.case.analysis.quadrature == "spacing":
            # one weight: the sum times the spacing, as the paper writes it
            uniform: np.ndarray = spectrum.sum(axis=-1) * self.d_omega
            return uniform
        out: np.ndarray = spectrum @ self.weights
        return out

    def pem_bytes(self) -> int:
        """Memory the PEM result needs, bytes: one complex value an output, time and frequency
        (the core writes it in place; nothing else grows with the result)."""
        return len(self.outputs) * len(self.time) * len(self.frequency) * 16

    def monte_carlo_bytes(self, n_samples: int, n_keep: int, block_columns: int) -> int:
        """Memory a Monte Carlo run holds, bytes: kept histories (twice, while assembled), each
        block's sums and exceedance counts until the ordered reduction, and for the steady start
        one harmonic state per frequency (3 complex vectors of the DOFs) and the real basis the
        blocks share (the same size again)."""
        n_t, n_out = len(self.time), len(self.outputs)
        n_blocks = -(-n_samples // block_columns)
        per_block = 2 * n_out * n_t * 8 + 4 * (self.n_steps + 1) + 4 * block_columns
        harmonic = 0.0
        if self.case.analysis.start == "steady":
            vehicle = CAR_DOFS * len(cars_of(self.case.vehicle))
            dofs = vehicle + (0 if self.case.track.rigid else derived.estimate_track_dofs(self.case.track))
            harmonic = len(self.frequency) * 6 * dofs * 16
        return int(2 * n_keep * n_t * n_samples * 8 + n_blocks * per_block + harmonic)


def plan(case: Case, outputs: tuple[str, ...] | list[str] | None = None) -> RunPlan:
    """Validates ``case`` and works out the run. ``outputs``: names (default :data:`DEFAULT_OUTPUTS`)."""
    validate(case)
    return plan_validated(case, outputs)


def plan_validated(case: Case, outputs: tuple[str, ...] | list[str] | None = None) -> RunPlan:
    """:func:`plan` of a case that has been validated already (e.g. read by
    :func:`pemtrack.load_case`): the run is worked out without checking the case again."""
    a = case.analysis
    offered = available_outputs(case)
    names = list(default_outputs(case) if outputs is None else outputs)
    unknown = [n for n in names if n not in offered]
    if unknown:
        raise ValueError(f"outputs: unknown name(s) {unknown}; available: {sorted(offered)}")
    if not names:
        raise ValueError("outputs: ask for at least one output")
    speed = a.speed
    lead_start = derived.lead_start(case)
    n_steps = int(derived.n_steps(case))  # validate() has refused an infinite or huge count
    times, position = derived.output_positions(case)
    freq, df = derived.frequency_points(a)
    window = derived.observation_window(case)
    return RunPlan(
        case=case,
        outputs=tuple(offered[n] for n in names),
        frequency=freq,
        d_omega=2 * math.pi * df,
        speed=speed,
        hertz_stiffness=case.contact.stiffness(case.vehicle),
        lead_start=lead_start,
        n_steps=n_steps,
        time=times,
        position=position,
        window=window,
    )
