//! Monte Carlo simulation: irregularity samples through the same march as PEM.
//!
//! Samples are columns; blocks of `block_columns` samples march in parallel. Each block keeps
//! running sums of `u` and `u²` per output and output time over its samples; the sums of the
//! blocks are added in block order, and the phases come from a counter-based generator, so the
//! ensemble statistics are bitwise the same for any thread count.
//!
//! A block is also the unit of work of a run spread over several processes or machines: a part
//! of the ensemble (whole blocks from `first_sample`) returns its blocks one by one
//! ([`run_monte_carlo_blocks`]), and adding them in block order ([`McResult::from_blocks`])
//! gives bitwise the statistics of the whole ensemble run at once.

use crate::block::{BlockState, Recorder};
use crate::error::{CoreError, Result};
use crate::excitation::SampledIrregularity;
use crate::harmonic::unit_state;
use crate::harmonic::{harmonic_basis, state_from_basis};
use crate::outputs::OutputRequest;
use crate::progress::Progress;
use crate::scalar::{Lane, LANES};
use crate::schedule::{column_blocks, run_queued, ColumnBlock};
use crate::stepper::Stepper;
use crate::system::{CoupledSystem, Start};
use num_complex::Complex64 as C64;
use rayon::prelude::*;

/// What a Monte Carlo run is asked for.
#[derive(Clone, Debug)]
pub struct McSettings {
    /// samples of this run
    pub n_samples: usize,
    /// index of this run's first sample in the ensemble (a multiple of the block width, so
    /// that the run's blocks are those of the whole ensemble); 0 for a whole ensemble
    pub first_sample: usize,
    pub seed: u64,
    /// indices (into the output requests) whose sample histories are kept
    pub keep: Vec<usize>,
    /// |P_j| above `contact_limit[j]` (N) is reported as a loss of linearity (the static wheel
    /// load P0 of each wheel)
    pub contact_limit: Vec<f64>,
}

/// What one block of samples produced: the sums over its samples, its kept histories
/// (`[kept output][time][sample]`) and its linearity report.
#[derive(Clone, Debug)]
pub struct McBlock {
    pub count: usize,
    pub sum: Vec<f64>,
    pub sum_sq: Vec<f64>,
    pub samples: Vec<f64>,
    pub exceed_steps: Vec<u32>,
    pub exceed_per_step: Vec<u32>,
}

/// Ensemble statistics, `[time][output]`, and the linearity report.
#[derive(Clone, Debug)]
pub struct McResult {
    pub n_outputs: usize,
    pub n_times: usize,
    pub n_samples: usize,
    pub sum: Vec<f64>,
    pub sum_sq: Vec<f64>,
    /// kept histories, `[kept output][time][sample]`
    pub samples: Vec<f64>,
    /// per sample: number of steps where some |P_j| exceeded the limit
    pub exceed_steps: Vec<u32>,
    /// per step: number of samples exceeding
    pub exceed_per_step: Vec<u32>,
}

/// Records a block's samples, marched as one or more sub-blocks in column order (see
/// [`run_monte_carlo_blocks`]): the sub-block now marching is columns `offset .. offset + sub`
/// of the block, in rows of `nl` lanes.
struct McRecorder<'a> {
    n_out: usize,
    nl: usize,
    offset: usize,
    sub: usize,
    count: usize,
    keep: &'a [usize],
    n_times: usize,
    limit: &'a [f64],
    n_wheels: usize,
    sum: Vec<f64>,
    sum_sq: Vec<f64>,
    samples: Vec<f64>,
    exceed_steps: Vec<u32>,
    exceed_per_step: Vec<u32>,
}

