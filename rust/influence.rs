//! How the contact forces move the track: the influence vectors `g_d = A_t⁻¹ e_d` of the rail
//! DOFs (once per run), the wheels' `Y_j = A_t⁻¹ N_j` assembled from them at each step, and the
//! correction `Σ_j Y_j λ_j` of the track's uncoupled solve (see [`crate::stepper`] for the
//! coupled step that finds the forces `λ_j`).

use crate::banded::BandedCholesky;
use crate::contact::Contacts;
use crate::error::{CoreError, Result};
use crate::layout::RAIL;
use crate::progress::Progress;
use crate::scalar::{Lane, Row, LANES};
#[cfg(target_arch = "x86_64")]
use crate::simd::SimdPath;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};

/// Influence vectors `g_d = A_t⁻¹ e_d` of the rail DOFs, each kept on the index range where it
/// is not negligible.
#[derive(Clone, Debug, Default)]
pub(crate) struct RailInfluence {
    /// track DOF → column index (`u32::MAX`: not a rail DOF)
    column_of: Vec<u32>,
    lo: Vec<usize>,
    values: Vec<Vec<f64>>,
}

/// How far below the kept entries (`tolerance · max|g_d|`) a window's edges must be before the
/// part of `g_d` outside the window counts as zero: `2⁻⁶⁴`. What the dropped tail would add to
/// a kept entry is smaller still (it decays from the window's edge inwards), far below the
/// kept entry's last bit; the tests compare with the full solve bit for bit.
const TAIL_MARGIN: f64 = 1.0 / 18_446_744_073_709_551_616.0;

/// `A_t⁻¹ e_d` computed on a window `[lo, hi)` around `d` only, row by row with the same
/// operations as the full solve [`BandedCholesky::solve_one`].
///
/// The forward sweep of `e_d` is zero before row `d` and decays after it; the backward sweep
/// decays before `d`. The window's top `hi` starts at `d + width` and doubles until the last
/// [`BandedCholesky::reach`] entries of both sweeps there are below `TAIL_MARGIN · tolerance ·
/// max|g_d|` (or `hi` is the last row); the backward sweep stops once `reach` consecutive
/// entries are below the same bound. The cost is the window's length, which depends on how
/// fast a wheel's influence decays along the track and not on the track's length.
///
/// With `tolerance = 0` the bound is zero: the window ends where both sweeps have underflowed
/// to zero over a whole profile width, beyond which the full solve is exactly zero too, so the
/// window holds the full solve's every non-zero entry bit for bit. With `tolerance > 0` the
/// entries dropped are `2⁶⁴` times smaller than the smallest one kept.
///
/// `reach` is [`BandedCholesky::reach`] (worked out once per factor, not per column). `x` is a
/// zeroed scratch vector of the track's length; it is zero again on return (only the
/// window is touched). Returns `(lo, g[lo..hi], width)`: the entries above `tolerance ·
/// max|g_d|` and the width of the window above `d` that was needed.
fn windowed_column(
    factor: &BandedCholesky,
    reach: usize,
    d: usize,
    tolerance: f64,
    width: usize,
    x: &mut [f64],
) -> (usize, Vec<f64>, usize) {
    match crate::simd::selected() {
        // SAFETY: `selected` returns a path only where the CPU has its features
        #[cfg(target_arch = "x86_64")]
        Ok(SimdPath::Avx512) => unsafe {
            windowed_column_avx512(factor, reach, d, tolerance, width, x)
        },
        #[cfg(target_arch = "x86_64")]
        Ok(SimdPath::Avx2) => unsafe {
            windowed_column_avx2(factor, reach, d, tolerance, width, x)
        },
        _ => windowed_column_body(factor, reach, d, tolerance, width, x),
    }
}

/// [`windowed_column`] compiled for AVX-512 (see [`crate::simd`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx512dq,avx2,fma")]
unsafe fn windowed_column_avx512(
    factor: &BandedCholesky,
    reach: usize,
    d: usize,
    tolerance: f64,
    width: usize,
    x: &mut [f64],
) -> (usize, Vec<f64>, usize) {
    windowed_column_body(factor, reach, d, tolerance, width, x)
}

/// [`windowed_column`] compiled for AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn windowed_column_avx2(
    factor: &BandedCholesky,
    reach: usize,
    d: usize,
    tolerance: f64,
    width: usize,
    x: &mut [f64],
) -> (usize, Vec<f64>, usize) {
    windowed_column_body(factor, reach, d, tolerance, width, x)
}

