//! The track's history right-hand side `b = M u + C w` in sparse row form, fused with the
//! update of the scaled history pair `(ũ, w̃)` (see [`crate::newmark`] for the history form)
//! and the scaled forward sweep of the track solve (see [`BandedCholesky`]).

use crate::banded::{BandedCholesky, SymBanded};
use crate::newmark::Newmark;
use crate::scalar::{Row, LANES};

/// A sparse matrix by rows (CSR), for the history products.
#[derive(Clone, Debug, Default)]
struct Csr {
    start: Vec<usize>,
    col: Vec<u32>,
    val: Vec<f64>,
}

impl Csr {
    /// The full symmetric rows of a band matrix's non-zeros.
    fn from_band(m: &SymBanded<f64>) -> Self {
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

/// The history right-hand side of the track, `b̂ = D² (4 a0 M ũ + 2 a1 C w̃)` (the scaled
/// history pair of [`crate::newmark`], the input scale `D²` of the scaled forward sweep of
/// [`BandedCholesky`]), fused with the step from the previous solve.
///
/// One pass over the track rows: row `i` of `(ũ, w̃)` is moved to the next step (its new
/// displacement is `b_i`: the uncoupled solve with the contact correction added), and rows of the
/// *next* step's `b̂` are formed a node pair at a time once all their neighbours are moved, and go
/// through the forward sweep at once, from registers. The state is read once a step. The pairs
/// multiply on the union of the two rows' patterns (a pair whose second row is empty, as the
/// first row alone): 1.17 × `nnz(M) + nnz(C)` multiply-adds on the paper track (the flop counts
/// report `nnz`, the useful work). Multiplying only the non-zeros, in separate loops for the
/// entries of one row of a pair, was 1.35x slower.
#[derive(Clone, Debug, Default)]
pub(crate) struct HistoryOperator {
    /// `nnz(M) + nnz(C)`, the useful multiply-adds of a row of `b` summed over the rows
    pub(crate) nnz: usize,
    m_pairs: RowPairCsr,
    c_pairs: RowPairCsr,
    reach: usize,
}

/// Rows `(2k, 2k + 1)` of a sparse matrix on the union of their patterns, `[a_2k,j, a_2k+1,j]`
/// (zero where one row has no entry): a pair of rows loads each source row once. Track DOFs
/// come in node pairs `(w, θ)`, whose rows couple the same neighbours.
///
/// Where the second row is empty (the dampers of slab and roadbed act on their displacements
/// only, so `C` has no rotation rows there) the pair is multiplied as the first row alone
/// (`lone`): the same sums, without the second row's products with zero.
#[derive(Clone, Debug, Default)]
struct RowPairCsr {
    start: Vec<usize>,
    col: Vec<u32>,
    val: Vec<[f64; 2]>,
    lone: Vec<bool>,
}

impl RowPairCsr {
    /// `a += row 2k · src`, and with `BOTH` also `b += row 2k + 1 · src` (a compile-time choice,
    /// so that a lone row's loop has no second row's products with zero).
    #[inline(always)]
    fn accumulate<const NL: usize, const BOTH: bool>(
        &self,
        k: usize,
        src: &[Row<NL>],
        a: &mut Row<NL>,
        b: &mut Row<NL>,
    ) {
        let range = self.start[k]..self.start[k + 1];
        for (&j, v) in self.col[range.clone()].iter().zip(&self.val[range]) {
            let s = &src[j as usize];
            for g in 0..NL {
                for q in 0..LANES {
                    a[g][q] = v[0].mul_add(s[g][q], a[g][q]);
                    if BOTH {
                        b[g][q] = v[1].mul_add(s[g][q], b[g][q]);
                    }
                }
            }
        }
    }

    fn new(m: &Csr) -> Self {
        let n = m.start.len() - 1;
        let mut p = RowPairCsr {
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
            p.lone.push(merged.iter().all(|(_, v)| v[1] == 0.0));
            for (j, v) in merged {
                p.col.push(j);
                p.val.push(v);
            }
            p.start.push(p.col.len());
        }
        p
    }
}

impl HistoryOperator {
    /// `b̂ = D² (s_u M ũ + s_w C w̃)`: the scales `(s_u, s_w)` of the history pair
    /// ([`Newmark::history_scales`]) and the input scale `D²` of `factor`'s forward sweep
    /// ([`BandedCholesky::forward_input_scale`]) folded into the coefficients.
    pub(crate) fn new(
        mass: &SymBanded<f64>,
        damping: &SymBanded<f64>,
        nm: &Newmark,
        factor: &BandedCholesky,
    ) -> Self {
        let (su, sw) = nm.history_scales();
        let (mut m, mut c) = (Csr::from_band(mass), Csr::from_band(damping));
        for (mat, s) in [(&mut m, su), (&mut c, sw)] {
            for i in 0..mat.start.len() - 1 {
                let row_scale = s * factor.forward_input_scale(i);
                mat.val[mat.start[i]..mat.start[i + 1]]
                    .iter_mut()
                    .for_each(|v| *v *= row_scale);
            }
        }
        let reach = m.reach().max(c.reach());
        let (m_pairs, c_pairs) = (RowPairCsr::new(&m), RowPairCsr::new(&c));
        HistoryOperator {
            nnz: m.val.len() + c.val.len(),
            m_pairs,
            c_pairs,
            reach,
        }
    }

    /// Rows `2k` and `2k + 1` of `b̂ = D² (M u + C w)`, from the scaled pair (see [`RowPairCsr`]).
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
            if mat.lone[k] {
                mat.accumulate::<NL, false>(k, src, &mut a, &mut b);
            } else {
                mat.accumulate::<NL, true>(k, src, &mut a, &mut b);
            }
        }
        (a, b)
    }

