//! Irregularity inputs of the march: PEM pseudo excitations and Monte Carlo samples.

use crate::block::BlockInput;
use crate::scalar::{Lane, LaneVec, LANES};
#[cfg(target_arch = "x86_64")]
use crate::simd::SimdPath;
use crate::system::{CoupledSystem, Start};
use num_complex::Complex64 as C64;

/// Pseudo excitation of frequencies `k0 .. k0 + nf` in cos/sin column pairs: column `2i` gets
/// `α_k cos(ω_k (t − t_j))`, column `2i + 1` gets `α_k sin(ω_k (t − t_j))` (times the ramp),
/// so that the pseudo response is `ũ = u_cos + i u_sin`. Unused columns stay zero.
/// `e^{iω_k t}` comes from [`StepPhasors`].
pub struct PseudoExcitation<'a> {
    amplitudes: &'a [f64],
    /// `e^{−iω_k t_j}`, `[k][j]`: a step needs one `e^{iω_k t}` per frequency
    lag_phasors: Vec<Vec<C64>>,
    phasors: StepPhasors<'a>,
    dt: f64,
    start: Start,
    nl: usize,
}

impl<'a> PseudoExcitation<'a> {
    /// Wheel `j` lags the leading wheel by `lags[j]` seconds.
    pub fn new(
        omegas: &'a [f64],
        amplitudes: &'a [f64],
        lags: &[f64],
        dt: f64,
        start: Start,
        nl: usize,
    ) -> Self {
        let lag_phasors = omegas
            .iter()
            .map(|&w| lags.iter().map(|t| C64::from_polar(1.0, -w * t)).collect())
            .collect();
        PseudoExcitation {
            amplitudes,
            lag_phasors,
            phasors: StepPhasors::new(omegas, dt),
            dt,
            start,
            nl,
        }
    }
}

impl BlockInput for PseudoExcitation<'_> {
    fn irregularity(&mut self, n: usize, r: &mut [Lane]) {
        let t = n as f64 * self.dt;
        let ramp = self.start.ramp(t);
        for v in r.iter_mut() {
            *v = [0.0; LANES];
        }
        let now = self.phasors.at(n);
        for (i, (&now, &a)) in now.iter().zip(self.amplitudes).enumerate() {
            let now = now * (ramp * a);
            for (j, &lag) in self.lag_phasors[i].iter().enumerate() {
                let z = now * lag;
                let (cc, cs) = (2 * i, 2 * i + 1);
                r[j * self.nl + cc / LANES][cc % LANES] = z.re;
                r[j * self.nl + cs / LANES][cs % LANES] = z.im;
            }
        }
    }
}

/// SplitMix64: a counter-based generator, so that the phase of sample `s`, frequency `k`
/// depends on `(seed, s, k)` only, never on how samples are split among threads.
fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Uniform random phase in `[0, 2π)` of sample `sample` at frequency index `k`.
pub fn random_phase(seed: u64, sample: u64, k: u64) -> f64 {
    let h =
        splitmix64(splitmix64(splitmix64(seed) ^ sample) ^ k.wrapping_mul(0x2545_F491_4F6C_DD1D));
    (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64) * std::f64::consts::TAU
}

/// Monte Carlo samples by harmonic superposition, evaluated at each wheel's actual position:
/// `r_s(x_j(t)) = Σ_k a_k cos(Ω_k x_j(t) + φ_ks)`, `a_k = sqrt(2 S(Ω_k) ΔΩ_k)`.
///
/// `Ω_k x_j(t) = Ω_k x_j(0) + ω_k t`, so each step needs `e^{iω_k t}` once per frequency
/// ([`StepPhasors`]) and a complex product per wheel; the phases are lanes of `cos φ`, `sin φ`
/// per frequency.
pub struct SampledIrregularity<'a> {
    pub omegas: &'a [f64],
    pub amplitudes: &'a [f64],
    /// `e^{iΩ_k x_j(0)}`, `[k][j]`
    pub start_phasors: Vec<Vec<C64>>,
    /// wheels
    n_wheels: usize,
    /// `[k * nl + l]`
    pub cos_phi: LaneVec,
    pub sin_phi: LaneVec,
    pub dt: f64,
    pub start: Start,
    pub nl: usize,
    phasors: StepPhasors<'a>,
    /// `a_k e^{iΩ_k x_j(t)}` of the current step, `[j][k]` as real and imaginary parts
    z_re: Vec<f64>,
    z_im: Vec<f64>,
}

