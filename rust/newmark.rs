//! The coupled Newmark step, marched for a block of right-hand-side columns.
//!
//! Average acceleration (β = ¼, γ = ½). With `a0 = 4/Δt²`, `a1 = 2/Δt`, `a2 = 4/Δt`, each step
//! solves `A x_{n+1} = b + f_c` with the constant effective matrix `A = K + a1 C + a0 M` and the
//! history `b = M(a0 x + a2 v + a) + C(a1 x + v)`, then
//! `a_{n+1} = a0 (x_{n+1} − x_n) − a2 v_n − a_n`, `v_{n+1} = v_n + Δt/2 (a_n + a_{n+1})`.
//!
//! ## History form of the track state
//! The track marches the history vectors `u = a0 x + a2 v + a`, `w = a1 x + v` instead of
//! `(x, v, a)`: substituting the update above gives `w_{n+1} = 2 a1 x_{n+1} − w_n` and
//! `u_{n+1} = 4 a0 x_{n+1} − 2 a1 w_n − u_n` (using `a0 = a1²`, `a2 = 2 a1`), so two vectors
//! are the whole state, and `b = M u + C w` reads them directly. Displacement, velocity and
//! acceleration are formed only at the DOFs an output reads: `x_{n+1}` is the solve's result,
//! `v_{n+1} = w_{n+1} − a1 x_{n+1}`, `a_{n+1} = a0 x_{n+1} − u_n`. A step moves three track
//! vectors through the cache instead of four and a ring.
//!
//! ## Exact moving contact
//! The four contact forces `λ_j = k_h (z_wj − N_jᵀ x_t − r_j)` load the vehicle by `−E λ` and
//! the track by `N λ`. Writing `x_v = x_v⁰ − A_v⁻¹ E λ` and `x_t = x_t⁰ + Y λ` with
//! `x⁰ = A⁻¹ b` and `Y = A_t⁻¹ N` gives a 4 × 4 system for λ,
//! `(I/k_h + Eᵀ A_v⁻¹ E + Nᵀ Y) λ = Eᵀ x_v⁰ − Nᵀ x_t⁰ − r`, the same for every column. So a
//! step costs one banded solve per column (all columns of the block in one sweep), a 4 × 4
//! product per column, and `Y λ`; `Y` is assembled from the precomputed influence vectors
//! `A_t⁻¹ e_d` of the rail DOFs, shared by all blocks. No iteration between subsystems.

use crate::banded::{BandedCholesky, SymBanded};
use crate::contact::Contacts;
use crate::dense::{inverse_fixed, Dense};
use crate::error::{CoreError, Result};
use crate::outputs::{OutputDef, OutputRequest, Quantity, Source};
use crate::progress::Progress;
use crate::scalar::{Lane, LaneVec, LANES, ZERO_LANE};
use crate::system::CoupledSystem;
use crate::track::Layer;
use crate::vehicle::{N_DOF, N_WHEELS, WHEEL_DOF0};
use rayon::prelude::*;

/// Steps between progress reports (and cancellation and divergence checks) of a block.
const REPORT_EVERY: usize = 32;

/// A column's contact force above this many times its `k_h · max|r|` (both maxima over the steps
/// so far) means the march has diverged (a stable linear response stays within a dynamic
/// amplification of tens).
const DIVERGENCE_FACTOR: f64 = 1e4;

/// Newmark average-acceleration constants.
#[derive(Clone, Copy, Debug)]
pub struct Newmark {
    pub dt: f64,
    pub a0: f64,
    pub a1: f64,
    pub a2: f64,
}

impl Newmark {
    pub fn new(dt: f64) -> Self {
        Newmark {
            dt,
            a0: 4.0 / (dt * dt),
            a1: 2.0 / dt,
            a2: 4.0 / dt,
        }
    }

    /// The effective stiffness `k + a1 c + a0 m` of a scalar (or diagonal) system.
    pub fn effective(&self, m: f64, c: f64, k: f64) -> f64 {
        k + self.a1 * c + self.a0 * m
    }

    /// The history coefficients `(p, q, m)` with `b = p x + q v + m a`, from mass and damping.
    pub fn history(&self, m: f64, c: f64) -> [f64; 3] {
        [self.a0 * m + self.a1 * c, self.a2 * m + c, m]
    }

    /// The history pair `(u, w) = (a0 x + a2 v + a, a1 x + v)` of a state.
    #[inline(always)]
    pub fn history_of_state(&self, x: f64, v: f64, a: f64) -> (f64, f64) {
        (
            self.a0.mul_add(x, self.a2.mul_add(v, a)),
            self.a1.mul_add(x, v),
        )
    }

    /// The history pair of the next step from the new displacement `xn` and the current pair:
    /// `(4 a0 xn − 2 a1 w − u, 2 a1 xn − w)`.
    #[inline(always)]
    pub fn advance_history(&self, xn: f64, u: f64, w: f64) -> (f64, f64) {
        (
            (4.0 * self.a0).mul_add(xn, (-2.0 * self.a1).mul_add(w, -u)),
            (2.0 * self.a1).mul_add(xn, -w),
        )
    }

    /// Velocity and acceleration at the new displacement `xn` from the new `w` and the old `u`:
    /// `(w_new − a1 xn, a0 xn − u_old)`.
    #[inline(always)]
    pub fn rates_of_history(&self, xn: f64, u_old: f64, w_new: f64) -> (f64, f64) {
        ((-self.a1).mul_add(xn, w_new), self.a0.mul_add(xn, -u_old))
    }

    /// Moves the state to the new displacement `xn`:
    /// `a ← a0 (xn − x) − a2 v − a`, `v ← v + Δt/2 (a_old + a_new)`, `x ← xn`.
    pub fn advance(&self, x: &mut [Lane], v: &mut [Lane], a: &mut [Lane], xn: &[Lane]) {
        // flat f64 loops: over arrays of lanes LLVM vectorises across lanes with gathers
        let (x, v, a, xn) = (
            x.as_flattened_mut(),
            v.as_flattened_mut(),
            a.as_flattened_mut(),
            xn.as_flattened(),
        );
        let half_dt = 0.5 * self.dt;
        for (((x, v), a), xn) in x.iter_mut().zip(v.iter_mut()).zip(a.iter_mut()).zip(xn) {
            let an = self.a0 * (xn - *x) - self.a2 * *v - *a;
            *v += half_dt * (*a + an);
            *a = an;
            *x = *xn;
        }
    }
}