impl Recorder for McRecorder<'_> {
    fn record(&mut self, k: usize, values: &[Lane]) {
        // the running sums go on from the previous sub-block's: the block's sums are the
        // samples added in column order from zero, as if the block marched at once
        for o in 0..self.n_out {
            let i = k * self.n_out + o;
            let (mut s, mut s2) = (self.sum[i], self.sum_sq[i]);
            for c in 0..self.sub {
                let v = values[o * self.nl + c / LANES][c % LANES];
                s += v;
                s2 += v * v;
            }
            (self.sum[i], self.sum_sq[i]) = (s, s2);
        }
        for (ki, &o) in self.keep.iter().enumerate() {
            for c in 0..self.sub {
                self.samples[(ki * self.n_times + k) * self.count + self.offset + c] =
                    values[o * self.nl + c / LANES][c % LANES];
            }
        }
    }

    fn contact_forces(&mut self, n: usize, lambda: &[Lane]) {
        for c in 0..self.sub {
            let over = (0..self.n_wheels)
                .any(|j| lambda[j * self.nl + c / LANES][c % LANES].abs() > self.limit[j]);
            if over {
                self.exceed_steps[self.offset + c] += 1;
                self.exceed_per_step[n] += 1;
            }
        }
    }
}

/// Runs the ensemble for frequencies `omegas` (rad/s) with amplitudes `a_k = sqrt(2 S_r Δω)`.
pub fn run_monte_carlo(
    sys: &CoupledSystem,
    requests: &[OutputRequest],
    omegas: &[f64],
    amplitudes: &[f64],
    settings: &McSettings,
    progress: &Progress,
) -> Result<McResult> {
    let blocks = run_monte_carlo_blocks(sys, requests, omegas, amplitudes, settings, progress)?;
    Ok(McResult::from_blocks(
        requests.len(),
        sys.n_output_times(),
        settings.keep.len(),
        sys.run.n_steps,
        blocks,
    ))
}

/// The blocks of samples `first_sample .. first_sample + n_samples`, in block order, each with
/// its own sums (see [`run_monte_carlo`]).
///
/// A block of `block_columns` samples marches as sub-blocks of the width its instruction set
/// runs fastest, in equal parts ([`crate::simd::sub_block_columns`]: on AVX2, whose registers
/// spill with rows of 32, two sub-blocks of 16 samples), one after the other; its sums go on
/// from one sub-block to the next in column order, so they are bitwise those of the block
/// marched at once (tested), on every path.
/// (A sample that diverges is reported by the first sub-block holding one: its step is the
/// earliest of that sub-block, not necessarily of the whole block.)
pub fn run_monte_carlo_blocks(
    sys: &CoupledSystem,
    requests: &[OutputRequest],
    omegas: &[f64],
    amplitudes: &[f64],
    settings: &McSettings,
    progress: &Progress,
) -> Result<Vec<McBlock>> {
    let width = crate::simd::sub_block_columns(sys.run.block_columns)?;
    run_monte_carlo_in(sys, requests, omegas, amplitudes, settings, width, progress)
}

