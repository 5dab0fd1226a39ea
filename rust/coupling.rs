//! The part of each step's contact coupling that is the same for every column: the contact
//! points, the wheels' `Y_j = A_t⁻¹ N_j` and the factor of the contact Schur complement `S`
//! (see [`crate::stepper`] for the step that uses them), and its table over a run.
//!
//! The wheels' positions depend on the step alone, so every block of a run would work out the
//! same coupling at each step (in the paper's base case about 3 % of a block's march). Where a
//! run marches more blocks than it has threads, the table works it out once, in parallel over
//! the steps, and the blocks read it (about 9 kB a step for a car: 52 MB for the base case,
//! at most [`MAX_TABLE_BYTES`]);
//! where it would not fit the memory left to the set-up, or the run has a block a thread, each
//! block works it out itself, with the same operations, so the numbers do not depend on which
//! way it is done.

use crate::contact::Contacts;
use crate::dense::{band_lu_in_place, bandwidth, invert_into};
use crate::error::Result;
use crate::influence::{RailInfluence, WheelInfluence};
use crate::progress::Progress;
use crate::system::CoupledSystem;
use crate::track::RailPoint;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// The name the contact Schur complement's errors give it.
const SCHUR: &str = "contact Schur complement";

/// Bytes the table may take at most, whatever the memory limit leaves: beyond it (a run of
/// some 28 000 steps of a car) the blocks work the steps out themselves, 2–3 % slower, rather
/// than hold gigabytes for a long run.
pub const MAX_TABLE_BYTES: f64 = 256.0 * 1024.0 * 1024.0;

/// Steps a task of the table's build works out in a row (each wheel's rail element is found
/// from its position at the previous step).
const TABLE_CHUNK: usize = 128;

/// What a step's coupling is made of: the system, the vehicle's `Eᵀ A_v⁻¹ E` (`n_w × n_w`,
/// row-major) and the track's influence vectors (absent on a rigid track).
#[derive(Clone, Copy)]
pub(crate) struct CouplingInputs<'a> {
    pub(crate) sys: &'a CoupledSystem,
    pub(crate) etqv: &'a [f64],
    pub(crate) influence: Option<&'a RailInfluence>,
}

/// The column-independent part of the coupling at one step.
#[derive(Clone, Debug)]
pub(crate) struct StepCoupling {
    /// the contact points (absent on a rigid track)
    pub(crate) contacts: Option<Contacts>,
    /// `Y_j` of the contact points
    pub(crate) wheels: WheelInfluence,
    /// `S`'s band LU where `schur_band` is `Some` (a train), else `S` overwritten
    pub(crate) schur: Vec<f64>,
    /// `Some(b)`: `schur` holds the band LU of `S` (half-bandwidth `b`) and `schur_inv` the
    /// reciprocals of `U`'s diagonal; `None`: `schur_inv` holds `S⁻¹`
    pub(crate) schur_inv: Vec<f64>,
    pub(crate) schur_band: Option<usize>,
}

impl StepCoupling {
    /// The coupling's buffers, with the contact points of step `n` (from which the next step's
    /// points are found).
    pub(crate) fn at_step(inp: &CouplingInputs, n: usize) -> Self {
        let nw = inp.sys.n_wheels();
        StepCoupling {
            contacts: inp.sys.track.as_ref().map(|t| Contacts::at(t, inp.sys, n)),
            wheels: WheelInfluence::empty(nw),
            schur: vec![0.0; nw * nw],
            schur_inv: vec![0.0; nw * nw],
            schur_band: None,
        }
    }

    /// The coupling of step `n`, in place: the contact points, `Y_j` and `S⁻¹` or its band LU.
    // inlined into each instruction-set version of the march and of the table's build
    #[inline(always)]
    pub(crate) fn compute(&mut self, inp: &CouplingInputs, n: usize) -> Result<()> {
        let sys = inp.sys;
        let kh = &sys.run.hertz_stiffness;
        let nw = kh.len();
        self.schur.copy_from_slice(inp.etqv);
        for (j, k) in kh.iter().enumerate() {
            self.schur[j * nw + j] += 1.0 / k;
        }
        if let (Some(c), Some(influence), Some(model)) =
            (&mut self.contacts, inp.influence, &sys.track)
        {
            c.refill(model, sys, n);
            self.wheels.assemble(influence, c);
            self.wheels.add_track_compliance(c, &mut self.schur);
        }
        // a car's wheels all couple through its bogies, so its S is dense: inverted, and each
        // column's λ = S⁻¹ g is one n_w × n_w product. A train's S is a band (wheels couple
        // within a car and, through the track, with their neighbours a few metres away): its
        // band LU (n_w·b² instead of n_w³, and 2·n_w·b a column instead of n_w²)
        let b = bandwidth(nw, &self.schur);
        if b + 1 < nw {
            self.schur_band = Some(b);
            band_lu_in_place(nw, b, &mut self.schur, &mut self.schur_inv, SCHUR)
        } else {
            self.schur_band = None;
            invert_into(nw, &mut self.schur, &mut self.schur_inv, SCHUR)
        }
    }

