//! Symmetric banded matrices: storage, products, LDLᵀ factorisation and multi-column solves.
//!
//! The track matrices are symmetric with half-bandwidth `kd` when the DOFs are ordered along the
//! track. Only the lower band is stored, row by row: row `i` holds `A[i][i-kd..=i]` (entries left
//! of column 0 are zero). The Newmark effective matrix is factored once, `A = L D Lᵀ`; for the
//! real SPD case the factor is turned into Cholesky form `A = R Rᵀ`, `R = L D^½`, whose solve
//! scales each row as it goes, and which is applied to [`LANES`]-wide groups of columns.

use crate::error::{CoreError, Result};
use crate::scalar::{Lane, Scalar, LANES};

/// A symmetric band matrix (lower band stored by rows).
#[derive(Clone, Debug, PartialEq)]
pub struct SymBanded<T> {
    n: usize,
    kd: usize,
    lower: Vec<T>,
}

impl<T: Scalar> SymBanded<T> {
    /// The `n × n` zero matrix of half-bandwidth `kd`.
    pub fn zeros(n: usize, kd: usize) -> Self {
        SymBanded {
            n,
            kd,
            lower: vec![T::zero(); n * (kd + 1)],
        }
    }

    pub fn n(&self) -> usize {
        self.n
    }

    /// Half-bandwidth: `A[i][j] = 0` for `|i - j| > kd`.
    pub fn kd(&self) -> usize {
        self.kd
    }

    fn index(&self, i: usize, j: usize) -> Option<usize> {
        let (i, j) = if i >= j { (i, j) } else { (j, i) };
        if i >= self.n || i - j > self.kd {
            None
        } else {
            Some(i * (self.kd + 1) + (j + self.kd - i))
        }
    }

    /// `A[i][j]` (zero outside the band).
    pub fn get(&self, i: usize, j: usize) -> T {
        self.index(i, j).map_or(T::zero(), |k| self.lower[k])
    }

    /// Adds `v` to `A[i][j]` and, by symmetry, to `A[j][i]`.
    ///
    /// # Errors
    /// When `(i, j)` lies outside the band: the assembly's bandwidth estimate was wrong.
    pub fn add(&mut self, i: usize, j: usize, v: T) -> Result<()> {
        match self.index(i, j) {
            Some(k) => {
                self.lower[k] += v;
                Ok(())
            }
            None => Err(CoreError::Internal(format!(
                "entry ({i}, {j}) outside the band (n = {}, kd = {})",
                self.n, self.kd
            ))),
        }
    }

    /// Sets row and column `i` to zero and the diagonal to `diag` (used for constrained DOFs).
    pub fn isolate(&mut self, i: usize, diag: T) {
        let lo = i.saturating_sub(self.kd);
        let hi = (i + self.kd).min(self.n - 1);
        for j in lo..=hi {
            if let Some(k) = self.index(i, j) {
                self.lower[k] = T::zero();
            }
        }
        let k = self.index(i, i).expect("diagonal is in the band");
        self.lower[k] = diag;
    }

    /// `y = A x`.
    pub fn matvec(&self, x: &[T], y: &mut [T]) {
        assert_eq!(x.len(), self.n);
        assert_eq!(y.len(), self.n);
        for v in y.iter_mut() {
            *v = T::zero();
        }
        for i in 0..self.n {
            let lo = i.saturating_sub(self.kd);
            let row = &self.lower[i * (self.kd + 1)..(i + 1) * (self.kd + 1)];
            let mut acc = T::zero();
            for j in lo..i {
                let a = row[j + self.kd - i];
                acc += a * x[j];
                y[j] += a * x[i];
            }
            y[i] += acc + row[self.kd] * x[i];
        }
    }

    /// The dense matrix, row-major (for tests and small problems).
    pub fn to_dense(&self) -> Vec<T> {
        let mut a = vec![T::zero(); self.n * self.n];
        for i in 0..self.n {
            for j in i.saturating_sub(self.kd)..=i {
                let v = self.get(i, j);
                a[i * self.n + j] = v;
                a[j * self.n + i] = v;
            }
        }
        a
    }

