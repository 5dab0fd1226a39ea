//! The harmonic steady state with the contacts frozen: the `steady` start of the march, and the
//! lane state of a block combined from such states.
//!
//! For a unit pseudo irregularity `r_j(t) = exp(iω(t − t_j))` the state `q(t) = X e^{iωt}`
//! solves `(s² M + s C + K(0)) X = F` with the contact points frozen at their `t = 0` positions.
//! Using the Newmark-discrete frequency `s = i (2/Δt) tan(ωΔt/2)` instead of `iω` makes `X`,
//! `sX`, `s²X` the *exact* steady state of the average-acceleration scheme (its discrete
//! transfer function is the bilinear map), so a time-invariant system started this way shows
//! no transient at all, and the moving one only the small one due to the moving contact.
//!
//! The coupled solve is the same Schur complement on the four contact forces as the march:
//! `λ = −S⁻¹ r`, `S = I/k_h + Eᵀ A_v⁻¹ E + Nᵀ A_t⁻¹ N`, `X_v = −A_v⁻¹ E λ`, `X_t = A_t⁻¹ N λ`.

use crate::block::BlockState;
use crate::contact::Contacts;
use crate::dense::Dense;
use crate::error::{CoreError, Result};
use crate::scalar::LANES;
#[cfg(target_arch = "x86_64")]
use crate::simd::SimdPath;
use crate::system::CoupledSystem;
use num_complex::Complex64 as C64;

/// Complex amplitudes of displacement, velocity and acceleration of every DOF.
#[derive(Clone, Debug)]
pub struct HarmonicState {
    pub xv: Vec<C64>,
    pub vv: Vec<C64>,
    pub av: Vec<C64>,
    pub xt: Vec<C64>,
    pub vt: Vec<C64>,
    pub at: Vec<C64>,
}

/// Largest `ω Δt` of the Newmark-discrete frequency: `tan(ωΔt/2)` stays well below its pole
/// at `ωΔt = π` (the Python validation reads this value).
pub const MAX_OMEGA_DT: f64 = 2.4;

/// Newmark-discrete Laplace variable of circular frequency `omega` (rad/s).
pub fn discrete_s(omega: f64, dt: f64) -> Result<C64> {
    let half = 0.5 * omega * dt;
    if !(half.abs() < 0.5 * MAX_OMEGA_DT) {
        return Err(CoreError::invalid(
            "analysis.dt",
            format!(
                "too coarse for ω = {omega} rad/s: need ω·dt < {MAX_OMEGA_DT}, got {}",
                omega * dt
            ),
        ));
    }
    Ok(C64::new(0.0, 2.0 / dt * half.tan()))
}

/// The state for a unit pseudo irregularity at circular frequency `omega`.
pub fn unit_state(sys: &CoupledSystem, omega: f64) -> Result<HarmonicState> {
    match crate::simd::selected() {
        // SAFETY: `selected` returns a path only where the CPU has its features
        #[cfg(target_arch = "x86_64")]
        Ok(SimdPath::Avx512) => unsafe { unit_state_avx512(sys, omega) },
        #[cfg(target_arch = "x86_64")]
        Ok(SimdPath::Avx2) => unsafe { unit_state_avx2(sys, omega) },
        _ => unit_state_body(sys, omega),
    }
}

/// [`unit_state`] compiled for AVX-512 (see [`crate::simd`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx512dq,avx2,fma")]
unsafe fn unit_state_avx512(sys: &CoupledSystem, omega: f64) -> Result<HarmonicState> {
    unit_state_body(sys, omega)
}

/// [`unit_state`] compiled for AVX2 and FMA: the band factor and solve of the dynamic
/// stiffness, inlined here, run 1.4x as fast as compiled for the baseline, with the same
/// operations (Rust fuses no multiply and add on its own).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn unit_state_avx2(sys: &CoupledSystem, omega: f64) -> Result<HarmonicState> {
    unit_state_body(sys, omega)
}

