//! Small dense matrices (the 10-DOF vehicle, the 4×4 contact Schur complement).
//!
//! Row-major `Vec`s; sizes are tiny, so plain Gaussian elimination with partial pivoting is
//! the right tool. Generic over [`Scalar`] so that the harmonic solves reuse it.

use crate::error::{CoreError, Result};
use crate::scalar::{axpy, Lane, Scalar, LANES};

/// A square row-major matrix.
#[derive(Clone, Debug, PartialEq)]
pub struct Dense<T> {
    pub n: usize,
    pub a: Vec<T>,
}

impl<T: Scalar> Dense<T> {
    pub fn zeros(n: usize) -> Self {
        Dense {
            n,
            a: vec![T::zero(); n * n],
        }
    }

    pub fn identity(n: usize) -> Self {
        let mut m = Self::zeros(n);
        for i in 0..n {
            m.a[i * n + i] = T::one();
        }
        m
    }

    #[inline]
    pub fn at(&self, i: usize, j: usize) -> T {
        self.a[i * self.n + j]
    }

    #[inline]
    pub fn at_mut(&mut self, i: usize, j: usize) -> &mut T {
        &mut self.a[i * self.n + j]
    }

    /// `Σ_k c_k A_k` over matrices of equal size with real weights.
    pub fn combine(terms: &[(T, &Dense<f64>)]) -> Dense<T> {
        let n = terms[0].1.n;
        let mut out = Dense::zeros(n);
        for (c, m) in terms {
            for (o, &v) in out.a.iter_mut().zip(&m.a) {
                *o += *c * T::from_real(v);
            }
        }
        out
    }

    /// `y = A x`.
    pub fn matvec(&self, x: &[T]) -> Vec<T> {
        (0..self.n)
            .map(|i| {
                let mut s = T::zero();
                for j in 0..self.n {
                    s += self.at(i, j) * x[j];
                }
                s
            })
            .collect()
    }

    /// The inverse, by Gauss–Jordan elimination with partial pivoting ([`invert_in_place`]).
    ///
    /// # Errors
    /// [`CoreError::NotPositiveDefinite`] (named `matrix`) when the matrix is singular.
    pub fn inverse(&self, matrix: &str) -> Result<Dense<T>> {
        let mut a = self.a.clone();
        let mut inv = Dense::identity(self.n);
        invert_in_place(self.n, &mut a, &mut inv.a, matrix)?;
        Ok(inv)
    }
}

/// The inverse of the row-major `n × n` matrix in `a` (destroyed) into `inv`, both caller's
/// buffers (the contact Schur complement of every time step: no allocation inside the step
/// loop).
// inlined into each instruction-set version of the march, which inverts a contact Schur
// complement every step (a train's 32 × 32 one was 5 % of a march compiled for the baseline)
#[inline(always)]
pub fn invert_into(n: usize, a: &mut [f64], inv: &mut [f64], matrix: &str) -> Result<()> {
    inv.iter_mut().for_each(|v| *v = 0.0);
    for i in 0..n {
        inv[i * n + i] = 1.0;
    }
    invert_in_place(n, a, inv, matrix)
}

/// Gauss–Jordan elimination with partial pivoting on row-major `n × n` slices: `a` is
/// destroyed, `inv` must hold the identity on entry and holds `a⁻¹` on return.
#[inline(always)]
fn invert_in_place<T: Scalar>(n: usize, a: &mut [T], inv: &mut [T], matrix: &str) -> Result<()> {
    let scale = a.iter().fold(0.0f64, |m, v| m.max(v.modulus()));
    for col in 0..n {
        let (p, pmax) = (col..n)
            .map(|r| (r, a[r * n + col].modulus()))
            .fold((col, -1.0), |best, x| if x.1 > best.1 { x } else { best });
        if !(pmax > 1e-14 * scale) || !pmax.is_finite() {
            return Err(CoreError::NotPositiveDefinite {
                matrix: matrix.to_string(),
                row: col,
                pivot: pmax,
            });
        }
        if p != col {
            for j in 0..n {
                a.swap(p * n + j, col * n + j);
                inv.swap(p * n + j, col * n + j);
            }
        }
        let d = T::one() / a[col * n + col];
        for j in 0..n {
            a[col * n + j] *= d;
            inv[col * n + j] *= d;
        }
        for r in 0..n {
            let f = a[r * n + col];
            if r != col && f != T::zero() {
                for j in 0..n {
                    let (ac, ic) = (a[col * n + j], inv[col * n + j]);
                    a[r * n + j] -= f * ac;
                    inv[r * n + j] -= f * ic;
                }
            }
        }
    }
    Ok(())
}

/// Half-bandwidth of the row-major `n × n` matrix `a`: the largest `|i − j|` of a non-zero.
#[inline(always)]
pub fn bandwidth(n: usize, a: &[f64]) -> usize {
    let mut b = 0;
    for i in 0..n {
        for j in 0..n {
            if a[i * n + j] != 0.0 {
                b = b.max(i.abs_diff(j));
            }
        }
    }
    b
}