    /// Iterates over the stored lower-band entries `(i, j, A[i][j])`, `j <= i`.
    pub fn lower_entries(&self) -> impl Iterator<Item = (usize, usize, T)> + '_ {
        (0..self.n)
            .flat_map(move |i| (i.saturating_sub(self.kd)..=i).map(move |j| (i, j, self.get(i, j))))
    }

    /// `f(a, b, c)` entry by entry of the band of three matrices of one size and bandwidth (the
    /// same sums as [`Self::add`] of `f` at each band entry into a zero matrix, without the
    /// index checks).
    ///
    /// # Errors
    /// When the three differ in size or bandwidth.
    // inlined into each instruction-set version of the steady start (`harmonic::unit_state`)
    #[inline(always)]
    pub fn combine3<U: Scalar>(
        a: &Self,
        b: &Self,
        c: &Self,
        f: impl Fn(T, T, T) -> U,
    ) -> Result<SymBanded<U>> {
        if (b.n, b.kd) != (a.n, a.kd) || (c.n, c.kd) != (a.n, a.kd) {
            return Err(CoreError::Internal(format!(
                "band matrices of sizes {}, {}, {} and bandwidths {}, {}, {} combined",
                a.n, b.n, c.n, a.kd, b.kd, c.kd
            )));
        }
        let (n, kd) = (a.n, a.kd);
        let mut out = SymBanded::<U>::zeros(n, kd);
        for i in 0..n {
            // row i's entries from column max(0, i − kd): the rest of the row is left of column 0
            let (first, end) = (i * (kd + 1) + kd - i.min(kd), (i + 1) * (kd + 1));
            for (o, ((&x, &y), &z)) in out.lower[first..end].iter_mut().zip(
                a.lower[first..end]
                    .iter()
                    .zip(&b.lower[first..end])
                    .zip(&c.lower[first..end]),
            ) {
                *o += f(x, y, z);
            }
        }
        Ok(out)
    }

    /// `L D Lᵀ` factorisation without pivoting (fine for SPD and for the complex-symmetric
    /// dynamic stiffness `K + sC + s²M` of a damped structure).
    ///
    /// # Errors
    /// [`CoreError::NotPositiveDefinite`] when a pivot vanishes (relative to its diagonal) or
    /// is not finite; `matrix` names the matrix in the message.
    // inlined into each instruction-set version of the steady start (`harmonic::unit_state`)
    #[inline(always)]
    pub fn factor_ldlt(&self, matrix: &str) -> Result<BandedLdlt<T>> {
        let (n, kd) = (self.n, self.kd);
        let mut l = vec![T::zero(); n * kd];
        let mut d = vec![T::zero(); n];
        let mut w = vec![T::zero(); kd]; // w[m] = L[i][m] D[m] for the current row
        for i in 0..n {
            let lo = i.saturating_sub(kd);
            // A[i][i − kd..=i]; the terms m of row i's entry j run over lo..j (j − kd < lo)
            let a_row = &self.lower[i * (kd + 1)..(i + 1) * (kd + 1)];
            for j in lo..i {
                let mut s = a_row[j + kd - i];
                let lj = &l[j * kd + (lo + kd - j)..(j + 1) * kd];
                for (&wm, &ljm) in w[lo + kd - i..j + kd - i].iter().zip(lj) {
                    s -= wm * ljm;
                }
                // s is L[i][j] D[j]
                w[j + kd - i] = s;
                l[i * kd + (j + kd - i)] = s / d[j];
            }
            let aii = a_row[kd];
            let mut dii = aii;
            let li = &l[i * kd + (lo + kd - i)..(i + 1) * kd];
            for (&wm, &lim) in w[lo + kd - i..kd].iter().zip(li) {
                dii -= wm * lim;
            }
            // the pivot is clear of zero when its modulus exceeds 1e-14 of its diagonal's; the
            // bounds settle that without square roots for all but pivots near the threshold
            let (low, _) = dii.modulus_bounds();
            let (_, high) = aii.modulus_bounds();
            let clear = low > 1e-14 * (high * (1.0 + 1e-12)) && high > 0.0 || {
                let scale = aii.modulus();
                !(dii.modulus() <= 1e-14 * scale || scale == 0.0)
            };
            if !dii.is_finite_value() || !clear {
                return Err(CoreError::NotPositiveDefinite {
                    matrix: matrix.to_string(),
                    row: i,
                    pivot: dii.modulus(),
                });
            }
            d[i] = dii;
        }
        Ok(BandedLdlt { n, kd, l, d })
    }
}

/// The factor `A = L D Lᵀ` of a [`SymBanded`] matrix.
#[derive(Clone, Debug)]
pub struct BandedLdlt<T> {
    n: usize,
    kd: usize,
    /// Strictly lower part of L, `kd` entries a row: `L[i][i-kd+k]` at `i*kd + k`.
    l: Vec<T>,
    d: Vec<T>,
}

impl<T: Scalar> BandedLdlt<T> {
    pub fn n(&self) -> usize {
        self.n
    }

    fn l_at(&self, i: usize, j: usize) -> T {
        self.l[i * self.kd + (j + self.kd - i)]
    }

    /// Solves `A x = b` in place for `cols` right-hand sides stored row by row (`x[i cols + c]`):
    /// the operations of [`Self::solve_in_place`] on each column, four columns at a time.
    // inlined into each instruction-set version of the steady start (`harmonic::unit_state`)
    #[inline(always)]
    pub fn solve_columns_in_place(&self, x: &mut [T], cols: usize) {
        assert_eq!(x.len(), self.n * cols);
        let mut c0 = 0;
        while c0 + 4 <= cols {
            self.solve_column_group::<4>(x, cols, c0);
            c0 += 4;
        }
        while c0 < cols {
            self.solve_column_group::<1>(x, cols, c0);
            c0 += 1;
        }
    }

    /// Columns `c0..c0 + C` of [`Self::solve_columns_in_place`].
    #[inline(always)]
    fn solve_column_group<const C: usize>(&self, x: &mut [T], cols: usize, c0: usize) {
        let kd = self.kd;
        let at = |i: usize| i * cols + c0;
        let row = |x: &[T], i: usize| -> [T; C] { std::array::from_fn(|c| x[at(i) + c]) };
        for i in 0..self.n {
            let lo = i.saturating_sub(kd);
            let l = &self.l[i * kd + (lo + kd - i)..(i + 1) * kd];
            let mut acc = row(x, i);
            for (j, &lij) in (lo..i).zip(l) {
                let xj = row(x, j);
                for c in 0..C {
                    acc[c] -= lij * xj[c];
                }
            }
            x[at(i)..at(i) + C].copy_from_slice(&acc);
        }
        for i in 0..self.n {
            let di = self.d[i];
            for v in &mut x[at(i)..at(i) + C] {
                *v = *v / di;
            }
        }
        for i in (0..self.n).rev() {
            let mut acc = row(x, i);
            for j in i + 1..(i + kd + 1).min(self.n) {
                let (lji, xj) = (self.l_at(j, i), row(x, j));
                for c in 0..C {
                    acc[c] -= lji * xj[c];
                }
            }
            x[at(i)..at(i) + C].copy_from_slice(&acc);
        }
    }

    /// Solves `A x = b` in place for one right-hand side.
    pub fn solve_in_place(&self, x: &mut [T]) {
        assert_eq!(x.len(), self.n);
        let kd = self.kd;
        for i in 0..self.n {
            let mut acc = x[i];
            for j in i.saturating_sub(kd)..i {
                acc -= self.l_at(i, j) * x[j];
            }
            x[i] = acc;
        }
        for (xi, di) in x.iter_mut().zip(&self.d) {
            *xi = *xi / *di;
        }
        for i in (0..self.n).rev() {
            let mut acc = x[i];
            for j in i + 1..(i + kd + 1).min(self.n) {
                acc -= self.l_at(j, i) * x[j];
            }
            x[i] = acc;
        }
    }
}