/// Steps between exact evaluations of `e^{iω_k t}` in [`StepPhasors`].
const REANCHOR: usize = 64;

/// `e^{iω_k t}` at the steps of a march: advanced by one rotation `e^{iω_k Δt}` from the step
/// before and evaluated afresh every [`REANCHOR`] steps (and at a step that does not follow the
/// last one), which bounds the rounding drift to about 1e-14, no more than the direct
/// evaluation's own rounding of `ω_k t`; a complex product a frequency and step instead of a
/// sine and cosine (these took 0.7 % of a PEM run).
pub struct StepPhasors<'a> {
    omegas: &'a [f64],
    dt: f64,
    /// `e^{iω_k Δt}`, and `e^{iω_k t}` at step `step`
    rotation: Vec<C64>,
    now: Vec<C64>,
    step: Option<usize>,
}

impl<'a> StepPhasors<'a> {
    pub fn new(omegas: &'a [f64], dt: f64) -> Self {
        StepPhasors {
            omegas,
            dt,
            rotation: omegas
                .iter()
                .map(|w| C64::from_polar(1.0, w * dt))
                .collect(),
            now: vec![C64::new(1.0, 0.0); omegas.len()],
            step: None,
        }
    }

    /// `e^{iω_k n Δt}` for every `k`.
    pub fn at(&mut self, n: usize) -> &[C64] {
        let sequential = self.step.is_some_and(|s| s + 1 == n) && !n.is_multiple_of(REANCHOR);
        let t = n as f64 * self.dt;
        for (k, now) in self.now.iter_mut().enumerate() {
            *now = if sequential {
                *now * self.rotation[k]
            } else {
                C64::from_polar(1.0, self.omegas[k] * t)
            };
        }
        self.step = Some(n);
        &self.now
    }
}

impl<'a> SampledIrregularity<'a> {
    /// Samples `first .. first + count` of the ensemble `seed` (further lanes stay zero).
    pub fn new(
        sys: &CoupledSystem,
        omegas: &'a [f64],
        amplitudes: &'a [f64],
        seed: u64,
        first: usize,
        count: usize,
        nl: usize,
    ) -> Self {
        let x0 = sys.wheel_positions(0);
        let v = sys.run.speed;
        let start_phasors = omegas
            .iter()
            .map(|w| x0.iter().map(|x| C64::from_polar(1.0, w / v * x)).collect())
            .collect();
        let mut cos_phi = LaneVec::zeros(omegas.len() * nl);
        let mut sin_phi = cos_phi.clone();
        for k in 0..omegas.len() {
            for c in 0..count {
                let (s, co) = random_phase(seed, (first + c) as u64, k as u64).sin_cos();
                cos_phi[k * nl + c / LANES][c % LANES] = co;
                sin_phi[k * nl + c / LANES][c % LANES] = s;
            }
        }
        let dt = sys.run.dt;
        SampledIrregularity {
            phasors: StepPhasors::new(omegas, dt),
            omegas,
            amplitudes,
            start_phasors,
            n_wheels: x0.len(),
            cos_phi,
            sin_phi,
            dt,
            start: sys.run.start,
            nl,
            z_re: vec![0.0; x0.len() * omegas.len()],
            z_im: vec![0.0; x0.len() * omegas.len()],
        }
    }

    /// [`Self::combine_widths`] compiled for AVX-512 (see [`crate::simd`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512vl,avx512dq,avx2,fma")]
    unsafe fn combine_avx512(&self, r: &mut [Lane]) {
        self.combine_widths(r)
    }

