//! The coupled step of vehicle and track, marched for a block of right-hand-side columns.
//!
//! Each step solves `A x_{n+1} = b + f_c` by the Newmark recursion of [`crate::newmark`], the
//! track in history form with its right-hand side from [`crate::history`].
//!
//! ## Exact moving contact
//! The contact forces `λ_j = k_hj (z_wj − N_jᵀ x_t − r_j)` of the `n_w` wheels load the vehicle
//! by `−E λ` and the track by `N λ`. Writing `x_v = x_v⁰ − A_v⁻¹ E λ` and `x_t = x_t⁰ + Y λ` with
//! `x⁰ = A⁻¹ b` and `Y = A_t⁻¹ N` gives an `n_w × n_w` system for λ,
//! `(K_h⁻¹ + Eᵀ A_v⁻¹ E + Nᵀ Y) λ = Eᵀ x_v⁰ − Nᵀ x_t⁰ − r`, the same for every column. So a
//! step costs one banded solve per column (all columns of the block in one sweep), an
//! `n_w × n_w` product per column, and `Y λ`; `Y` is assembled from the precomputed influence vectors
//! `A_t⁻¹ e_d` of the rail DOFs ([`crate::influence`]), shared by all blocks. No iteration
//! between subsystems.
//!
//! ## A step
//! 1. predictor: the uncoupled solves `x⁰ = A⁻¹ b` of vehicle and track;
//! 2. contact: the contact points, the Schur complement `S` (both from the run's table of them
//!    where it has one, see [`crate::coupling`]), and the forces `λ` of every column;
//! 3. corrector: `x = x⁰ + (correction by λ)` (for the track `Σ_j Y_j λ_j` over each wheel's
//!    range), then the fused pass that moves the track's history and forms the next step's;
//! 4. record: contact forces every step, outputs every `output_every` steps.
//!
//! All buffers of a block (`BlockScratch`, and the track rows `[ũ | w̃ | b]` of the fused pass)
//! are allocated before its first step; without a table, the wheels' `Y_j` grow to their
//! ranges in the first steps and are reused after.

use crate::banded::{BandedCholesky, SymBanded};
use crate::block::{BlockInput, BlockState, Recorder};
use crate::contact::Contacts;
use crate::coupling::{CouplingInputs, CouplingTable, StepCoupling};
use crate::dense::{band_lu_solve, Dense};
use crate::error::{CoreError, Result};
use crate::history::{split_rows, HistoryOperator};
use crate::influence::RailInfluence;
use crate::newmark::Newmark;
use crate::observation::{OutputMap, TrackObservation};
use crate::outputs::OutputRequest;
use crate::progress::Progress;
use crate::scalar::{axpy, rows, rows_mut, Lane, LaneVec, Row, LANES, ZERO_LANE};
#[cfg(target_arch = "x86_64")]
use crate::simd::SimdPath;
use crate::system::{CoupledSystem, RunParams};
use crate::track::TrackModel;

/// Steps between progress reports (and cancellation and divergence checks) of a block.
const REPORT_EVERY: usize = 32;

/// A column's contact force above this many times its `k_h · max|r|` (both maxima over the steps
/// so far) means the march has diverged (a stable linear response stays within a dynamic
/// amplification of tens).
const DIVERGENCE_FACTOR: f64 = 1e4;

/// The vehicle's constant step operators (from the Newmark formulas entry by entry; kept as
/// the non-zeros of each row: a train's cars do not couple, so its matrices are block diagonal).
struct VehicleOperators {
    /// `A_v⁻¹`: row `i`'s non-zero `(j, a)`
    av_inv: Vec<Vec<(usize, f64)>>,
    /// vehicle history `b_v = P x + Q v + M a`: row `i`'s non-zero `(j, [p, q, m])`
    history: Vec<Vec<(usize, [f64; 3])>>,
    /// `A_v⁻¹ E` (`n_dof × n_w`): row `i`'s non-zero `(wheel, q)`
    qv: Vec<Vec<(usize, f64)>>,
    /// `Eᵀ A_v⁻¹ E` (`n_w × n_w`, row-major)
    etqv: Vec<f64>,
}