impl BandedLdlt<f64> {
    /// The Cholesky form `A = R Rᵀ` for the lane solver; requires `D > 0` (SPD).
    ///
    /// `R` is stored by its *monotone profile*: row `i` from column `first[i]`, with
    /// `first[i] = min_{j ≥ i}` (first non-zero of row `j` of L). LDLᵀ fills in only inside
    /// the envelope, so nothing is lost, and monotonicity makes each column below the diagonal
    /// a contiguous run of rows too. For the paper track this holds 31 % fewer entries than
    /// the band, and both sweeps skip them.
    pub fn to_cholesky(&self, matrix: &str) -> Result<BandedCholesky> {
        let (n, kd) = (self.n, self.kd);
        let mut sqrt_d = vec![0.0; n];
        for (i, &d) in self.d.iter().enumerate() {
            if !(d > 0.0) {
                return Err(CoreError::NotPositiveDefinite {
                    matrix: matrix.to_string(),
                    row: i,
                    pivot: d,
                });
            }
            sqrt_d[i] = d.sqrt();
        }
        let mut first: Vec<usize> = (0..n)
            .map(|i| {
                (i.saturating_sub(kd)..i)
                    .find(|&j| self.l_at(i, j) != 0.0)
                    .unwrap_or(i)
            })
            .collect();
        for i in (0..n.saturating_sub(1)).rev() {
            first[i] = first[i].min(first[i + 1]);
        }
        // last[j]: the last row whose profile reaches column j
        let mut last: Vec<usize> = (0..n).collect();
        for (i, &f) in first.iter().enumerate() {
            for l in &mut last[f..i] {
                *l = (*l).max(i);
            }
        }
        let mut lower_start = Vec::with_capacity(n + 1);
        let mut lower = Vec::new();
        for i in 0..n {
            lower_start.push(lower.len());
            lower.extend((first[i]..i).map(|j| self.l_at(i, j) * sqrt_d[j]));
        }
        lower_start.push(lower.len());
        let mut upper_start = Vec::with_capacity(n + 1);
        let mut upper = Vec::new();
        for j in 0..n {
            upper_start.push(upper.len());
            upper.extend((j + 1..=last[j]).map(|i| self.l_at(i, j) * sqrt_d[j]));
        }
        upper_start.push(upper.len());
        let inv_diag: Vec<f64> = sqrt_d.iter().map(|s| 1.0 / s).collect();
        // R(i, j), j < i, zero outside the profile
        let r_at = |i: usize, j: usize| {
            let run = &lower[lower_start[i]..lower_start[i + 1]];
            j.checked_sub(first[i])
                .and_then(|o| run.get(o))
                .copied()
                .unwrap_or(0.0)
        };
        // the scaled sweeps' coefficients (see `BandedCholesky`): forward, of ŷ_j in ŷ_i;
        // backward, of x_j in x_i
        let d = &inv_diag;
        let fwd = |i: usize, j: usize| d[i] * d[i] * r_at(i, j) * sqrt_d[j];
        let bwd = |i: usize, j: usize| d[i] * r_at(j, i);
        let forward_pairs = RowPairs::build(n / 2, |k| {
            let (a, b) = (2 * k, 2 * k + 1);
            // offsets from row 0
            let far: Vec<_> = (first[a]..a.saturating_sub(1))
                .map(|j| (j, [fwd(a, j), fwd(b, j)]))
                .collect();
            let newest = if a > 0 {
                [fwd(a, a - 1), fwd(b, a - 1)]
            } else {
                [0.0; 2]
            };
            (far, newest, fwd(b, a))
        });
        let backward_pairs = RowPairs::build(n / 2, |k| {
            let (a, b) = (n - 1 - 2 * k, n - 2 - 2 * k);
            // offsets from row a + 2
            let far: Vec<_> = (a + 2..=last[a].max(a + 1))
                .map(|j| (j - (a + 2), [bwd(a, j), bwd(b, j)]))
                .collect();
            let newest = if a + 1 < n {
                [bwd(a, a + 1), bwd(b, a + 1)]
            } else {
                [0.0; 2]
            };
            (far, newest, bwd(b, a))
        });
        // with n odd, the forward sweep's last row and the backward sweep's row 0 are single
        let odd_forward = match n % 2 {
            1 => (first[n - 1]..n - 1).map(|j| fwd(n - 1, j)).collect(),
            _ => Vec::new(),
        };
        let odd_backward = match n % 2 {
            1 => (1..=last[0]).map(|j| bwd(0, j)).collect(),
            _ => Vec::new(),
        };
        Ok(BandedCholesky {
            n,
            first,
            lower_start,
            lower,
            upper_start,
            upper,
            inv_diag,
            forward_pairs,
            backward_pairs,
            odd_forward,
            odd_backward,
        })
    }
}

/// Which end of a sweep row holds the row computed just before (nearest the diagonal).
#[derive(Clone, Copy)]
enum Newest {
    First,
    Last,
}

/// `acc -= Σ_k c[k] · rows[k]` with two interleaved partial sums per lane (FMA latency), and
/// explicit `mul_add` so that the compiler emits fused multiply-adds (it does not contract
/// `a - b * c` by itself). The row computed just before (`newest`) is subtracted last, after the
/// partial sums are folded: a sweep row then waits on its predecessor for one FMA only, not for
/// a chain through all its entries. `rows` and `c` have equal lengths.
#[inline(always)]
fn subtract_rows<const NL: usize>(
    acc: &mut [Lane; NL],
    c: &[f64],
    rows: &[[Lane; NL]],
    newest: Newest,
) {
    let k = rows.len();
    debug_assert_eq!(k, c.len());
    if k == 0 {
        return;
    }
    let (near, cn, rows, c) = match newest {
        Newest::First => (&rows[0], c[0], &rows[1..], &c[1..]),
        Newest::Last => (&rows[k - 1], c[k - 1], &rows[..k - 1], &c[..k - 1]),
    };
    let mut odd = [[0.0; LANES]; NL];
    for (rr, cc) in rows.chunks_exact(2).zip(c.chunks_exact(2)) {
        let (n0, n1) = (-cc[0], -cc[1]);
        for g in 0..NL {
            for q in 0..LANES {
                acc[g][q] = n0.mul_add(rr[0][g][q], acc[g][q]);
                odd[g][q] = n1.mul_add(rr[1][g][q], odd[g][q]);
            }
        }
    }
    if let (Some(r), Some(&c)) = (
        rows.chunks_exact(2).remainder().first(),
        c.chunks_exact(2).remainder().first(),
    ) {
        for g in 0..NL {
            for q in 0..LANES {
                acc[g][q] = (-c).mul_add(r[g][q], acc[g][q]);
            }
        }
    }
    for g in 0..NL {
        for q in 0..LANES {
            acc[g][q] = (-cn).mul_add(near[g][q], acc[g][q] + odd[g][q]);
        }
    }
}