/// A sparse matrix by rows (CSR), for the history products.
#[derive(Clone, Debug, Default)]
struct Csr {
    start: Vec<usize>,
    col: Vec<u32>,
    val: Vec<f64>,
}

impl Csr {
    /// The full symmetric rows of a band matrix's non-zeros.
    fn from_band(m: &crate::banded::SymBanded<f64>) -> Self {
        let n = m.n();
        let mut rows: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
        for (i, j, v) in m.lower_entries() {
            if v != 0.0 {
                rows[i].push((j as u32, v));
                if i != j {
                    rows[j].push((i as u32, v));
                }
            }
        }
        let mut csr = Csr {
            start: vec![0],
            ..Default::default()
        };
        for mut r in rows {
            r.sort_by_key(|e| e.0);
            for (j, v) in r {
                csr.col.push(j);
                csr.val.push(v);
            }
            csr.start.push(csr.col.len());
        }
        csr
    }

    /// Largest `|i − j|` of a stored entry.
    fn reach(&self) -> usize {
        self.start
            .windows(2)
            .enumerate()
            .flat_map(|(i, w)| {
                self.col[w[0]..w[1]]
                    .iter()
                    .map(move |&j| i.abs_diff(j as usize))
            })
            .max()
            .unwrap_or(0)
    }
}

/// The history right-hand side `b = M u + C w` of the track, fused with the step from the
/// previous solve.
///
/// One pass over the track rows: row `i` of `(u, w)` is moved to the next step (its new
/// displacement is `b_i`, the uncoupled solve, plus the contact correction), and rows of the
/// *next* step's `b` are formed a node pair at a time once all their neighbours are moved, and go
/// through the forward sweep at once. The state is read once a step. The pairs multiply on the
/// union of the two rows' patterns: 1.24 × `nnz(M) + nnz(C)` multiply-adds on the paper track
/// (the flop counts report `nnz`, the useful work).
#[derive(Clone, Debug, Default)]
struct History {
    /// `nnz(M) + nnz(C)`, the useful multiply-adds of a row of `b` summed over the rows
    nnz: usize,
    m_pairs: PairCsr,
    c_pairs: PairCsr,
    reach: usize,
}

/// Rows `(2k, 2k + 1)` of a sparse matrix on the union of their patterns, `[a_2k,j, a_2k+1,j]`
/// (zero where one row has no entry): a pair of rows loads each source row once. Track DOFs
/// come in node pairs `(w, θ)`, whose rows couple the same neighbours.
#[derive(Clone, Debug, Default)]
struct PairCsr {
    start: Vec<usize>,
    col: Vec<u32>,
    val: Vec<[f64; 2]>,
}

impl PairCsr {
    fn new(m: &Csr) -> Self {
        let n = m.start.len() - 1;
        let mut p = PairCsr {
            start: vec![0],
            ..Default::default()
        };
        // with n odd the last pair's second row is empty
        for k in 0..n.div_ceil(2) {
            let mut merged: Vec<(u32, [f64; 2])> = Vec::new();
            for (half, r) in [2 * k, 2 * k + 1]
                .into_iter()
                .take_while(|&r| r < n)
                .enumerate()
            {
                for e in m.start[r]..m.start[r + 1] {
                    let j = m.col[e];
                    match merged.iter_mut().find(|(c, _)| *c == j) {
                        Some((_, v)) => v[half] = m.val[e],
                        None => {
                            let mut v = [0.0; 2];
                            v[half] = m.val[e];
                            merged.push((j, v));
                        }
                    }
                }
            }
            merged.sort_by_key(|e| e.0);
            for (j, v) in merged {
                p.col.push(j);
                p.val.push(v);
            }
            p.start.push(p.col.len());
        }
        p
    }
}

/// `[Lane; NL]`: one track row of a block.
type Row<const NL: usize> = [Lane; NL];

impl History {
    fn new(mass: &crate::banded::SymBanded<f64>, damping: &crate::banded::SymBanded<f64>) -> Self {
        let (m, c) = (Csr::from_band(mass), Csr::from_band(damping));
        let reach = m.reach().max(c.reach());
        let (m_pairs, c_pairs) = (PairCsr::new(&m), PairCsr::new(&c));
        History {
            nnz: m.val.len() + c.val.len(),
            m_pairs,
            c_pairs,
            reach,
        }
    }

    /// Rows `2k` and `2k + 1` of `M u + C w` (see [`PairCsr`]).
    #[inline(always)]
    fn row_pair<const NL: usize>(
        &self,
        k: usize,
        u: &[Row<NL>],
        w: &[Row<NL>],
    ) -> (Row<NL>, Row<NL>) {
        let mut a = [[0.0; LANES]; NL];
        let mut b = [[0.0; LANES]; NL];
        for (mat, src) in [(&self.m_pairs, u), (&self.c_pairs, w)] {
            let range = mat.start[k]..mat.start[k + 1];
            for (&j, v) in mat.col[range.clone()].iter().zip(&mat.val[range]) {
                let s = &src[j as usize];
                for g in 0..NL {
                    for q in 0..LANES {
                        a[g][q] = v[0].mul_add(s[g][q], a[g][q]);
                        b[g][q] = v[1].mul_add(s[g][q], b[g][q]);
                    }
                }
            }
        }
        (a, b)
    }

    /// With `step`: moves `(u, w)` to the new displacements — `b` (the uncoupled solve `x⁰`)
    /// plus the contact correction — and replaces `b` by the next step's history; without:
    /// just forms `b` from the current `(u, w)`. Each row
    /// of `b` goes through the forward sweep of `factor` as soon as it and its pair partner are
    /// formed (rows below them are done by then), so `b` leaves holding `R⁻¹ b` and the solve
    /// only has its backward sweep left.
    #[allow(clippy::too_many_arguments)]
    fn pass<const NL: usize>(
        &self,
        nm: &Newmark,
        step: Option<&ContactCorrection>,
        u: &mut [Row<NL>],
        w: &mut [Row<NL>],
        b: &mut [Row<NL>],
        factor: &BandedCholesky,
    ) {
        let n = u.len();
        for i in 0..n + self.reach {
            if let (Some(cc), true) = (step, i < n) {
                let mut xn = b[i];
                cc.add::<NL>(i, &mut xn);
                let (ui, wi) = (&mut u[i], &mut w[i]);
                for g in 0..NL {
                    for q in 0..LANES {
                        (ui[g][q], wi[g][q]) = nm.advance_history(xn[g][q], ui[g][q], wi[g][q]);
                    }
                }
            }
            if i >= self.reach {
                let r = i - self.reach;
                // rows are formed and go through the forward sweep in pairs (2k, 2k + 1)
                if r % 2 == 1 {
                    (b[r - 1], b[r]) = self.row_pair::<NL>(r / 2, u, w);
                    factor.forward_pair::<NL>(r / 2, b);
                } else if r == n - 1 {
                    b[r] = self.row_pair::<NL>(r / 2, u, w).0;
                }
            }
        }
        if n % 2 == 1 {
            factor.forward_row::<NL>(n - 1, b);
        }
    }
}

