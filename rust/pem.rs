//! The non-stationary pseudo excitation method: frequencies in parallel blocks.
//!
//! For each circular frequency `ω_k` the pseudo irregularity under wheel `j` is
//! `r̃_j = α_k exp(iω_k (t − t_j))` with `α_k = sqrt(S_r(ω_k))`; the pseudo response `ũ(ω_k, t)`
//! of every output gives `S_uu(ω_k, t) = |ũ|²` (done in Python). Frequencies are independent,
//! so blocks of up to `block_columns / 2` frequencies (narrower where the instruction set marches
//! narrow rows faster, see [`crate::simd::SimdPath::march_lanes`]) march through all steps on
//! separate threads (what is left after the last whole round of blocks cut so that it does not
//! run with threads idle, see [`balanced_column_blocks`]); each block writes its own
//! frequencies' slice of the result, so the numbers do not depend on the thread count or the
//! split, and the result is the only copy of the responses.

use crate::block::{BlockState, Recorder};
use crate::error::{CoreError, Result};
use crate::excitation::PseudoExcitation;
use crate::harmonic::state_from_harmonics;
use crate::harmonic::unit_state;
use crate::outputs::OutputRequest;
use crate::progress::Progress;
use crate::scalar::{Lane, LANES};
use crate::schedule::{balanced_column_blocks, run_queued};
use crate::stepper::Stepper;
use crate::system::{CoupledSystem, Start};
use num_complex::Complex64 as C64;

/// Complex pseudo responses, `[frequency][output][time]` (a block's frequencies are one
/// contiguous slice).
#[derive(Clone, Debug)]
pub struct PemResult {
    pub n_outputs: usize,
    pub n_times: usize,
    pub n_freq: usize,
    pub data: Vec<C64>,
}

/// Writes a block's recorded lanes into its slice of the result: column `2i` is the real and
/// `2i + 1` the imaginary part of the block's frequency `i`.
struct BlockRecorder<'a> {
    n_out: usize,
    n_times: usize,
    n_freq: usize,
    nl: usize,
    data: &'a mut [C64],
}

impl Recorder for BlockRecorder<'_> {
    fn record(&mut self, k: usize, values: &[Lane]) {
        for i in 0..self.n_freq {
            let (cr, ci) = (2 * i, 2 * i + 1);
            for o in 0..self.n_out {
                let lane = |c: usize| values[o * self.nl + c / LANES][c % LANES];
                self.data[(i * self.n_out + o) * self.n_times + k] = C64::new(lane(cr), lane(ci));
            }
        }
    }
}

/// Runs PEM for circular frequencies `omegas` (rad/s) with amplitudes `sqrt(S_r)`.
pub fn run_pem(
    sys: &CoupledSystem,
    requests: &[OutputRequest],
    omegas: &[f64],
    amplitudes: &[f64],
    progress: &Progress,
) -> Result<PemResult> {
    if omegas.is_empty() || omegas.len() != amplitudes.len() {
        return Err(CoreError::Internal(
            "need as many amplitudes as frequencies (>= 1)".into(),
        ));
    }
    for (&w, &a) in omegas.iter().zip(amplitudes) {
        if !(w.is_finite() && w > 0.0 && a.is_finite() && a >= 0.0) {
            return Err(CoreError::invalid(
                "irregularity",
                format!("the frequency points (analysis.f_min..f_max) must be finite and > 0 and the spectrum's amplitudes finite and >= 0, got ω = {w}, α = {a}"),
            ));
        }
    }
    // frequencies are independent, so the block width changes no number (tested): PEM marches
    // in the width the instruction set runs fastest, within `block_columns`
    let width = crate::simd::march_columns(sys.run.block_columns)?;
    run_pem_in_blocks(sys, requests, omegas, amplitudes, width, progress)
}

