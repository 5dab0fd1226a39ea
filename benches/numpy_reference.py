"""Plain numpy/scipy PEM march of the paper base case: the speed baseline for the Rust core.

``python3 benches/numpy_reference.py [--n-freq N] [--threads T] [--start steady|rest] [--workers W]``

The same algorithm as the core, written the way a careful numpy/scipy user would:

* the model's matrices come from the core as data (``pemtrack._core.track_matrices`` /
  ``vehicle_matrices`` via :func:`pemtrack.testing.assemble_monolithic`), the Hermite rail
  interpolation, wheel positions, lags and the Hertz stiffness are those of that independent
  reference (:mod:`pemtrack.testing.dense_newmark`);
* Newmark average acceleration (β = 1/4, γ = 1/2) in ``(x, v, a)`` form, the ``2 · n_freq`` real
  columns (cos/sin of every frequency) batched as ``(n_dof, n_cols)`` arrays and split between
  ``--workers`` processes (default 2, one BLAS thread each), every process marching its share of
  the frequencies through all steps;
* the constant track matrix ``A_t = K + 2/Δt C + 4/Δt² M`` factored once by
  ``scipy.linalg.cholesky_banded``; each step one LAPACK ``dpbtrs`` on all of a worker's columns, in
  place in a preallocated Fortran-order array; the history ``M (a0 x + a2 v + a) + C (a1 x + v)`` by
  one scipy.sparse CSR product ``[M C] [hm; hc]``, the two history terms written in place into one
  preallocated stack (the product's result is the only per-step temporary of the state's size);
* the four moving contacts coupled exactly by a 4×4 Schur complement: ``x_t = x_t⁰ + Y λ`` with
  ``Y = A_t⁻¹ N``, the vehicle by a dense 10×10 inverse, and
  ``(I/k_h + Eᵀ A_v⁻¹ E + Nᵀ Y) λ = Eᵀ x_v⁰ − Nᵀ x_t⁰ − r`` (λ: the wheel–rail forces). The
  contact positions do not depend on the frequency, so the columns ``A_t⁻¹ e_d`` of every rail DOF
  the wheels pass are solved once, each step's ``Y`` is a weighted sum of four of them per wheel
  (added as ``Y λ`` in place by BLAS ``dgemm``), and the Schur matrices of all steps are inverted
  once, vectorised;
* the core's default ``steady`` start (the coupled harmonic state with the contacts frozen at t = 0,
  at Newmark's discrete frequency; banded complex LU per frequency), or ``rest``.

It prints its wall time (worker start-up included), the wall times of ``pt.pem`` on the same case in
the same process (``--core-runs``, default 3: one run before the reference and the rest after,
since the reference's minutes average the host's other load and one short run samples a moment of
it), the ratio to their median, and the difference of the pseudo responses (must be round-off:
< 1e-8 of each output's peak). ``--workers 1`` marches in this process with the BLAS library's
default thread count. ``--n-freq 16`` is a quick check; the default 200 is the paper base case.
"""

from __future__ import annotations

import argparse
import dataclasses
import multiprocessing as mp
import os
import statistics
import sys
import time
import warnings
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

import pemtrack as pt
from pemtrack.testing import Monolithic, assemble_monolithic, hermite

#: Outputs recorded by the reference and compared with the core.
OUTPUTS = (
    "wheel_rail_force_1",
    "wheel_rail_force_2",
    "car_body_acceleration",
    "rail_acceleration",
    "rail_displacement",
)

#: Pass mark of the comparison: max |difference| / peak |reference| of these outputs (the others are
#: printed too; a low-frequency acceleration is round-off amplified by 4/(ωΔt)², see tests/test_dense_reference.py).
RTOL = 1e-8
CHECKED = ("wheel_rail_force_1", "rail_acceleration")

WHEELS = slice(6, 10)  # vehicle DOFs of the four wheelsets (E picks these)