    /// [`Self::combine_widths`] compiled for AVX2 and FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn combine_avx2(&self, r: &mut [Lane]) {
        self.combine_widths(r)
    }

    #[inline(always)]
    fn combine_widths(&self, r: &mut [Lane]) {
        match self.nl {
            1 => self.combine::<1>(r),
            2 => self.combine::<2>(r),
            3 => self.combine::<3>(r),
            4 => self.combine::<4>(r),
            nl => unreachable!("the march admits widths 1 to 4, not {nl}"),
        }
    }

    /// `r_j = Σ_k Re(z_jk) cos φ_k − Im(z_jk) sin φ_k` for rows of `NL` lanes, the cos and sin
    /// sums in separate accumulators held in registers; two wheels at a time, so that each
    /// frequency's `cos φ`, `sin φ` lanes are loaded once for both.
    #[inline(always)]
    fn combine<const NL: usize>(&self, r: &mut [Lane]) {
        let nk = self.omegas.len();
        let (cp, sp) = (
            self.cos_phi.as_chunks::<NL>().0,
            self.sin_phi.as_chunks::<NL>().0,
        );
        for (pair, out) in r.as_chunks_mut::<NL>().0.chunks_mut(2).enumerate() {
            let zero = [[0.0; LANES]; NL];
            let (mut c0, mut s0, mut c1, mut s1) = (zero, zero, zero, zero);
            let wheel = |h: usize| (2 * pair + h) * nk..(2 * pair + h + 1) * nk;
            // an odd last wheel is summed twice and written once
            let second = out.len() - 1;
            let z0 = self.z_re[wheel(0)].iter().zip(&self.z_im[wheel(0)]);
            let z1 = self.z_re[wheel(second)]
                .iter()
                .zip(&self.z_im[wheel(second)]);
            for ((((&a0, &b0), (&a1, &b1)), c), s) in z0.zip(z1).zip(cp).zip(sp) {
                for g in 0..NL {
                    for q in 0..LANES {
                        c0[g][q] = a0.mul_add(c[g][q], c0[g][q]);
                        s0[g][q] = b0.mul_add(s[g][q], s0[g][q]);
                        c1[g][q] = a1.mul_add(c[g][q], c1[g][q]);
                        s1[g][q] = b1.mul_add(s[g][q], s1[g][q]);
                    }
                }
            }
            let (ac, as_) = ([c0, c1], [s0, s1]);
            for (h, row) in out.iter_mut().enumerate() {
                for g in 0..NL {
                    for q in 0..LANES {
                        row[g][q] = ac[h][g][q] - as_[h][g][q];
                    }
                }
            }
        }
    }
}