/// [`run_pem`] in blocks of up to `width` columns (8, 16, 24 or 32).
fn run_pem_in_blocks(
    sys: &CoupledSystem,
    requests: &[OutputRequest],
    omegas: &[f64],
    amplitudes: &[f64],
    width: usize,
    progress: &Progress,
) -> Result<PemResult> {
    let blocks = balanced_column_blocks(2 * omegas.len(), width, rayon::current_num_threads());
    // the set-up first, then the march of every block
    progress.set_total(Stepper::setup_work(sys) + (blocks.len() * sys.run.n_steps) as u64);
    let mut stepper = Stepper::new(sys, requests, progress)?;
    if blocks.len() > rayon::current_num_threads() {
        stepper.tabulate_couplings(progress)?;
    }
    let n_times = sys.n_output_times();
    let n_out = stepper.n_outputs();

    let n_freq = omegas.len();
    let mut data = zeroed_complex(n_freq * n_out * n_times);
    let mut slices = Vec::with_capacity(blocks.len());
    let mut rest = data.as_mut_slice();
    for blk in &blocks {
        let (head, tail) = rest.split_at_mut(blk.count / 2 * n_out * n_times);
        slices.push(head);
        rest = tail;
    }

    let lags = sys.wheel_lags();
    run_queued(blocks.iter().zip(slices).collect(), |(blk, slice)| {
        let nl = blk.nl;
        let (k0, k1) = (blk.first / 2, (blk.first + blk.count) / 2);
        let (w, a) = (&omegas[k0..k1], &amplitudes[k0..k1]);
        let st = match sys.run.start {
            Start::Steady => {
                let states = w
                    .iter()
                    .map(|&wk| progress.check().and_then(|()| unit_state(sys, wk)))
                    .collect::<Result<Vec<_>>>()?;
                // cos column: Re(α X); sin column: Im(α X) = Re(−iα X)
                state_from_harmonics(stepper.n_track(), nl, &states, &|col, k| match (
                    col / 2 == k,
                    col % 2,
                ) {
                    (true, 0) => C64::new(a[k], 0.0),
                    (true, _) => C64::new(0.0, -a[k]),
                    _ => C64::new(0.0, 0.0),
                })
            }
            _ => BlockState::zeros(stepper.n_vehicle(), stepper.n_track(), nl),
        };
        let mut input = PseudoExcitation::new(w, a, &lags, sys.run.dt, sys.run.start, nl);
        let mut rec = BlockRecorder {
            n_out,
            n_times,
            n_freq: blk.count / 2,
            nl,
            data: slice,
        };
        let rest = sys.run.start != Start::Steady;
        stepper.march(st, rest, &mut input, &mut rec, progress)
    })?;
    Ok(PemResult {
        n_outputs: n_out,
        n_times,
        n_freq,
        data,
    })
}