/// The contact part of the new track displacements, `Σ_j Y_j λ_j`, added row by row where the
/// history pass reads them (no pass of its own over the rows).
struct ContactCorrection<'a> {
    /// `Y_j = A_t⁻¹ N_j` (zero outside `range[j]`)
    y: &'a [Vec<f64>; N_WHEELS],
    range: [(usize, usize); N_WHEELS],
    /// the union of the ranges: most rows are outside it and need one test, not four
    span: (usize, usize),
    /// `λ_j`, `[j * nl + l]`
    lam: &'a [Lane],
}

impl<'a> ContactCorrection<'a> {
    fn new(
        y: &'a [Vec<f64>; N_WHEELS],
        range: [(usize, usize); N_WHEELS],
        lam: &'a [Lane],
    ) -> Self {
        let span = range
            .iter()
            .filter(|(lo, hi)| lo < hi)
            .fold((usize::MAX, 0), |(a, b), &(lo, hi)| (a.min(lo), b.max(hi)));
        ContactCorrection {
            y,
            range,
            span,
            lam,
        }
    }

    #[inline(always)]
    fn add<const NL: usize>(&self, i: usize, row: &mut Row<NL>) {
        if !(self.span.0..self.span.1).contains(&i) {
            return;
        }
        for j in 0..N_WHEELS {
            let (lo, hi) = self.range[j];
            if (lo..hi).contains(&i) {
                let (yi, lj) = (self.y[j][i], &self.lam[j * NL..(j + 1) * NL]);
                for g in 0..NL {
                    for q in 0..LANES {
                        row[g][q] = yi.mul_add(lj[g][q], row[g][q]);
                    }
                }
            }
        }
    }
}

/// Displacement, velocity and acceleration at the track DOFs the outputs read (the march keeps
/// the track in history form, see the module docs): `values[(q · n_dofs + s) · nl + l]` for
/// quantity `q` and slot `s`.
struct TrackObservation {
    dofs: Vec<usize>,
    nl: usize,
    values: Vec<Lane>,
}

impl TrackObservation {
    fn new(dofs: Vec<usize>, nl: usize) -> Self {
        let values = vec![ZERO_LANE; 3 * dofs.len() * nl];
        TrackObservation { dofs, nl, values }
    }

    fn at(&self, quantity: Quantity, slot: usize, l: usize) -> &Lane {
        &self.values[((quantity as usize) * self.dofs.len() + slot) * self.nl + l]
    }

    /// From a state in `(x, v, a)` form.
    fn set_from_state(&mut self, x: &[Lane], v: &[Lane], a: &[Lane]) {
        let (nd, nl) = (self.dofs.len(), self.nl);
        for (s, &d) in self.dofs.iter().enumerate() {
            for l in 0..nl {
                for (q, src) in [x, v, a].into_iter().enumerate() {
                    self.values[(q * nd + s) * nl + l] = src[d * nl + l];
                }
            }
        }
    }

    /// Before a history pass: the new displacements (the uncoupled solve `x0` plus the contact
    /// correction) and the old `u` (kept in the acceleration slots until [`Self::finish`]).
    fn capture<const NL: usize>(&mut self, x0: &[Row<NL>], cc: &ContactCorrection, u: &[Row<NL>]) {
        let nd = self.dofs.len();
        let slots = rows_mut::<NL>(&mut self.values);
        for (s, &d) in self.dofs.iter().enumerate() {
            let mut x = x0[d];
            cc.add::<NL>(d, &mut x);
            slots[s] = x;
            slots[2 * nd + s] = u[d];
        }
    }

    /// After the pass: velocity and acceleration from the new `w`.
    fn finish(&mut self, w: &[Lane], nm: &Newmark) {
        let (nd, nl) = (self.dofs.len(), self.nl);
        for (s, &d) in self.dofs.iter().enumerate() {
            for l in 0..nl {
                let (x, u_old, w_new) = (
                    self.values[s * nl + l],
                    self.values[(2 * nd + s) * nl + l],
                    w[d * nl + l],
                );
                for q in 0..LANES {
                    let (v, a) = nm.rates_of_history(x[q], u_old[q], w_new[q]);
                    self.values[(nd + s) * nl + l][q] = v;
                    self.values[(2 * nd + s) * nl + l][q] = a;
                }
            }
        }
    }
}

/// Views a lane array as rows of `NL` lanes.
fn rows<const NL: usize>(x: &[Lane]) -> &[Row<NL>] {
    let (rows, rest) = x.as_chunks::<NL>();
    debug_assert!(rest.is_empty());
    rows
}

/// Views a lane array as rows of `NL` lanes, mutably.
fn rows_mut<const NL: usize>(x: &mut [Lane]) -> &mut [Row<NL>] {
    let (rows, rest) = x.as_chunks_mut::<NL>();
    debug_assert!(rest.is_empty());
    rows
}

/// Influence vectors `g_d = A_t⁻¹ e_d` of the rail DOFs, each kept on the index range where it
/// is not negligible.
#[derive(Clone, Debug, Default)]
struct Influence {
    /// track DOF → column index (`u32::MAX`: not a rail DOF)
    column_of: Vec<u32>,
    lo: Vec<usize>,
    values: Vec<Vec<f64>>,
}

impl Influence {
    fn column(&self, dof: usize) -> Option<(usize, &[f64])> {
        let c = self.column_of[dof];
        (c != u32::MAX).then(|| (self.lo[c as usize], self.values[c as usize].as_slice()))
    }
}