/// [`run_monte_carlo_blocks`] with sub-blocks of up to `width` samples (8, 16, 24 or 32, at most
/// `block_columns`).
fn run_monte_carlo_in(
    sys: &CoupledSystem,
    requests: &[OutputRequest],
    omegas: &[f64],
    amplitudes: &[f64],
    settings: &McSettings,
    width: usize,
    progress: &Progress,
) -> Result<Vec<McBlock>> {
    if settings.n_samples == 0 {
        return Err(CoreError::invalid("n_samples", "must be >= 1"));
    }
    if !settings.first_sample.is_multiple_of(sys.run.block_columns) {
        return Err(CoreError::Internal(format!(
            "a part of an ensemble starts on a block boundary (a multiple of {}), got sample {}",
            sys.run.block_columns, settings.first_sample
        )));
    }
    if omegas.is_empty() || omegas.len() != amplitudes.len() {
        return Err(CoreError::Internal(
            "need as many amplitudes as frequencies (>= 1)".into(),
        ));
    }
    if settings.contact_limit.len() != sys.n_wheels() {
        return Err(CoreError::Internal(format!(
            "{} contact limits for {} wheels",
            settings.contact_limit.len(),
            sys.n_wheels()
        )));
    }
    if let Some(&bad) = settings.keep.iter().find(|&&o| o >= requests.len()) {
        return Err(CoreError::invalid(
            "keep",
            format!("output index {bad} out of range"),
        ));
    }
    let blocks = column_blocks(settings.n_samples, sys.run.block_columns);
    let subs_of = |blk: &ColumnBlock| column_blocks(blk.count, width);
    let n_steps = sys.run.n_steps;
    // the set-up first, then the march of every sub-block
    let marches: usize = blocks.iter().map(|b| subs_of(b).len()).sum();
    progress.set_total(Stepper::setup_work(sys) + (marches * n_steps) as u64);
    let mut stepper = Stepper::new(sys, requests, progress)?;
    if marches > rayon::current_num_threads() {
        stepper.tabulate_couplings(progress)?;
    }
    let n_times = sys.n_output_times();
    let n_out = stepper.n_outputs();

    // every block combines the same harmonic states: their real basis once, shared (the states
    // themselves are not kept)
    let basis = if sys.run.start == Start::Steady {
        let states = omegas
            .par_iter()
            .map(|&w| progress.check().and_then(|()| unit_state(sys, w)))
            .collect::<Result<Vec<_>>>()?;
        Some(harmonic_basis(stepper.n_track(), &states))
    } else {
        None
    };

    run_queued(blocks, |blk| {
        let count = blk.count;
        let mut rec = McRecorder {
            n_out,
            nl: 0,
            offset: 0,
            sub: 0,
            count,
            keep: &settings.keep,
            n_times,
            limit: &settings.contact_limit,
            n_wheels: sys.n_wheels(),
            sum: vec![0.0; n_times * n_out],
            sum_sq: vec![0.0; n_times * n_out],
            samples: vec![0.0; settings.keep.len() * n_times * count],
            exceed_steps: vec![0; count],
            exceed_per_step: vec![0; n_steps + 1],
        };
        for sub in subs_of(&blk) {
            let (n, nl) = (sub.count, sub.nl);
            let first = settings.first_sample + blk.first + sub.first;
            let mut input =
                SampledIrregularity::new(sys, omegas, amplitudes, settings.seed, first, n, nl);
            let st = if let Some(basis) = &basis {
                // r_s = Σ a_k Re(e^{i(φ_ks + Ω_k x_1(0))} e^{iω_k (t − t_j)}): combine unit states
                let lead = sys.wheel_positions(0)[0];
                state_from_basis(
                    stepper.n_vehicle(),
                    stepper.n_track(),
                    nl,
                    basis,
                    &|col, k| {
                        if col < n {
                            let (l, q) = (col / LANES, col % LANES);
                            let phi = C64::new(
                                input.cos_phi[k * nl + l][q],
                                input.sin_phi[k * nl + l][q],
                            );
                            phi * C64::from_polar(amplitudes[k], omegas[k] / sys.run.speed * lead)
                        } else {
                            C64::new(0.0, 0.0)
                        }
                    },
                )
            } else {
                BlockState::zeros(stepper.n_vehicle(), stepper.n_track(), nl)
            };
            (rec.nl, rec.offset, rec.sub) = (nl, sub.first, n);
            stepper.march(st, basis.is_none(), &mut input, &mut rec, progress)?;
        }
        Ok(McBlock {
            count,
            sum: rec.sum,
            sum_sq: rec.sum_sq,
            samples: rec.samples,
            exceed_steps: rec.exceed_steps,
            exceed_per_step: rec.exceed_per_step,
        })
    })
}