/// `len` complex zeros from a zeroed allocation: the system hands out zero pages on first touch,
/// where writing the zeros first (`vec![C64::new(0.0, 0.0); len]`, the result of the base case
/// is 89 MB) cost a serial pass over the result before the march.
fn zeroed_complex(len: usize) -> Vec<C64> {
    let n = len.checked_mul(2).expect("capacity overflow");
    let mut parts = std::mem::ManuallyDrop::new(vec![0.0f64; n]);
    assert_eq!(parts.capacity(), n, "vec! allocates exactly");
    // SAFETY: `Complex64` is `repr(C)` of two `f64` (size 16, alignment 8, all-zero bits are
    // 0 + 0i); the allocation of `2 len` zeroed `f64` (capacity `2 len`, asserted) is one of
    // `len` of them with capacity `len`: the same size and alignment
    unsafe { Vec::from_raw_parts(parts.as_mut_ptr().cast::<C64>(), len, len) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::paper;

    /// No requested outputs is an empty result, not a division by zero in the recorder.
    #[test]
    fn no_outputs_give_an_empty_result() {
        let sys = CoupledSystem::new(
            &paper::vehicle().layout().unwrap(),
            Some(&paper::track_layout()),
            &paper::run(8),
        )
        .expect("paper system");
        let res = run_pem(&sys, &[], &[10.0, 20.0], &[1e-3, 1e-3], &Progress::new())
            .expect("a run without outputs");
        assert_eq!((res.n_outputs, res.n_freq), (0, 2));
        assert!(res.data.is_empty());
    }

    /// The steps' couplings give bitwise the same pseudo responses whether they come from the
    /// table of the run or each block works them out (the table dropped by a set-up memory
    /// limit it does not fit), for a car (`S⁻¹`) and a 3-car train (`S`'s band LU).
    #[test]
    fn the_coupling_table_changes_no_number() {
        let requests = [
            OutputRequest::ContactForce { wheel: 1 },
            OutputRequest::Track {
                layer: "rail".into(),
                x: 61.875,
                quantity: crate::outputs::Quantity::Displacement,
            },
        ];
        let car = paper::vehicle().layout().unwrap();
        let train = crate::vehicle::VehicleLayout::train(
            &[car.clone(), car.clone(), car.clone()],
            &[0.0, 25.0, 50.0],
        )
        .expect("train");
        // 10 frequencies in blocks of 8 columns on one thread: more blocks than threads
        let omegas: Vec<f64> = (0..10).map(|k| 3.0 + 19.0 * k as f64).collect();
        let amps = vec![1e-3; omegas.len()];
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .expect("pool");
        for (vehicle, behind) in [(car, 0.0), (train, 50.0)] {
            // the rear car's rear wheel where the car's is in the paper's run
            let mut run = paper::run(300);
            run.lead_start += behind;
            let mut sys =
                CoupledSystem::new(&vehicle, Some(&paper::track_layout()), &run).expect("system");
            let tabled = |sys: &CoupledSystem| {
                let mut s = Stepper::new(sys, &requests, &Progress::new()).expect("stepper");
                s.tabulate_couplings(&Progress::new()).expect("table");
                (s.coupling_table_bytes(), s.influence_bytes())
            };
            let run_on_one = |sys: &CoupledSystem| {
                pool.install(|| {
                    run_pem_in_blocks(sys, &requests, &omegas, &amps, 8, &Progress::new())
                        .expect("PEM")
                        .data
                })
            };
            let (table, influence) = tabled(&sys);
            assert!(
                table > 0 && influence > 0,
                "table {table} B, influence {influence} B"
            );
            let with_table = run_on_one(&sys);
            sys.run.setup_memory_limit = (influence + table / 2) as f64;
            assert_eq!(tabled(&sys).0, 0, "the table does not fit");
            let without = run_on_one(&sys);
            assert!(with_table.iter().any(|z| z.norm() > 0.0));
            let bits = |d: &[C64]| -> Vec<(u64, u64)> {
                d.iter().map(|z| (z.re.to_bits(), z.im.to_bits())).collect()
            };
            assert!(
                bits(&with_table) == bits(&without),
                "{} wheels",
                sys.n_wheels()
            );
        }
    }

    /// A column's numbers do not depend on the block it is marched in: blocks of 8, 16, 24 and
    /// 32 columns (rows of 1, 2, 3 and 4 lanes, and a last block narrower than the others) give
    /// bitwise the same pseudo responses.
    #[test]
    fn the_block_width_changes_no_number() {
        let requests = [
            OutputRequest::ContactForce { wheel: 0 },
            OutputRequest::Track {
                layer: "rail".into(),
                x: 61.875,
                quantity: crate::outputs::Quantity::Acceleration,
            },
        ];
        let omegas: Vec<f64> = (0..20).map(|k| 2.0 + 9.0 * k as f64).collect();
        let amps = vec![1e-3; omegas.len()];
        let sys = CoupledSystem::new(
            &paper::vehicle().layout().unwrap(),
            Some(&paper::track_layout()),
            &paper::run(64),
        )
        .expect("paper system");
        // one thread: the plain split, [32, 8], [24, 16], [16, 16, 8] and 5 × 8 columns (more
        // threads cut blocks further, and the layouts could coincide)
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .expect("pool");
        let run_with = |width: usize| {
            pool.install(|| {
                run_pem_in_blocks(&sys, &requests, &omegas, &amps, width, &Progress::new())
                    .expect("PEM")
                    .data
            })
        };
        let wide = run_with(32);
        assert!(wide.iter().any(|z| z.norm() > 0.0));
        for width in [8, 16, 24] {
            assert!(run_with(width) == wide, "block of {width} columns");
        }
    }
}
