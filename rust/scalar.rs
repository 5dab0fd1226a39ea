//! The scalar trait shared by the real march and the complex harmonic (steady-start) solves.

use num_complex::Complex64;
use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// A field element: `f64` for the time march, `Complex64` for frequency-domain solves.
pub trait Scalar:
    Copy
    + Send
    + Sync
    + Debug
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
{
    fn zero() -> Self;
    fn one() -> Self;
    fn from_real(x: f64) -> Self;
    /// Modulus.
    fn modulus(self) -> f64;
    /// Bounds `(lower, upper)` on the modulus that cost no square root (for a complex number
    /// the larger part and the sum of the parts).
    fn modulus_bounds(self) -> (f64, f64);
    fn is_finite_value(self) -> bool;
}

impl Scalar for f64 {
    fn zero() -> Self {
        0.0
    }
    fn one() -> Self {
        1.0
    }
    fn from_real(x: f64) -> Self {
        x
    }
    fn modulus(self) -> f64 {
        self.abs()
    }
    fn modulus_bounds(self) -> (f64, f64) {
        (self.abs(), self.abs())
    }
    fn is_finite_value(self) -> bool {
        self.is_finite()
    }
}

impl Scalar for Complex64 {
    fn zero() -> Self {
        Complex64::new(0.0, 0.0)
    }
    fn one() -> Self {
        Complex64::new(1.0, 0.0)
    }
    fn from_real(x: f64) -> Self {
        Complex64::new(x, 0.0)
    }
    fn modulus(self) -> f64 {
        self.norm()
    }
    fn modulus_bounds(self) -> (f64, f64) {
        let (a, b) = (self.re.abs(), self.im.abs());
        (a.max(b), a + b)
    }
    fn is_finite_value(self) -> bool {
        self.re.is_finite() && self.im.is_finite()
    }
}

/// Number of columns processed together in the time march: one 512-bit register of `f64`.
pub const LANES: usize = 8;

/// A group of [`LANES`] right-hand-side columns of one matrix row, kept contiguous so that
/// every row operation is one vector instruction.
pub type Lane = [f64; LANES];

/// The zero lane.
pub const ZERO_LANE: Lane = [0.0; LANES];

/// One [`Lane`] on a cache line of its own alignment.
#[derive(Clone, Copy)]
#[repr(C, align(64))]
struct CacheLine(Lane);

const _: () = assert!(std::mem::size_of::<CacheLine>() == std::mem::size_of::<Lane>());

/// A vector of lanes starting on a cache-line boundary, so that no 512-bit load or store of a
/// lane splits across two lines. A `Vec<Lane>` from the allocator need not start on one (glibc's
/// sit 16 bytes off), and split accesses cost the march about a fifth of its time. Dereferences
/// to `[Lane]`.
#[derive(Clone, Default)]
pub struct LaneVec(Vec<CacheLine>);

impl LaneVec {
    pub fn zeros(n: usize) -> Self {
        LaneVec(vec![CacheLine(ZERO_LANE); n])
    }
}

impl std::ops::Deref for LaneVec {
    type Target = [Lane];
    fn deref(&self) -> &[Lane] {
        // SAFETY: `CacheLine` is `repr(C)` around one `Lane` with the same size (asserted
        // above) and a stricter alignment, so `n` of them are laid out as `n` lanes.
        unsafe { std::slice::from_raw_parts(self.0.as_ptr().cast::<Lane>(), self.0.len()) }
    }
}

impl std::ops::DerefMut for LaneVec {
    fn deref_mut(&mut self) -> &mut [Lane] {
        // SAFETY: as in `deref`; the borrow of `self.0` is unique.
        unsafe { std::slice::from_raw_parts_mut(self.0.as_mut_ptr().cast::<Lane>(), self.0.len()) }
    }
}

impl std::fmt::Debug for LaneVec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

/// `[Lane; NL]`: one matrix row of a block of `NL` lanes.
pub type Row<const NL: usize> = [Lane; NL];

/// Views a lane array as rows of `NL` lanes.
pub fn rows<const NL: usize>(x: &[Lane]) -> &[Row<NL>] {
    let (rows, rest) = x.as_chunks::<NL>();
    debug_assert!(rest.is_empty());
    rows
}

/// Views a lane array as rows of `NL` lanes, mutably.
pub fn rows_mut<const NL: usize>(x: &mut [Lane]) -> &mut [Row<NL>] {
    let (rows, rest) = x.as_chunks_mut::<NL>();
    debug_assert!(rest.is_empty());
    rows
}

/// `acc += c · x`, lane by lane.
#[inline(always)]
pub fn axpy(acc: &mut Lane, c: f64, x: &Lane) {
    for q in 0..LANES {
        acc[q] = c.mul_add(x[q], acc[q]);
    }
}