#: Thread-count variables of the BLAS libraries numpy may be built with; set to 1 in the workers.
BLAS_THREADS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def paper_case(n_freq: int, start: str) -> pt.Case:
    """The paper base case with ``n_freq`` frequencies and the given start."""
    case = pt.Case.paper()
    return dataclasses.replace(case, analysis=dataclasses.replace(case.analysis, n_freq=n_freq, start=start))


def bandwidth(a: np.ndarray) -> int:
    i, j = np.nonzero(a)
    return int(np.abs(i - j).max())


def upper_banded(a: np.ndarray, kd: int) -> np.ndarray:
    """LAPACK upper band storage ``ab[kd + i - j, j] = a[i, j]`` (i ≤ j) of a symmetric matrix."""
    ab = np.zeros((kd + 1, len(a)))
    for k in range(kd + 1):
        ab[kd - k, k:] = np.diagonal(a, k)
    return ab


def general_banded(a: np.ndarray, kd: int) -> np.ndarray:
    """``solve_banded`` storage ``ab[kd + i - j, j] = a[i, j]`` with kd sub- and superdiagonals."""
    ab = np.zeros((2 * kd + 1, len(a)))
    for k in range(-kd, kd + 1):
        ab[kd - k, max(k, 0) : len(a) + min(k, 0)] = np.diagonal(a, k)
    return ab