/// `A = R Rᵀ` in the layout of the lane solver: row `i` of `R` left of the diagonal (from
/// column `first[i]`), the column of `R` below the diagonal as a row (so both sweeps read
/// memory forwards), and `d_i = 1 / R[i][i]`, for the single-column solves; and the
/// coefficients of the multi-column sweeps, in scaled form.
///
/// The scaled sweeps have no multiplication by the diagonal: with `D = diag(d)`, the forward
/// sweep solves for `ŷ = D y` (where `R y = b`) from `b̂ = D² b`,
/// `ŷ_i = b̂_i − Σ_j (d_i² R_ij / d_j) ŷ_j`, and the backward sweep for `x` from `ŷ`,
/// `x_i = ŷ_i − Σ_j (d_i R_ji) x_j`. A caller that forms `b` can form `b̂` at no cost (the
/// track history folds `D²` into its rows); [`BandedCholesky::solve_rows`] scales `b` itself.
#[derive(Clone, Debug)]
pub struct BandedCholesky {
    n: usize,
    first: Vec<usize>,
    lower_start: Vec<usize>,
    lower: Vec<f64>,
    upper_start: Vec<usize>,
    upper: Vec<f64>,
    inv_diag: Vec<f64>,
    forward_pairs: RowPairs,
    backward_pairs: RowPairs,
    /// with `n` odd: the scaled forward coefficients of row `n − 1` (from column `first[n − 1]`)
    odd_forward: Vec<f64>,
    /// with `n` odd: the scaled backward coefficients of row 0 (from column 1)
    odd_backward: Vec<f64>,
}

/// Sweep rows in pairs, so that each solved row is loaded once for two rows.
///
/// Pair `k` solves a row `a` and then a row `b` that also depends on `a` through `link`:
/// `far[start[k]..start[k + 1]]` holds `[coefficient in a, coefficient in b]` for the rows
/// solved before the last one (zero where one row's profile does not reach), `newest` the same
/// for the row solved last before the pair (subtracted last: the pair waits on it for one
/// multiply-add), `link` the coefficient of `a` in `b`.
///
/// Forward (`R y = b`, scaled: `ŷ` from `b̂`, see [`BandedCholesky`]): pair `k` is rows
/// `(2k, 2k + 1)`, far rows `first[2k] .. 2k − 1`, newest `2k − 1`. Backward (`Rᵀ x = y`,
/// scaled: `x` from `ŷ`): pair `k` is rows `(i, i − 1)` with `i = n − 1 − 2k`,
/// far rows `i + 2 ..`, newest `i + 1`. Profiles are monotone, so in both directions row `b`'s
/// reach lies within row `a`'s and the far rows are one contiguous run of the solution.
///
/// A far row whose coefficients are both zero is left out (`far` holds the others, ascending:
/// forward as row numbers, backward as offsets from row `i + 2`). The profile holds many: the
/// rotations of nodes beyond the next one, and the monotone profile's extension of short rows;
/// on the paper track 20 % of the far entries. Leaving them out changes no number: the entries
/// kept are subtracted in the same order, and the products left out were zeros.
#[derive(Clone, Debug, Default)]
struct RowPairs {
    start: Vec<usize>,
    far: Vec<PairTerm>,
    newest: Vec<[f64; 2]>,
    link: Vec<f64>,
}

/// One term of a pair of rows: `[coefficient in the first row, in the second]` times row
/// `row()` of a buffer of rows. The row is held as its byte offset in a buffer of one-lane
/// rows, so that in a buffer of `NL` lanes a row is at `NL` times it: one scaled index in the
/// innermost loops instead of a multiply by the row's size, and one stream for row and
/// coefficients.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PairTerm {
    pub(crate) coef: [f64; 2],
    lane_offset: u32,
}

/// The byte offset of row `row` in a buffer of one-lane rows (see [`PairTerm`]).
pub(crate) fn lane_offset(row: usize) -> u32 {
    row.checked_mul(size_of::<Lane>())
        .and_then(|b| u32::try_from(b).ok())
        .expect("a pair term's row offset fits u32")
}

/// The row of `rows` (rows of `NL` lanes) at one-lane byte offset `lane_offset`, unchecked.
///
/// # Safety
/// `lane_offset / size_of::<Lane>() < rows.len()`.
#[inline(always)]
pub(crate) unsafe fn row_at<const NL: usize>(rows: &[[Lane; NL]], lane_offset: u32) -> &[Lane; NL] {
    debug_assert!((lane_offset as usize / size_of::<Lane>()) < rows.len());
    // SAFETY: the caller's contract; row `j` of `NL` lanes starts at `NL · j · size_of::<Lane>()`
    unsafe { &*rows.as_ptr().byte_add(lane_offset as usize * NL) }
}

impl PairTerm {
    pub(crate) fn new(row: usize, coef: [f64; 2]) -> Self {
        PairTerm {
            coef,
            lane_offset: lane_offset(row),
        }
    }

    pub(crate) fn row(&self) -> usize {
        self.lane_offset as usize / size_of::<Lane>()
    }

    /// The term's row of `rows`, unchecked.
    ///
    /// # Safety
    /// `self.row() < rows.len()`.
    #[inline(always)]
    pub(crate) unsafe fn row_in<'a, const NL: usize>(
        &self,
        rows: &'a [[Lane; NL]],
    ) -> &'a [Lane; NL] {
        // SAFETY: the caller's contract
        unsafe { row_at(rows, self.lane_offset) }
    }
}