/// Everything a march needs that does not depend on the columns: factors, history operators,
/// influence vectors, resolved outputs. Built once per run, shared read-only by all threads.
pub struct Stepper<'s> {
    pub sys: &'s CoupledSystem,
    pub newmark: Newmark,
    nt: usize,
    track_factor: Option<BandedCholesky>,
    mass_factor: Option<BandedCholesky>,
    history: History,
    influence: Influence,
    av_inv: Dense<f64>,
    /// vehicle history `b_v = P x + Q v + M a`: row `i`'s non-zero `(j, [p, q, m])`
    vehicle_history: Vec<Vec<(usize, [f64; 3])>>,
    /// `A_v⁻¹ E` (10 × 4) and `Eᵀ A_v⁻¹ E` (4 × 4)
    qv: [[f64; N_WHEELS]; N_DOF],
    etqv: [[f64; N_WHEELS]; N_WHEELS],
    /// each output as `Σ coef · term`, track terms by their slot in `observed`
    outputs: Vec<Vec<(Term, f64)>>,
    /// the track DOFs the outputs read, sorted
    observed: Vec<usize>,
}

/// Where an output term reads its value from in the march (see [`Source`]); track DOFs are
/// resolved once to their slot in the [`TrackObservation`].
#[derive(Clone, Copy, Debug)]
enum Term {
    Vehicle { quantity: Quantity, dof: usize },
    Track { quantity: Quantity, slot: usize },
    Contact { wheel: usize },
}

/// Lane state of a block of columns: displacement, velocity, acceleration of the vehicle
/// (`N_DOF · nl` lanes) and the track (`n_track · nl` lanes), row-major by DOF.
#[derive(Clone, Debug)]
pub struct BlockState {
    pub nl: usize,
    pub xv: LaneVec,
    pub vv: LaneVec,
    pub av: LaneVec,
    pub xt: LaneVec,
    pub vt: LaneVec,
    pub at: LaneVec,
}

impl BlockState {
    pub fn zeros(n_track: usize, nl: usize) -> Self {
        let v = LaneVec::zeros(N_DOF * nl);
        let t = LaneVec::zeros(n_track * nl);
        BlockState {
            nl,
            xv: v.clone(),
            vv: v.clone(),
            av: v,
            xt: t.clone(),
            vt: t.clone(),
            at: t,
        }
    }
}

/// The irregularity under each wheel, per column: fills `r[j * nl + l]` at step `n`.
pub trait BlockInput {
    fn irregularity(&mut self, n: usize, r: &mut [Lane]);
}

/// Receives what a block produces.
pub trait Recorder {
    /// Output values at output time `k`: `values[o * nl + l]`.
    fn record(&mut self, k: usize, values: &[Lane]);
    /// Contact forces at step `n`: `lambda[j * nl + l]`.
    fn contact_forces(&mut self, _n: usize, _lambda: &[Lane]) {}
}

#[inline(always)]
fn axpy(acc: &mut Lane, c: f64, x: &Lane) {
    for q in 0..LANES {
        acc[q] = c.mul_add(x[q], acc[q]);
    }
}

impl<'s> Stepper<'s> {
    pub fn new(sys: &'s CoupledSystem, requests: &[OutputRequest]) -> Result<Self> {
        let nm = Newmark::new(sys.run.dt);
        let nt = sys.n_track();
        let outputs = requests
            .iter()
            .map(|r| OutputDef::new(r, sys))
            .collect::<Result<Vec<_>>>()?;

        // vehicle
        let vm = &sys.vehicle_matrices;
        // the same scalar formulas as the SDOF test exercises, entry by entry
        let mut av = Dense::zeros(N_DOF);
        let mut hv = [
            Dense::zeros(N_DOF),
            Dense::zeros(N_DOF),
            Dense::zeros(N_DOF),
        ];
        for i in 0..N_DOF {
            for j in 0..N_DOF {
                let (m, c, k) = (vm.mass.at(i, j), vm.damping.at(i, j), vm.stiffness.at(i, j));
                *av.at_mut(i, j) = nm.effective(m, c, k);
                for (h, v) in hv.iter_mut().zip(nm.history(m, c)) {
                    *h.at_mut(i, j) = v;
                }
            }
        }
        let av_inv = av.inverse("vehicle effective stiffness")?;
        // the coupling pattern of the vehicle is sparse; the rows keep the dense order of `j`
        let vehicle_history = (0..N_DOF)
            .map(|i| {
                (0..N_DOF)
                    .map(|j| (j, [0, 1, 2].map(|h| hv[h].at(i, j))))
                    .filter(|(_, pqm)| pqm.iter().any(|&v| v != 0.0))
                    .collect()
            })
            .collect();
        let qv: [[f64; N_WHEELS]; N_DOF] =
            std::array::from_fn(|i| std::array::from_fn(|j| av_inv.at(i, WHEEL_DOF0 + j)));
        let etqv = std::array::from_fn(|i| qv[WHEEL_DOF0 + i]);

        let mut stepper = Stepper {
            sys,
            newmark: nm,
            nt,
            track_factor: None,
            mass_factor: None,
            history: History::default(),
            influence: Influence::default(),
            av_inv,
            vehicle_history,
            qv,
            etqv,
            observed: Vec::new(),
            outputs: Vec::new(),
        };
        stepper.observed = {
            let mut d: Vec<usize> = outputs
                .iter()
                .flat_map(|o| &o.terms)
                .filter_map(|(src, _)| match *src {
                    Source::Track { dof, .. } => Some(dof),
                    _ => None,
                })
                .collect();
            d.sort_unstable();
            d.dedup();
            d
        };
        stepper.outputs = outputs
            .iter()
            .map(|o| {
                o.terms
                    .iter()
                    .map(|&(src, c)| {
                        let term = match src {
                            Source::Vehicle { quantity, dof } => Term::Vehicle { quantity, dof },
                            Source::Track { quantity, dof } => Term::Track {
                                quantity,
                                // present: `observed` was collected from these terms
                                slot: stepper.observed.partition_point(|&d| d < dof),
                            },
                            Source::Contact { wheel } => Term::Contact { wheel },
                        };
                        (term, c)
                    })
                    .collect()
            })
            .collect();
        if let Some(track) = &sys.track {
            let mut a = SymBanded::zeros(nt, track.stiffness.kd());
            for ((i, j, k), ((_, _, c), (_, _, m))) in track.stiffness.lower_entries().zip(
                track
                    .damping
                    .lower_entries()
                    .zip(track.mass.lower_entries()),
            ) {
                a.add(i, j, nm.effective(m, c, k))?;
            }
            let mut mass = track.mass.clone();
            for (d, &held) in track.constrained.iter().enumerate() {
                if held {
                    mass.add(d, d, 1.0)?;
                }
            }
            let chol = a
                .factor_ldlt("track effective stiffness")?
                .to_cholesky("track effective stiffness")?;
            stepper.mass_factor = Some(mass.factor_ldlt("track mass")?.to_cholesky("track mass")?);

            stepper.history = History::new(&track.mass, &track.damping);

            // influence vectors of the rail DOFs
            let rail_dofs: Vec<usize> = (0..nt)
                .filter(|&d| track.dof_layer[d] == Layer::Rail)
                .collect();
            let tol = sys.run.influence_tolerance;
            let cols: Vec<(usize, Vec<f64>)> = rail_dofs
                .par_iter()
                .map(|&d| {
                    let mut g = vec![0.0; nt];
                    g[d] = 1.0;
                    chol.solve_one(&mut g);
                    let gmax = g.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    let keep = |v: &f64| v.abs() > tol * gmax;
                    let lo = g.iter().position(keep).unwrap_or(d);
                    let hi = g.iter().rposition(keep).map_or(d + 1, |p| p + 1);
                    (lo, g[lo..hi].to_vec())
                })
                .collect();
            let mut column_of = vec![u32::MAX; nt];
            for (c, &d) in rail_dofs.iter().enumerate() {
                column_of[d] = c as u32;
            }
            let (lo, values) = cols.into_iter().unzip();
            stepper.influence = Influence {
                column_of,
                lo,
                values,
            };
            stepper.track_factor = Some(chol);
        }
        Ok(stepper)
    }

