//! What the march records: each output resolved to the values it reads, and those values at
//! the track DOFs, which the march (in history form, see [`crate::newmark`]) forms only there.

use crate::block::BlockState;
use crate::error::Result;
use crate::newmark::Newmark;
use crate::outputs::{OutputDef, OutputRequest, Quantity, Source};
use crate::scalar::{axpy, rows_mut, Lane, Row, LANES, ZERO_LANE};
use crate::system::CoupledSystem;

/// Where an output term reads its value from in the march (see [`Source`]); track DOFs are
/// resolved once to their slot in the [`TrackObservation`].
#[derive(Clone, Copy, Debug)]
enum OutputTerm {
    Vehicle { quantity: Quantity, dof: usize },
    Track { quantity: Quantity, slot: usize },
    Contact { wheel: usize },
}

/// The outputs of a run, each as `Σ coef · term`, and the track DOFs they read.
pub(crate) struct OutputMap {
    /// each output as `Σ coef · term`, track terms by their slot in `observed`
    outputs: Vec<Vec<(OutputTerm, f64)>>,
    /// the track DOFs the outputs read, sorted
    observed: Vec<usize>,
}

impl OutputMap {
    pub(crate) fn new(sys: &CoupledSystem, requests: &[OutputRequest]) -> Result<Self> {
        let outputs = requests
            .iter()
            .map(|r| OutputDef::new(r, sys))
            .collect::<Result<Vec<_>>>()?;
        let observed = {
            let mut d: Vec<usize> = outputs
                .iter()
                .flat_map(|o| &o.terms)
                .filter_map(|(src, _)| match *src {
                    Source::Track { dof, .. } => Some(dof),
                    _ => None,
                })
                .collect();
            d.sort_unstable();
            d.dedup();
            d
        };
        let outputs = outputs
            .iter()
            .map(|o| {
                o.terms
                    .iter()
                    .map(|&(src, c)| {
                        let term = match src {
                            Source::Vehicle { quantity, dof } => {
                                OutputTerm::Vehicle { quantity, dof }
                            }
                            Source::Track { quantity, dof } => OutputTerm::Track {
                                quantity,
                                // present: `observed` was collected from these terms
                                slot: observed.partition_point(|&d| d < dof),
                            },
                            Source::Contact { wheel } => OutputTerm::Contact { wheel },
                        };
                        (term, c)
                    })
                    .collect()
            })
            .collect();
        Ok(OutputMap { outputs, observed })
    }

    pub(crate) fn len(&self) -> usize {
        self.outputs.len()
    }

    /// An empty observation of the track DOFs the outputs read, for a block of `nl` lanes.
    pub(crate) fn track_observation(&self, nl: usize) -> TrackObservation {
        TrackObservation::new(self.observed.clone(), nl)
    }

    /// The outputs of a block, `out[o * nl + l]`, from the vehicle state, the track observation
    /// and the contact forces.
    #[inline(always)]
    pub(crate) fn evaluate(
        &self,
        st: &BlockState,
        track: &TrackObservation,
        lam: &[Lane],
        out: &mut [Lane],
    ) {
        let nl = st.nl;
        for (o, terms) in self.outputs.iter().enumerate() {
            for l in 0..nl {
                let mut acc = ZERO_LANE;
                for &(term, c) in terms {
                    let x = match term {
                        OutputTerm::Vehicle { quantity, dof } => match quantity {
                            Quantity::Displacement => &st.xv[dof * nl + l],
                            Quantity::Velocity => &st.vv[dof * nl + l],
                            Quantity::Acceleration => &st.av[dof * nl + l],
                        },
                        OutputTerm::Track { quantity, slot } => track.at(quantity, slot, l),
                        OutputTerm::Contact { wheel } => &lam[wheel * nl + l],
                    };
                    axpy(&mut acc, c, x);
                }
                out[o * nl + l] = acc;
            }
        }
    }
}

/// Displacement, velocity and acceleration at the track DOFs the outputs read (the march keeps
/// the track in history form, see [`crate::newmark`]): `values[(q · n_dofs + s) · nl + l]` for
/// quantity `q` and slot `s`.
pub(crate) struct TrackObservation {
    dofs: Vec<usize>,
    nl: usize,
    values: Vec<Lane>,
}

impl TrackObservation {
    pub(crate) fn new(dofs: Vec<usize>, nl: usize) -> Self {
        let values = vec![ZERO_LANE; 3 * dofs.len() * nl];
        TrackObservation { dofs, nl, values }
    }

    pub(crate) fn at(&self, quantity: Quantity, slot: usize, l: usize) -> &Lane {
        &self.values[((quantity as usize) * self.dofs.len() + slot) * self.nl + l]
    }

    /// From a state in `(x, v, a)` form.
    #[inline(always)]
    pub(crate) fn set_from_state(&mut self, x: &[Lane], v: &[Lane], a: &[Lane]) {
        let (nd, nl) = (self.dofs.len(), self.nl);
        for (s, &d) in self.dofs.iter().enumerate() {
            for l in 0..nl {
                for (q, src) in [x, v, a].into_iter().enumerate() {
                    self.values[(q * nd + s) * nl + l] = src[d * nl + l];
                }
            }
        }
    }

    /// Before a history pass: the new displacements `x` (the uncoupled solve with the contact
    /// correction added) and the old `u` (kept in the acceleration slots until [`Self::finish`]).
    #[inline(always)]
    pub(crate) fn capture<const NL: usize>(&mut self, x: &[Row<NL>], u: &[Row<NL>]) {
        let nd = self.dofs.len();
        let slots = rows_mut::<NL>(&mut self.values);
        for (s, &d) in self.dofs.iter().enumerate() {
            slots[s] = x[d];
            slots[2 * nd + s] = u[d];
        }
    }

    /// After the pass: velocity and acceleration from the new `w`.
    #[inline(always)]
    pub(crate) fn finish(&mut self, w: &[Lane], nm: &Newmark) {
        let (nd, nl) = (self.dofs.len(), self.nl);
        for (s, &d) in self.dofs.iter().enumerate() {
            for l in 0..nl {
                let (x, u_old, w_new) = (
                    self.values[s * nl + l],
                    self.values[(2 * nd + s) * nl + l],
                    w[d * nl + l],
                );
                for q in 0..LANES {
                    let (v, a) = nm.rates_of_history(x[q], u_old[q], w_new[q]);
                    self.values[(nd + s) * nl + l][q] = v;
                    self.values[(2 * nd + s) * nl + l][q] = a;
                }
            }
        }
    }
}
