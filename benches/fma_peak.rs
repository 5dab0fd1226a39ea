//! The machine's fp64 peak, measured the way the kernel computes: independent FMA chains on
//! [`Lane`]s (`[f64; 8]`: one AVX-512 register, two AVX2 ones), one chain per accumulator,
//! enough chains to cover the FMA latency on every FMA unit, compiled for the instruction set the
//! march runs on (`pemtrack::simd::selected()`: the best the CPU has, or `PEMTRACK_SIMD`).
//! `cargo bench --bench fma_peak [-- REPS]` prints the fastest and the median of `REPS` short
//! measurements on one thread and on all threads at once (the fastest is the peak: other load on
//! a shared machine only ever lowers a measurement).

use pemtrack::scalar::{Lane, LANES};
use pemtrack::simd::{self, SimdPath};
use std::hint::black_box;
use std::time::Instant;

/// Independent accumulators (`Lane`s): 2 FMA units × 4 cycles latency need 8 vector chains. On
/// AVX-512 a chain is one of 32 registers and 16 leave slack; on AVX2 it is two of 16, and more
/// than 6 chains spill to memory (16 measured 21 GFLOP/s a core on the development machine's
/// AVX2 path, 4 twice that).
const CHAINS_AVX512: usize = 16;
const CHAINS_AVX2: usize = 4;
/// FMAs a chain per measurement (about 50 ms at 80 GFLOP/s).
const ITERS: usize = 8_000_000;

/// `x · m + a`, lane by lane: one vector FMA.
#[inline(always)]
fn fma(x: Lane, m: &Lane, a: &Lane) -> Lane {
    std::array::from_fn(|q| x[q].mul_add(m[q], a[q]))
}

/// GFLOP/s of one measurement on the calling thread, on the march's instruction set.
fn measure() -> f64 {
    match simd::selected().expect("PEMTRACK_SIMD") {
        // SAFETY: `selected` returns a path only where the CPU has its features
        #[cfg(target_arch = "x86_64")]
        SimdPath::Avx512 => unsafe { measure_avx512() },
        #[cfg(target_arch = "x86_64")]
        SimdPath::Avx2 => unsafe { measure_avx2() },
        _ => measure_chains::<CHAINS_AVX512>(),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx512dq,avx2,fma")]
unsafe fn measure_avx512() -> f64 {
    measure_chains::<CHAINS_AVX512>()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn measure_avx2() -> f64 {
    measure_chains::<CHAINS_AVX2>()
}

/// `CHAINS` (4 or 16) independent chains.
#[inline(always)]
fn measure_chains<const CHAINS: usize>() -> f64 {
    let (m, a) = (black_box([1.000_000_1; LANES]), black_box([1e-9; LANES]));
    // one local a chain: a loop over an array of chains gets vectorised across the chains
    macro_rules! chains {
        ($($x:ident)*) => {{
            $(let mut $x: Lane = black_box([1.0; LANES]);)*
            for _ in 0..ITERS {
                $($x = fma($x, &m, &a);)*
            }
            [$($x),*]
        }};
    }
    let t = Instant::now();
    if CHAINS == 4 {
        black_box(chains!(c0 c1 c2 c3));
    } else {
        black_box(chains!(c0 c1 c2 c3 c4 c5 c6 c7 c8 c9 c10 c11 c12 c13 c14 c15));
    }
    let secs = t.elapsed().as_secs_f64();
    (ITERS * CHAINS * LANES * 2) as f64 / secs / 1e9
}

/// Fastest and median of `reps` measurements, each the sum over `threads` threads run together.
fn peak(reps: usize, threads: usize) -> (f64, f64) {
    let mut v: Vec<f64> = (0..reps)
        .map(|_| {
            std::thread::scope(|s| {
                let hs: Vec<_> = (0..threads).map(|_| s.spawn(measure)).collect();
                hs.into_iter().map(|h| h.join().expect("thread")).sum()
            })
        })
        .collect();
    v.sort_by(f64::total_cmp);
    (v[reps - 1], v[reps / 2])
}

fn main() {
    let reps: usize = std::env::args()
        .filter_map(|a| a.parse().ok())
        .next()
        .unwrap_or(20);
    let all = std::thread::available_parallelism().map_or(1, |n| n.get());
    let path = simd::selected().expect("PEMTRACK_SIMD");
    for threads in [1, all] {
        let (best, median) = peak(reps, threads);
        println!(
            "fp64 FMA peak, {threads} thread(s): {best:.1} GFLOP/s fastest, {median:.1} median of {reps} ({} chains of {LANES}-wide FMAs, {} path)",
            if path == SimdPath::Avx2 { CHAINS_AVX2 } else { CHAINS_AVX512 },
            path.name()
        );
        if all == 1 {
            break;
        }
    }
}