#[inline(always)]
fn windowed_column_body(
    factor: &BandedCholesky,
    reach: usize,
    d: usize,
    tolerance: f64,
    width: usize,
    x: &mut [f64],
) -> (usize, Vec<f64>, usize) {
    let n = factor.n();
    let eps = tolerance * TAIL_MARGIN;
    let mut width = width.max(reach);
    loop {
        let hi = n.min(d + 1 + width);
        x[d] = 1.0;
        for i in d..hi {
            factor.forward_one(i, x);
        }
        // |y_i| / R_ii at the window's top: what the dropped part of the forward sweep adds
        let top = hi.saturating_sub(reach).max(d);
        let y_top = (top..hi)
            .map(|i| x[i].abs() / factor.diag(i))
            .fold(0.0f64, f64::max);
        let y_zero = (top..hi).all(|i| x[i] == 0.0);
        let mut gmax = 0.0f64;
        let mut lo = 0;
        let mut small = 0;
        for i in (0..hi).rev() {
            factor.backward_one(i, x);
            let a = x[i].abs();
            gmax = gmax.max(a);
            if i < d {
                small = if a <= eps * gmax { small + 1 } else { 0 };
                if small >= reach {
                    lo = i;
                    break;
                }
            }
        }
        let g_top = (top..hi).map(|i| x[i].abs()).fold(0.0f64, f64::max);
        let bound = eps * gmax;
        let closed = hi == n || (g_top <= bound && y_top <= bound && (eps > 0.0 || y_zero));
        if closed {
            let keep = |v: &f64| v.abs() > tolerance * gmax;
            let w = &x[lo..hi];
            let klo = w.iter().position(keep).map_or(d, |p| lo + p);
            let khi = w.iter().rposition(keep).map_or(d + 1, |p| lo + p + 1);
            let kept = x[klo..khi].to_vec();
            x[lo..hi].iter_mut().for_each(|v| *v = 0.0);
            return (klo, kept, hi - d - 1);
        }
        x[lo..hi].iter_mut().for_each(|v| *v = 0.0);
        width *= 2;
    }
}

impl RailInfluence {
    /// Solves `A_t g_d = e_d` for every rail DOF on a window around `d` (see
    /// [`windowed_column`]) and keeps each `g_d` where `|g| > tolerance · max|g_d|`: time and
    /// memory linear in the track's length. Advances `progress` by one a rail DOF and stops
    /// with [`CoreError::Cancelled`] once it is cancelled.
    /// The vectors' memory is counted as they are made: past `memory_limit` bytes the set-up
    /// stops with [`CoreError::OutOfMemory`] (a tolerance of 0 keeps every entry down to the
    /// underflow: thousands a vector, gigabytes on a long track).
    pub(crate) fn new(
        factor: &BandedCholesky,
        dof_layer: &[usize],
        tolerance: f64,
        memory_limit: f64,
        progress: &Progress,
    ) -> Result<Self> {
        let nt = dof_layer.len();
        let rail_dofs: Vec<usize> = (0..nt).filter(|&d| dof_layer[d] == RAIL).collect();
        // the window that the middle DOF needed, as every column's first try (the same for
        // every thread count: the window a column ends with depends only on the column)
        let reach = factor.reach();
        let width = match rail_dofs.get(rail_dofs.len() / 2) {
            Some(&d) => {
                let mut x = vec![0.0; nt];
                windowed_column(factor, reach, d, tolerance, 8 * reach, &mut x).2
            }
            None => 0,
        };
        let (used, made) = (AtomicU64::new(0), AtomicU64::new(0));
        let cols: Vec<(usize, Vec<f64>)> = rail_dofs
            .par_iter()
            .map_init(
                || vec![0.0; nt],
                |x, &d| {
                    let (lo, g, _) = windowed_column(factor, reach, d, tolerance, width, x);
                    let bytes = (g.len() * std::mem::size_of::<f64>() + 32) as u64;
                    let total = used.fetch_add(bytes, Ordering::Relaxed) + bytes;
                    let made = made.fetch_add(1, Ordering::Relaxed) + 1;
                    if total as f64 > memory_limit {
                        // what all of them would need, from the mean so far
                        let needed = total as f64 / made as f64 * rail_dofs.len() as f64;
                        return Err(CoreError::OutOfMemory {
                            what: "the contact influence vectors".into(),
                            needed: needed.max(total as f64),
                            limit: memory_limit,
                            advice: format!(
                                "raise analysis.influence_tolerance (now {tolerance:e}; 1e-14 changes \
                                 results at round-off only) or shorten the track"
                            ),
                        });
                    }
                    progress.advance(1)?;
                    Ok((lo, g))
                },
            )
            .collect::<Result<_>>()?;
        let mut column_of = vec![u32::MAX; nt];
        for (c, &d) in rail_dofs.iter().enumerate() {
            column_of[d] = c as u32;
        }
        let (lo, values) = cols.into_iter().unzip();
        Ok(RailInfluence {
            column_of,
            lo,
            values,
        })
    }