impl RowPairs {
    /// `pair(k)` gives pair `k`'s far rows (as stored in `far`, with their coefficients), newest
    /// coefficients and link.
    fn build(
        n_pairs: usize,
        pair: impl Fn(usize) -> (Vec<(usize, [f64; 2])>, [f64; 2], f64),
    ) -> Self {
        let mut p = RowPairs::default();
        for k in 0..n_pairs {
            let (far, newest, link) = pair(k);
            p.start.push(p.far.len());
            p.far.extend(
                far.into_iter()
                    .filter(|(_, c)| c[0] != 0.0 || c[1] != 0.0)
                    .map(|(j, c)| PairTerm::new(j, c)),
            );
            p.newest.push(newest);
            p.link.push(link);
        }
        p.start.push(p.far.len());
        p
    }

    /// Solves pair `k` in place: `a ← a − Σ c_a x_j`, then `b ← b − Σ c_b x_j − link · a`, over
    /// the far rows (`far`'s terms, rows of `far_rows`) and `newest`: multiply-adds only, the diagonal being in
    /// the coefficients (see [`BandedCholesky`]).
    #[inline(always)]
    fn solve<const NL: usize>(
        &self,
        k: usize,
        rows: ([Lane; NL], [Lane; NL]),
        far_rows: &[[Lane; NL]],
        newest: Option<&[Lane; NL]>,
    ) -> ([Lane; NL], [Lane; NL]) {
        let (mut a, mut b) = rows;
        let range = self.start[k]..self.start[k + 1];
        for t in &self.far[range] {
            // SAFETY: `build` kept far rows inside the profile: forward, `j < 2k`, the rows
            // solved before the pair (`far_rows`); backward, `j ≤ last[i] − (i + 2) < n − (i + 2)`,
            // the rows after `i + 1` (`backward_rows` passes the rows from `i + 2` of an `x` of at
            // least `n` rows, asserted)
            let xj = unsafe { t.row_in(far_rows) };
            eliminate_pair(&t.coef, xj, &mut a, &mut b);
        }
        if let Some(xj) = newest {
            eliminate_pair(&self.newest[k], xj, &mut a, &mut b);
        }
        let link = -self.link[k];
        for g in 0..NL {
            for q in 0..LANES {
                b[g][q] = link.mul_add(a[g][q], b[g][q]);
            }
        }
        (a, b)
    }
}

/// `a −= c₀ x`, `b −= c₁ x` for one earlier row `x` (a function, not a closure, so that it is
/// inlined into each instruction-set version of the march: see [`crate::simd`]).
#[inline(always)]
fn eliminate_pair<const NL: usize>(
    c: &[f64; 2],
    xj: &[Lane; NL],
    a: &mut [Lane; NL],
    b: &mut [Lane; NL],
) {
    let (c0, c1) = (-c[0], -c[1]);
    for g in 0..NL {
        for q in 0..LANES {
            a[g][q] = c0.mul_add(xj[g][q], a[g][q]);
            b[g][q] = c1.mul_add(xj[g][q], b[g][q]);
        }
    }
}

impl BandedCholesky {
    pub fn n(&self) -> usize {
        self.n
    }

    /// Solves `A X = B` in place for `nl · LANES` columns. `x` is row-major: row `i` is
    /// `x[i*nl .. (i+1)*nl]`, each [`Lane`] holding [`LANES`] columns.
    ///
    /// Widths of 1, 2, 3, 4 and 8 lanes run in place ([`Self::solve_rows`], which the march calls
    /// directly); other widths are solved in groups of those through a contiguous copy.
    pub fn solve_lanes(&self, x: &mut [Lane], nl: usize) {
        debug_assert_eq!(x.len(), self.n * nl);
        match nl {
            1 => self.solve_rows::<1>(x.as_chunks_mut().0),
            2 => self.solve_rows::<2>(x.as_chunks_mut().0),
            3 => self.solve_rows::<3>(x.as_chunks_mut().0),
            4 => self.solve_rows::<4>(x.as_chunks_mut().0),
            8 => self.solve_rows::<8>(x.as_chunks_mut().0),
            _ => {
                let mut l0 = 0;
                while l0 < nl {
                    let g = [8, 4, 2, 1]
                        .into_iter()
                        .find(|&g| g <= nl - l0)
                        .unwrap_or(1);
                    let mut tmp: Vec<Lane> = (0..self.n)
                        .flat_map(|i| x[i * nl + l0..i * nl + l0 + g].to_vec())
                        .collect();
                    self.solve_lanes(&mut tmp, g);
                    for i in 0..self.n {
                        x[i * nl + l0..i * nl + l0 + g].copy_from_slice(&tmp[i * g..(i + 1) * g]);
                    }
                    l0 += g;
                }
            }
        }
    }

    /// Solves `A X = B` in place for rows of `NL` lanes (`NL · LANES` columns).
    ///
    /// Every band entry feeds `2 · NL` independent accumulators, so the FMA latency is hidden and
    /// the loop runs at the load/FMA throughput.
    #[inline(always)]
    pub fn solve_rows<const NL: usize>(&self, x: &mut [[Lane; NL]]) {
        for (i, row) in x.iter_mut().enumerate() {
            let s = self.forward_input_scale(i);
            for lane in row.iter_mut() {
                lane.iter_mut().for_each(|v| *v *= s);
            }
        }
        for k in 0..self.n / 2 {
            self.forward_pair::<NL>(k, (x[2 * k], x[2 * k + 1]), x);
        }
        if self.n % 2 == 1 {
            self.forward_odd_row::<NL>(x);
        }
        self.backward_rows::<NL>(x);
    }

    /// `d_i²`: the scaled forward sweep takes row `i` of the right-hand side times this (see
    /// [`BandedCholesky`]).
    #[inline]
    pub fn forward_input_scale(&self, i: usize) -> f64 {
        self.inv_diag[i] * self.inv_diag[i]
    }

    /// With `n` odd, the last row of the scaled forward sweep, in place: rows `< n − 1` of `x`
    /// must hold `ŷ` already, row `n − 1` holds `b̂`.
    #[inline(always)]
    pub fn forward_odd_row<const NL: usize>(&self, x: &mut [[Lane; NL]]) {
        let i = self.n - 1;
        let (done, rest) = x.split_at_mut(i);
        subtract_rows::<NL>(
            &mut rest[0],
            &self.odd_forward,
            &done[self.first[i]..],
            Newest::Last,
        );
    }