impl McResult {
    /// The ensemble of `blocks` (consecutive, in block order): sums added block after block,
    /// kept histories and per-sample reports side by side.
    pub fn from_blocks(
        n_outputs: usize,
        n_times: usize,
        n_keep: usize,
        n_steps: usize,
        blocks: impl IntoIterator<Item = McBlock>,
    ) -> Self {
        let blocks: Vec<McBlock> = blocks.into_iter().collect();
        let n_samples = blocks.iter().map(|b| b.count).sum();
        let mut res = McResult {
            n_outputs,
            n_times,
            n_samples,
            sum: vec![0.0; n_times * n_outputs],
            sum_sq: vec![0.0; n_times * n_outputs],
            samples: vec![0.0; n_keep * n_times * n_samples],
            exceed_steps: Vec::with_capacity(n_samples),
            exceed_per_step: vec![0; n_steps + 1],
        };
        let mut first = 0;
        for b in blocks {
            res.sum.iter_mut().zip(&b.sum).for_each(|(a, x)| *a += x);
            res.sum_sq
                .iter_mut()
                .zip(&b.sum_sq)
                .for_each(|(a, x)| *a += x);
            for ki in 0..n_keep {
                for t in 0..n_times {
                    let src = &b.samples[(ki * n_times + t) * b.count..][..b.count];
                    let dst = (ki * n_times + t) * n_samples + first;
                    res.samples[dst..dst + b.count].copy_from_slice(src);
                }
            }
            res.exceed_steps.extend(b.exceed_steps);
            res.exceed_per_step
                .iter_mut()
                .zip(&b.exceed_per_step)
                .for_each(|(a, x)| *a += x);
            first += b.count;
        }
        res
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::outputs::Quantity;
    use crate::paper;

    struct Fixture {
        sys: CoupledSystem,
        requests: Vec<OutputRequest>,
        omegas: Vec<f64>,
        amplitudes: Vec<f64>,
    }

    fn fixture() -> Fixture {
        let mut run = paper::run(96);
        // blocks of 8 samples: several blocks, the last one narrower
        run.block_columns = 8;
        let sys = CoupledSystem::new(
            &paper::vehicle().layout().unwrap(),
            Some(&paper::track_layout()),
            &run,
        )
        .expect("paper system");
        let requests = vec![
            OutputRequest::ContactForce { wheel: 0 },
            OutputRequest::Vehicle {
                dof: 0,
                quantity: Quantity::Acceleration,
            },
            OutputRequest::Track {
                layer: "rail".into(),
                x: 30.0,
                quantity: Quantity::Displacement,
            },
        ];
        let omegas: Vec<f64> = (0..6).map(|k| 20.0 + 150.0 * k as f64).collect();
        let amplitudes = vec![1e-4; omegas.len()];
        Fixture {
            sys,
            requests,
            omegas,
            amplitudes,
        }
    }

    fn settings(n_samples: usize, first_sample: usize) -> McSettings {
        McSettings {
            n_samples,
            first_sample,
            seed: 42,
            keep: vec![0, 1, 2],
            contact_limit: vec![3e4; 4],
        }
    }

    fn on_threads<T: Send>(threads: usize, work: impl FnOnce() -> T + Send) -> T {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool")
            .install(work)
    }

    fn ensemble(threads: usize, n_samples: usize) -> McResult {
        let f = fixture();
        on_threads(threads, || {
            run_monte_carlo(
                &f.sys,
                &f.requests,
                &f.omegas,
                &f.amplitudes,
                &settings(n_samples, 0),
                &Progress::new(),
            )
        })
        .expect("ensemble")
    }

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    fn assert_bitwise_equal(a: &McResult, b: &McResult) {
        assert_eq!(bits(&a.sum), bits(&b.sum));
        assert_eq!(bits(&a.sum_sq), bits(&b.sum_sq));
        assert_eq!(bits(&a.samples), bits(&b.samples));
        assert_eq!(a.exceed_steps, b.exceed_steps);
        assert_eq!(a.exceed_per_step, b.exceed_per_step);
    }

    /// A block marched as sub-blocks of 8, 16 or 24 samples (24 and then 8: unequal parts, as a
    /// run's last block may march) gives bitwise the sums, kept samples and exceedance counts
    /// of the block marched at once (blocks of 32 samples, the last of 8).
    #[test]
    fn sub_blocks_give_bitwise_the_blocks_statistics() {
        let mut f = fixture();
        f.sys.run.block_columns = 32;
        let blocks_of = |width: usize| {
            let b = run_monte_carlo_in(
                &f.sys,
                &f.requests,
                &f.omegas,
                &f.amplitudes,
                &settings(40, 0),
                width,
                &Progress::new(),
            )
            .expect("ensemble");
            McResult::from_blocks(f.requests.len(), f.sys.n_output_times(), 3, 96, b)
        };
        let whole = blocks_of(32);
        assert!(whole.exceed_steps.iter().any(|&e| e > 0), "some exceedance");
        for width in [8, 16, 24] {
            assert_bitwise_equal(&blocks_of(width), &whole);
        }
    }

    /// The block-ordered sums of `u` and `u²` against a plain sum over the kept sample
    /// histories: two orders of summing the same `n` values differ by at most
    /// `2 (n − 1) ε Σ|u|` (each is within `(n − 1) ε Σ|u|` of the exact sum).
    #[test]
    fn block_sums_equal_the_direct_sum_over_samples() {
        let n_samples = 21; // blocks of 8, 8 and 5
        let res = ensemble(2, n_samples);
        let tol = 2.0 * (n_samples - 1) as f64 * f64::EPSILON;
        let mut checked = 0;
        for o in 0..res.n_outputs {
            for t in 0..res.n_times {
                let u = &res.samples[(o * res.n_times + t) * n_samples..][..n_samples];
                let (mut s, mut s2, mut abs) = (0.0, 0.0, 0.0);
                for &v in u {
                    s += v;
                    s2 += v * v;
                    abs += v.abs();
                }
                let i = t * res.n_outputs + o;
                assert!(
                    (res.sum[i] - s).abs() <= tol * abs,
                    "output {o}, time {t}: {} vs {s}",
                    res.sum[i]
                );
                assert!(
                    (res.sum_sq[i] - s2).abs() <= tol * s2,
                    "output {o}, time {t}: {} vs {s2}",
                    res.sum_sq[i]
                );
                checked += usize::from(abs > 0.0);
            }
        }
        // the histories are not all zero (the comparison compares something)
        assert!(checked > res.n_outputs * res.n_times / 2);
        let exceeding: u32 = res.exceed_steps.iter().sum();
        assert_eq!(exceeding, res.exceed_per_step.iter().sum::<u32>());
    }

    /// Blocks finish in any order on two threads; their sums are added in block order, so the
    /// statistics are bitwise those of one thread.
    #[test]
    fn one_and_two_threads_give_bitwise_equal_statistics() {
        assert_bitwise_equal(&ensemble(1, 29), &ensemble(2, 29));
    }

    /// The ensemble run in parts of whole blocks (16, 8 and 5 samples, each part its own run
    /// with its own set-up) and added in block order is bitwise the ensemble run at once.
    #[test]
    fn parts_of_an_ensemble_add_up_bitwise_to_the_whole() {
        let f = fixture();
        let whole = ensemble(2, 29);
        let part = |first: usize, n: usize| {
            on_threads(1, || {
                run_monte_carlo_blocks(
                    &f.sys,
                    &f.requests,
                    &f.omegas,
                    &f.amplitudes,
                    &settings(n, first),
                    &Progress::new(),
                )
            })
            .expect("part of the ensemble")
        };
        let blocks = [part(0, 16), part(16, 8), part(24, 5)].concat();
        assert_eq!(blocks.len(), 4);
        let (n_out, n_times) = (whole.n_outputs, whole.n_times);
        let joined = McResult::from_blocks(n_out, n_times, 3, f.sys.run.n_steps, blocks);
        assert_eq!(joined.n_samples, 29);
        assert_bitwise_equal(&whole, &joined);
        // a part must start on a block boundary
        assert!(run_monte_carlo_blocks(
            &f.sys,
            &f.requests,
            &f.omegas,
            &f.amplitudes,
            &settings(5, 3),
            &Progress::new()
        )
        .is_err());
    }
}
