//! The Newmark average-acceleration recursion (β = ¼, γ = ½) of one scalar (or diagonal) DOF.
//!
//! With `a0 = 4/Δt²`, `a1 = 2/Δt`, `a2 = 4/Δt`, each step solves `A x_{n+1} = b + f` with the
//! constant effective matrix `A = K + a1 C + a0 M` and the history
//! `b = M(a0 x + a2 v + a) + C(a1 x + v)`, then
//! `a_{n+1} = a0 (x_{n+1} − x_n) − a2 v_n − a_n`, `v_{n+1} = v_n + Δt/2 (a_n + a_{n+1})`.
//!
//! ## History form
//! The track marches the history vectors `u = a0 x + a2 v + a`, `w = a1 x + v` instead of
//! `(x, v, a)`, scaled to `ũ = u / (4 a0)`, `w̃ = w / (2 a1)`: substituting the update above
//! gives `w̃_{n+1} = x_{n+1} − w̃_n` and `ũ_{n+1} = w̃_{n+1} − ũ_n` (using `a0 = a1²`,
//! `a2 = 2 a1`), so two vectors are the whole state, their update is two subtractions a DOF
//! (on x86 they run beside the multiply–adds, on the adder pipes of Zen, not on the FMA ones),
//! and `b = (4 a0 M) ũ + (2 a1 C) w̃` reads them directly, the scales folded into the matrices.
//! Displacement, velocity and acceleration are formed only at the DOFs an output reads:
//! `x_{n+1}` is the solve's result, `v_{n+1} = a1 (2 w̃_{n+1} − x_{n+1})`,
//! `a_{n+1} = a0 (x_{n+1} − 4 ũ_n)`. A step moves three track vectors through the cache instead
//! of four and a ring.
//!
//! The matrices and the coupled step that use these formulas are in [`crate::history`] and
//! [`crate::stepper`].

use crate::scalar::Lane;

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

    /// The scaled history pair `(ũ, w̃) = ((a0 x + a2 v + a) / (4 a0), (a1 x + v) / (2 a1))
    /// = (x/4 + Δt v/4 + Δt² a/16, x/2 + Δt v/4)` of a state.
    #[inline(always)]
    pub fn history_of_state(&self, x: f64, v: f64, a: f64) -> (f64, f64) {
        let (quarter_dt, dt2_16) = (0.25 * self.dt, self.dt * self.dt / 16.0);
        (
            0.25f64.mul_add(x, quarter_dt.mul_add(v, dt2_16 * a)),
            0.5f64.mul_add(x, quarter_dt * v),
        )
    }

    /// The scales `(4 a0, 2 a1)` of the history pair: `b = 4 a0 M ũ + 2 a1 C w̃`.
    pub fn history_scales(&self) -> (f64, f64) {
        (4.0 * self.a0, 2.0 * self.a1)
    }

    /// The scaled history pair of the next step from the new displacement `xn` and the current
    /// pair: `w̃' = xn − w̃`, `ũ' = w̃' − ũ`.
    #[inline(always)]
    pub fn advance_history(&self, xn: f64, u: f64, w: f64) -> (f64, f64) {
        let w_new = xn - w;
        (w_new - u, w_new)
    }

    /// Velocity and acceleration at the new displacement `xn` from the new `w̃` and the old `ũ`:
    /// `(a1 (2 w̃_new − xn), a0 (xn − 4 ũ_old))`.
    #[inline(always)]
    pub fn rates_of_history(&self, xn: f64, u_old: f64, w_new: f64) -> (f64, f64) {
        (
            self.a1 * 2.0f64.mul_add(w_new, -xn),
            self.a0 * (-4.0f64).mul_add(u_old, xn),
        )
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scalar::LANES;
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
            // the same step in history form: b = 4 a0 m ũ + 2 a1 c w̃
            let (su, sw) = nm.history_scales();
            let xh = (force(s) + su * m * u + sw * c * w) / a_eff;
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