    /// Forward rows `2k` and `2k + 1` of the scaled sweep as a pair (see [`RowPairs`]), from
    /// their `b̂` rows (`rows`) into `x`: rows `< 2k` of `x` must hold `ŷ` already. (The track's
    /// fused history pass runs the same terms in its own loop: [`Self::forward_pair_terms`].)
    #[inline(always)]
    pub fn forward_pair<const NL: usize>(
        &self,
        k: usize,
        rows: ([Lane; NL], [Lane; NL]),
        x: &mut [[Lane; NL]],
    ) {
        let a = 2 * k;
        let (done, rest) = x.split_at_mut(a);
        // the far rows' offsets count from row 0
        (rest[0], rest[1]) = self.forward_pairs.solve::<NL>(k, rows, done, done.last());
    }

    /// The terms of forward pair `k` (rows `2k`, `2k + 1`) of the scaled sweep, for a caller
    /// that runs the pair's multiply-adds in a loop of its own (the fused history pass): the
    /// rows it subtracts in order, far rows ascending and then the newest row `2k − 1`, each
    /// with `[coefficient in 2k, coefficient in 2k + 1]`, and the link (the coefficient of row
    /// `2k` in row `2k + 1`, subtracted last). `ŷ_2k = b̂_2k − Σ c₀ ŷ_j`,
    /// `ŷ_2k+1 = b̂_2k+1 − Σ c₁ ŷ_j − link · ŷ_2k`: the operations of [`Self::forward_pair`].
    pub(crate) fn forward_pair_terms(&self, k: usize) -> (Vec<(usize, [f64; 2])>, f64) {
        let p = &self.forward_pairs;
        let mut terms: Vec<(usize, [f64; 2])> = p.far[p.start[k]..p.start[k + 1]]
            .iter()
            .map(|t| (t.row(), t.coef))
            .collect();
        if k > 0 {
            terms.push((2 * k - 1, p.newest[k]));
        }
        (terms, p.link[k])
    }

    /// The scaled backward sweep, `x` from `ŷ` in place (after all forward rows), two rows at a
    /// time (see [`RowPairs`]); with `n` odd, row 0 comes last on its own.
    #[inline(always)]
    pub fn backward_rows<const NL: usize>(&self, x: &mut [[Lane; NL]]) {
        let n = self.n;
        let len = x.len();
        assert!(len >= n, "the backward sweep solves n rows");
        let base = x.as_mut_ptr();
        for k in 0..n / 2 {
            let (a, b) = (n - 1 - 2 * k, n - 2 - 2 * k);
            // SAFETY: b < a < n ≤ len, so rows a and b are in `x`; the far rows are those after
            // a + 1 and the newest row a + 1 (absent for a = n − 1), all after a: the references
            // into them end before rows a and b are written
            unsafe {
                let far_start = (a + 2).min(len);
                let far =
                    std::slice::from_raw_parts(base.add(far_start).cast_const(), len - far_start);
                let newest = (a + 1 < len).then(|| &*base.add(a + 1));
                let (ra, rb) =
                    self.backward_pairs
                        .solve::<NL>(k, (*base.add(a), *base.add(b)), far, newest);
                (*base.add(a), *base.add(b)) = (ra, rb);
            }
        }
        if n % 2 == 1 {
            let u = &self.odd_backward;
            let (head, tail) = x.split_at_mut(1);
            subtract_rows::<NL>(&mut head[0], u, &tail[..u.len()], Newest::First);
        }
    }

    /// Solves `A x = b` for one column (used for influence vectors and the rest start).
    pub fn solve_one(&self, x: &mut [f64]) {
        for i in 0..self.n {
            self.forward_one(i, x);
        }
        for i in (0..self.n).rev() {
            self.backward_one(i, x);
        }
    }

    /// Row `i` of the forward sweep `R y = b` of [`Self::solve_one`]: reads `x[first[i]..i]`.
    #[inline(always)]
    pub fn forward_one(&self, i: usize, x: &mut [f64]) {
        let r = &self.lower[self.lower_start[i]..self.lower_start[i + 1]];
        let acc: f64 = r.iter().zip(&x[self.first[i]..i]).map(|(c, v)| c * v).sum();
        x[i] = (x[i] - acc) * self.inv_diag[i];
    }

    /// Row `i` of the backward sweep `Rᵀ x = y` of [`Self::solve_one`]: reads `x[i + 1..]`, at
    /// most [`Self::reach`] entries.
    #[inline(always)]
    pub fn backward_one(&self, i: usize, x: &mut [f64]) {
        let u = &self.upper[self.upper_start[i]..self.upper_start[i + 1]];
        let acc: f64 = u.iter().zip(&x[i + 1..]).map(|(c, v)| c * v).sum();
        x[i] = (x[i] - acc) * self.inv_diag[i];
    }

    /// The widest profile: no row of `R` reaches further than this left of its diagonal, and no
    /// column further below it (at least 1).
    pub fn reach(&self) -> usize {
        (0..self.n)
            .map(|i| i - self.first[i])
            .max()
            .unwrap_or(0)
            .max(1)
    }

    /// `R[i][i]`.
    #[inline]
    pub fn diag(&self, i: usize) -> f64 {
        1.0 / self.inv_diag[i]
    }

    /// Useful flops of the two scaled sweeps per column (multiply-add = 2 flops): the factor's
    /// non-zeros, not its profile (the sweeps skip most of the profile's zeros), and no
    /// multiplications by the diagonal (see [`BandedCholesky`]).
    pub fn sweep_flops_per_column(&self) -> f64 {
        let nonzeros = self.lower.iter().filter(|&&v| v != 0.0).count();
        (2 * 2 * nonzeros) as f64
    }
}