impl VehicleOperators {
    fn new(sys: &CoupledSystem, nm: &Newmark) -> Result<Self> {
        let vm = &sys.vehicle_matrices;
        let (n, nw) = (vm.n_dof(), vm.n_wheels());
        // the same scalar formulas as the SDOF test exercises, entry by entry
        let mut av = Dense::zeros(n);
        let mut hv = [Dense::zeros(n), Dense::zeros(n), Dense::zeros(n)];
        for i in 0..n {
            for j in 0..n {
                let (m, c, k) = (vm.mass.at(i, j), vm.damping.at(i, j), vm.stiffness.at(i, j));
                *av.at_mut(i, j) = nm.effective(m, c, k);
                for (h, v) in hv.iter_mut().zip(nm.history(m, c)) {
                    *h.at_mut(i, j) = v;
                }
            }
        }
        let av_inv = av.inverse("vehicle effective stiffness")?;
        // the coupling pattern of the vehicle is sparse; the rows keep the dense order of `j`
        let history = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| (j, [0, 1, 2].map(|h| hv[h].at(i, j))))
                    .filter(|(_, pqm)| pqm.iter().any(|&v| v != 0.0))
                    .collect()
            })
            .collect();
        let wd = &vm.wheel_dofs;
        // exact zeros only: across cars (the inverse of a block-diagonal matrix is block diagonal
        // to the bit); within a car every entry is kept, in the dense order
        let rows_of = |cols: &mut dyn Iterator<Item = (usize, f64)>| -> Vec<(usize, f64)> {
            cols.filter(|&(_, v)| v != 0.0).collect()
        };
        let av_inv_rows = (0..n)
            .map(|i| rows_of(&mut (0..n).map(|j| (j, av_inv.at(i, j)))))
            .collect();
        let qv = (0..n)
            .map(|i| rows_of(&mut (0..nw).map(|j| (j, av_inv.at(i, wd[j])))))
            .collect();
        let etqv = (0..nw * nw)
            .map(|e| av_inv.at(wd[e / nw], wd[e % nw]))
            .collect();
        Ok(VehicleOperators {
            av_inv: av_inv_rows,
            history,
            qv,
            etqv,
        })
    }

    /// The uncoupled solve `x_v⁰ = A_v⁻¹ b_v` of the vehicle history (`b_v` into `rhs`).
    #[inline(always)]
    fn predict<const NL: usize>(&self, st: &BlockState, rhs: &mut [Lane], xv0: &mut [Lane]) {
        let (xv, vv, av) = (rows::<NL>(&st.xv), rows::<NL>(&st.vv), rows::<NL>(&st.av));
        for (i, row) in self.history.iter().enumerate() {
            let mut acc = [ZERO_LANE; NL];
            for &(j, [p, q, m]) in row {
                for l in 0..NL {
                    for c in 0..LANES {
                        acc[l][c] += p * xv[j][l][c] + q * vv[j][l][c] + m * av[j][l][c];
                    }
                }
            }
            rows_mut::<NL>(rhs)[i] = acc;
        }
        let rv = rows::<NL>(rhs);
        for (x0, row) in rows_mut::<NL>(xv0).iter_mut().zip(&self.av_inv) {
            let mut acc = [ZERO_LANE; NL];
            for &(j, a) in row {
                for l in 0..NL {
                    axpy(&mut acc[l], a, &rv[j][l]);
                }
            }
            *x0 = acc;
        }
    }

    /// `x_v = x_v⁰ − A_v⁻¹ E λ`, in place.
    #[inline(always)]
    fn correct<const NL: usize>(&self, lam: &[Lane], xv: &mut [Lane]) {
        for (i, row) in self.qv.iter().enumerate() {
            for l in 0..NL {
                let mut acc = xv[i * NL + l];
                for &(j, q) in row {
                    axpy(&mut acc, -q, &lam[j * NL + l]);
                }
                xv[i * NL + l] = acc;
            }
        }
    }
}

/// The track's constant step operators.
struct TrackOperators {
    /// `A_t = K + a1 C + a0 M`
    factor: BandedCholesky,
    /// `M` (unit diagonal at held DOFs), for the initial acceleration from rest
    mass_factor: BandedCholesky,
    history: HistoryOperator,
    influence: RailInfluence,
}

