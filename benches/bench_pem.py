"""Python benchmark of pemtrack: ``python benches/bench_pem.py [--quick] [--mc] [--peak]``.

Prints one table with, per run: wall time, time per DOF·step·column, GFLOP/s (from the core's
flop count of a step), with ``--peak`` the share of the machine's fp64 peak (measured by
``cargo bench --bench fma_peak`` in the same session), peak RSS (each run in its own process), and
the thread speed-up against one thread in the same session; then the measured cost exponents in
frequencies, track DOFs and time steps (one thread), and the PEM thread scaling beside the paper's
Table 1 (on a machine with 16 cores: ``--threads 1 2 4 6 8 16``). Every
run is repeated (``--repeat``, interleaved with the others; the small runs of the exponents at
least 5 times) and its fastest repetition reported, with the spread (slowest / fastest): machines
are shared and noisy, and other load only ever adds time.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import re
import subprocess
import sys
import warnings

import numpy as np

PAPER_TABLE_1 = {1: 2849.9, 2: 1679.4, 4: 841.4, 6: 532.3, 8: 399.0}  # s, 40 frequency points, 2.67 GHz


def _case(n_freq: int, n_slabs: int, dt: float):
    import pemtrack as pt

    case = pt.Case.paper()
    # a longer track keeps the paper's run (same start, same travel, same window): only the
    # DOF count changes
    extra = (n_slabs - case.track.n_slabs) * case.track.slab.length
    a = dataclasses.replace(
        case.analysis,
        n_freq=n_freq,
        dt=dt,
        end_clearance=case.analysis.end_clearance + extra,
        output_every=max(1, round(case.analysis.output_every * 2.5e-4 / dt)),
    )
    return dataclasses.replace(case, track=dataclasses.replace(case.track, n_slabs=n_slabs), analysis=a)


def child(spec: dict) -> dict:
    """One timed run (in a fresh process, so that ru_maxrss is this run's peak)."""
    import resource

    import pemtrack as pt

    warnings.simplefilter("ignore")
    case = _case(spec["n_freq"], spec["n_slabs"], spec["dt"])
    p = pt.plan(case)
    info = pt._core.system_info(p)
    if spec["kind"] == "pem":
        res = pt.pem(case, threads=spec["threads"])
        columns = 2 * case.analysis.n_freq
    else:
        res = pt.monte_carlo(case, n_samples=spec["n_samples"], threads=spec["threads"])
        columns = spec["n_samples"]
    work = info["n_track_dof"] * info["n_steps"] * columns
    return {
        **spec,
        "wall": res.wall_time,
        "dofs": info["n_track_dof"],
        "steps": info["n_steps"],
        "columns": columns,
        "ns_per_dof_step_col": res.wall_time / work * 1e9,
        "gflops": info["flops_per_column_step"] * info["n_steps"] * columns / res.wall_time / 1e9,
        "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }


def run_once(spec: dict) -> dict:
    out = subprocess.run(
        [sys.executable, __file__, "--child", json.dumps(spec)], check=True, capture_output=True, text=True
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def run_all(specs: list[dict], repeat: int) -> list[dict]:
    """Each spec `repeat` times, interleaved; the fastest repetition, with ``median`` (s, the median
    wall time of the repetitions) and ``spread`` = slowest / fastest."""
    reps: list[list[dict]] = [[] for _ in specs]
    for _ in range(repeat):
        for i, spec in enumerate(specs):
            reps[i].append(run_once(spec))
    best = []
    for rs in reps:
        fastest = min(rs, key=lambda r: r["wall"])
        walls = [r["wall"] for r in rs]
        best.append({**fastest, "median": float(np.median(walls)), "spread": max(walls) / fastest["wall"]})
    return best


def fma_peak() -> dict[int, float]:
    """GFLOP/s peak by thread count, the fastest of ``cargo bench --bench fma_peak``."""
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out = subprocess.run(
        ["cargo", "bench", "--quiet", "--bench", "fma_peak", "--", "20"],
        cwd=root,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    found = re.findall(r"(\d+) thread\(s\): ([0-9.]+) GFLOP/s fastest", out)
    if not found:
        raise RuntimeError(f"no peak in the output of the fma_peak bench:\n{out}")
    return {int(t): float(g) for t, g in found}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="40 frequencies instead of 200")
    ap.add_argument("--mc", action="store_true", help="also Monte Carlo with 500 samples")
    ap.add_argument("--threads", type=int, nargs="*", default=None, help="thread counts (default 1 and all)")
    ap.add_argument("--repeat", type=int, default=3, help="repetitions of each run (the fastest is reported)")
    ap.add_argument(
        "--peak",
        action="store_true",
        help="measure the fp64 peak (cargo bench --bench fma_peak) and report the share of it",
    )
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        print(json.dumps(child(json.loads(args.child))))
        return
    n_freq = 40 if args.quick else 200
    threads = args.threads or sorted({1, os.cpu_count() or 1})
    base = {"kind": "pem", "n_freq": n_freq, "n_slabs": 20, "dt": 2.5e-4}
    specs = [{**base, "threads": t} for t in threads]
    if args.mc:
        specs += [
            {"kind": "mc", "n_samples": 500, "n_freq": n_freq, "n_slabs": 20, "dt": 2.5e-4, "threads": t}
            for t in threads
        ]
    # cost exponents: d log(wall) / d log(size), one size doubled at a time, one thread
    small = {"kind": "pem", "n_freq": 64, "n_slabs": 20, "dt": 2.5e-4, "threads": 1}
    doubled = [
        ("frequencies", {**small, "n_freq": 128}, "columns"),
        ("track DOFs", {**small, "n_slabs": 40}, "dofs"),
        ("time steps", {**small, "dt": 1.25e-4}, "steps"),
    ]
    peak = fma_peak() if args.peak else {}
    rows = run_all(specs, args.repeat)
    # the small runs are cheap and noisier in proportion: more repetitions
    ref, *grown = run_all([small] + [d[1] for d in doubled], max(args.repeat, 5))
    print(f"best and median of {args.repeat} runs each, interleaved (speed-ups of both)\n")
    print(
        f"{'run':<28} {'threads':>7} {'wall s':>8} {'median s':>8} {'spread':>7} {'ns/DOF·step·col':>16} "
        f"{'GFLOP/s':>8} " + (f"{'% peak':>7} " if peak else "") + f"{'RSS MB':>7} {'speed-up':>8} {'median':>7}"
    )
    for r in rows:
        one = next(x for x in rows if x["kind"] == r["kind"] and x["threads"] == threads[0])
        label = (
            f"PEM {r['n_freq']} freq" if r["kind"] == "pem" else f"MC {r['n_samples']} samples"
        ) + f", {r['dofs']} DOF"
        # the peak of as many cores as the run has threads (measured for 1 and all threads)
        share = f"{100 * r['gflops'] / peak.get(r['threads'], r['threads'] * peak[1]):7.1f} " if peak else ""
        print(
            f"{label:<28} {r['threads']:>7} {r['wall']:8.2f} {r['median']:8.2f} {r['spread']:7.2f} "
            f"{r['ns_per_dof_step_col']:16.3f} {r['gflops']:8.1f} {share}{r['rss_mb']:7.0f} "
            f"{one['wall'] / r['wall']:8.2f} {one['median'] / r['median']:7.2f}"
        )

    if peak:
        print(
            "\nfp64 peak (cargo bench --bench fma_peak, fastest of 20): "
            + ", ".join(f"{g:.1f} GFLOP/s on {t} thread(s)" for t, g in sorted(peak.items()))
        )
    print(
        f"\ncost exponents (wall ∝ size^p, from doubling each size, 1 thread, best of {max(args.repeat, 5)};"
        " 1 means linear):"
    )
    for (name, _, key), r in zip(doubled, grown, strict=True):
        p = np.log(r["wall"] / ref["wall"]) / np.log(r[key] / ref[key])
        print(f"  {name:<12} p = {p:.2f}  ({ref[key]} -> {r[key]}: {ref['wall']:.2f} s -> {r['wall']:.2f} s)")
    print_scaling([r for r in rows if r["kind"] == "pem"])


def print_scaling(pem_rows: list[dict]) -> None:
    """This run's PEM thread scaling beside the paper's Table 1 (40 frequency points, 2.67 GHz)."""
    ours = {r["threads"]: r for r in pem_rows}
    one = ours.get(1)
    n_freq = pem_rows[0]["n_freq"]
    print(f"\nthread scaling beside the paper's Table 1 (here {n_freq} frequency points, the paper 40)")
    print(
        f"{'threads':>7} {'wall s':>8} {'s/freq':>8} {'speed-up':>8} {'effic.':>6}   "
        f"{'paper s':>8} {'s/freq':>7} {'speed-up':>8}"
    )
    for t in sorted(set(ours) | set(PAPER_TABLE_1)):
        mine = f"{'':>33}"
        if t in ours:
            w = ours[t]["wall"]
            gain = f"{one['wall'] / w:8.2f} {one['wall'] / w / t:6.2f}" if one else f"{'':>15}"
            mine = f"{w:8.2f} {w / n_freq:8.4f} {gain}"
        paper = (
            f"{PAPER_TABLE_1[t]:8.1f} {PAPER_TABLE_1[t] / 40:7.1f} {PAPER_TABLE_1[1] / PAPER_TABLE_1[t]:8.2f}"
            if t in PAPER_TABLE_1
            else ""
        )
        print(f"{t:>7} {mine}   {paper}")


if __name__ == "__main__":
    main()