    /// With `advance`: moves `(ũ, w̃)` (`u`, `w`) to the new displacements `b` (the uncoupled
    /// solve `x⁰` with the contact correction already added) and replaces `b` by the next step's
    /// history; without: just forms it from the current `(ũ, w̃)`. Each pair of rows of `b̂`
    /// goes through the scaled forward sweep of `factor` as soon as it is formed (rows below
    /// them are done by then), so `b` leaves holding `ŷ = D R⁻¹ b` and the solve only has its
    /// backward sweep left.
    #[inline(always)]
    pub(crate) fn pass<const NL: usize>(
        &self,
        nm: &Newmark,
        advance: bool,
        u: &mut [Row<NL>],
        w: &mut [Row<NL>],
        b: &mut [Row<NL>],
        factor: &BandedCholesky,
    ) {
        let n = u.len();
        for i in 0..n + self.reach {
            if advance && i < n {
                let xn = b[i];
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
                    factor.forward_pair::<NL>(r / 2, self.row_pair::<NL>(r / 2, u, w), b);
                } else if r == n - 1 {
                    b[r] = self.row_pair::<NL>(r / 2, u, w).0;
                }
            }
        }
        if n % 2 == 1 {
            factor.forward_odd_row::<NL>(b);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::banded::random_band as band;

    fn rows<const NL: usize>(n: usize, seed: usize) -> Vec<Row<NL>> {
        (0..n)
            .map(|i| {
                std::array::from_fn(|g| {
                    std::array::from_fn(|q| (((i * 31 + g * 7 + q * 3 + seed) % 17) as f64) - 8.0)
                })
            })
            .collect()
    }

    /// Column `c` of rows of lanes.
    fn column<const NL: usize>(x: &[Row<NL>], c: usize) -> Vec<f64> {
        x.iter().map(|r| r[c / LANES][c % LANES]).collect()
    }

    /// The fused pass (history rows with the forward sweep's `D²` folded in, the forward sweep
    /// from registers) and then the backward sweep solve `A x = 4 a0 M ũ + 2 a1 C w̃`, against
    /// the unscaled LDLᵀ solve of the same system; with `advance`, the pair moves by
    /// `w̃' = x − w̃`, `ũ' = w̃' − ũ` first.
    fn check<const NL: usize>(n: usize) {
        let nm = Newmark::new(2.5e-4);
        let mass = band(n, 3, 11 + n as u64, |_, _| true);
        // no entries in odd rows: pairs whose second row is empty (multiplied alone)
        let damping = band(n, 2, 5, |i, j| i % 2 == 0 && j % 2 == 0);
        let stiffness = band(n, 3, 3, |_, _| true);
        let mut a = SymBanded::zeros(n, 3);
        for (m, s) in [(&stiffness, 1.0), (&damping, nm.a1), (&mass, nm.a0)] {
            for (i, j, v) in m.lower_entries() {
                a.add(i, j, s * v).unwrap();
            }
        }
        let ldlt = a.factor_ldlt("A").unwrap();
        let factor = ldlt.to_cholesky("A").unwrap();
        let history = HistoryOperator::new(&mass, &damping, &nm, &factor);
        let (su, sw) = nm.history_scales();
        for advance in [false, true] {
            let (mut u, mut w, mut b) = (rows::<NL>(n, 1), rows::<NL>(n, 5), rows::<NL>(n, 9));
            let (u0, w0, x0) = (u.clone(), w.clone(), b.clone());
            history.pass::<NL>(&nm, advance, &mut u, &mut w, &mut b, &factor);
            factor.backward_rows::<NL>(&mut b);
            for c in 0..NL * LANES {
                let (mut uc, mut wc) = (column(&u0, c), column(&w0, c));
                if advance {
                    for (i, x) in column(&x0, c).into_iter().enumerate() {
                        wc[i] = x - wc[i];
                        uc[i] = wc[i] - uc[i];
                    }
                    assert_eq!(column(&u, c), uc, "ũ' (n = {n}, NL = {NL})");
                    assert_eq!(column(&w, c), wc, "w̃' (n = {n}, NL = {NL})");
                }
                let (mut mu, mut cw) = (vec![0.0; n], vec![0.0; n]);
                mass.matvec(&uc, &mut mu);
                damping.matvec(&wc, &mut cw);
                let mut want: Vec<f64> = (0..n).map(|i| su * mu[i] + sw * cw[i]).collect();
                ldlt.solve_in_place(&mut want);
                let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                for (i, (got, want)) in column(&b, c).iter().zip(&want).enumerate() {
                    assert!(
                        (got - want).abs() <= 1e-12 * scale,
                        "row {i}: {got} against {want} (n = {n}, NL = {NL}, advance {advance})"
                    );
                }
            }
        }
    }

    #[test]
    fn the_fused_pass_and_backward_sweep_solve_the_history_system() {
        for n in [2, 9, 10, 37, 40] {
            check::<1>(n);
            check::<3>(n);
        }
    }
}