/// `A = L U` in place without pivoting for a row-major `n × n` band matrix of half-bandwidth
/// `b` (entries outside the band are not read): `L` (unit diagonal, not stored) below and `U`
/// on and above the diagonal, and `1 / U_ii` into `inv_diag`. Meant for diagonally dominant
/// matrices (a train's contact Schur complement: the contact compliance `1/k_h` dominates its
/// diagonal), where pivoting is not needed; a pivot below `1e-14` of the largest entry is
/// reported like a singular matrix. `n · b²` multiply–adds instead of the inverse's `n³`.
#[inline(always)]
pub fn band_lu_in_place(
    n: usize,
    b: usize,
    a: &mut [f64],
    inv_diag: &mut [f64],
    matrix: &str,
) -> Result<()> {
    let mut scale = 0.0f64;
    for i in 0..n {
        for j in i.saturating_sub(b)..(i + b + 1).min(n) {
            scale = scale.max(a[i * n + j].abs());
        }
    }
    for k in 0..n {
        let p = a[k * n + k];
        if !(p.abs() > 1e-14 * scale) || !p.is_finite() {
            return Err(CoreError::NotPositiveDefinite {
                matrix: matrix.to_string(),
                row: k,
                pivot: p,
            });
        }
        inv_diag[k] = 1.0 / p;
        let end = (k + b + 1).min(n);
        for r in k + 1..end {
            let f = a[r * n + k] * inv_diag[k];
            a[r * n + k] = f;
            for j in k + 1..end {
                a[r * n + j] -= f * a[k * n + j];
            }
        }
    }
    Ok(())
}

/// Solves `L U x = g` in place for lanes of columns, with the factors of [`band_lu_in_place`]
/// (`lu`, half-bandwidth `b`, `inv_diag`): forward through `L`, then backward through `U`.
#[inline(always)]
pub fn band_lu_solve(n: usize, b: usize, lu: &[f64], inv_diag: &[f64], g: &mut [Lane]) {
    for j in 0..n {
        for k in j.saturating_sub(b)..j {
            let gk = g[k];
            axpy(&mut g[j], -lu[j * n + k], &gk);
        }
    }
    for j in (0..n).rev() {
        for k in j + 1..(j + b + 1).min(n) {
            let gk = g[k];
            axpy(&mut g[j], -lu[j * n + k], &gk);
        }
        for q in 0..LANES {
            g[j][q] *= inv_diag[j];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The band LU of a diagonally dominant band matrix and its lane solve solve it (checked
    /// against the dense inverse), and read nothing outside the band.
    #[test]
    fn band_lu_solves_a_band_matrix() {
        let (n, b) = (12, 3);
        let mut m = vec![0.0; n * n];
        for i in 0..n {
            for j in i.saturating_sub(b)..(i + b + 1).min(n) {
                m[i * n + j] = if i == j {
                    4.0 + i as f64
                } else {
                    0.3 / (1.0 + i as f64 + 2.0 * j as f64)
                };
            }
        }
        assert_eq!(bandwidth(n, &m), b);
        let inv = Dense { n, a: m.clone() }.inverse("m").unwrap();
        let mut lu = m.clone();
        // garbage outside the band must not be read (a huge entry would also spoil the pivot
        // test's scale)
        for i in 0..n {
            for j in 0..n {
                if i.abs_diff(j) > b {
                    lu[i * n + j] = 1e300;
                }
            }
        }
        let mut inv_diag = vec![0.0; n];
        band_lu_in_place(n, b, &mut lu, &mut inv_diag, "m").unwrap();
        // a different right-hand side in every column of the lane
        let rhs: Vec<Lane> = (0..n)
            .map(|i| std::array::from_fn(|q| ((i * LANES + q) as f64 * 0.7).sin()))
            .collect();
        let mut x = rhs.clone();
        band_lu_solve(n, b, &lu, &inv_diag, &mut x);
        for i in 0..n {
            for q in 0..LANES {
                let want: f64 = (0..n).map(|k| inv.at(i, k) * rhs[k][q]).sum();
                assert!(
                    (x[i][q] - want).abs() < 1e-14 * want.abs().max(1.0),
                    "{i}, {q}"
                );
            }
        }
        let mut zero = vec![0.0; n * n];
        zero[0] = 1.0;
        assert!(band_lu_in_place(n, b, &mut zero, &mut inv_diag, "z").is_err());
    }

    #[test]
    fn inverse_times_matrix_is_identity() {
        let n = 6;
        let mut m = Dense::<f64>::zeros(n);
        for i in 0..n {
            for j in 0..n {
                *m.at_mut(i, j) =
                    1.0 / (1.0 + i as f64 + j as f64) + if i == j { 1.0 } else { 0.0 };
            }
        }
        // a row swap is needed for this one
        m.a.swap(0, n);
        let inv = m.inverse("m").unwrap();
        for i in 0..n {
            for j in 0..n {
                let s: f64 = (0..n).map(|k| m.at(i, k) * inv.at(k, j)).sum();
                assert!((s - if i == j { 1.0 } else { 0.0 }).abs() < 1e-12);
            }
        }
        assert!(Dense::<f64>::zeros(3).inverse("z").is_err());
        let (mut a, mut f) = (m.a.clone(), vec![7.0; n * n]);
        invert_into(n, &mut a, &mut f, "m").unwrap();
        for i in 0..n {
            for j in 0..n {
                assert_eq!(f[i * n + j].to_bits(), inv.at(i, j).to_bits());
            }
        }
    }
}