    pub fn n_outputs(&self) -> usize {
        self.outputs.len()
    }

    pub fn n_track(&self) -> usize {
        self.nt
    }

    /// Mean number of entries kept per influence vector (a measure of the contact update's cost).
    pub fn mean_influence_length(&self) -> f64 {
        let v = &self.influence.values;
        if v.is_empty() {
            0.0
        } else {
            v.iter().map(|c| c.len()).sum::<usize>() as f64 / v.len() as f64
        }
    }

    /// Approximate flops of one step for one column (multiply-add = 2): the useful work, i.e.
    /// the non-zeros of `M` and `C`, the factor's profile and the influence ranges (the paired
    /// history rows also multiply the zeros of their union pattern).
    pub fn flops_per_column_step(&self) -> f64 {
        let nt = self.nt as f64;
        let hist = 2.0 * self.history.nnz as f64;
        let solve = self
            .track_factor
            .as_ref()
            .map_or(0.0, |f| f.flops_per_column());
        // per wheel: Y_j λ_j over its range (the influence length and the few DOFs the
        // contact point spans) and N_jᵀ x⁰; then S⁻¹ g (4 × 4) and the vehicle's A_v⁻¹ E λ
        let w = N_WHEELS as f64;
        let contact = w * 2.0 * (self.mean_influence_length() + 4.0)
            + w * 2.0 * 4.0
            + 2.0 * w * w
            + 2.0 * (N_DOF * N_WHEELS) as f64;
        // track: history form (3 multiply-adds a DOF); vehicle: (x, v, a) update
        let update = 6.0 * nt + 7.0 * N_DOF as f64;
        let vehicle = 2.0 * 3.0 * (N_DOF * N_DOF) as f64 + 2.0 * (N_DOF * N_DOF) as f64;
        hist + solve + contact + update + vehicle
    }

    /// Contact points, `S⁻¹`, and `Y_j = A_t⁻¹ N_j` (into `y`, on `range[j]`) at step `n`.
    fn contact_step(
        &self,
        n: usize,
        y: &mut [Vec<f64>; N_WHEELS],
        range: &mut [(usize, usize); N_WHEELS],
    ) -> Result<(Option<Contacts>, [[f64; N_WHEELS]; N_WHEELS])> {
        let kh = self.sys.run.hertz_stiffness;
        let mut s = [[0.0; N_WHEELS]; N_WHEELS];
        s.copy_from_slice(&self.etqv);
        for j in 0..N_WHEELS {
            s[j][j] += 1.0 / kh;
        }
        let contacts = self
            .sys
            .track
            .as_ref()
            .map(|t| Contacts::at(t, &self.sys.wheel_positions(n)));
        if let Some(c) = &contacts {
            for j in 0..N_WHEELS {
                let (plo, phi) = range[j];
                y[j][plo..phi].iter_mut().for_each(|v| *v = 0.0);
                let pt = &c.points[j];
                let (mut lo, mut hi) = (usize::MAX, 0);
                for (&d, &w) in pt.dofs.iter().zip(&pt.shape) {
                    if w == 0.0 {
                        continue;
                    }
                    if let Some((clo, g)) = self.influence.column(d) {
                        lo = lo.min(clo);
                        hi = hi.max(clo + g.len());
                        for (yi, gi) in y[j][clo..clo + g.len()].iter_mut().zip(g) {
                            *yi += w * gi;
                        }
                    }
                }
                range[j] = if lo < hi { (lo, hi) } else { (0, 0) };
            }
            for j in 0..N_WHEELS {
                let pt = &c.points[j];
                for k in 0..N_WHEELS {
                    let (lo, hi) = range[k];
                    for (&d, &w) in pt.dofs.iter().zip(&pt.shape) {
                        if d >= lo && d < hi {
                            s[j][k] += w * y[k][d];
                        }
                    }
                }
            }
        }
        Ok((contacts, inverse_fixed(&s, "contact Schur complement")?))
    }

    /// Contact forces of the current state: `λ_j = k_h (z_wj − N_jᵀ x_t − r_j)`.
    fn contact_forces_of(
        &self,
        st: &BlockState,
        contacts: &Option<Contacts>,
        r: &[Lane],
        lam: &mut [Lane],
    ) {
        let (nl, kh) = (st.nl, self.sys.run.hertz_stiffness);
        for j in 0..N_WHEELS {
            for l in 0..nl {
                let mut g = st.xv[(WHEEL_DOF0 + j) * nl + l];
                for q in 0..LANES {
                    g[q] -= r[j * nl + l][q];
                }
                if let Some(c) = contacts {
                    let pt = &c.points[j];
                    for (&d, &w) in pt.dofs.iter().zip(&pt.shape) {
                        axpy(&mut g, -w, &st.xt[d * nl + l]);
                    }
                }
                for q in 0..LANES {
                    g[q] *= kh;
                }
                lam[j * nl + l] = g;
            }
        }
    }

