//! The coupled vehicle–track system and the settings of one time march.

use crate::error::{require_positive, CoreError, Result};
use crate::layout::TrackLayout;
use crate::track::TrackModel;
use crate::vehicle::{VehicleLayout, VehicleMatrices};

/// How the march starts (docs/model.md, Start-up).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Start {
    /// zero initial state, excitation switched on at t = 0 (the literal set-up)
    Rest,
    /// zero initial state, excitation faded in by `½(1 − cos(π t / duration))`
    Ramp { duration: f64 },
    /// the state starts in the harmonic steady state of the coupled system with the contacts
    /// frozen at their t = 0 positions (Newmark-consistent, see [`crate::harmonic`])
    Steady,
}

impl Start {
    pub fn parse(name: &str, ramp_time: f64) -> Result<Self> {
        match name {
            "rest" => Ok(Start::Rest),
            "ramp" => Ok(Start::Ramp {
                duration: require_positive("analysis.ramp_time", ramp_time)?,
            }),
            "steady" => Ok(Start::Steady),
            _ => Err(CoreError::invalid(
                "analysis.start",
                format!("must be one of 'rest', 'ramp', 'steady', got {name:?}"),
            )),
        }
    }

    /// Factor applied to the excitation at time `t`.
    pub fn ramp(&self, t: f64) -> f64 {
        match *self {
            Start::Ramp { duration } if t < duration => {
                0.5 * (1.0 - (std::f64::consts::PI * t / duration).cos())
            }
            _ => 1.0,
        }
    }
}

/// Settings of one march.
#[derive(Clone, Debug, PartialEq)]
pub struct RunParams {
    /// m/s
    pub speed: f64,
    /// s, Newmark step
    pub dt: f64,
    /// number of steps after t = 0
    pub n_steps: usize,
    /// m, position of wheel 1 (the leading wheel) at t = 0
    pub lead_start: f64,
    /// N/m, linearised Hertz stiffness of each wheel (one value: the same under every wheel)
    pub hertz_stiffness: Vec<f64>,
    pub start: Start,
    /// store outputs every this many steps
    pub output_every: usize,
    /// relative cut-off below which entries of the contact influence vectors `A_t⁻¹ e_d` are
    /// dropped (0 keeps them all); 1e-14 changes results at round-off level only
    pub influence_tolerance: f64,
    /// columns marched together by one thread (a multiple of [`crate::scalar::LANES`])
    pub block_columns: usize,
    /// bytes the set-up's structures may take: the contact influence vectors (past it the run
    /// stops), then the table of the steps' contact couplings (where it does not fit, each
    /// block works them out itself: the same numbers); infinite: no limit (the Python side
    /// passes what its memory_limit leaves after the results)
    pub setup_memory_limit: f64,
}

/// Vehicle, track (absent: rigid track) and run settings, validated together.
#[derive(Clone, Debug)]
pub struct CoupledSystem {
    pub vehicle: VehicleLayout,
    pub vehicle_matrices: VehicleMatrices,
    /// distance of each wheel behind the leading one, m
    pub wheel_distances: Vec<f64>,
    pub track: Option<TrackModel>,
    pub run: RunParams,
}