#[inline(always)]
fn unit_state_body(sys: &CoupledSystem, omega: f64) -> Result<HarmonicState> {
    let s = discrete_s(omega, sys.run.dt)?;
    let s2 = s * s;
    let vm = &sys.vehicle_matrices;
    let av = Dense::combine(&[
        (C64::new(1.0, 0.0), &vm.stiffness),
        (s, &vm.damping),
        (s2, &vm.mass),
    ]);
    let av_inv = av.inverse("vehicle dynamic stiffness")?;
    let r: Vec<C64> = sys
        .wheel_lags()
        .iter()
        .map(|t| C64::from_polar(1.0, -omega * t))
        .collect();
    let (wd, nw) = (&vm.wheel_dofs, vm.n_wheels());

    // S = K_h⁻¹ + Eᵀ A_v⁻¹ E + Nᵀ A_t⁻¹ N
    let mut smat = Dense::<C64>::zeros(nw);
    for j in 0..nw {
        for k in 0..nw {
            *smat.at_mut(j, k) = av_inv.at(wd[j], wd[k]);
        }
        *smat.at_mut(j, j) += C64::new(1.0 / sys.run.hertz_stiffness[j], 0.0);
    }
    // Y = A_t⁻¹ N, the wheels' columns row by row (`y[d n_w + j]`)
    let mut y: Vec<C64> = Vec::new();
    let mut contacts = None;
    if let Some(track) = &sys.track {
        let n = track.n_dof();
        let f = track
            .dynamic_stiffness(s)?
            .factor_ldlt("track dynamic stiffness")?;
        let cts = Contacts::at(track, sys, 0);
        // the wheels' unit loads N_j as the columns of one solve
        y = vec![C64::new(0.0, 0.0); n * nw];
        for (j, pt) in cts.points.iter().enumerate() {
            for (&d, &w) in pt.dofs.iter().zip(&pt.shape) {
                y[d * nw + j] += C64::new(w, 0.0);
            }
        }
        f.solve_columns_in_place(&mut y, nw);
        for j in 0..nw {
            for k in 0..nw {
                let pt = &cts.points[j];
                let mut v = C64::new(0.0, 0.0);
                for (&d, &w) in pt.dofs.iter().zip(&pt.shape) {
                    v += y[d * nw + k] * w;
                }
                *smat.at_mut(j, k) += v;
            }
        }
        contacts = Some(cts);
    }
    let sinv = smat.inverse("contact Schur complement")?;
    let lambda: Vec<C64> = sinv.matvec(&r).into_iter().map(|v| -v).collect();

    let mut xv = vec![C64::new(0.0, 0.0); vm.n_dof()];
    for (i, x) in xv.iter_mut().enumerate() {
        for (j, l) in lambda.iter().enumerate() {
            *x -= av_inv.at(i, wd[j]) * *l;
        }
    }
    let n = sys.n_track();
    let mut xt = vec![C64::new(0.0, 0.0); n];
    if contacts.is_some() {
        // each row adds the wheels in order, as a loop over the wheels' columns would
        for (x, yr) in xt.iter_mut().zip(y.chunks_exact(nw)) {
            for (yi, l) in yr.iter().zip(&lambda) {
                *x += *yi * *l;
            }
        }
    }
    let scale = |v: &[C64], f: C64| v.iter().map(|x| *x * f).collect::<Vec<_>>();
    Ok(HarmonicState {
        vv: scale(&xv, s),
        av: scale(&xv, s2),
        xv,
        vt: scale(&xt, s),
        at: scale(&xt, s2),
        xt,
    })
}

/// Lane state from harmonic unit states: column `c` gets `Re Σ_k coef(c, k) · X_k`.
///
/// As one real matrix product `S = H C` (faer, sequential: we are inside the block loop),
/// `H = [Re X_k, −Im X_k]` (state × 2K, [`harmonic_basis`]), `C = [Re coef; Im coef]`
/// (2K × columns): a Monte Carlo block combines all frequencies for all its samples at GEMM
/// speed.
pub fn state_from_harmonics(
    n_track: usize,
    nl: usize,
    states: &[HarmonicState],
    coef: &dyn Fn(usize, usize) -> C64,
) -> BlockState {
    let nv = states.first().map_or(0, |h| h.xv.len());
    state_from_basis(nv, n_track, nl, &harmonic_basis(n_track, states), coef)
}

