"""Single precision for the march? ``python3 benches/single_precision.py [--n-freq N] [--workers W]``.

A single-precision march would hold 16 columns in a 512-bit register instead of 8, so it could at
best double the speed; it is worth building only if its results stay within 1e-4 of double on
every output. This experiment answers the accuracy question first, with the numpy/scipy reference
march of ``benches/numpy_reference.py`` (the same algorithm as the core: Newmark average
acceleration, banded Cholesky, exact contact coupling), run in ``float32`` and in ``float64`` on
the paper base case. It prints per output the largest difference of the SD time history (relative
to its peak) and of the largest PSD value, and whether both are within 1e-4.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings

import numpy as np

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from numpy_reference import OUTPUTS, paper_case, reference_pem  # noqa: E402

import pemtrack as pt  # noqa: E402

#: The accuracy a single-precision option would have to keep.
TOLERANCE = 1e-4


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-freq", type=int, default=200, help="frequency points (200: the paper base case)")
    ap.add_argument("--workers", type=int, default=2, help="processes of each march (default: 2)")
    args = ap.parse_args()
    warnings.simplefilter("ignore", UserWarning)
    case = paper_case(args.n_freq, "steady")
    p = pt.plan(case, OUTPUTS)
    runs = {}
    for dtype in (np.float64, np.float32):
        t0 = time.perf_counter()
        runs[dtype] = reference_pem(case, args.workers, dtype)
        print(f"{np.dtype(dtype).name}: {time.perf_counter() - t0:.1f} s")
    print(f"paper base case, {args.n_freq} frequencies, {p.n_steps} steps")
    print(f"{'output':24s} {'SD: max|diff|/peak':>19s} {'max PSD: rel. diff':>19s}  within {TOLERANCE:g}")
    ok = True
    for name in OUTPUTS:
        psd = {k: np.abs(v[name]) ** 2 for k, v in runs.items()}
        sd = {k: np.sqrt(p.integrate(v)) for k, v in psd.items()}
        sd_err = float(np.abs(sd[np.float32] - sd[np.float64]).max() / sd[np.float64].max())
        peak = {k: float(v.max()) for k, v in psd.items()}
        psd_err = abs(peak[np.float32] - peak[np.float64]) / peak[np.float64]
        good = sd_err <= TOLERANCE and psd_err <= TOLERANCE
        ok &= good
        print(f"{name:24s} {sd_err:19.2e} {psd_err:19.2e}  {'yes' if good else 'NO'}")
    print(f"single precision within {TOLERANCE:g} on every output: {'yes' if ok else 'no'}")


if __name__ == "__main__":
    main()