    /// Initial acceleration of a block at rest: `M a₀ = f₀` from the contact forces alone.
    fn rest_acceleration(&self, st: &mut BlockState, contacts: &Option<Contacts>, lam: &[Lane]) {
        let nl = st.nl;
        let vm = &self.sys.vehicle_matrices;
        for j in 0..N_WHEELS {
            let m = vm.mass.at(WHEEL_DOF0 + j, WHEEL_DOF0 + j);
            for l in 0..nl {
                let mut a = ZERO_LANE;
                axpy(&mut a, -1.0 / m, &lam[j * nl + l]);
                st.av[(WHEEL_DOF0 + j) * nl + l] = a;
            }
        }
        if let (Some(c), Some(mf)) = (contacts, &self.mass_factor) {
            st.at.iter_mut().for_each(|v| *v = ZERO_LANE);
            for j in 0..N_WHEELS {
                let pt = &c.points[j];
                for (&d, &w) in pt.dofs.iter().zip(&pt.shape) {
                    for l in 0..nl {
                        let lj = lam[j * nl + l];
                        axpy(&mut st.at[d * nl + l], w, &lj);
                    }
                }
            }
            mf.solve_lanes(&mut st.at, nl);
        }
    }

    fn record_outputs(
        &self,
        st: &BlockState,
        track: &TrackObservation,
        lam: &[Lane],
        out: &mut [Lane],
    ) {
        let nl = st.nl;
        for (o, terms) in self.outputs.iter().enumerate() {
            for l in 0..nl {
                let mut acc = ZERO_LANE;
                for &(term, c) in terms {
                    let x = match term {
                        Term::Vehicle { quantity, dof } => match quantity {
                            Quantity::Displacement => &st.xv[dof * nl + l],
                            Quantity::Velocity => &st.vv[dof * nl + l],
                            Quantity::Acceleration => &st.av[dof * nl + l],
                        },
                        Term::Track { quantity, slot } => track.at(quantity, slot, l),
                        Term::Contact { wheel } => &lam[wheel * nl + l],
                    };
                    axpy(&mut acc, c, x);
                }
                out[o * nl + l] = acc;
            }
        }
    }

    /// The fused track pass (see [`History`]) on a block's history `(u, w)`.
    fn track_pass<const NL: usize>(
        &self,
        step: Option<&ContactCorrection>,
        u: &mut [Lane],
        w: &mut [Lane],
        rhs: &mut [Lane],
    ) {
        if let Some(factor) = &self.track_factor {
            self.history.pass::<NL>(
                &self.newmark,
                step,
                rows_mut(u),
                rows_mut(w),
                rows_mut(rhs),
                factor,
            );
        }
    }

    /// Marches one block of `st.nl · LANES` columns from its initial state through all steps.
    /// `rest`: the state is zero and the initial acceleration follows from the t = 0 load.
    /// The state is consumed: the track part becomes the history form (see the module docs).
    pub fn march(
        &self,
        st: BlockState,
        rest: bool,
        input: &mut dyn BlockInput,
        rec: &mut dyn Recorder,
        progress: &Progress,
    ) -> Result<()> {
        // the row width is a compile-time constant of the fused history pass
        match st.nl {
            1 => self.march_nl::<1>(st, rest, input, rec, progress),
            2 => self.march_nl::<2>(st, rest, input, rec, progress),
            4 => self.march_nl::<4>(st, rest, input, rec, progress),
            nl => Err(CoreError::Internal(format!(
                "unsupported block width {nl} lanes"
            ))),
        }
    }

