//! The track's history right-hand side `b = M u + C w` in sparse row form, fused with the
//! update of the scaled history pair `(ũ, w̃)` (see [`crate::newmark`] for the history form)
//! and the scaled forward sweep of the track solve (see [`BandedCholesky`]).

use crate::banded::{lane_offset, row_at, BandedCholesky, PairTerm, SymBanded};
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
/// [`BandedCholesky`]), fused with the step from the previous solve and with the forward sweep.
///
/// The pass works on one buffer of `3 n` rows, `[ũ | w̃ | b]`. One pass over the
/// track rows: row `i` of `(ũ, w̃)` is moved to the next step (its new displacement is `b_i`: the
/// uncoupled solve with the contact correction added), and the *next* step's rows of `ŷ` are
/// formed a node pair at a time once all their neighbours are moved. A pair's products with `ũ`
/// (`M`), with `w̃` (`C`) and its forward sweep (the earlier rows of `ŷ`) are one list of terms
/// over the buffer ([`PassPairs`]), run in one loop into the pair's two accumulators (three loops
/// for a pair with lone terms), after its own-node terms (below). The state is read once a step. The
/// pairs multiply on the union of the two rows' patterns, except where that would multiply
/// zeros: a pair whose second row of `M` or of `C` is empty multiplies that matrix's terms as the
/// first row alone, and the node's own terms, where its two rows do not couple (`[m_ww, 0]`,
/// `[0, m_θθ]`), go each into its own row. On the paper track that is 1.014 × `nnz(M) +
/// nnz(C)` multiply-adds (1.17 on the union patterns alone; the flop counts report `nnz`, the
/// useful work).
#[derive(Clone, Debug, Default)]
pub(crate) struct HistoryOperator {
    /// `nnz(M) + nnz(C)`, the useful multiply-adds of a row of `b` summed over the rows
    pub(crate) nnz: usize,
    n: usize,
    pairs: PassPairs,
    reach: usize,
}

/// The fused pass's terms, pair by pair: pair `k` (rows `2k`, `2k + 1` of `ŷ`) is
/// `Σ c · row` over its terms, each a row of the pass buffer `[ũ | w̃ | b]` with
/// `[coefficient in 2k, coefficient in 2k + 1]`: first the own-node terms of `M` and of `C`
/// where the node's rows do not couple ([`PairSpan::own`]), then the rest of `M` on `ũ` in
/// column order, of `C` on `w̃` in column order, then the forward sweep's rows of `ŷ` (negated
/// coefficients, far rows ascending, the newest row last), and then `ŷ_2k+1 −= link · ŷ_2k`.
///
/// A pair's terms are `terms[span.start..span.end]` (see [`PairSpan`]).
#[derive(Clone, Debug, Default)]
struct PassPairs {
    spans: Vec<PairSpan>,
    terms: Vec<PairTerm>,
}

/// Where pair `k`'s terms are, and its link: terms `[start, lone_start)` feed both rows;
/// `[lone_start, lone_end)` the first row alone (the terms of a matrix whose second row in the
/// pair is empty: the dampers of slab and roadbed act on their displacements only, so `C` has no
/// rotation rows there; with `n` odd the last pair has no second row), and `[lone_end, end)`
/// both rows again (lone terms are contiguous: `M`'s, `C`'s or both, before the sweep's). A pair
/// without lone terms is one loop. (One record a pair: the pass reads one place per pair.)
#[derive(Clone, Copy, Debug)]
struct PairSpan {
    start: u32,
    lone_start: u32,
    lone_end: u32,
    end: u32,
    link: f64,
    /// `M`'s and `C`'s own-node terms `[a, 0]` at row `2k` and `[0, b]` at row `2k + 1` of
    /// `ũ` (of `w̃`), where the node's two rows do not couple (the interior nodes of a Hermite
    /// beam: its consistent mass and stiffness have no `w`–`θ` entry there; `C` holds the rail's
    /// stiffness-proportional damping): `(the two rows' lane offsets, [a, b])`, multiplied
    /// first, each into its own row, instead of as two terms of both rows with a zero each
    own: [Option<([u32; 2], [f64; 2])>; 2],
}

/// `a += c₀ x`, and with `BOTH` also `b += c₁ x`, over terms (rows of `rows`) `range`.
///
/// # Safety
/// Every term of `range` must index `rows` (checked once a pass: see [`HistoryOperator::pass`]).
#[inline(always)]
unsafe fn accumulate_terms<const NL: usize, const BOTH: bool>(
    p: &PassPairs,
    range: std::ops::Range<usize>,
    rows: &[Row<NL>],
    a: &mut Row<NL>,
    b: &mut Row<NL>,
) {
    for t in &p.terms[range] {
        let c = t.coef;
        // SAFETY: the caller's contract
        let x = unsafe { t.row_in(rows) };
        for g in 0..NL {
            for q in 0..LANES {
                a[g][q] = c[0].mul_add(x[g][q], a[g][q]);
                if BOTH {
                    b[g][q] = c[1].mul_add(x[g][q], b[g][q]);
                }
            }
        }
    }
}