    /// Units of [`Progress`] that [`Self::new`] reports: one per rail DOF.
    pub(crate) fn setup_work(dof_layer: &[usize]) -> u64 {
        dof_layer.iter().filter(|&&l| l == RAIL).count() as u64
    }

    /// Heap bytes of the vectors (as [`Self::new`] counts them).
    pub(crate) fn bytes(&self) -> usize {
        let f = std::mem::size_of::<f64>();
        self.values.iter().map(|g| g.len() * f + 32).sum()
    }

    /// Mean number of entries kept per influence vector.
    pub(crate) fn mean_length(&self) -> f64 {
        let v = &self.values;
        if v.is_empty() {
            0.0
        } else {
            v.iter().map(|c| c.len()).sum::<usize>() as f64 / v.len() as f64
        }
    }

    #[inline]
    pub(crate) fn column(&self, dof: usize) -> Option<(usize, &[f64])> {
        let c = self.column_of[dof];
        (c != u32::MAX).then(|| (self.lo[c as usize], self.values[c as usize].as_slice()))
    }
}

/// `Y_j = A_t⁻¹ N_j` of the contact points of one step, each on its index range `range[j]`
/// (zero outside it; `y[j][i − lo]` is row `i`): the columns of the track's compliance that the
/// contact forces load.
#[derive(Clone, Debug)]
pub(crate) struct WheelInfluence {
    pub(crate) y: Vec<Vec<f64>>,
    pub(crate) range: Vec<(usize, usize)>,
    /// the rows the ranges cover, cut where a range starts or ends (see [`Self::index_runs`])
    runs: Vec<CoverRun>,
    /// each run's wheels, ascending: `run_wheels[run.first..run.end]`
    run_wheels: Vec<u32>,
}

/// Rows `lo..hi` that the same wheels reach (`first..end` into
/// [`WheelInfluence::run_wheels`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct CoverRun {
    lo: u32,
    hi: u32,
    first: u32,
    end: u32,
}

/// Wheels a run's rows take in one pass over them (their forces held in registers).
const RUN_WHEELS: usize = 4;

impl WheelInfluence {
    pub(crate) fn empty(n_wheels: usize) -> Self {
        WheelInfluence {
            y: vec![Vec::new(); n_wheels],
            range: vec![(0, 0); n_wheels],
            runs: Vec::new(),
            run_wheels: Vec::new(),
        }
    }

    /// Heap bytes of the vectors.
    pub(crate) fn bytes(&self) -> usize {
        let f = std::mem::size_of::<f64>();
        self.y.iter().map(|y| y.len() * f + 40).sum::<usize>()
            + self.runs.len() * std::mem::size_of::<CoverRun>()
            + self.run_wheels.len() * std::mem::size_of::<u32>()
    }

    /// Cuts the rows the ranges cover into runs that the same wheels reach, for
    /// [`Self::add_correction`]: the cut points are the ranges' ends; a run's wheels ascend.
    /// In place, with no allocation once the buffers have grown (a block without a table
    /// calls it every step).
    pub(crate) fn index_runs(&mut self) {
        let at = |i: usize| u32::try_from(i).expect("track rows and wheels fit u32");
        self.runs.clear();
        self.run_wheels.clear();
        let covered = || self.range.iter().filter(|(lo, hi)| lo < hi);
        // from the first covered row, each run ends at the nearest range end after its start
        let mut next = covered().map(|&(lo, _)| lo).min();
        while let Some(lo) = next {
            next = covered()
                .flat_map(|&(a, b)| [a, b])
                .filter(|&c| c > lo)
                .min();
            let Some(hi) = next else { break };
            let first = self.run_wheels.len();
            // the ranges start and end at cuts: one that holds row lo holds the whole run
            for (j, &(a, b)) in self.range.iter().enumerate() {
                if a <= lo && lo < b {
                    self.run_wheels.push(at(j));
                }
            }
            if self.run_wheels.len() > first {
                self.runs.push(CoverRun {
                    lo: at(lo),
                    hi: at(hi),
                    first: at(first),
                    end: at(self.run_wheels.len()),
                });
            }
        }
    }