    fn march_nl<const NL: usize>(
        &self,
        mut st: BlockState,
        rest: bool,
        input: &mut dyn BlockInput,
        rec: &mut dyn Recorder,
        progress: &Progress,
    ) -> Result<()> {
        let (nl, nt) = (st.nl, self.nt);
        // running maxima of |r| and |λ| per column: whether a column diverges must not depend on
        // the columns it shares a block with (PEM's split depends on the thread count)
        let (mut r_max, mut lam_max) = ([ZERO_LANE; NL], [ZERO_LANE; NL]);
        let nm = self.newmark;
        let every = self.sys.run.output_every;
        let mut r = vec![ZERO_LANE; N_WHEELS * nl];
        let mut lam = vec![ZERO_LANE; N_WHEELS * nl];
        let mut out = vec![ZERO_LANE; self.outputs.len() * nl];
        let mut rhs_t = LaneVec::zeros(nt * nl);
        let mut rhs_v = vec![ZERO_LANE; N_DOF * nl];
        let mut xv0 = vec![ZERO_LANE; N_DOF * nl];
        let mut y: [Vec<f64>; N_WHEELS] = std::array::from_fn(|_| vec![0.0; nt]);
        let mut range = [(0usize, 0usize); N_WHEELS];

        // t = 0
        let contacts0 = self
            .sys
            .track
            .as_ref()
            .map(|t| Contacts::at(t, &self.sys.wheel_positions(0)));
        input.irregularity(0, &mut r);
        self.contact_forces_of(&st, &contacts0, &r, &mut lam);
        if rest {
            self.rest_acceleration(&mut st, &contacts0, &lam);
        }
        let mut observed = TrackObservation::new(self.observed.clone(), nl);
        observed.set_from_state(&st.xt, &st.vt, &st.at);
        rec.contact_forces(0, &lam);
        self.record_outputs(&st, &observed, &lam, &mut out);
        rec.record(0, &out);

        // the track state in history form, in place: u over x, w over v
        let (mut u, mut w) = (std::mem::take(&mut st.xt), std::mem::take(&mut st.vt));
        let at = std::mem::take(&mut st.at);
        for ((u, w), a) in u.iter_mut().zip(w.iter_mut()).zip(at.iter()) {
            for q in 0..LANES {
                (u[q], w[q]) = nm.history_of_state(u[q], w[q], a[q]);
            }
        }
        drop(at);
        // history of the first step; later ones come out of the fused update
        self.track_pass::<NL>(None, &mut u, &mut w, &mut rhs_t);

        for n in 1..=self.sys.run.n_steps {
            let (contacts, sinv) = self.contact_step(n, &mut y, &mut range)?;

            // vehicle history (the track's is in rhs_t already), then its uncoupled solve
            let (xv, vv, av) = (rows::<NL>(&st.xv), rows::<NL>(&st.vv), rows::<NL>(&st.av));
            for (i, row) in self.vehicle_history.iter().enumerate() {
                let mut acc = [ZERO_LANE; NL];
                for &(j, [p, q, m]) in row {
                    for l in 0..NL {
                        for c in 0..LANES {
                            acc[l][c] += p * xv[j][l][c] + q * vv[j][l][c] + m * av[j][l][c];
                        }
                    }
                }
                rows_mut::<NL>(&mut rhs_v)[i] = acc;
            }
            // the track's forward sweep was done in the history pass
            if let Some(f) = &self.track_factor {
                f.backward_rows::<NL>(rows_mut(&mut rhs_t));
            }
            let rv = rows::<NL>(&rhs_v);
            for (i, x0) in rows_mut::<NL>(&mut xv0).iter_mut().enumerate() {
                let mut acc = [ZERO_LANE; NL];
                for (j, rj) in rv.iter().enumerate() {
                    let a = self.av_inv.at(i, j);
                    for l in 0..NL {
                        axpy(&mut acc[l], a, &rj[l]);
                    }
                }
                *x0 = acc;
            }

            // contact forces (exact coupling) and the corrections
            input.irregularity(n, &mut r);
            for (k, rk) in r.iter().enumerate() {
                let m = &mut r_max[k % NL];
                for q in 0..LANES {
                    m[q] = m[q].max(rk[q].abs());
                }
            }
            for l in 0..nl {
                let mut g = [ZERO_LANE; N_WHEELS];
                for j in 0..N_WHEELS {
                    g[j] = xv0[(WHEEL_DOF0 + j) * nl + l];
                    for c in 0..LANES {
                        g[j][c] -= r[j * nl + l][c];
                    }
                    if let Some(ct) = &contacts {
                        let pt = &ct.points[j];
                        for (&d, &w) in pt.dofs.iter().zip(&pt.shape) {
                            axpy(&mut g[j], -w, &rhs_t[d * nl + l]);
                        }
                    }
                }
                for j in 0..N_WHEELS {
                    let mut acc = ZERO_LANE;
                    for k in 0..N_WHEELS {
                        axpy(&mut acc, sinv[j][k], &g[k]);
                    }
                    if !acc.iter().all(|v| v.is_finite()) {
                        return Err(CoreError::NonFinite {
                            step: n,
                            what: "wheel–rail force".into(),
                        });
                    }
                    for q in 0..LANES {
                        lam_max[l][q] = lam_max[l][q].max(acc[q].abs());
                    }
                    lam[j * nl + l] = acc;
                }
            }
            for i in 0..N_DOF {
                for l in 0..nl {
                    let mut acc = xv0[i * nl + l];
                    for j in 0..N_WHEELS {
                        axpy(&mut acc, -self.qv[i][j], &lam[j * nl + l]);
                    }
                    xv0[i * nl + l] = acc;
                }
            }
            // x_t = x_t⁰ + Σ_j Y_j λ_j, added as the pass reads each row
            let correction = ContactCorrection::new(
                &y,
                if contacts.is_some() {
                    range
                } else {
                    [(0, 0); N_WHEELS]
                },
                &lam,
            );
            let record = n % every == 0;
            if record {
                observed.capture::<NL>(rows(&rhs_t), &correction, rows(&u));
            }
            self.track_pass::<NL>(Some(&correction), &mut u, &mut w, &mut rhs_t);
            nm.advance(&mut st.xv, &mut st.vv, &mut st.av, &xv0);

            rec.contact_forces(n, &lam);
            if record {
                observed.finish(&w, &nm);
                self.record_outputs(&st, &observed, &lam, &mut out);
                rec.record(n / every, &out);
            }
            if n % REPORT_EVERY == 0 {
                progress.advance(REPORT_EVERY as u64)?;
                // a stable linear march keeps |P| within a dynamic amplification of k_h·|r|
                let limit = DIVERGENCE_FACTOR * self.sys.run.hertz_stiffness;
                let column =
                    |c: usize| (lam_max[c / LANES][c % LANES], r_max[c / LANES][c % LANES]);
                if let Some((force, _)) = (0..NL * LANES).map(column).find(|&(f, r)| f > limit * r)
                {
                    return Err(CoreError::Diverged { step: n, force });
                }
            }
        }
        progress.advance((self.sys.run.n_steps % REPORT_EVERY) as u64)?;
        Ok(())
    }

    /// Lane state from harmonic unit states: column `c` gets `Re Σ_k coef(c, k) · X_k`.
    ///
    /// As one real matrix product `S = H C` (faer, sequential: we are inside the block loop),
    /// `H = [Re X_k, −Im X_k]` (state × 2K, [`Self::harmonic_basis`]), `C = [Re coef; Im coef]`
    /// (2K × columns): a Monte Carlo block combines all frequencies for all its samples at GEMM
    /// speed.
    pub fn state_from_harmonics(
        &self,
        nl: usize,
        states: &[crate::harmonic::HarmonicState],
        coef: &dyn Fn(usize, usize) -> num_complex::Complex64,
    ) -> BlockState {
        self.state_from_basis(nl, &self.harmonic_basis(states), coef)
    }

    /// `H = [Re X_k, −Im X_k]`, state × 2K, the basis of [`Self::state_from_basis`]: built once
    /// per run where all blocks combine the same states (Monte Carlo).
    pub fn harmonic_basis(&self, states: &[crate::harmonic::HarmonicState]) -> faer::Mat<f64> {
        let nt = self.nt;
        let entry = |h: &crate::harmonic::HarmonicState, r: usize| {
            let (part, i) = (r / (N_DOF + nt), r % (N_DOF + nt));
            let (v, t) = match part {
                0 => (&h.xv, &h.xt),
                1 => (&h.vv, &h.vt),
                _ => (&h.av, &h.at),
            };
            if i < N_DOF {
                v[i]
            } else {
                t[i - N_DOF]
            }
        };
        faer::Mat::from_fn(3 * (N_DOF + nt), 2 * states.len(), |r, c| {
            let x = entry(&states[c / 2], r);
            if c % 2 == 0 {
                x.re
            } else {
                -x.im
            }
        })
    }