/// Takes the own-node terms `[a, 0]` at row `2k` and `[0, b]` at row `2k + 1` out of pair `k`'s
/// terms of a matrix (the interior nodes of a Hermite beam's consistent mass and stiffness have
/// no `w`–`θ` coupling), as the lane offsets of those rows (`offset +` the row in the pass
/// buffer) and `[a, b]`.
fn own_node(
    terms: &mut Vec<(u32, [f64; 2])>,
    k: usize,
    offset: usize,
) -> Option<([u32; 2], [f64; 2])> {
    let t = terms.windows(2).position(|t| {
        t[0].0 as usize == 2 * k
            && t[1].0 as usize == 2 * k + 1
            && t[0].1[1] == 0.0
            && t[1].1[0] == 0.0
            && t[0].1[0] != 0.0
            && t[1].1[1] != 0.0
    })?;
    let coef = [terms[t].1[0], terms[t + 1].1[1]];
    terms.drain(t..t + 2);
    Some((
        [lane_offset(offset + 2 * k), lane_offset(offset + 2 * k + 1)],
        coef,
    ))
}

/// `a += c₀ x`, `b += c₁ y` for the rows `x`, `y` at lane offsets `off` (see [`own_node`]).
///
/// # Safety
/// Both offsets must be rows of `rows`.
#[inline(always)]
unsafe fn own_terms<const NL: usize>(
    rows: &[Row<NL>],
    off: [u32; 2],
    c: [f64; 2],
    a: &mut Row<NL>,
    b: &mut Row<NL>,
) {
    // SAFETY: the caller's contract
    let (x, y) = unsafe { (row_at(rows, off[0]), row_at(rows, off[1])) };
    for g in 0..NL {
        for q in 0..LANES {
            a[g][q] = c[0].mul_add(x[g][q], a[g][q]);
            b[g][q] = c[1].mul_add(y[g][q], b[g][q]);
        }
    }
}

/// Rows `(2k, 2k + 1)` of a sparse matrix on the union of their patterns: `(j, [a_2k,j,
/// a_2k+1,j])` in column order (zero where one row has no entry). Track DOFs come in node pairs
/// `(w, θ)`, whose rows couple the same neighbours, so a pair of rows loads each source row once.
fn union_pair(m: &Csr, k: usize) -> Vec<(u32, [f64; 2])> {
    let n = m.start.len() - 1;
    let mut merged: Vec<(u32, [f64; 2])> = Vec::new();
    // with n odd the last pair's second row is empty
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
    merged
}

impl HistoryOperator {
    /// `b̂ = D² (s_u M ũ + s_w C w̃)`: the scales `(s_u, s_w)` of the history pair
    /// ([`Newmark::history_scales`]) and the input scale `D²` of `factor`'s forward sweep
    /// ([`BandedCholesky::forward_input_scale`]) folded into the coefficients, and the forward
    /// sweep's terms ([`BandedCholesky::forward_pair_terms`]) appended to each pair's.
    pub(crate) fn new(
        mass: &SymBanded<f64>,
        damping: &SymBanded<f64>,
        nm: &Newmark,
        factor: &BandedCholesky,
    ) -> Self {
        let n = mass.n();
        // the terms index the pass buffer of 3 n rows without bounds checks (see `pass`)
        assert!(
            damping.n() == n && factor.n() == n,
            "M, C and the factor of the history pass have one size"
        );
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
        let mut p = PassPairs::default();
        let lone = |terms: &[(u32, [f64; 2])]| terms.iter().all(|(_, v)| v[1] == 0.0);
        let at = |i: usize| u32::try_from(i).expect("the pass's terms fit u32 indices");
        for k in 0..n.div_ceil(2) {
            let (mut inertia, mut damped) = (union_pair(&m, k), union_pair(&c, k));
            let own = [(&mut inertia, 0), (&mut damped, n)]
                .map(|(terms, offset)| own_node(terms, k, offset));
            let (lone_m, lone_c) = (lone(&inertia), lone(&damped));
            let start = p.terms.len();
            // the lone terms: M's and C's (contiguous, since M's come first), or C's alone
            let mut lone_range = (None, None);
            for (offset, terms, is_lone) in [(0, inertia, lone_m), (n, damped, lone_c)] {
                if is_lone && lone_range.0.is_none() {
                    lone_range.0 = Some(p.terms.len());
                }
                for (j, v) in terms {
                    p.terms.push(PairTerm::new(offset + j as usize, v));
                }
                if is_lone {
                    lone_range.1 = Some(p.terms.len());
                }
            }
            let lone_end = lone_range.1.unwrap_or(p.terms.len());
            let lone_start = lone_range.0.unwrap_or(lone_end);
            // a whole pair goes through the forward sweep; with n odd the last row alone does,
            // after the pass (`forward_odd_row`)
            let link = if 2 * k + 1 < n {
                let (terms, link) = factor.forward_pair_terms(k);
                for (j, c) in terms {
                    p.terms.push(PairTerm::new(2 * n + j, [-c[0], -c[1]]));
                }
                link
            } else {
                0.0
            };
            p.spans.push(PairSpan {
                start: at(start),
                lone_start: at(lone_start),
                lone_end: at(lone_end),
                end: at(p.terms.len()),
                link,
                own,
            });
        }
        HistoryOperator {
            nnz: m.val.len() + c.val.len(),
            n,
            reach: m.reach().max(c.reach()),
            pairs: p,
        }
    }

