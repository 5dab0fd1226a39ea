//! # pemtrack core
//!
//! Non-stationary random vibration of a vehicle running over a three-layer slab track,
//! by the pseudo excitation method (PEM) with Newmark time stepping, and its Monte Carlo check.
//!
//! The crate reads top-down:
//!
//! 1. model assembly — [`vehicle`] (10-DOF half car on one rail); [`layout`] (a track as
//!    physical primitives: beam and mass layers, discrete, distributed and shear springs),
//!    [`unit_slab`] (the paper's slab track laid out in them) and [`track`] (meshing and
//!    assembly of any layout);
//! 2. banded matrices — [`banded`] (symmetric band storage, LDLᵀ, multi-column solves) and
//!    [`dense`] (the small dense pieces);
//! 3. time stepping — [`newmark`] (the scalar average-acceleration recursion and its history
//!    form), [`history`] (the track's history right-hand side `M u + C w`, in scaled form, fused
//!    with the update and the forward sweep), [`contact`] (Hertz spring, shape functions at the
//!    moving wheel), [`influence`] (how the contact forces move the track), [`coupling`] (the
//!    column-independent part of each step's contact coupling, tabled once a run),
//!    [`observation`] (what a step records), [`block`] (a block's state, input and
//!    recorder), [`stepper`] (the coupled step, contact coupled exactly by a Schur complement
//!    on the four wheel–rail forces, and its march), [`harmonic`] (the frozen-contact steady
//!    state used as a start) and [`outputs`] (the linear functionals that are stored);
//! 4. drivers — [`excitation`] (pseudo and sampled irregularity inputs), [`schedule`] (column
//!    blocks and their queue over threads), [`pem`], [`monte_carlo`], with [`progress`] for
//!    progress and cancellation;
//! 5. `python` (feature `python`) — the pyo3 bindings, the only module that knows Python.
//!
//! Units are SI throughout: m, s, kg, N, rad.

// Numerical kernels index several arrays with one loop index, and `!(x > 0.0)` is how NaN is
// refused along with non-positive values: both lints would make the code harder to read.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

pub mod banded;
pub mod block;
pub mod contact;
pub mod coupling;
pub mod dense;
pub mod error;
pub mod excitation;
pub mod harmonic;
pub mod history;
pub mod influence;
pub mod layout;
pub mod monte_carlo;
pub mod newmark;
pub mod observation;
pub mod outputs;
pub mod paper;
pub mod pem;
pub mod progress;
pub mod receptance;
pub mod scalar;
pub mod schedule;
pub mod simd;
pub mod stepper;
pub mod system;
pub mod track;
pub mod unit_slab;
pub mod vehicle;

#[cfg(feature = "python")]
mod python;

pub use error::{CoreError, Result};