/// The track's constant Newmark matrix `A_t = K + a1 C + a0 M` (not yet factored).
pub(crate) fn effective_track_matrix(track: &TrackModel, nm: &Newmark) -> Result<SymBanded<f64>> {
    let mut a = SymBanded::zeros(track.n_dof(), track.stiffness.kd());
    for ((i, j, k), ((_, _, c), (_, _, m))) in track.stiffness.lower_entries().zip(
        track
            .damping
            .lower_entries()
            .zip(track.mass.lower_entries()),
    ) {
        a.add(i, j, nm.effective(m, c, k))?;
    }
    Ok(a)
}

impl TrackOperators {
    fn new(track: &TrackModel, nm: &Newmark, run: &RunParams, progress: &Progress) -> Result<Self> {
        let a = effective_track_matrix(track, nm)?;
        let mut mass = track.mass.clone();
        for (d, &held) in track.constrained.iter().enumerate() {
            if held {
                mass.add(d, d, 1.0)?;
            }
        }
        let factor = a
            .factor_ldlt("track effective stiffness")?
            .to_cholesky("track effective stiffness")?;
        let mass_factor = mass.factor_ldlt("track mass")?.to_cholesky("track mass")?;
        let history = HistoryOperator::new(&track.mass, &track.damping, nm, &factor);
        progress.check()?;
        let influence = RailInfluence::new(
            &factor,
            &track.dof_layer,
            run.influence_tolerance,
            run.setup_memory_limit,
            progress,
        )?;
        Ok(TrackOperators {
            factor,
            mass_factor,
            history,
            influence,
        })
    }
}

/// Everything a march needs that does not depend on the columns: factors, history operators,
/// influence vectors, resolved outputs. Built once per run, shared read-only by all threads.
pub struct Stepper<'s> {
    pub sys: &'s CoupledSystem,
    pub newmark: Newmark,
    nt: usize,
    vehicle: VehicleOperators,
    /// absent on a rigid track
    track: Option<TrackOperators>,
    outputs: OutputMap,
    /// the coupling of every step, where it fits the set-up's memory (else each block works
    /// it out as it goes: the same numbers)
    couplings: Option<CouplingTable>,
}

/// The buffers of one block's march, allocated once before its first step; lanes are
/// `[dof * nl + l]` (`[wheel * nl + l]` for `r` and `lam`).
struct BlockScratch {
    /// irregularity under each wheel
    r: Vec<Lane>,
    /// contact forces
    lam: Vec<Lane>,
    /// output values of a recorded step, `[output * nl + l]`
    out: Vec<Lane>,
    /// vehicle history `b_v`
    rhs_v: Vec<Lane>,
    /// vehicle: `x_v⁰`, then the new displacement
    xv0: Vec<Lane>,
    /// a column row's right-hand side of the contact system, `[wheel]`
    gap: Vec<Lane>,
    observed: TrackObservation,
}

impl BlockScratch {
    fn new(stepper: &Stepper, nl: usize) -> Self {
        let (nv, nw) = (stepper.n_vehicle(), stepper.sys.n_wheels());
        BlockScratch {
            r: vec![ZERO_LANE; nw * nl],
            lam: vec![ZERO_LANE; nw * nl],
            out: vec![ZERO_LANE; stepper.outputs.len() * nl],
            rhs_v: vec![ZERO_LANE; nv * nl],
            xv0: vec![ZERO_LANE; nv * nl],
            gap: vec![ZERO_LANE; nw],
            observed: stepper.outputs.track_observation(nl),
        }
    }
}

/// Running maxima of `|r|` and `|λ|` per column: whether a column diverges must not depend on
/// the columns it shares a block with (PEM's split depends on the thread count).
struct DivergenceGuard<const NL: usize> {
    r_max: Row<NL>,
    lam_max: Row<NL>,
}

impl<const NL: usize> DivergenceGuard<NL> {
    fn new() -> Self {
        DivergenceGuard {
            r_max: [ZERO_LANE; NL],
            lam_max: [ZERO_LANE; NL],
        }
    }

    #[inline(always)]
    fn note_irregularity(&mut self, r: &[Lane]) {
        for (k, rk) in r.iter().enumerate() {
            let m = &mut self.r_max[k % NL];
            for q in 0..LANES {
                m[q] = m[q].max(rk[q].abs());
            }
        }
    }