    /// Pair `k` of the pass from the buffer (see [`PassPairs`]).
    ///
    /// # Safety
    /// `rows` must hold the `3 n` rows of the pass buffer (every term indexes one of them).
    #[inline(always)]
    unsafe fn pair<const NL: usize>(&self, k: usize, rows: &[Row<NL>]) -> (Row<NL>, Row<NL>) {
        let p = &self.pairs;
        let mut a = [[0.0; LANES]; NL];
        let mut b = [[0.0; LANES]; NL];
        let span = p.spans[k];
        let (s, ls, le, e) = (
            span.start as usize,
            span.lone_start as usize,
            span.lone_end as usize,
            span.end as usize,
        );
        // SAFETY: the caller's contract; the terms index rows `< 3 n` by construction (`new`)
        unsafe {
            if let Some((off, c)) = span.own[0] {
                own_terms::<NL>(rows, off, c, &mut a, &mut b);
            }
            if let Some((off, c)) = span.own[1] {
                own_terms::<NL>(rows, off, c, &mut a, &mut b);
            }
            if ls == le {
                accumulate_terms::<NL, true>(p, s..e, rows, &mut a, &mut b);
            } else {
                accumulate_terms::<NL, true>(p, s..ls, rows, &mut a, &mut b);
                accumulate_terms::<NL, false>(p, ls..le, rows, &mut a, &mut b);
                accumulate_terms::<NL, true>(p, le..e, rows, &mut a, &mut b);
            }
        }
        let link = -span.link;
        for g in 0..NL {
            for q in 0..LANES {
                b[g][q] = link.mul_add(a[g][q], b[g][q]);
            }
        }
        (a, b)
    }

    /// On a block's track rows `rows = [ũ | w̃ | b]` (`3 n` rows, see [`split_rows`]): with
    /// `advance`, moves `(ũ, w̃)` to the new displacements `b` (the uncoupled solve `x⁰` with the
    /// contact correction already added) and replaces `b` by the next step's history; without,
    /// just forms it from the current `(ũ, w̃)`. Each pair of rows of `b̂` goes through the
    /// scaled forward sweep as it is formed (rows below them are done by then), so `b` leaves
    /// holding `ŷ = D R⁻¹ b` and the solve only has its backward sweep left. `factor` must be
    /// the one given to [`Self::new`] (its pair terms are in the operator's; the odd last row of
    /// the sweep is its own).
    #[inline(always)]
    pub(crate) fn pass<const NL: usize>(
        &self,
        nm: &Newmark,
        advance: bool,
        rows: &mut [Row<NL>],
        factor: &BandedCholesky,
    ) {
        let n = self.n;
        // every term indexes the 3 n rows (see `PassPairs`): the unchecked reads rely on this
        assert_eq!(rows.len(), 3 * n, "the pass buffer holds [ũ | w̃ | b]");
        debug_assert_eq!(factor.n(), n);
        for i in 0..n + self.reach {
            if advance && i < n {
                // SAFETY: `rows` holds the 3 n rows (asserted above) and i < n: rows i, n + i
                // and 2 n + i are in it and distinct
                let (ui, wi, xn) = unsafe {
                    let base = rows.as_mut_ptr();
                    (
                        &mut *base.add(i),
                        &mut *base.add(n + i),
                        *base.add(2 * n + i),
                    )
                };
                for g in 0..NL {
                    for q in 0..LANES {
                        (ui[g][q], wi[g][q]) = nm.advance_history(xn[g][q], ui[g][q], wi[g][q]);
                    }
                }
            }
            if i >= self.reach {
                let r = i - self.reach;
                // rows are formed and go through the forward sweep in pairs (2k, 2k + 1)
                // SAFETY: `rows` holds the 3 n rows (asserted above)
                // and r < n, so rows 2 n + r − 1 and 2 n + r are in it
                if r % 2 == 1 {
                    unsafe {
                        let (a, b) = self.pair::<NL>(r / 2, rows);
                        *rows.get_unchecked_mut(2 * n + r - 1) = a;
                        *rows.get_unchecked_mut(2 * n + r) = b;
                    }
                } else if r == n - 1 {
                    unsafe { *rows.get_unchecked_mut(2 * n + r) = self.pair::<NL>(r / 2, rows).0 };
                }
            }
        }
        if n % 2 == 1 {
            factor.forward_odd_row::<NL>(&mut rows[2 * n..]);
        }
    }
}