    /// Heap bytes this step holds.
    fn bytes(&self) -> usize {
        let f = std::mem::size_of::<f64>();
        // a point and its element hint (`Contacts`)
        let point = std::mem::size_of::<RailPoint>() + std::mem::size_of::<usize>();
        let points = self.contacts.as_ref().map_or(0, |c| c.points.len() * point);
        std::mem::size_of::<Self>()
            + self.wheels.bytes()
            + (self.schur.len() + self.schur_inv.len()) * f
            + points
    }
}

/// The coupling of every step of a run, `1..=n_steps`, shared read-only by all blocks.
#[derive(Debug)]
pub(crate) struct CouplingTable {
    steps: Vec<StepCoupling>,
}

impl CouplingTable {
    /// The table of steps `1..=n_steps`, in parallel over chunks of steps; `None` where it
    /// would need more than `budget` bytes or [`MAX_TABLE_BYTES`] (the blocks then work each
    /// step out themselves). Stops with [`crate::error::CoreError::Cancelled`] once `progress`
    /// is cancelled.
    pub(crate) fn build(
        inp: &CouplingInputs,
        n_steps: usize,
        budget: f64,
        progress: &Progress,
    ) -> Result<Option<Self>> {
        let budget = budget.min(MAX_TABLE_BYTES);
        // a rigid track's coupling is the same at every step: nothing to table
        if inp.influence.is_none() || Self::estimate(inp, n_steps)? as f64 > budget {
            return Ok(None);
        }
        let (used, over) = (AtomicU64::new(0), AtomicBool::new(false));
        let starts: Vec<usize> = (1..=n_steps).step_by(TABLE_CHUNK).collect();
        let chunks = starts
            .par_iter()
            .map(|&first| {
                progress.check()?;
                if over.load(Ordering::Relaxed) {
                    return Ok(Vec::new());
                }
                let last = (first + TABLE_CHUNK - 1).min(n_steps);
                let chunk = build_chunk(inp, first, last)?;
                let bytes: usize = chunk.iter().map(StepCoupling::bytes).sum();
                let total = used.fetch_add(bytes as u64, Ordering::Relaxed) + bytes as u64;
                if total as f64 > budget {
                    over.store(true, Ordering::Relaxed);
                }
                Ok(chunk)
            })
            .collect::<Result<Vec<_>>>()?;
        if over.load(Ordering::Relaxed) {
            return Ok(None);
        }
        Ok(Some(CouplingTable {
            steps: chunks.into_iter().flatten().collect(),
        }))
    }

    /// About the bytes the table of `n_steps` steps takes: `n_steps` times the largest of the
    /// first, middle and last steps' (a wheel near a rail end has a shorter influence window, so
    /// the first step alone would underestimate); 0 on a rigid track, which has no table.
    pub(crate) fn estimate(inp: &CouplingInputs, n_steps: usize) -> Result<usize> {
        if n_steps == 0 || inp.influence.is_none() {
            return Ok(0);
        }
        let mut largest = 0;
        for n in [1, n_steps.div_ceil(2), n_steps] {
            let mut step = StepCoupling::at_step(inp, n - 1);
            step.compute(inp, n)?;
            largest = largest.max(step.bytes());
        }
        Ok(largest.saturating_mul(n_steps))
    }

    /// The coupling of step `n` (`1..=n_steps`).
    #[inline(always)]
    pub(crate) fn at(&self, n: usize) -> &StepCoupling {
        &self.steps[n - 1]
    }

    /// Heap bytes the table holds.
    pub(crate) fn bytes(&self) -> usize {
        self.steps.iter().map(StepCoupling::bytes).sum()
    }
}

/// Steps `first..=last` of the table, each wheel's element found from the step before.
fn build_chunk(inp: &CouplingInputs, first: usize, last: usize) -> Result<Vec<StepCoupling>> {
    match crate::simd::selected() {
        // SAFETY: `selected` returns a path only where the CPU has its features
        #[cfg(target_arch = "x86_64")]
        Ok(crate::simd::SimdPath::Avx512) => unsafe { build_chunk_avx512(inp, first, last) },
        #[cfg(target_arch = "x86_64")]
        Ok(crate::simd::SimdPath::Avx2) => unsafe { build_chunk_avx2(inp, first, last) },
        _ => build_chunk_body(inp, first, last),
    }
}

/// [`build_chunk`] compiled for AVX-512 (see [`crate::simd`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx512dq,avx2,fma")]
unsafe fn build_chunk_avx512(
    inp: &CouplingInputs,
    first: usize,
    last: usize,
) -> Result<Vec<StepCoupling>> {
    build_chunk_body(inp, first, last)
}

/// [`build_chunk`] compiled for AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn build_chunk_avx2(
    inp: &CouplingInputs,
    first: usize,
    last: usize,
) -> Result<Vec<StepCoupling>> {
    build_chunk_body(inp, first, last)
}

#[inline(always)]
fn build_chunk_body(inp: &CouplingInputs, first: usize, last: usize) -> Result<Vec<StepCoupling>> {
    let mut cur = StepCoupling::at_step(inp, first - 1);
    let mut steps = Vec::with_capacity(last + 1 - first);
    for n in first..=last {
        cur.compute(inp, n)?;
        steps.push(cur.clone());
    }
    Ok(steps)
}