    /// `Y_j = Σ_d N_jd g_d` over the rail DOFs `d` of contact point `j`, on the union of their
    /// ranges (in place: a vector reused from step to step keeps its allocation).
    // inlined into each instruction-set version of the march (a train's 32 wheels made it
    // 3.5 % of a march compiled for the baseline) and of the coupling table's build
    #[inline(always)]
    pub(crate) fn assemble(&mut self, influence: &RailInfluence, c: &Contacts) {
        for (j, (yj, range)) in self.y.iter_mut().zip(&mut self.range).enumerate() {
            let pt = &c.points[j];
            let columns = || {
                pt.dofs
                    .iter()
                    .zip(&pt.shape)
                    .filter(|&(_, &w)| w != 0.0)
                    .filter_map(|(&d, &w)| influence.column(d).map(|(lo, g)| (lo, g, w)))
            };
            let (lo, hi) = columns().fold((usize::MAX, 0), |(lo, hi), (clo, g, _)| {
                (lo.min(clo), hi.max(clo + g.len()))
            });
            yj.clear();
            if lo >= hi {
                *range = (0, 0);
                continue;
            }
            yj.resize(hi - lo, 0.0);
            for (clo, g, w) in columns() {
                for (yi, gi) in yj[clo - lo..clo - lo + g.len()].iter_mut().zip(g) {
                    *yi += w * gi;
                }
            }
            *range = (lo, hi);
        }
        self.index_runs();
    }

    /// The contact correction of the track's uncoupled solve, `x += Σ_j Y_j λ_j` on the rows of
    /// `x` (`λ_j`: `lam[j * NL ..][..NL]`); a row that several wheels reach adds them in
    /// ascending order. Rows of two lanes or more go run by run of rows that the same wheels
    /// reach ([`Self::index_runs`]), each row read and written once for up to [`RUN_WHEELS`]
    /// wheels: the rows stream from the L2 cache, and the paper car's two wheels a bogie reach
    /// nearly the same rows (on its rows alone 1.5x, 1.7x and 1.6x faster than wheel after wheel
    /// for 2, 3 and 4 lanes). Rows of one lane go wheel after wheel over each range, which is
    /// 1.3x faster there. A loop of its own, not a test in every row of the history pass: that
    /// cost a train's pass 15 % and the paper car's march 5 % (`march_cycles`: 36.6 against
    /// 38.5 ns a row-step).
    #[inline(always)]
    pub(crate) fn add_correction<const NL: usize>(&self, lam: &[Lane], x: &mut [Row<NL>]) {
        if NL == 1 {
            self.add_wheel_by_wheel(lam, x);
            return;
        }
        for run in &self.runs {
            let (lo, hi) = (run.lo as usize, run.hi as usize);
            for wheels in self.run_wheels[run.first as usize..run.end as usize].chunks(RUN_WHEELS) {
                match wheels.len() {
                    1 => self.add_run::<NL, 1>(lam, &mut x[lo..hi], lo, wheels),
                    2 => self.add_run::<NL, 2>(lam, &mut x[lo..hi], lo, wheels),
                    3 => self.add_run::<NL, 3>(lam, &mut x[lo..hi], lo, wheels),
                    _ => self.add_run::<NL, RUN_WHEELS>(lam, &mut x[lo..hi], lo, wheels),
                }
            }
        }
    }

    /// [`Self::add_correction`] wheel after wheel, each over its whole range.
    #[inline(always)]
    fn add_wheel_by_wheel<const NL: usize>(&self, lam: &[Lane], x: &mut [Row<NL>]) {
        for (j, (yj, &(lo, hi))) in self.y.iter().zip(&self.range).enumerate() {
            let lj: [Lane; NL] = std::array::from_fn(|g| lam[j * NL + g]);
            for (row, &yi) in x[lo..hi].iter_mut().zip(yj) {
                for g in 0..NL {
                    for q in 0..LANES {
                        row[g][q] = yi.mul_add(lj[g][q], row[g][q]);
                    }
                }
            }
        }
    }

