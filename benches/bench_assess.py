"""Time of each assessment of :mod:`pemtrack.assess` on the paper's base case:
``python3 benches/bench_assess.py [--repeat N]``.

One PEM run of the base case (200 frequencies, 1396 stored times; the car body and the four
wheel–rail forces), then each assessment ``--repeat`` times (default 5); prints the fastest and the
median wall time of each. The assessments are vectorised over time and frequency: none loops in
Python over the time steps.
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np


def main() -> None:
    import pemtrack as pt
    from pemtrack import assess

    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=5, help="repetitions of each assessment (default 5)")
    args = ap.parse_args()
    outs = ["car_body_acceleration", "car_body_pitch_acceleration", *(f"wheel_rail_force_{j}" for j in range(1, 5))]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = pt.pem(pt.Case.paper(), outputs=outs)
    floor, force = assess.floor_point(8.75), "wheel_rail_force_1"
    levels = np.linspace(1.0, 4.5, 20) * float(assess.sd(res, force)[res.window].max())
    cases: list[tuple[str, Callable[[], Any]]] = [
        ("weighted_rms Wk (spectral)", lambda: assess.weighted_rms(res, floor, "Wk")),
        ("weighted_rms Wb (time filter)", lambda: assess.weighted_rms(res, floor, "Wb", method="time")),
        ("sperling", lambda: assess.sperling(res, floor)),
        ("en12299_vertical", lambda: assess.en12299_vertical(res, floor)),
        ("crossing_rate", lambda: assess.crossing_rate(res, force, float(levels[5]))),
        ("exceedance_probability, 20 levels", lambda: assess.exceedance_probability(res, force, levels)),
        ("expected_maximum", lambda: assess.expected_maximum(res, force)),
        ("wheel_unloading", lambda: assess.wheel_unloading(res, 1, 0.6)),
        ("spectral_moments", lambda: assess.spectral_moments(res, force)),
        ("coherence (fourier)", lambda: assess.coherence(res, force, "car_body_acceleration", method="fourier")),
        ("comfort_safety_rows (the run's table)", lambda: assess.comfort_safety_rows(res)),
    ]
    print(
        f"pemtrack.assess on the base case ({len(res.frequency)} frequencies, {len(res.time)} times), "
        f"best and median of {args.repeat}"
    )
    print(f"{'assessment':<40} {'best s':>8} {'median s':>9}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for name, fn in cases:
            walls = []
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                fn()
                walls.append(time.perf_counter() - t0)
            print(f"{name:<40} {min(walls):8.3f} {statistics.median(walls):9.3f}")


if __name__ == "__main__":
    main()