    /// [`Self::state_from_harmonics`] with the basis of the states given.
    pub fn state_from_basis(
        &self,
        nl: usize,
        h: &faer::Mat<f64>,
        coef: &dyn Fn(usize, usize) -> num_complex::Complex64,
    ) -> BlockState {
        let nt = self.nt;
        let (n_state, k2) = (h.nrows(), h.ncols());
        debug_assert_eq!(
            n_state,
            3 * (N_DOF + nt),
            "a basis of this stepper's states"
        );
        let n_cols = nl * LANES;
        let cm = faer::Mat::from_fn(k2, n_cols, |r, col| {
            let z = coef(col, r / 2);
            if r % 2 == 0 {
                z.re
            } else {
                z.im
            }
        });
        let mut sm = faer::Mat::<f64>::zeros(n_state, n_cols);
        faer::linalg::matmul::matmul(&mut sm, faer::Accum::Replace, h, &cm, 1.0, faer::Par::Seq);
        let mut st = BlockState::zeros(nt, nl);
        for col in 0..n_cols {
            let (l, q) = (col / LANES, col % LANES);
            for (part, (v, t)) in [
                (&mut st.xv, &mut st.xt),
                (&mut st.vv, &mut st.vt),
                (&mut st.av, &mut st.at),
            ]
            .into_iter()
            .enumerate()
            {
                let base = part * (N_DOF + nt);
                for i in 0..N_DOF {
                    v[i * nl + l][q] = sm[(base + i, col)];
                }
                for i in 0..nt {
                    t[i * nl + l][q] = sm[(base + N_DOF + i, col)];
                }
            }
        }
        st
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_complex::Complex64 as C64;

    /// Marches `m x'' + c x' + k x = k r(t)`, `r = e^{iΩt}` from rest with the kernel's Newmark
    /// pieces (cos and sin columns), returns the largest error against the closed form over
    /// `periods` forcing periods, relative to the steady amplitude.
    fn sdof_error(dt: f64, periods: f64) -> f64 {
        let (m, c, k, big_omega) = (2.0, 3.0, 8000.0, 40.0);
        let nm = Newmark::new(dt);
        let a_eff = nm.effective(m, c, k);
        let [p, q, mm] = nm.history(m, c);
        let omega = (k / m).sqrt();
        let zeta = c / (2.0 * (k * m).sqrt());
        let wd = omega * (1.0 - zeta * zeta).sqrt();
        let x_ss = C64::new(k, 0.0) / C64::new(k - m * big_omega * big_omega, c * big_omega);
        let amp = -x_ss;
        let bmp = (amp * zeta * omega - C64::new(0.0, big_omega) * x_ss) / wd;
        let exact = |t: f64| {
            x_ss * C64::from_polar(1.0, big_omega * t)
                + (amp * (wd * t).cos() + bmp * (wd * t).sin()) * (-zeta * omega * t).exp()
        };
        let force = |t: f64| -> Lane {
            let mut f = [0.0; LANES];
            f[0] = k * (big_omega * t).cos();
            f[1] = k * (big_omega * t).sin();
            f
        };
        let (mut x, mut v) = ([[0.0; LANES]], [[0.0; LANES]]);
        let f0 = force(0.0);
        let mut a = [f0.map(|f| f / m)];
        let n = (periods * std::f64::consts::TAU / big_omega / dt).round() as usize;
        let mut err: f64 = 0.0;
        for s in 1..=n {
            let t = s as f64 * dt;
            let f = force(t);
            let mut xn = [[0.0; LANES]];
            for l in 0..LANES {
                xn[0][l] = (f[l] + p * x[0][l] + q * v[0][l] + mm * a[0][l]) / a_eff;
            }
            nm.advance(&mut x, &mut v, &mut a, &xn);
            let e = exact(t);
            err = err.max((C64::new(x[0][0], x[0][1]) - e).norm() / x_ss.norm());
        }
        err
    }

    /// The history form `(u, w)` the track marches is the same recursion as `(x, v, a)`: an
    /// SDOF marched both ways agrees to round-off in displacement, velocity and acceleration.
    #[test]
    fn history_form_is_the_newmark_recursion() {
        let (m, c, k, dt) = (2.0, 3.0, 8000.0, 1e-3);
        let nm = Newmark::new(dt);
        let a_eff = nm.effective(m, c, k);
        let [p, q, mm] = nm.history(m, c);
        let force = |s: usize| (40.0 * s as f64 * dt).sin() * k;
        let (mut x, mut v, mut a) = ([[0.0; LANES]], [[0.0; LANES]], [[force(0) / m; LANES]]);
        let (mut u, mut w) = nm.history_of_state(0.0, 0.0, a[0][0]);
        let mut worst: [f64; 3] = [0.0; 3];
        for s in 1..=2000 {
            let xn = (force(s) + p * x[0][0] + q * v[0][0] + mm * a[0][0]) / a_eff;
            nm.advance(&mut x, &mut v, &mut a, &[[xn; LANES]]);
            // the same step in history form: b = m u + c w
            let xh = (force(s) + m * u + c * w) / a_eff;
            let u_old = u;
            (u, w) = nm.advance_history(xh, u, w);
            let (vh, ah) = nm.rates_of_history(xh, u_old, w);
            for (e, (h, r)) in worst
                .iter_mut()
                .zip([(xh, x[0][0]), (vh, v[0][0]), (ah, a[0][0])])
            {
                *e = e.max((h - r).abs());
            }
        }
        let scale = [1.0, 40.0, 1600.0]; // |x| ≈ 1, |v| ≈ Ω|x|, |a| ≈ Ω²|x|
        for (e, s) in worst.iter().zip(scale) {
            assert!(*e < 1e-9 * s, "history form differs by {e} (scale {s})");
        }
    }

    #[test]
    fn sdof_pseudo_harmonic_from_rest_matches_closed_form_transient_included() {
        // forcing period 0.157 s, natural period 0.099 s, ζ ≈ 0.012: the transient lasts the run
        let coarse = sdof_error(1e-3, 20.0);
        let fine = sdof_error(5e-4, 20.0);
        assert!(fine < 2e-2, "error {fine}");
        // second order: halving the step divides the error by about four
        let order = (coarse / fine).log2();
        assert!(
            (order - 2.0).abs() < 0.15,
            "order {order} ({coarse} -> {fine})"
        );
        assert!(sdof_error(1e-4, 20.0) < 1e-3);
    }
}