def rail_weights(sysm: Monolithic, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Track DOF indices and Hermite weights (each of shape ``x.shape + (4,)``) of the rail deflection
    at the points ``x`` (the element choice of ``Monolithic.rail_functional``)."""
    nx = sysm.node_x
    e = np.clip(np.searchsorted(nx, x, side="right") - 1, 0, len(nx) - 2)
    idx = np.stack([sysm.node_w[e], sysm.node_r[e], sysm.node_w[e + 1], sysm.node_r[e + 1]], axis=-1) - 10
    le = nx[e + 1] - nx[e]
    return idx, np.moveaxis(hermite((x - nx[e]) / le, le), 0, -1)


def as_real(z: np.ndarray) -> np.ndarray:
    """Complex columns (…, n_freq) as real (cos, sin) column pairs (…, 2 n_freq), no copy."""
    return np.ascontiguousarray(z).view(np.float64)


def rail_at(q: np.ndarray, idx: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``Nᵀ q`` for the contacts (idx, w of shape (4, 4)) or a point (shape (4,))."""
    return np.einsum("...k,...kc->...c", w, q[idx])


def march(case: pt.Case, freqs: np.ndarray, dtype: type = np.float64) -> dict[str, np.ndarray]:
    """Pseudo responses of :data:`OUTPUTS` at the frequencies ``plan.omega[freqs]``, as real column
    pairs (shape ``(n_rec, 2 len(freqs))``): one worker's share of :func:`reference_pem`. ``dtype``:
    the precision of the march (its matrices, factor, state and contact terms; the model is
    assembled and the start computed in double), ``np.float32`` for the single-precision
    experiment of ``benches/single_precision.py``."""
    p = pt.plan(case, OUTPUTS)
    a = case.analysis
    sysm = assemble_monolithic(case)
    kh, dt, every, speed = sysm.kh, a.dt, a.output_every, p.speed
    a0, a1, a2 = 4 / dt**2, 2 / dt, 4 / dt
    omega = p.omega[freqs]
    n_freq, n_cols = len(omega), 2 * len(omega)
    amp = np.sqrt(case.irregularity.temporal_psd(omega, speed))
    offsets = np.array(case.vehicle.wheel_offsets)
    lags = offsets / speed

    # constant matrices: vehicle dense 10×10, track banded Cholesky and one CSR [M C]
    mv, cv, kv = (m[:10, :10] for m in (sysm.M, sysm.C, sysm.K))
    mt, ct, kt = (m[10:, 10:] for m in (sysm.M, sysm.C, sysm.K))
    nt = len(mt)
    kd = max(bandwidth(m) for m in (mt, ct, kt))
    chol_t = sla.cholesky_banded(
        upper_banded(kt + a1 * ct + a0 * mt, kd).astype(dtype), lower=False, check_finite=False
    )
    (pbtrs,) = sla.get_lapack_funcs(("pbtrs",), (chol_t,))
    (gemm,) = sla.get_blas_funcs(("gemm",), (chol_t,))
    av_inv = np.linalg.inv(kv + a1 * cv + a0 * mv).astype(dtype)
    mv, cv = mv.astype(dtype), cv.astype(dtype)
    av_inv_e, gv = av_inv[:, WHEELS], av_inv[WHEELS, WHEELS]  # A_v⁻¹ E and Eᵀ A_v⁻¹ E
    mc_csr = sp.csr_matrix(np.hstack([mt, ct]).astype(dtype))

    def solve_t(b: np.ndarray) -> np.ndarray:
        """``A_t⁻¹ b`` in place for a Fortran-order ``b`` (all its columns in one dpbtrs)."""
        x, info = pbtrs(chol_t, b, lower=0, overwrite_b=1)
        assert info == 0 and x is b, info
        return x

    # contacts of all steps (frequency independent): DOFs, weights, Y columns, Schur inverses
    steps = np.arange(p.n_steps + 1)
    idx, w = rail_weights(sysm, (p.lead_start + speed * steps * dt)[:, None] - offsets)  # (steps, 4, 4)
    rail, loc = np.unique(idx, return_inverse=True)  # the rail DOFs the wheels touch
    loc = loc.reshape(idx.shape)
    e_rail = np.zeros((nt, len(rail)), dtype, order="F")
    e_rail[rail, np.arange(len(rail))] = 1
    z_t = np.ascontiguousarray(solve_t(e_rail).T)  # rows: A_t⁻¹ e_d of the rail DOFs (rows to gather)
    g = z_t[:, rail]  # e_dᵀ A_t⁻¹ e_d' between rail DOFs
    nty = np.einsum("nck,nckdl,ndl->ncd", w, g[loc[:, :, :, None, None], loc[:, None, None, :, :]], w)
    schur_inv = np.linalg.inv(np.eye(4) / kh + gv + nty).astype(dtype)  # (steps, 4, 4)

    def y_t(n: int) -> np.ndarray:
        """``Yᵀ = (A_t⁻¹ N)ᵀ`` (4 × nt) at step n from the precomputed rail columns."""
        return np.einsum("ck,ckj->cj", w[n], z_t[loc[n]])

    def irregularity(n: int) -> np.ndarray:
        """Pseudo irregularity ``r̃_j = α_k e^{iω_k (t − t_j)}`` under the 4 wheels, real columns."""
        return as_real(amp * np.exp(1j * np.outer(n * dt - lags, omega)))

    obs_idx, obs_w = rail_weights(sysm, np.array(a.observation_points[0]))
    obs_w = obs_w.astype(dtype)
    r = irregularity(0)
    nmat = np.zeros((nt, 4))  # N at t = 0
    nmat[idx[0].T, np.arange(4)] = w[0].T

    # initial state
    xt, vt, at = (np.empty((nt, n_cols), dtype) for _ in range(3))
    if a.start == "steady":
        # coupled harmonic state, contacts frozen at t = 0, at Newmark's discrete frequency
        s = 1j * (2 / dt) * np.tan(omega * dt / 2)
        mb, cb, kb = (general_banded(m, kd) for m in (mt, ct, kt))
        r0 = r.view(np.complex128)
        xt_c = np.empty((nt, n_freq), complex)
        xv_c = np.empty((10, n_freq), complex)
        for k, sk in enumerate(s):
            y = sla.solve_banded((kd, kd), sk**2 * mb + sk * cb + kb, nmat, check_finite=False)
            zv_inv = np.linalg.inv(sk**2 * mv + sk * cv + kv)
            schur = np.eye(4) / kh + zv_inv[WHEELS, WHEELS] + nmat.T @ y
            lam = np.linalg.solve(schur, -r0[:, k])
            xv_c[:, k] = -zv_inv[:, WHEELS] @ lam
            xt_c[:, k] = y @ lam
        for q, f in ((xt, 1), (vt, s), (at, s**2)):
            q[...] = as_real(f * xt_c)
        xv, vv, av = (as_real(f * xv_c).astype(dtype) for f in (1, s, s**2))
    elif a.start == "rest":
        # zero state, M a0 = f0 with f0 = k_h g r (g = e_w − N)
        xt[...], vt[...] = 0, 0
        xv, vv = np.zeros((10, n_cols), dtype), np.zeros((10, n_cols), dtype)
        fv = np.zeros((10, n_cols))
        fv[WHEELS] = kh * r
        av = np.linalg.solve(mv, fv).astype(dtype)
        at[...] = sla.cho_solve_banded((sla.cholesky_banded(upper_banded(mt, kd)), False), -kh * nmat @ r)
    else:
        raise ValueError(f"start: {a.start!r} not supported here (steady, rest)")

    n_rec = p.n_steps // every + 1
    rec = {name: np.empty((n_rec, n_cols)) for name in OUTPUTS}

    def record(i: int, lam: np.ndarray) -> None:
        rec["wheel_rail_force_1"][i], rec["wheel_rail_force_2"][i] = lam[0], lam[1]
        rec["car_body_acceleration"][i] = av[0]
        rec["rail_acceleration"][i] = rail_at(at, obs_idx, obs_w)
        rec["rail_displacement"][i] = rail_at(xt, obs_idx, obs_w)

    record(0, kh * (xv[WHEELS] - rail_at(xt, idx[0], w[0]) - r))
    # work arrays: the history terms stacked for the one [M C] product (C order, as scipy.sparse
    # wants), the solve's right-hand side / solution in Fortran order (as dpbtrs wants), a scratch
    hist = np.empty((2 * nt, n_cols), dtype)
    hm, hc = hist[:nt], hist[nt:]
    xt_new = np.empty((nt, n_cols), dtype, order="F")
    tmp = np.empty((nt, n_cols), dtype)
    w = w.astype(dtype)  # the contact weights of the steps in the march's precision (the start used double)
    for n in range(1, p.n_steps + 1):
        # history right-hand sides b = M hm + C hc, hm = a0 x + a2 v + a, hc = a1 x + v
        np.multiply(xt, a0, out=hm)
        hm += np.multiply(vt, a2, out=tmp)
        hm += at
        np.multiply(xt, a1, out=hc)
        hc += vt
        xt_new[...] = mc_csr @ hist
        hmv, hcv = a0 * xv + a2 * vv + av, a1 * xv + vv
        xv_new = av_inv @ (mv @ hmv + cv @ hcv)
        # uncoupled predictions, then the exact contact forces λ by the 4×4 Schur complement
        solve_t(xt_new)
        r = irregularity(n).astype(dtype, copy=False)
        lam = schur_inv[n] @ (xv_new[WHEELS] - rail_at(xt_new, idx[n], w[n]) - r)
        gemm(1.0, y_t(n).T, lam, 1.0, xt_new, overwrite_c=1)  # x_t⁰ += Y λ in place (no temporary)
        xv_new -= av_inv_e @ lam
        # Newmark update, a' = a0 (x' − x) − a2 v − a = a0 x' − hm and v' = a1 (x' − x) − v = a1 x' − hc
        xt[...] = xt_new  # back to C order: the history terms above are formed row-wise for the product
        np.multiply(xt, a0, out=at)
        at -= hm
        np.multiply(xt, a1, out=vt)
        vt -= hc
        xv, vv, av = xv_new, a1 * xv_new - hcv, a0 * xv_new - hmv
        if n % every == 0:
            record(n // every, lam)
    return rec


def reference_pem(case: pt.Case, workers: int = 2, dtype: type = np.float64) -> dict[str, np.ndarray]:
    """Pseudo responses ``ũ(t, ω_k)`` (shape ``(n_time, n_freq)``, complex) of :data:`OUTPUTS`, the
    frequencies split between ``workers`` processes, marched in ``dtype``."""
    chunks = [c for c in np.array_split(np.arange(len(pt.plan(case, OUTPUTS).omega)), workers) if len(c)]
    if len(chunks) == 1:
        parts = [march(case, chunks[0], dtype)]
    else:
        # one BLAS thread per worker: the variables must be in the environment the spawned process
        # starts with, as BLAS reads them when numpy is first imported
        saved = {k: os.environ.get(k) for k in BLAS_THREADS}
        os.environ.update(dict.fromkeys(BLAS_THREADS, "1"))
        try:
            with ProcessPoolExecutor(len(chunks), mp_context=mp.get_context("spawn")) as pool:
                parts = list(pool.map(march, [case] * len(chunks), chunks, [dtype] * len(chunks)))
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
    return {name: np.hstack([part[name] for part in parts]).view(np.complex128) for name in OUTPUTS}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-freq", type=int, default=200, help="frequency points (200: the paper base case)")
    ap.add_argument("--threads", type=int, default=None, help="threads of pt.pem (default: all cores)")
    ap.add_argument("--start", choices=("steady", "rest"), default="steady", help="start of both runs")
    ap.add_argument("--workers", type=int, default=2, help="processes of the reference (default: 2)")
    ap.add_argument(
        "--core-runs", type=int, default=3, help="runs of pt.pem: one before the reference, the rest after (default: 3)"
    )
    args = ap.parse_args()
    if args.workers < 1:
        ap.error("--workers must be at least 1")
    if args.core_runs < 1:
        ap.error("--core-runs must be at least 1")
    warnings.simplefilter("ignore", UserWarning)  # the German spectrum's validity band note

    case = paper_case(args.n_freq, args.start)
    p = pt.plan(case, OUTPUTS)
    blas = {k: os.environ[k] for k in BLAS_THREADS if k in os.environ}
    print(
        f"paper base case: {args.n_freq} frequencies ({2 * args.n_freq} real columns), {p.n_steps} steps, "
        f"start {args.start!r}, {os.cpu_count()} cores"
    )
    workers = (
        f"{args.workers} worker processes, 1 BLAS thread each"
        if args.workers > 1
        else f"in process, BLAS threads {blas or 'library default (up to all cores)'}"
    )
    print(
        f"reference: numpy {np.__version__}, scipy {__import__('scipy').__version__}, {workers}; "
        f"pt.pem threads: {args.threads or 'all'}"
    )

    def core_run() -> tuple[pt.PemResult, float]:
        t0 = time.perf_counter()
        r = pt.pem(case, outputs=list(OUTPUTS), threads=args.threads)
        return r, time.perf_counter() - t0

    # the reference's long run averages the host's other load over its minutes; one short core
    # run samples a moment of it: the core runs before and after the reference, and the ratio
    # takes their median
    res, t_first = core_run()
    t0 = time.perf_counter()
    want = reference_pem(case, args.workers)
    t_ref = time.perf_counter() - t0
    t_core = [t_first] + [core_run()[1] for _ in range(args.core_runs - 1)]
    median = statistics.median(t_core)

    print(f"numpy/scipy reference: {t_ref:9.3f} s")
    print(
        f"pt.pem               : {median:9.3f} s median of {len(t_core)} runs, one before and "
        f"{len(t_core) - 1} after the reference ({', '.join(f'{t:.3f}' for t in t_core)} s)"
    )
    print(
        f"ratio reference / pt.pem: {t_ref / median:.1f}x (median; "
        f"{t_ref / max(t_core):.1f}x–{t_ref / min(t_core):.1f}x over the runs)"
    )
    print(f"{'output':24s} {'max|diff|/peak':>15s} {'worst per-frequency':>20s}")
    ok = True
    for name in OUTPUTS:
        got, ref_u = res.pseudo(name), want[name]
        diff, size = np.abs(got - ref_u), np.abs(ref_u)
        rel = float(diff.max() / size.max())
        per_freq = float((diff.max(axis=0) / size.max(axis=0)).max())
        ok &= rel < RTOL or name not in CHECKED
        print(f"{name:24s} {rel:15.2e} {per_freq:20.2e}{'  (checked)' if name in CHECKED else ''}")
    print(f"agreement to round-off (checked outputs < {RTOL:g} of the peak): {'yes' if ok else 'NO'}")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