impl BlockInput for SampledIrregularity<'_> {
    fn irregularity(&mut self, n: usize, r: &mut [Lane]) {
        let t = n as f64 * self.dt;
        let ramp = self.start.ramp(t);
        let nk = self.omegas.len();
        let now = self.phasors.at(n);
        for (k, (&now, &a)) in now.iter().zip(self.amplitudes).enumerate() {
            let rot = now * (ramp * a);
            for j in 0..self.n_wheels {
                // a cos(θ + φ) = Re(z) cos φ − Im(z) sin φ with z = a e^{iθ}
                let z = rot * self.start_phasors[k][j];
                self.z_re[j * nk + k] = z.re;
                self.z_im[j * nk + k] = z.im;
            }
        }
        match crate::simd::selected() {
            // SAFETY: `selected` returns a path only where the CPU has its features
            #[cfg(target_arch = "x86_64")]
            Ok(SimdPath::Avx512) => unsafe { self.combine_avx512(r) },
            #[cfg(target_arch = "x86_64")]
            Ok(SimdPath::Avx2) => unsafe { self.combine_avx2(r) },
            _ => self.combine_widths(r),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::paper;

    /// The rotated `e^{iω_k t}` against the direct `cos(ω_k t) + i sin(ω_k t)` over 10⁵ steps.
    ///
    /// With `Δt = 2⁻¹²` and integer `ω` the angle `ω · (n Δt)` is exact in `f64`, so the direct
    /// value is within an ulp of the true one and the difference is the rotation's own drift.
    /// A rotation multiplies two unit complex numbers (about 2ε of rounding) by a rotation
    /// factor that is itself within about 2ε of `e^{iωΔt}`: at most 4ε a step, and the drift is
    /// reset at every re-anchor, so `|now − e^{iωt}| ≤ (4 (REANCHOR − 1) + 2) ε` at any step.
    #[test]
    fn rotation_stays_within_its_rounding_bound_of_the_direct_phasor() {
        let (n_steps, dt) = (100_000, 1.0 / 4096.0);
        // ωΔt from 0.003 to 3.9 rad (the last beyond π: the rotation does not care)
        let omegas = [12.0, 1000.0, 5000.0, 9000.0, 16000.0];
        let mut phasors = StepPhasors::new(&omegas, dt);
        let bound = (4.0 * (REANCHOR - 1) as f64 + 2.0) * f64::EPSILON;
        let mut worst = [0.0f64; 5];
        for n in 0..=n_steps {
            let now = phasors.at(n);
            let t = n as f64 * dt;
            for (k, &w) in omegas.iter().enumerate() {
                let drift = (now[k] - C64::from_polar(1.0, w * t)).norm();
                if n % REANCHOR == 0 {
                    assert_eq!(drift, 0.0, "step {n} is re-anchored to the direct value");
                }
                worst[k] = worst[k].max(drift);
            }
        }
        for (w, e) in omegas.iter().zip(worst) {
            assert!(e <= bound, "ω = {w}: drift {e:.2e} above {bound:.2e}");
        }
        // the rotation is used between anchors (a drift of exactly zero would mean it is not)
        assert!(worst.iter().any(|&e| e > 0.0));
    }

    /// The pseudo excitation's columns are `α_k cos(ω_k (t − t_j))` and `α_k sin(ω_k (t − t_j))`
    /// to within 1e-12 of `α_k` over the paper's run (the direct formula's own rounding of
    /// `ω_k t`, up to 4e3 rad here, is about 5e-13), the ramp included, whatever the steps
    /// asked for (a restart re-anchors), and the unused columns stay zero.
    #[test]
    fn the_pseudo_excitation_is_the_direct_phasor() {
        let sys = CoupledSystem::new(&paper::vehicle().layout().unwrap(), None, &paper::run(5580))
            .expect("rigid-track system");
        let lags = sys.wheel_lags();
        let (omegas, amplitudes) = ([3.1, 97.0, 640.0], [1e-3, 2e-4, 3e-6]);
        for start in [Start::Steady, Start::Ramp { duration: 0.5 }] {
            let mut input =
                PseudoExcitation::new(&omegas, &amplitudes, &lags, sys.run.dt, start, 1);
            let mut r = vec![[f64::NAN; LANES]; lags.len()];
            for n in (0..=5580).chain([17, 16, 3000]) {
                input.irregularity(n, &mut r);
                let t = n as f64 * sys.run.dt;
                for (k, (&w, &a)) in omegas.iter().zip(&amplitudes).enumerate() {
                    let alpha = start.ramp(t) * a;
                    for (j, &lag) in lags.iter().enumerate() {
                        let phase = w * t - w * lag;
                        let (c, s) = (r[j][2 * k], r[j][2 * k + 1]);
                        assert!(
                            (c - alpha * phase.cos()).abs() <= 1e-12 * a
                                && (s - alpha * phase.sin()).abs() <= 1e-12 * a,
                            "step {n}, ω {w}, wheel {j}: {c}, {s}"
                        );
                    }
                }
                assert!(r
                    .iter()
                    .all(|row| row[2 * omegas.len()..].iter().all(|&v| v == 0.0)));
            }
        }
    }
}