impl CoupledSystem {
    pub fn new(
        vehicle: &VehicleLayout,
        track: Option<&TrackLayout>,
        run: &RunParams,
    ) -> Result<Self> {
        let vehicle_matrices = VehicleMatrices::new(vehicle)?;
        let n_wheels = vehicle.n_wheels();
        let mut run = run.clone();
        if run.hertz_stiffness.len() == 1 {
            run.hertz_stiffness = vec![run.hertz_stiffness[0]; n_wheels];
        }
        let track = track.map(TrackModel::new).transpose()?;
        // names are the fields a user sets: the speed comes from `analysis.speed_kmh`, the
        // Hertz stiffness from the contact's `g_coefficient` and the static wheel load
        require_positive("analysis.speed_kmh", run.speed)?;
        require_positive("analysis.dt", run.dt)?;
        if run.hertz_stiffness.len() != n_wheels {
            return Err(CoreError::Internal(format!(
                "{} Hertz stiffnesses for {n_wheels} wheels",
                run.hertz_stiffness.len()
            )));
        }
        for &k in &run.hertz_stiffness {
            require_positive("contact.g_coefficient", k)?;
        }
        if run.n_steps == 0 {
            return Err(CoreError::invalid(
                "analysis.dt",
                "the run is shorter than one time step: use a smaller step or a longer track",
            ));
        }
        if run.output_every == 0 || run.output_every > run.n_steps {
            return Err(CoreError::invalid(
                "analysis.output_every",
                format!("must be in 1..={}, got {}", run.n_steps, run.output_every),
            ));
        }
        if !(run.influence_tolerance >= 0.0 && run.influence_tolerance < 1e-6) {
            return Err(CoreError::invalid(
                "analysis.influence_tolerance",
                format!("must be in [0, 1e-6), got {}", run.influence_tolerance),
            ));
        }
        let lanes = crate::scalar::LANES;
        // a block of samples or frequencies is 1, 2 or 4 lanes (the march has kernels for 1 to
        // 4 lanes a row and marches a block in sub-blocks of its path's width; 8 lanes overflow
        // the registers of the paired sweeps: measured 6x slower a column)
        if ![1, 2, 4].map(|k| k * lanes).contains(&run.block_columns) {
            // not a user setting: the Python side always passes a compiled width
            return Err(CoreError::Internal(format!(
                "block_columns must be {lanes}, {} or {}, got {}",
                2 * lanes,
                4 * lanes,
                run.block_columns
            )));
        }
        if let Start::Ramp { duration } = run.start {
            require_positive("analysis.ramp_time", duration)?;
        }
        let sys = CoupledSystem {
            vehicle: vehicle.clone(),
            vehicle_matrices,
            wheel_distances: vehicle.wheel_distances(),
            track,
            run,
        };
        if let Some(t) = &sys.track {
            let rear0 = sys.wheel_position(0, n_wheels - 1);
            let lead_end = sys.wheel_position(sys.run.n_steps, 0);
            if !(rear0 >= 0.0) {
                return Err(CoreError::invalid(
                    "analysis.start_clearance",
                    format!("the rear wheel starts at x = {rear0} m, before the track (x >= 0)"),
                ));
            }
            if !(lead_end <= t.length()) {
                return Err(CoreError::invalid(
                    "track.n_slabs",
                    format!(
                        "the leading wheel reaches x = {lead_end} m, past the track end at {} m: \
                         shorten the run or lengthen the track",
                        t.length()
                    ),
                ));
            }
        }
        Ok(sys)
    }

    /// Track DOFs (0 on a rigid track).
    pub fn n_track(&self) -> usize {
        self.track.as_ref().map_or(0, |t| t.n_dof())
    }

    /// Time of step `n`, s.
    pub fn time(&self, n: usize) -> f64 {
        n as f64 * self.run.dt
    }

    pub fn n_wheels(&self) -> usize {
        self.wheel_distances.len()
    }

    /// Position (m) of wheel `j` at step `n`.
    #[inline]
    pub fn wheel_position(&self, n: usize, j: usize) -> f64 {
        let x1 = self.run.lead_start + self.run.speed * self.time(n);
        x1 - self.wheel_distances[j]
    }

    /// Wheel positions (m) at step `n`.
    pub fn wheel_positions(&self, n: usize) -> Vec<f64> {
        (0..self.n_wheels())
            .map(|j| self.wheel_position(n, j))
            .collect()
    }

    /// Time lag of each wheel behind wheel 1, s.
    pub fn wheel_lags(&self) -> Vec<f64> {
        self.wheel_distances
            .iter()
            .map(|d| d / self.run.speed)
            .collect()
    }

    /// The largest Hertz stiffness of the wheels, N/m.
    pub fn max_hertz_stiffness(&self) -> f64 {
        self.run.hertz_stiffness.iter().fold(0.0, |m, &k| m.max(k))
    }

    /// Number of stored output times.
    pub fn n_output_times(&self) -> usize {
        self.run.n_steps / self.run.output_every + 1
    }
}