/// `H = [Re X_k, −Im X_k]`, state × 2K, the basis of [`state_from_basis`]: built once
/// per run where all blocks combine the same states (Monte Carlo).
pub fn harmonic_basis(n_track: usize, states: &[HarmonicState]) -> faer::Mat<f64> {
    let nt = n_track;
    let nv = states.first().map_or(0, |h| h.xv.len());
    let entry = |h: &HarmonicState, r: usize| {
        let (part, i) = (r / (nv + nt), r % (nv + nt));
        let (v, t) = match part {
            0 => (&h.xv, &h.xt),
            1 => (&h.vv, &h.vt),
            _ => (&h.av, &h.at),
        };
        if i < nv {
            v[i]
        } else {
            t[i - nv]
        }
    };
    faer::Mat::from_fn(3 * (nv + nt), 2 * states.len(), |r, c| {
        let x = entry(&states[c / 2], r);
        if c % 2 == 0 {
            x.re
        } else {
            -x.im
        }
    })
}

/// [`state_from_harmonics`] with the basis of the states given.
pub fn state_from_basis(
    n_vehicle: usize,
    n_track: usize,
    nl: usize,
    h: &faer::Mat<f64>,
    coef: &dyn Fn(usize, usize) -> C64,
) -> BlockState {
    let (nv, nt) = (n_vehicle, n_track);
    let (n_state, k2) = (h.nrows(), h.ncols());
    debug_assert_eq!(n_state, 3 * (nv + nt), "a basis of states of this system");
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
    let mut st = BlockState::zeros(nv, nt, nl);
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
            let base = part * (nv + nt);
            for i in 0..nv {
                v[i * nl + l][q] = sm[(base + i, col)];
            }
            for i in 0..nt {
                t[i * nl + l][q] = sm[(base + nv + i, col)];
            }
        }
    }
    st
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::Contacts;
    use crate::newmark::Newmark;
    use crate::paper;
    use crate::system::CoupledSystem;

    /// `m x'' + c x' + k x = f e^{iωt}` started in `(X, sX, s²X)` with
    /// `X = f / (s² m + s c + k)`: the Newmark march stays on `X e^{iωt}`, and its largest
    /// relative deviation over `steps` steps is returned.
    fn sdof_steady_deviation(s: C64, omega: f64, dt: f64, steps: usize) -> f64 {
        let (m, c, k, f) = (2.0, 3.0, 8000.0, 8000.0);
        let nm = Newmark::new(dt);
        let a_eff = nm.effective(m, c, k);
        let [p, q, mm] = nm.history(m, c);
        let x_amp = C64::new(f, 0.0) / (s * s * m + s * c + k);
        // the real and imaginary parts march as two columns
        let (mut x, mut v, mut a) = ([[0.0; LANES]], [[0.0; LANES]], [[0.0; LANES]]);
        for (l, z) in [(0, C64::new(1.0, 0.0)), (1, C64::new(0.0, -1.0))] {
            x[0][l] = (z * x_amp).re;
            v[0][l] = (z * x_amp * s).re;
            a[0][l] = (z * x_amp * s * s).re;
        }
        let mut worst: f64 = 0.0;
        for n in 1..=steps {
            let e = C64::from_polar(1.0, omega * n as f64 * dt);
            let mut xn = [[0.0; LANES]];
            for (l, z) in [(0, C64::new(1.0, 0.0)), (1, C64::new(0.0, -1.0))] {
                let force = (z * e * f).re;
                xn[0][l] = (force + p * x[0][l] + q * v[0][l] + mm * a[0][l]) / a_eff;
            }
            nm.advance(&mut x, &mut v, &mut a, &xn);
            let exact = x_amp * e;
            worst = worst.max((C64::new(x[0][0], x[0][1]) - exact).norm() / x_amp.norm());
        }
        worst
    }

    /// The discrete `s = i (2/Δt) tan(ωΔt/2)` makes `X e^{iωt}` the exact steady state of the
    /// average-acceleration march, to round-off: the scheme is neutrally stable, so rounding of
    /// a few ε a step adds up linearly, at most about 2000 · 10 ε ≈ 5e-12 relative over 2000
    /// steps (about 5e-13 is seen). The continuous `s = iω` does not: it leaves a transient of
    /// order `(ωΔt)²/12` relative or more (near resonance), which the march shows.
    #[test]
    fn discrete_s_gives_the_exact_newmark_steady_state() {
        let dt = 1e-3;
        for omega in [40.0, 300.0, 1500.0] {
            let s = discrete_s(omega, dt).expect("ω dt < 2.4");
            let e = sdof_steady_deviation(s, omega, dt, 2000);
            assert!(e < 5e-12, "ω = {omega}: deviation {e:.2e}");
            let continuous = sdof_steady_deviation(C64::new(0.0, omega), omega, dt, 2000);
            let expected = (omega * dt).powi(2) / 12.0;
            assert!(
                continuous > 0.1 * expected,
                "ω = {omega}: iω deviates by only {continuous:.2e}"
            );
        }
    }

    /// A small track (6 slabs, 30 m), the wheels from 0.5 m to 20.5 m.
    fn small_system() -> CoupledSystem {
        let mut track = paper::track();
        track.n_slabs = 6;
        CoupledSystem::new(
            &paper::vehicle().layout().unwrap(),
            Some(&track.layout().unwrap()),
            &paper::run(8),
        )
        .expect("small system")
    }

    /// The unit state (banded track solve and a Schur complement on the contact forces)
    /// against one dense solve of the whole coupled system,
    /// `[A_v + k_h E Eᵀ, −k_h E Nᵀ; −k_h N Eᵀ, A_t + k_h N Nᵀ] X = k_h [E r; −N r]`
    /// with `A = s² M + s C + K`: equal to 1e-11 relative to `max |X|` (the coupled matrix spans
    /// stiffnesses from about 1e5 to 1e10 N/m, so round-off of either solve stays below
    /// ε · 1e5 ≈ 2e-11; about 4e-14 is seen).
    #[test]
    fn unit_state_equals_a_dense_solve_of_the_coupled_system() {
        let sys = small_system();
        let track = sys.track.as_ref().expect("a track");
        let nt = track.n_dof();
        let vm = &sys.vehicle_matrices;
        let nv = vm.n_dof();
        let n = nv + nt;
        let kh = sys.run.hertz_stiffness[0];
        let contacts = Contacts::at(track, &sys, 0);
        for omega in [
            2.0 * std::f64::consts::PI * 3.0,
            2.0 * std::f64::consts::PI * 120.0,
        ] {
            let s = discrete_s(omega, sys.run.dt).expect("ω dt < 2.4");
            let s2 = s * s;
            let mut a = Dense::<C64>::zeros(n);
            for i in 0..nv {
                for j in 0..nv {
                    *a.at_mut(i, j) =
                        vm.stiffness.at(i, j) + s * vm.damping.at(i, j) + s2 * vm.mass.at(i, j);
                }
            }
            let (mut kk, mut cc, mut mm) =
                (vec![0.0; nt * nt], vec![0.0; nt * nt], vec![0.0; nt * nt]);
            for (dst, src) in [
                (&mut kk, &track.stiffness),
                (&mut cc, &track.damping),
                (&mut mm, &track.mass),
            ] {
                for (i, j, v) in src.lower_entries() {
                    dst[i * nt + j] = v;
                    dst[j * nt + i] = v;
                }
            }
            for i in 0..nt {
                for j in 0..nt {
                    let e = i * nt + j;
                    *a.at_mut(nv + i, nv + j) = kk[e] + s * cc[e] + s2 * mm[e];
                }
            }
            let lags = sys.wheel_lags();
            let mut rhs = vec![C64::new(0.0, 0.0); n];
            for (j, pt) in contacts.points.iter().enumerate() {
                let r = C64::from_polar(1.0, -omega * lags[j]);
                // the contact spring between wheel DOF w and the rail point N_j
                let w = vm.wheel_dofs[j];
                let mut g: Vec<(usize, f64)> = vec![(w, 1.0)];
                g.extend(pt.dofs.iter().zip(&pt.shape).map(|(&d, &sh)| (nv + d, -sh)));
                for &(p, gp) in &g {
                    for &(q, gq) in &g {
                        *a.at_mut(p, q) += kh * gp * gq;
                    }
                    rhs[p] += r * (kh * gp);
                }
            }
            let x = a
                .inverse("coupled dynamic stiffness")
                .expect("regular")
                .matvec(&rhs);
            let h = unit_state(&sys, omega).expect("unit state");
            let scale = x.iter().fold(0.0f64, |m, v| m.max(v.norm()));
            let got = h.xv.iter().chain(&h.xt);
            let err = got.zip(&x).fold(0.0f64, |m, (g, e)| m.max((g - e).norm()));
            assert!(
                err < 1e-11 * scale,
                "ω = {omega}: {err:.2e} against max |X| {scale:.2e}"
            );
            // velocity and acceleration are sX and s²X
            for i in 0..nv {
                assert_eq!(h.vv[i], h.xv[i] * s);
                assert_eq!(h.av[i], h.xv[i] * s2);
            }
        }
    }
}
