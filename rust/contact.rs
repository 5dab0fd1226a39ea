//! Wheel–rail contact: the linearised Hertz spring and the moving contact points.
//!
//! `P_j = k_h (z_wj − z_r(x_j) − r(x_j))` (compression positive, displacements downward), with
//! `z_r(x)` the rail deflection interpolated by the Hermite shape functions of the rail element
//! under the wheel. Each contact couples one wheel DOF to the four DOFs of one rail element.

use crate::error::{require_positive, Result};
use crate::system::CoupledSystem;
use crate::track::{RailPoint, TrackModel};

/// Linearised Hertz stiffness, N/m: `k_h = 3/(2G) · P0^(1/3)` with
/// `G = g_coefficient · R^g_exponent` (m/N^(2/3); worn profile: `3.86e-8 · R^-0.115`).
pub fn hertz_stiffness(
    static_wheel_load: f64,
    wheel_radius: f64,
    g_coefficient: f64,
    g_exponent: f64,
) -> Result<f64> {
    require_positive("contact.static_wheel_load", static_wheel_load)?;
    require_positive("vehicle.wheel_radius", wheel_radius)?;
    require_positive("contact.g_coefficient", g_coefficient)?;
    if !g_exponent.is_finite() {
        return Err(crate::CoreError::invalid(
            "contact.g_exponent",
            "must be finite",
        ));
    }
    let g = g_coefficient * wheel_radius.powf(g_exponent);
    Ok(1.5 / g * static_wheel_load.cbrt())
}

/// The contact points of every wheel at one instant (refilled in place from step to step: no
/// allocation).
#[derive(Clone, Debug)]
pub struct Contacts {
    pub points: Vec<RailPoint>,
    /// each wheel's rail element, where the next step's search starts
    elements: Vec<usize>,
}

impl Contacts {
    /// Contact points of the wheels of `sys` at step `n` on `track`.
    pub fn at(track: &TrackModel, sys: &CoupledSystem, n: usize) -> Self {
        let mut elements = vec![0; sys.n_wheels()];
        let points = elements
            .iter_mut()
            .enumerate()
            .map(|(j, e)| track.rail_point_near(sys.wheel_position(n, j), e))
            .collect();
        Contacts { points, elements }
    }

    /// The contact points at step `n`, in place (each wheel's element found from its last).
    #[inline(always)]
    pub fn refill(&mut self, track: &TrackModel, sys: &CoupledSystem, n: usize) {
        for (j, (p, e)) in self.points.iter_mut().zip(&mut self.elements).enumerate() {
            *p = track.rail_point_near(sys.wheel_position(n, j), e);
        }
    }
}