/// A block's track rows in the fused pass's layout: one buffer `[ũ | w̃ | b]` of `3 n` rows
/// (see [`HistoryOperator`]; rows, or the lanes of rows), as its three parts.
pub(crate) fn split_rows<T>(rows: &mut [T]) -> (&mut [T], &mut [T], &mut [T]) {
    let n = rows.len() / 3;
    let (u, rest) = rows.split_at_mut(n);
    let (w, b) = rest.split_at_mut(n);
    (u, w, b)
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
    /// The patterns of `M` and `C` a check runs on.
    #[derive(Clone, Copy, PartialEq)]
    enum Patterns {
        /// `C` without entries in odd rows: pairs whose second row is empty, multiplied alone
        OddDampingRowsEmpty,
        /// `M` and `C` without coupling between the two rows of a node pair (as at a Hermite
        /// beam's interior nodes): the own-node terms are multiplied apart
        NodeRowsUncoupled,
        /// as `NodeRowsUncoupled`, and the odd rows of `C` hold their diagonal only: once the
        /// own-node terms are out, the rest of `C`'s terms feed the first row alone
        OwnTermsThenLone,
    }

    fn check<const NL: usize>(n: usize, patterns: Patterns) {
        use Patterns::*;
        let nm = Newmark::new(2.5e-4);
        let apart =
            move |i: usize, j: usize| patterns == OddDampingRowsEmpty || i == j || i / 2 != j / 2;
        let mass = band(n, 3, 11 + n as u64, apart);
        let damping = band(n, 2, 5, move |i, j| match patterns {
            OddDampingRowsEmpty => i % 2 == 0 && j % 2 == 0,
            NodeRowsUncoupled => apart(i, j),
            OwnTermsThenLone => apart(i, j) && ((i % 2 == 0 && j % 2 == 0) || i == j),
        });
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
        let spans = &history.pairs.spans;
        let own = spans.iter().filter(|s| s.own.iter().any(Option::is_some));
        assert_eq!(
            own.count() > 0,
            patterns != OddDampingRowsEmpty && n > 1,
            "own-node terms (n = {n})"
        );
        if patterns == OwnTermsThenLone && n > 3 {
            assert!(
                spans
                    .iter()
                    .any(|s| s.own[1].is_some() && s.lone_start < s.lone_end),
                "C's own-node terms out and the rest lone (n = {n})"
            );
        }
        let (su, sw) = nm.history_scales();
        for advance in [false, true] {
            let (u0, w0, x0) = (rows::<NL>(n, 1), rows::<NL>(n, 5), rows::<NL>(n, 9));
            let mut buffer: Vec<Row<NL>> = [u0.as_slice(), &w0, &x0].concat();
            history.pass::<NL>(&nm, advance, &mut buffer, &factor);
            let (u, w, b) = split_rows(&mut buffer);
            factor.backward_rows::<NL>(b);
            for c in 0..NL * LANES {
                let (mut uc, mut wc) = (column(&u0, c), column(&w0, c));
                if advance {
                    for (i, x) in column(&x0, c).into_iter().enumerate() {
                        wc[i] = x - wc[i];
                        uc[i] = wc[i] - uc[i];
                    }
                    assert_eq!(column(u, c), uc, "ũ' (n = {n}, NL = {NL})");
                    assert_eq!(column(w, c), wc, "w̃' (n = {n}, NL = {NL})");
                }
                let (mut mu, mut cw) = (vec![0.0; n], vec![0.0; n]);
                mass.matvec(&uc, &mut mu);
                damping.matvec(&wc, &mut cw);
                let mut want: Vec<f64> = (0..n).map(|i| su * mu[i] + sw * cw[i]).collect();
                ldlt.solve_in_place(&mut want);
                let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                for (i, (got, want)) in column(b, c).iter().zip(&want).enumerate() {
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
            for patterns in [
                Patterns::OddDampingRowsEmpty,
                Patterns::NodeRowsUncoupled,
                Patterns::OwnTermsThenLone,
            ] {
                check::<1>(n, patterns);
                check::<3>(n, patterns);
            }
        }
    }
}
