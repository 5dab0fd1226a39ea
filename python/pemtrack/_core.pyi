"""Typed stubs of the Rust extension (``rust/python.rs``)."""

from collections.abc import Callable
from typing import Any

import numpy as np
import numpy.typing as npt

LANES: int

class NumericalError(ArithmeticError):
    """A numerical breakdown in the core (non-positive pivot, non-finite value in the march)."""

OutputTuple = tuple[str, str, int, float]

def hertz_contact_stiffness(
    static_wheel_load: float, wheel_radius: float, g_coefficient: float, g_exponent: float
) -> float: ...
def vehicle_matrices(params: dict[str, Any]) -> list[npt.NDArray[np.float64]]: ...
def vehicle_natural_frequencies(params: dict[str, Any], contact_stiffness: float) -> npt.NDArray[np.float64]: ...
def track_matrices(params: dict[str, Any]) -> dict[str, Any]: ...
def system_info(params: dict[str, Any]) -> dict[str, Any]: ...
def pem(
    params: dict[str, Any],
    outputs: list[OutputTuple],
    omegas: npt.NDArray[np.float64],
    amplitudes: npt.NDArray[np.float64],
    threads: int = 0,
    progress: Callable[[int, int], object] | None = None,
) -> npt.NDArray[np.complex128]:
    """Complex pseudo responses, flat ``[frequency][output][time]``."""
def monte_carlo(
    params: dict[str, Any],
    outputs: list[OutputTuple],
    omegas: npt.NDArray[np.float64],
    amplitudes: npt.NDArray[np.float64],
    n_samples: int,
    seed: int,
    keep: list[int],
    contact_limit: float,
    threads: int = 0,
    progress: Callable[[int, int], object] | None = None,
) -> dict[str, npt.NDArray[Any]]: ...
def _panic_for_test(threads: int = 1) -> None: ...
