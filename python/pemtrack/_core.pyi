"""Typed stubs of the Rust extension (``rust/python.rs``).

The core reads the model's dataclasses (:class:`~pemtrack.model.Vehicle`, the track kinds of
:mod:`pemtrack.tracks` and their :class:`~pemtrack.tracks.layout.TrackLayout`) and a
:class:`~pemtrack.plan.RunPlan` attribute by attribute.
"""

from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

from .model import Train, Vehicle
from .plan import RunPlan
from .tracks import AnyTrack, Track, TrackLayout

__all__ = [
    "NumericalError",
    "LANES",
    "MAX_OMEGA_DT",
    "MAX_TRACK_DOF",
    "hertz_contact_stiffness",
    "vehicle_matrices",
    "vehicle_natural_frequencies",
    "track_matrices",
    "mesh_estimate",
    "layout_dof_estimate",
    "receptance",
    "system_info",
    "pem",
    "monte_carlo",
    "monte_carlo_blocks",
    "build_info",
    "march_columns",
    "_panic_for_test",
    "_paper_defaults_match",
]

LANES: int
MAX_OMEGA_DT: float
MAX_TRACK_DOF: float

class NumericalError(ArithmeticError):
    """A numerical breakdown in the core (non-positive pivot, non-finite value in the march)."""

def hertz_contact_stiffness(
    static_wheel_load: float, wheel_radius: float, g_coefficient: float, g_exponent: float
) -> float: ...
def vehicle_matrices(vehicle: Vehicle | Train) -> list[npt.NDArray[np.float64]]: ...
def vehicle_natural_frequencies(vehicle: Vehicle | Train, contact_stiffness: float) -> npt.NDArray[np.float64]: ...
def track_matrices(track: AnyTrack) -> dict[str, Any]: ...
def mesh_estimate(track: Track) -> dict[str, float]: ...
def layout_dof_estimate(layout: TrackLayout) -> float: ...
def receptance(track: AnyTrack, x: float, omegas: npt.NDArray[np.float64]) -> npt.NDArray[np.complex128]: ...
def system_info(plan: RunPlan) -> dict[str, Any]: ...
def pem(
    plan: RunPlan,
    omegas: npt.NDArray[np.float64],
    amplitudes: npt.NDArray[np.float64],
    threads: int = 0,
    progress: Callable[[int, int], object] | None = None,
    setup_memory_limit: float = ...,
) -> npt.NDArray[np.complex128]:
    """Complex pseudo responses, flat ``[frequency][output][time]``."""

def monte_carlo(
    plan: RunPlan,
    omegas: npt.NDArray[np.float64],
    amplitudes: npt.NDArray[np.float64],
    n_samples: int,
    seed: int,
    keep: list[int],
    contact_limit: list[float],
    threads: int = 0,
    progress: Callable[[int, int], object] | None = None,
    setup_memory_limit: float = ...,
) -> dict[str, npt.NDArray[Any]]: ...
def monte_carlo_blocks(
    plan: RunPlan,
    omegas: npt.NDArray[np.float64],
    amplitudes: npt.NDArray[np.float64],
    first_sample: int,
    n_samples: int,
    seed: int,
    keep: list[int],
    contact_limit: list[float],
    threads: int = 0,
    progress: Callable[[int, int], object] | None = None,
    setup_memory_limit: float = ...,
) -> list[dict[str, npt.NDArray[Any]]]:
    """The blocks of samples ``first_sample ..`` of an ensemble, each a dict as :func:`monte_carlo`'s."""

def build_info() -> dict[str, Any]: ...
def march_columns(block_columns: int) -> int: ...
def _panic_for_test(threads: int = 1) -> None: ...
def _paper_defaults_match(plan: RunPlan) -> tuple[bool, bool, bool]: ...