    /// `x += Σ_m Y_wm λ_wm` on the rows `x` of a run that starts at row `lo`, wheels `w`
    /// (`K` of them) in order.
    #[inline(always)]
    fn add_run<const NL: usize, const K: usize>(
        &self,
        lam: &[Lane],
        x: &mut [Row<NL>],
        lo: usize,
        w: &[u32],
    ) {
        let ys: [&[f64]; K] = std::array::from_fn(|m| {
            let j = w[m] as usize;
            let start = lo - self.range[j].0;
            &self.y[j][start..start + x.len()]
        });
        let ls: [Row<NL>; K] =
            std::array::from_fn(|m| std::array::from_fn(|g| lam[w[m] as usize * NL + g]));
        for (i, row) in x.iter_mut().enumerate() {
            let mut r = *row;
            for (y, l) in ys.iter().zip(&ls) {
                let yi = y[i];
                for g in 0..NL {
                    for q in 0..LANES {
                        r[g][q] = yi.mul_add(l[g][q], r[g][q]);
                    }
                }
            }
            *row = r;
        }
    }

    /// Adds the track's part `N_jᵀ Y_k` of the contact Schur complement to `s` (`n_w × n_w`,
    /// row-major).
    #[inline(always)]
    pub(crate) fn add_track_compliance(&self, c: &Contacts, s: &mut [f64]) {
        let (y, range, nw) = (&self.y, &self.range, self.y.len());
        for (j, pt) in c.points.iter().enumerate() {
            for k in 0..nw {
                let (lo, hi) = range[k];
                for (&d, &w) in pt.dofs.iter().zip(&pt.shape) {
                    if d >= lo && d < hi {
                        s[j * nw + k] += w * y[k][d - lo];
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::newmark::Newmark;
    use crate::paper;
    use crate::track::TrackModel;

    /// `A_t` of the paper's track (`n_slabs` slabs) at time step `dt`, factored.
    fn paper_factor(n_slabs: usize, dt: f64) -> (BandedCholesky, Vec<usize>) {
        let mut params = paper::track();
        params.n_slabs = n_slabs;
        let track = TrackModel::new(&params.layout().unwrap()).expect("paper track");
        let a = crate::stepper::effective_track_matrix(&track, &Newmark::new(dt)).unwrap();
        let factor = a.factor_ldlt("A").unwrap().to_cholesky("A").unwrap();
        (factor, track.dof_layer.clone())
    }

    /// The kept part of the full solve, as the influence vectors were computed before windows.
    fn full_column(factor: &BandedCholesky, d: usize, tolerance: f64) -> (usize, Vec<f64>) {
        let mut g = vec![0.0; factor.n()];
        g[d] = 1.0;
        factor.solve_one(&mut g);
        let gmax = g.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let keep = |v: &f64| v.abs() > tolerance * gmax;
        let lo = g.iter().position(keep).unwrap_or(d);
        let hi = g.iter().rposition(keep).map_or(d + 1, |p| p + 1);
        (lo, g[lo..hi].to_vec())
    }

    /// Every tolerance the validation allows (and a long time step, whose influence decays
    /// slowly): the windowed vectors are the full solve's kept entries, bit for bit.
    #[test]
    fn windowed_columns_are_the_full_solve_bit_for_bit() {
        for (n_slabs, dt) in [(20, 2.5e-4), (6, 0.1)] {
            let (factor, layer) = paper_factor(n_slabs, dt);
            let influence_of = |tol: f64| {
                RailInfluence::new(&factor, &layer, tol, f64::INFINITY, &Progress::new())
                    .expect("influence")
            };
            for tol in [0.0, 1e-300, 1e-14, 1e-9, 9.9e-7] {
                let inf = influence_of(tol);
                let mut n_rail = 0;
                for d in (0..layer.len()).filter(|&d| layer[d] == RAIL) {
                    let (lo, g) = full_column(&factor, d, tol);
                    let (wlo, wg) = inf.column(d).expect("a rail DOF");
                    assert_eq!(lo, wlo, "dof {d}, tolerance {tol}");
                    let same = g.len() == wg.len()
                        && g.iter()
                            .zip(wg)
                            .all(|(a, b)| a.to_bits() == b.to_bits() || (*a == 0.0 && *b == 0.0));
                    assert!(same, "dof {d}, tolerance {tol}, dt {dt}");
                    n_rail += 1;
                }
                assert!(n_rail > 100, "{n_rail} rail DOFs");
            }
        }
    }

    /// The window is far shorter than a long track: the work per column does not grow with it.
    #[test]
    fn a_column_costs_the_same_on_a_long_track() {
        let (factor, _) = paper_factor(200, 2.5e-4);
        let mut x = vec![0.0; factor.n()];
        let d = factor.n() / 2;
        let (_, g, width) = windowed_column(&factor, factor.reach(), d, 1e-14, 8, &mut x);
        assert!(
            width < factor.n() / 20,
            "window {width} of {} rows",
            factor.n()
        );
        assert!(g.len() < width, "kept {} of {width}", g.len());
        assert!(
            x.iter().all(|&v| v == 0.0),
            "the scratch vector is left zeroed"
        );
    }

    /// The correction adds `Y_j λ_j` of every wheel whose range covers a row, in ascending wheel
    /// order, bit for bit as a sum written out row by row (overlapping, nested, touching, empty
    /// and disjoint ranges, and rows that more than [`RUN_WHEELS`] wheels reach).
    #[test]
    fn the_correction_adds_the_covering_wheels_in_order() {
        // rows 14 and 15 are reached by five wheels (more than a run takes in one pass); rows
        // 0..5, 25..30 and 55..60 by none
        let (n, nw) = (60, 9);
        let mut w = WheelInfluence::empty(nw);
        w.range = vec![
            (40, 55),
            (30, 50),
            (0, 0),
            (10, 20),
            (20, 25),
            (12, 18),
            (5, 24),
            (14, 16),
            (8, 22),
        ];
        for (j, &(lo, hi)) in w.range.clone().iter().enumerate() {
            w.y[j] = (lo..hi)
                .map(|i| 1.0 / (1.0 + (i * 7 + j * 3) as f64))
                .collect();
        }
        w.index_runs();
        // rows of one lane (wheel after wheel), and of two, three and four (run by run)
        fn check<const NL: usize>(w: &WheelInfluence, n: usize) {
            let nw = w.y.len();
            let lam: Vec<Lane> = (0..nw * NL)
                .map(|k| std::array::from_fn(|q| (k * LANES + q) as f64 * 0.37 - 3.1))
                .collect();
            let start: Vec<Row<NL>> = (0..n)
                .map(|i| {
                    std::array::from_fn(|g| std::array::from_fn(|q| (i + g + q) as f64 * 1e-3))
                })
                .collect();
            let mut x = start.clone();
            w.add_correction::<NL>(&lam, &mut x);
            for i in 0..n {
                let mut want = start[i];
                for j in (0..nw).filter(|&j| (w.range[j].0..w.range[j].1).contains(&i)) {
                    for g in 0..NL {
                        for q in 0..LANES {
                            want[g][q] =
                                w.y[j][i - w.range[j].0].mul_add(lam[j * NL + g][q], want[g][q]);
                        }
                    }
                }
                assert!(
                    (0..NL)
                        .all(|g| (0..LANES).all(|q| x[i][g][q].to_bits() == want[g][q].to_bits())),
                    "row {i}, {NL} lanes"
                );
            }
        }
        check::<1>(&w, n);
        check::<2>(&w, n);
        check::<3>(&w, n);
        check::<4>(&w, n);
    }

    /// Cancellation stops the set-up with `Cancelled`.
    #[test]
    fn a_cancelled_set_up_stops() {
        let (factor, layer) = paper_factor(20, 2.5e-4);
        let progress = Progress::new();
        progress.cancel();
        let err = RailInfluence::new(&factor, &layer, 1e-14, f64::INFINITY, &progress).unwrap_err();
        assert!(matches!(err, crate::error::CoreError::Cancelled), "{err}");
        let done = Progress::new();
        RailInfluence::new(&factor, &layer, 1e-14, f64::INFINITY, &done).expect("influence");
        let n_rail = RailInfluence::setup_work(&layer);
        assert_eq!(done.get().0, n_rail);
    }
}