    /// A stable linear march keeps `|P|` within a dynamic amplification of `k_h·|r|`.
    #[inline(always)]
    fn check(&self, n: usize, hertz_stiffness: f64) -> Result<()> {
        let limit = DIVERGENCE_FACTOR * hertz_stiffness;
        let column = |c: usize| {
            (
                self.lam_max[c / LANES][c % LANES],
                self.r_max[c / LANES][c % LANES],
            )
        };
        match (0..NL * LANES).map(column).find(|&(f, r)| f > limit * r) {
            Some((force, _)) => Err(CoreError::Diverged { step: n, force }),
            None => Ok(()),
        }
    }
}

impl<'s> Stepper<'s> {
    /// Builds the operators; advances `progress` by [`Self::setup_work`] units on the way and
    /// stops with [`CoreError::Cancelled`] once it is cancelled.
    pub fn new(
        sys: &'s CoupledSystem,
        requests: &[OutputRequest],
        progress: &Progress,
    ) -> Result<Self> {
        let newmark = Newmark::new(sys.run.dt);
        let outputs = OutputMap::new(sys, requests)?;
        let vehicle = VehicleOperators::new(sys, &newmark)?;
        let track = sys
            .track
            .as_ref()
            .map(|t| TrackOperators::new(t, &newmark, &sys.run, progress))
            .transpose()?;
        Ok(Stepper {
            sys,
            newmark,
            nt: sys.n_track(),
            vehicle,
            track,
            outputs,
            couplings: None,
        })
    }

    /// Works out the coupling of every step once, for all blocks (`coupling::CouplingTable`),
    /// where it fits what the influence vectors leave of the set-up's memory (else each block
    /// works it out as it goes: the same numbers). Worth it where a run marches more blocks than it has
    /// threads: each thread marches several, and each block would work every step out again.
    pub fn tabulate_couplings(&mut self, progress: &Progress) -> Result<()> {
        let budget = self.sys.run.setup_memory_limit - self.influence_bytes() as f64;
        self.couplings = CouplingTable::build(
            &self.coupling_inputs(),
            self.sys.run.n_steps,
            budget,
            progress,
        )?;
        Ok(())
    }

