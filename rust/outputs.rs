//! The responses that are stored: linear functionals of the state and the contact forces.
//!
//! Only the requested outputs are kept, at every `output_every`-th step; the full state history
//! never is.

use crate::error::{CoreError, Result};
use crate::system::CoupledSystem;

/// Which derivative of the displacement.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    Displacement = 0,
    Velocity = 1,
    Acceleration = 2,
}

impl Quantity {
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "displacement" => Ok(Quantity::Displacement),
            "velocity" => Ok(Quantity::Velocity),
            "acceleration" => Ok(Quantity::Acceleration),
            _ => Err(CoreError::invalid(
                "outputs.quantity",
                format!("must be 'displacement', 'velocity' or 'acceleration', got {s:?}"),
            )),
        }
    }
}

/// One requested response.
#[derive(Clone, Debug, PartialEq)]
pub enum OutputRequest {
    /// a vehicle DOF (0..10, see [`crate::vehicle`])
    Vehicle { dof: usize, quantity: Quantity },
    /// wheel–rail force `P_j`, N (dynamic part, compression positive)
    ContactForce { wheel: usize },
    /// deflection (or its rates) of the track layer called `layer` at `x`, m
    Track {
        layer: String,
        x: f64,
        quantity: Quantity,
    },
    /// force in the spring of the set called `set` nearest `x` (spring + damper), N,
    /// compression positive ([`crate::track::TrackModel::nearest_spring`]); with `rate` its
    /// time derivative, N/s, from the Newmark velocities and accelerations
    Spring { set: String, x: f64, rate: bool },
}

/// Where a term reads its value from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Source {
    Vehicle { quantity: Quantity, dof: usize },
    Track { quantity: Quantity, dof: usize },
    Contact { wheel: usize },
}

/// An output as `Σ coef · source`.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputDef {
    pub terms: Vec<(Source, f64)>,
}

impl OutputDef {
    /// Resolves a request against the system's DOFs.
    pub fn new(req: &OutputRequest, sys: &CoupledSystem) -> Result<Self> {
        let need_track = || {
            sys.track.as_ref().ok_or_else(|| {
                CoreError::invalid(
                    "outputs",
                    "track outputs are not available on a rigid track",
                )
            })
        };
        let terms = match req {
            &OutputRequest::Vehicle { dof, quantity } => {
                let n = sys.vehicle_matrices.n_dof();
                if dof >= n {
                    return Err(CoreError::Internal(format!(
                        "vehicle output DOF must be < {n}, got {dof}"
                    )));
                }
                vec![(Source::Vehicle { quantity, dof }, 1.0)]
            }
            &OutputRequest::ContactForce { wheel } => {
                let n = sys.n_wheels();
                if wheel >= n {
                    return Err(CoreError::Internal(format!(
                        "wheel index must be < {n}, got {wheel}"
                    )));
                }
                vec![(Source::Contact { wheel }, 1.0)]
            }
            OutputRequest::Track { layer, x, quantity } => {
                let t = need_track()?;
                let index = t.layout.layer_index(layer).ok_or_else(|| {
                    let names: Vec<&str> = t.layout.layers.iter().map(|l| l.name()).collect();
                    CoreError::invalid(
                        "outputs",
                        format!(
                            "this track has no layer {layer:?} (layers: {})",
                            names.join(", ")
                        ),
                    )
                })?;
                let quantity = *quantity;
                t.deflection_at(index, *x, "analysis.observation_points")?
                    .into_iter()
                    .map(|(dof, c)| (Source::Track { quantity, dof }, c))
                    .collect()
            }
            OutputRequest::Spring { set, x, rate } => {
                let t = need_track()?;
                let names = t.layout.spring_names();
                let index = names.iter().position(|n| n == set).ok_or_else(|| {
                    CoreError::invalid(
                        "outputs",
                        format!(
                            "this track has no spring set {set:?} (sets: {})",
                            names.join(", ")
                        ),
                    )
                })?;
                t.deflection_at(0, *x, "analysis.observation_points")?;
                let s = t.nearest_spring(index, *x).ok_or_else(|| {
                    CoreError::invalid("outputs", format!("spring set {set:?} has no springs"))
                })?;
                let (lo, hi) = if *rate {
                    (Quantity::Velocity, Quantity::Acceleration)
                } else {
                    (Quantity::Displacement, Quantity::Velocity)
                };
                spring_terms(s.upper, s.lower, s.stiffness, s.damping, lo, hi)
            }
        };
        Ok(OutputDef { terms })
    }
}

/// `k (u_a − u_b) + c (u̇_a − u̇_b)` (`b` absent: the ground, `u_b = 0`) with `u` read as
/// `lo` and `u̇` as `hi`: displacement and velocity for the force, velocity and acceleration
/// for its rate.
fn spring_terms(
    a: usize,
    b: Option<usize>,
    k: f64,
    c: f64,
    lo: Quantity,
    hi: Quantity,
) -> Vec<(Source, f64)> {
    let term = |quantity, dof, coef| (Source::Track { quantity, dof }, coef);
    match b {
        None => vec![term(lo, a, k), term(hi, a, c)],
        Some(b) => vec![
            term(lo, a, k),
            term(lo, b, -k),
            term(hi, a, c),
            term(hi, b, -c),
        ],
    }
}
