"""pemtrack: non-stationary random vibration of a train on a slab track by the pseudo excitation method.

Quick start::

    import pemtrack as pt
    case = pt.Case.paper()
    res = pt.pem(case)
    res.psd("wheel_rail_force_1")   # (n_time, n_freq), N²/Hz
    res.sd("rail_acceleration")     # (n_time,), m/s²
"""

from . import spectra, vehicles
from ._core import NumericalError
from ._core import build_info as _core_build_info
from .analyses import monte_carlo, pem
from .case_file import load_case, save_case
from .model import Analysis, Case, Contact, Train, Vehicle
from .plan import DEFAULT_OUTPUTS, available_outputs, plan
from .receptance import receptance, static_stiffness
from .results import MonteCarloResult, PemResult
from .results_io import load_assessment, load_result, save_result
from .study import study, study_tracks
from .tracks import (
    BallastedTrack,
    BeamOnFoundationTrack,
    ContinuousSlabTrack,
    Mesh,
    Rail,
    RailPad,
    Roadbed,
    Slab,
    SupportLayer,
    Track,
)
from .validation import validate

__version__ = "0.1.0"


def build_info() -> dict[str, object]:
    """What runs: ``version`` (of the package and ``core_version`` of the Rust core), ``simd``
    (the instruction-set path of the time march: ``avx512``, ``avx2`` or ``generic``, the best
    the CPU has unless the environment variable ``PEMTRACK_SIMD`` names one), ``simd_supported``
    (the paths this CPU can run), ``march_columns`` (the columns of a block that path marches
    fastest: 32 on AVX-512, 24 on AVX2, 16 on the generic path; a PEM block holds half as many
    frequencies, within ``block_columns``), ``threads`` (worker threads of a run by default: all
    cores, or ``RAYON_NUM_THREADS``) and ``target`` (the architecture the core is built for)."""
    info = dict(_core_build_info())
    info["core_version"] = info.pop("version")
    return {"version": __version__, **info}


__all__ = [
    "Analysis",
    "BallastedTrack",
    "BeamOnFoundationTrack",
    "Case",
    "ContinuousSlabTrack",
    "Contact",
    "DEFAULT_OUTPUTS",
    "Mesh",
    "MonteCarloResult",
    "NumericalError",
    "PemResult",
    "Rail",
    "RailPad",
    "Roadbed",
    "Slab",
    "SupportLayer",
    "Track",
    "Train",
    "Vehicle",
    "available_outputs",
    "build_info",
    "monte_carlo",
    "pem",
    "plan",
    "receptance",
    "spectra",
    "vehicles",
    "static_stiffness",
    "validate",
    "study",
    "study_tracks",
    "save_case",
    "load_case",
    "save_result",
    "load_result",
    "load_assessment",
]