    /// What a step's coupling is made of.
    fn coupling_inputs(&self) -> CouplingInputs<'_> {
        CouplingInputs {
            sys: self.sys,
            etqv: &self.vehicle.etqv,
            influence: self.track.as_ref().map(|t| &t.influence),
        }
    }

    /// Heap bytes of the contact influence vectors.
    pub fn influence_bytes(&self) -> usize {
        self.track.as_ref().map_or(0, |t| t.influence.bytes())
    }

    /// About the bytes the table of the steps' couplings takes where it is built (see
    /// `CouplingTable::estimate`; [`Self::tabulate_couplings`] builds it only below the
    /// set-up's memory limit and [`crate::coupling::MAX_TABLE_BYTES`]).
    pub fn coupling_table_estimate(&self) -> Result<usize> {
        CouplingTable::estimate(&self.coupling_inputs(), self.sys.run.n_steps)
    }

    /// Heap bytes of the table of the steps' couplings (0 where each block works them out).
    pub fn coupling_table_bytes(&self) -> usize {
        self.couplings.as_ref().map_or(0, CouplingTable::bytes)
    }

    /// Units of [`Progress`] that [`Self::new`] reports for `sys` (one per rail DOF, whose
    /// influence vector it computes).
    pub fn setup_work(sys: &CoupledSystem) -> u64 {
        sys.track
            .as_ref()
            .map_or(0, |t| RailInfluence::setup_work(&t.dof_layer))
    }

    pub fn n_outputs(&self) -> usize {
        self.outputs.len()
    }

    pub fn n_track(&self) -> usize {
        self.nt
    }

    pub fn n_vehicle(&self) -> usize {
        self.vehicle.av_inv.len()
    }

    /// Mean number of entries kept per influence vector (a measure of the contact update's cost).
    pub fn mean_influence_length(&self) -> f64 {
        self.track
            .as_ref()
            .map_or(0.0, |t| t.influence.mean_length())
    }

    /// Approximate flops of one step for one column (multiply-add = 2): the useful work, i.e.
    /// the non-zeros of `M` and `C`, the factor's profile and the influence ranges (the paired
    /// history rows also multiply the zeros of their union pattern).
    pub fn flops_per_column_step(&self) -> f64 {
        let nt = self.nt as f64;
        let hist = 2.0 * self.track.as_ref().map_or(0, |t| t.history.nnz) as f64;
        let solve = self
            .track
            .as_ref()
            .map_or(0.0, |t| t.factor.sweep_flops_per_column());
        // per wheel: Y_j λ_j over its range (the influence length and the few DOFs the
        // contact point spans) and N_jᵀ x⁰; then S⁻¹ g (n_w × n_w) and the vehicle's A_v⁻¹ E λ
        let v = &self.vehicle;
        let w = self.sys.n_wheels() as f64;
        let nnz = |rows: &[Vec<(usize, f64)>]| rows.iter().map(Vec::len).sum::<usize>() as f64;
        let contact = w * 2.0 * (self.mean_influence_length() + 4.0)
            + w * 2.0 * 4.0
            + 2.0 * w * w
            + 2.0 * nnz(&v.qv);
        // track: the scaled history pair (2 subtractions a DOF); vehicle: (x, v, a) update
        let update = 2.0 * nt + 7.0 * self.n_vehicle() as f64;
        let history_nnz = v.history.iter().map(Vec::len).sum::<usize>() as f64;
        let vehicle = 2.0 * 3.0 * history_nnz + 2.0 * nnz(&v.av_inv);
        hist + solve + contact + update + vehicle
    }

    /// Contact forces of the current state: `λ_j = k_h (z_wj − N_jᵀ x_t − r_j)`.
    #[inline(always)]
    fn contact_forces_of(
        &self,
        st: &BlockState,
        contacts: &Option<Contacts>,
        r: &[Lane],
        lam: &mut [Lane],
    ) {
        let nl = st.nl;
        let (wheel_dofs, kh) = (
            &self.sys.vehicle_matrices.wheel_dofs,
            &self.sys.run.hertz_stiffness,
        );
        for (j, (&wd, &kh)) in wheel_dofs.iter().zip(kh).enumerate() {
            for l in 0..nl {
                let mut g = st.xv[wd * nl + l];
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

    /// The coupled contact forces of step `n`, `λ = S⁻¹ (Eᵀ x_v⁰ − Nᵀ x_t⁰ − r)`, column by
    /// column (into `s.lam`), and their running maxima.
    #[inline(always)]
    fn solve_contact_forces<const NL: usize>(
        &self,
        n: usize,
        s: &mut BlockScratch,
        coupling: &StepCoupling,
        xt0: &[Lane],
        lam_max: &mut Row<NL>,
    ) -> Result<()> {
        let (xv0, r, g) = (&s.xv0, &s.r, &mut s.gap);
        let (contacts, sinv) = (coupling.contacts.as_ref(), &coupling.schur_inv);
        let nw = g.len();
        for l in 0..NL {
            for (j, &wd) in self.sys.vehicle_matrices.wheel_dofs.iter().enumerate() {
                g[j] = xv0[wd * NL + l];
                for c in 0..LANES {
                    g[j][c] -= r[j * NL + l][c];
                }
                if let Some(ct) = contacts {
                    let pt = &ct.points[j];
                    for (&d, &w) in pt.dofs.iter().zip(&pt.shape) {
                        axpy(&mut g[j], -w, &xt0[d * NL + l]);
                    }
                }
            }
            if let Some(b) = coupling.schur_band {
                // a train: S = L U in band form (see `StepCoupling::compute`); g becomes λ in
                // place
                band_lu_solve(nw, b, &coupling.schur, sinv, g);
            }
            for j in 0..nw {
                let acc = match coupling.schur_band {
                    Some(_) => g[j],
                    None => {
                        let mut acc = ZERO_LANE;
                        for k in 0..nw {
                            axpy(&mut acc, sinv[j * nw + k], &g[k]);
                        }
                        acc
                    }
                };
                if !acc.iter().all(|v| v.is_finite()) {
                    return Err(CoreError::NonFinite {
                        step: n,
                        what: "wheel–rail force".into(),
                    });
                }
                for q in 0..LANES {
                    lam_max[l][q] = lam_max[l][q].max(acc[q].abs());
                }
                s.lam[j * NL + l] = acc;
            }
        }
        Ok(())
    }

    /// Initial acceleration of a block at rest: `M a₀ = f₀` from the contact forces alone
    /// (inlined into the march: compiled for its instruction set, like the sweeps of a step).
    #[inline(always)]
    fn rest_acceleration<const NL: usize>(
        &self,
        st: &mut BlockState,
        contacts: &Option<Contacts>,
        lam: &[Lane],
    ) {
        let vm = &self.sys.vehicle_matrices;
        for (j, &wd) in vm.wheel_dofs.iter().enumerate() {
            let m = vm.mass.at(wd, wd);
            for l in 0..NL {
                let mut a = ZERO_LANE;
                axpy(&mut a, -1.0 / m, &lam[j * NL + l]);
                st.av[wd * NL + l] = a;
            }
        }
        if let (Some(c), Some(t)) = (contacts, &self.track) {
            st.at.iter_mut().for_each(|v| *v = ZERO_LANE);
            for (j, pt) in c.points.iter().enumerate() {
                for (&d, &w) in pt.dofs.iter().zip(&pt.shape) {
                    for l in 0..NL {
                        let lj = lam[j * NL + l];
                        axpy(&mut st.at[d * NL + l], w, &lj);
                    }
                }
            }
            t.mass_factor.solve_rows::<NL>(rows_mut(&mut st.at));
        }
    }

    /// The fused track pass (see [`HistoryOperator`]) on a block's track rows `[ũ | w̃ | b]`.
    #[inline(always)]
    fn track_pass<const NL: usize>(&self, advance: bool, rows: &mut [Lane]) {
        if let Some(t) = &self.track {
            t.history
                .pass::<NL>(&self.newmark, advance, rows_mut(rows), &t.factor);
        }
    }

    /// Marches one block of `st.nl · LANES` columns from its initial state through all steps.
    /// `rest`: the state is zero and the initial acceleration follows from the t = 0 load.
    /// The state is consumed: the track part becomes the history form (see [`crate::newmark`]).
    pub fn march(
        &self,
        st: BlockState,
        rest: bool,
        input: &mut dyn BlockInput,
        rec: &mut dyn Recorder,
        progress: &Progress,
    ) -> Result<()> {
        match crate::simd::selected()? {
            // SAFETY: `selected` returns a path only where the CPU has its features
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx512 => unsafe { self.march_avx512(st, rest, input, rec, progress) },
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx2 => unsafe { self.march_avx2(st, rest, input, rec, progress) },
            _ => self.march_widths(st, rest, input, rec, progress),
        }
    }

    /// [`Self::march`] compiled for AVX-512 (the whole march is inlined into it).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512vl,avx512dq,avx2,fma")]
    unsafe fn march_avx512(
        &self,
        st: BlockState,
        rest: bool,
        input: &mut dyn BlockInput,
        rec: &mut dyn Recorder,
        progress: &Progress,
    ) -> Result<()> {
        self.march_widths(st, rest, input, rec, progress)
    }

    /// [`Self::march`] compiled for AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn march_avx2(
        &self,
        st: BlockState,
        rest: bool,
        input: &mut dyn BlockInput,
        rec: &mut dyn Recorder,
        progress: &Progress,
    ) -> Result<()> {
        self.march_widths(st, rest, input, rec, progress)
    }

    #[inline(always)]
    fn march_widths(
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
            3 => self.march_nl::<3>(st, rest, input, rec, progress),
            4 => self.march_nl::<4>(st, rest, input, rec, progress),
            nl => Err(CoreError::Internal(format!(
                "unsupported block width {nl} lanes"
            ))),
        }
    }

    #[inline(always)]
    fn march_nl<const NL: usize>(
        &self,
        mut st: BlockState,
        rest: bool,
        input: &mut dyn BlockInput,
        rec: &mut dyn Recorder,
        progress: &Progress,
    ) -> Result<()> {
        let nm = self.newmark;
        let every = self.sys.run.output_every;
        let mut s = BlockScratch::new(self, NL);
        let mut guard = DivergenceGuard::<NL>::new();

        // the contact points of t = 0, and where each block works out its steps' coupling, the
        // buffers it does that in
        let inputs = self.coupling_inputs();
        let mut own = StepCoupling::at_step(&inputs, 0);
        self.record_start::<NL>(&mut st, rest, input, rec, &mut s, &own.contacts);
        // the track rows [ũ | w̃ | b] (b: `ŷ` after the fused pass, `x_t⁰` after the backward
        // sweep, then `x_t`)
        let mut track = self.history_form(&mut st);
        // history of the first step; later ones come out of the fused update
        self.track_pass::<NL>(false, &mut track);

        for n in 1..=self.sys.run.n_steps {
            let coupling = match &self.couplings {
                Some(table) => table.at(n),
                None => {
                    own.compute(&inputs, n)?;
                    &own
                }
            };
            // predictor: the uncoupled solves x⁰ (the track's forward sweep was done in the
            // history pass)
            self.vehicle.predict::<NL>(&st, &mut s.rhs_v, &mut s.xv0);
            if let Some(t) = &self.track {
                t.factor
                    .backward_rows::<NL>(rows_mut(split_rows(&mut track).2));
            }

            // contact: the exact wheel–rail forces
            input.irregularity(n, &mut s.r);
            guard.note_irregularity(&s.r);
            self.solve_contact_forces::<NL>(
                n,
                &mut s,
                coupling,
                split_rows(&mut track).2,
                &mut guard.lam_max,
            )?;

            // corrector: x = x⁰ + correction; x_t = x_t⁰ + Σ_j Y_j λ_j over the wheels' ranges,
            // then the fused pass moves the history to x_t and forms the next step's
            self.vehicle.correct::<NL>(&s.lam, &mut s.xv0);
            if coupling.contacts.is_some() {
                coupling
                    .wheels
                    .add_correction::<NL>(&s.lam, rows_mut(split_rows(&mut track).2));
            }
            let record = n % every == 0;
            if record {
                // the pass overwrites x_t and u: the observed DOFs keep what they need first
                let (u, _, x) = split_rows(&mut track);
                s.observed.capture::<NL>(rows(x), rows(u));
            }
            self.track_pass::<NL>(true, &mut track);
            nm.advance(&mut st.xv, &mut st.vv, &mut st.av, &s.xv0);

            // record
            rec.contact_forces(n, &s.lam);
            if record {
                s.observed.finish(split_rows(&mut track).1, &nm);
                self.outputs.evaluate(&st, &s.observed, &s.lam, &mut s.out);
                rec.record(n / every, &s.out);
            }
            if n % REPORT_EVERY == 0 {
                progress.advance(REPORT_EVERY as u64)?;
                guard.check(n, self.sys.max_hertz_stiffness())?;
            }
        }
        progress.advance((self.sys.run.n_steps % REPORT_EVERY) as u64)?;
        Ok(())
    }

    /// t = 0: the contact forces of the initial state (from rest, also the initial
    /// acceleration they cause), recorded.
    #[inline(always)]
    fn record_start<const NL: usize>(
        &self,
        st: &mut BlockState,
        rest: bool,
        input: &mut dyn BlockInput,
        rec: &mut dyn Recorder,
        s: &mut BlockScratch,
        contacts: &Option<Contacts>,
    ) {
        input.irregularity(0, &mut s.r);
        self.contact_forces_of(st, contacts, &s.r, &mut s.lam);
        if rest {
            self.rest_acceleration::<NL>(st, contacts, &s.lam);
        }
        s.observed.set_from_state(&st.xt, &st.vt, &st.at);
        rec.contact_forces(0, &s.lam);
        self.outputs.evaluate(st, &s.observed, &s.lam, &mut s.out);
        rec.record(0, &s.out);
    }

    /// The track rows of the fused pass, `[ũ | w̃ | b]`: the state in history form `(ũ, w̃)`,
    /// in place of `(x, v)` (the acceleration is dropped), and `b` zero.
    #[inline(always)]
    fn history_form(&self, st: &mut BlockState) -> LaneVec {
        let nm = self.newmark;
        let mut track = LaneVec::zeros(3 * st.xt.len());
        let (u, w, _) = split_rows(&mut track);
        let (x, v) = (std::mem::take(&mut st.xt), std::mem::take(&mut st.vt));
        let at = std::mem::take(&mut st.at);
        for (((u, w), (x, v)), a) in u
            .iter_mut()
            .zip(w.iter_mut())
            .zip(x.iter().zip(v.iter()))
            .zip(at.iter())
        {
            for q in 0..LANES {
                (u[q], w[q]) = nm.history_of_state(x[q], v[q], a[q]);
            }
        }
        track
    }
}