/// A random symmetric band matrix for the unit tests: pseudo-random entries where `keep(i, j)`
/// (`j ≤ i`), and a dominant diagonal where it keeps the diagonal (SPD when it keeps all of it).
#[cfg(test)]
pub(crate) fn random_band(
    n: usize,
    kd: usize,
    seed: u64,
    keep: impl Fn(usize, usize) -> bool,
) -> SymBanded<f64> {
    let mut a = SymBanded::zeros(n, kd);
    let mut s = seed;
    let mut rnd = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    for i in 0..n {
        for j in i.saturating_sub(kd)..i {
            if keep(i, j) {
                a.add(i, j, rnd()).unwrap();
            }
        }
        if keep(i, i) {
            a.add(i, i, 2.0 * kd as f64 + 1.0 + rnd()).unwrap();
        }
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_complex::Complex64;

    /// A random SPD band matrix: diagonally dominant with pseudo-random off-diagonals.
    fn spd(n: usize, kd: usize, seed: u64) -> SymBanded<f64> {
        random_band(n, kd, seed, |_, _| true)
    }

    /// Dense reference solve with faer's Cholesky.
    fn faer_solve(a: &SymBanded<f64>, b: &[f64]) -> Vec<f64> {
        use faer::linalg::solvers::Solve;
        let n = a.n();
        let dense = a.to_dense();
        let m = faer::Mat::from_fn(n, n, |i, j| dense[i * n + j]);
        let llt = m.llt(faer::Side::Lower).expect("SPD");
        let rhs = faer::Mat::from_fn(n, 1, |i, _| b[i]);
        let x = llt.solve(&rhs);
        (0..n).map(|i| x[(i, 0)]).collect()
    }

    /// Block diagonal with blocks of 1 to 5 rows: the profile has rows with no entries left of
    /// the diagonal, pairs that straddle two blocks, and an odd or even row count.
    fn spd_blocks(n: usize, seed: u64) -> SymBanded<f64> {
        let full = spd(n, 4, seed);
        let mut a = SymBanded::zeros(n, 4);
        let sizes = [1, 3, 2, 5, 1, 1, 4, 2];
        let mut block_start = vec![0; n];
        let (mut s0, mut b) = (0, 0);
        while s0 < n {
            let e = (s0 + sizes[b % sizes.len()]).min(n);
            block_start[s0..e].iter_mut().for_each(|v| *v = s0);
            (s0, b) = (e, b + 1);
        }
        for (i, j, v) in full.lower_entries() {
            if j >= block_start[i] {
                a.add(i, j, v).unwrap();
            }
        }
        a
    }

    #[test]
    fn ldlt_and_lane_solve_match_faer_dense() {
        let cases = [(1, 0), (5, 1), (40, 3), (97, 11), (30, 29)]
            .into_iter()
            .map(|(n, kd)| (n, kd, spd(n, kd, 7 + n as u64)))
            .chain([24, 31].map(|n| (n, 4, spd_blocks(n, 5))));
        for (n, kd, a) in cases {
            let ldlt = a.factor_ldlt("A").unwrap();
            let chol = ldlt.to_cholesky("A").unwrap();
            for nl in [1, 2, 3, 5] {
                let mut x = vec![[0.0; LANES]; n * nl];
                let mut cols = Vec::new();
                for c in 0..nl * LANES {
                    let b: Vec<f64> = (0..n)
                        .map(|i| ((i * 31 + c * 17) % 13) as f64 - 6.0)
                        .collect();
                    for i in 0..n {
                        x[i * nl + c / LANES][c % LANES] = b[i];
                    }
                    cols.push(b);
                }
                chol.solve_lanes(&mut x, nl);
                for (c, b) in cols.iter().enumerate() {
                    let reference = faer_solve(&a, b);
                    let mut one = b.clone();
                    ldlt.solve_in_place(&mut one);
                    let mut two = b.clone();
                    chol.solve_one(&mut two);
                    let scale = reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                    for i in 0..n {
                        let lane = x[i * nl + c / LANES][c % LANES];
                        assert!(
                            (lane - reference[i]).abs() <= 1e-12 * scale,
                            "lanes n={n} kd={kd}"
                        );
                        assert!((one[i] - reference[i]).abs() <= 1e-12 * scale, "ldlt n={n}");
                        assert!((two[i] - reference[i]).abs() <= 1e-12 * scale, "one n={n}");
                    }
                }
            }
        }
    }

    #[test]
    fn matvec_matches_dense_and_symmetry_holds() {
        let a = spd(23, 4, 3);
        let d = a.to_dense();
        let x: Vec<f64> = (0..23).map(|i| (i as f64).sin()).collect();
        let mut y = vec![0.0; 23];
        a.matvec(&x, &mut y);
        for i in 0..23 {
            let r: f64 = (0..23).map(|j| d[i * 23 + j] * x[j]).sum();
            assert!((y[i] - r).abs() < 1e-12);
            for j in 0..23 {
                assert_eq!(d[i * 23 + j], d[j * 23 + i]);
            }
        }
    }

    #[test]
    fn complex_symmetric_ldlt_solves() {
        let a = complex_band(31, 5);
        let ldlt = a.factor_ldlt("A").unwrap();
        let b: Vec<Complex64> = (0..31).map(|i| Complex64::new(i as f64, 1.0)).collect();
        let mut x = b.clone();
        ldlt.solve_in_place(&mut x);
        let mut r = vec![Complex64::new(0.0, 0.0); 31];
        a.matvec(&x, &mut r);
        for i in 0..31 {
            assert!((r[i] - b[i]).norm() < 1e-10 * (1.0 + b[i].norm()));
        }
    }

    /// The complex-symmetric matrix of [`complex_symmetric_ldlt_solves`], assembled entry by
    /// entry with `add`.
    fn complex_band(n: usize, kd: usize) -> SymBanded<Complex64> {
        let (re, im) = (spd(n, kd, 11), spd(n, kd, 12));
        let mut a = SymBanded::<Complex64>::zeros(n, kd);
        for (i, j, v) in re.lower_entries() {
            a.add(i, j, Complex64::new(v, 0.3 * im.get(i, j))).unwrap();
        }
        a
    }

    /// The textbook row-by-row `L D Lᵀ` (dense storage): each entry `L[i][j] D[j] = A[i][j] −
    /// Σ_m L[i][m] D[m] · L[j][m]` over ascending `m`, then `D[i]`.
    fn row_by_row_ldlt<T: Scalar>(a: &SymBanded<T>) -> (Vec<T>, Vec<T>) {
        let (n, kd) = (a.n(), a.kd());
        let (mut l, mut d) = (vec![T::zero(); n * n], vec![T::zero(); n]);
        for i in 0..n {
            let lo = i.saturating_sub(kd);
            let mut w = vec![T::zero(); n];
            for j in lo..i {
                let mut s = a.get(i, j);
                for m in lo..j {
                    s -= w[m] * l[j * n + m];
                }
                w[j] = s;
                l[i * n + j] = s / d[j];
            }
            let mut dii = a.get(i, i);
            for m in lo..i {
                dii -= w[m] * l[i * n + m];
            }
            d[i] = dii;
        }
        (l, d)
    }

    /// The factor, two rows at a time, is the row-by-row one bit for bit: real and complex,
    /// odd and even sizes, bands of 0, 1, 2 and 11 and one wider than the matrix.
    #[test]
    fn the_factor_is_the_row_by_row_one_bit_for_bit() {
        fn check<T: Scalar + std::fmt::Debug>(a: &SymBanded<T>, bits: impl Fn(T) -> (u64, u64)) {
            let f = a.factor_ldlt("A").expect("factor");
            let (l, d) = row_by_row_ldlt(a);
            let n = a.n();
            for i in 0..n {
                assert_eq!(bits(f.d[i]), bits(d[i]), "D[{i}], n {n}, kd {}", a.kd());
                for j in i.saturating_sub(a.kd())..i {
                    assert_eq!(bits(f.l_at(i, j)), bits(l[i * n + j]), "L[{i}][{j}]");
                }
            }
        }
        for (n, kd) in [
            (1, 0),
            (7, 0),
            (2, 1),
            (9, 1),
            (10, 2),
            (57, 11),
            (60, 11),
            (5, 8),
        ] {
            check(&spd(n, kd, 5), |v: f64| (v.to_bits(), 0));
            check(&complex_band(n, kd), |v: Complex64| {
                (v.re.to_bits(), v.im.to_bits())
            });
        }
    }

    /// Several columns solved together give bitwise each column's own solve (groups of four
    /// and the columns left over).
    #[test]
    fn columns_solved_together_are_each_columns_solve() {
        let ldlt = complex_band(31, 5).factor_ldlt("A").unwrap();
        for cols in [1, 3, 4, 6, 9] {
            let column = |c: usize| -> Vec<Complex64> {
                (0..31)
                    .map(|i| {
                        Complex64::new(
                            (i * 7 + c * 3) as f64 % 5.0 - 2.0,
                            c as f64 - 0.5 * i as f64,
                        )
                    })
                    .collect()
            };
            let mut together = vec![Complex64::new(0.0, 0.0); 31 * cols];
            for c in 0..cols {
                for (i, v) in column(c).into_iter().enumerate() {
                    together[i * cols + c] = v;
                }
            }
            ldlt.solve_columns_in_place(&mut together, cols);
            for c in 0..cols {
                let mut alone = column(c);
                ldlt.solve_in_place(&mut alone);
                for i in 0..31 {
                    assert_eq!(
                        together[i * cols + c],
                        alone[i],
                        "row {i}, column {c} of {cols}"
                    );
                }
            }
        }
    }

    /// `combine3` is bitwise the entry-by-entry assembly with `add`, and refuses matrices of
    /// different shapes.
    #[test]
    fn three_band_matrices_combine_entry_by_entry() {
        let (k, c, m) = (spd(23, 4, 1), spd(23, 4, 2), spd(23, 4, 3));
        let s = Complex64::new(0.0, 37.5);
        let f = |k: f64, c: f64, m: f64| Complex64::new(k, 0.0) + s * c + s * s * m;
        let mut want = SymBanded::<Complex64>::zeros(23, 4);
        for (((i, j, kv), (_, _, cv)), (_, _, mv)) in k
            .lower_entries()
            .zip(c.lower_entries())
            .zip(m.lower_entries())
        {
            want.add(i, j, f(kv, cv, mv)).unwrap();
        }
        let got = SymBanded::combine3(&k, &c, &m, f).unwrap();
        assert!(got == want);
        assert!(SymBanded::combine3(&k, &spd(23, 3, 2), &m, f).is_err());
        assert!(SymBanded::combine3(&k, &c, &spd(22, 4, 3), f).is_err());
    }

    /// A pivot is refused when its modulus is at most 1e-14 of its diagonal's, accepted above:
    /// on both sides of the threshold, for real and complex matrices.
    #[test]
    fn pivots_at_the_threshold_are_judged_by_their_modulus() {
        for (ratio, refused) in [
            (0.9e-14, true),
            (1e-14, true),
            (1.2e-14, false),
            (1e-10, false),
        ] {
            // [[1, 1], [1, 1 + δ]]: the second pivot is δ, its diagonal 1 + δ
            let mut a = SymBanded::<f64>::zeros(2, 1);
            a.add(0, 0, 1.0).unwrap();
            a.add(1, 0, 1.0).unwrap();
            a.add(1, 1, 1.0 + ratio).unwrap();
            assert_eq!(a.factor_ldlt("A").is_err(), refused, "real, δ = {ratio:e}");
            // the same with a complex pivot δ (3 + 4i)/5 of modulus δ
            let z = Complex64::new(0.6 * ratio, 0.8 * ratio);
            let mut b = SymBanded::<Complex64>::zeros(2, 1);
            b.add(0, 0, Complex64::new(1.0, 0.0)).unwrap();
            b.add(1, 0, Complex64::new(1.0, 0.0)).unwrap();
            b.add(1, 1, Complex64::new(1.0, 0.0) + z).unwrap();
            assert_eq!(
                b.factor_ldlt("B").is_err(),
                refused,
                "complex, δ = {ratio:e}"
            );
        }
    }

    #[test]
    fn indefinite_matrix_is_reported_not_panicked() {
        let mut a = SymBanded::<f64>::zeros(3, 1);
        a.add(0, 0, 1.0).unwrap();
        a.add(1, 0, 2.0).unwrap();
        a.add(1, 1, 1.0).unwrap();
        a.add(2, 2, 1.0).unwrap();
        let ldlt = a.factor_ldlt("K").unwrap();
        assert!(matches!(
            ldlt.to_cholesky("K"),
            Err(CoreError::NotPositiveDefinite { row: 1, .. })
        ));
        let zero = SymBanded::<f64>::zeros(2, 1);
        assert!(zero.factor_ldlt("Z").is_err());
        assert!(a.add(2, 0, 1.0).is_err());
    }
}
