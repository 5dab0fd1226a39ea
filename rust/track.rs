//! Meshing and assembly of a track layout ([`crate::layout`]): node positions, DOF numbering
//! along the track, and the banded `M`, `C`, `K`.
//!
//! * **Beams**: two-node Hermite cubic elements (DOFs: deflection `w`, rotation `θ = dw/dx`),
//!   consistent mass, stiffness-proportional damping `C = η K`; each beam of a layer (between
//!   two joints) has nodes at its ends, at the layer's breakpoints and where a discrete spring
//!   attaches, every interval cut into equal elements no longer than the layer's element length.
//! * **Masses**: one vertical DOF each.
//! * **Springs**: spring–dashpots between deflection DOFs; a distributed layer is lumped to the
//!   upper layer's nodes by tributary length.
//!
//! DOFs are numbered node by node along the track (by position, then layer, then beam), so the
//! matrices are banded. Rail-end conditions hold DOFs at zero.

use crate::banded::SymBanded;
use crate::error::{CoreError, Result};
use crate::layout::{TrackLayer, TrackLayout, POSITION_TOLERANCE, RAIL};
use crate::unit_slab::RailEnd;
use num_complex::Complex64 as C64;

/// Subdivides `[a, b]` into pieces of about `target` length (at least one); returns the interior
/// points followed by `b`.
fn subdivide(a: f64, b: f64, target: f64, out: &mut Vec<f64>) {
    let len = b - a;
    if len <= 1e-12 {
        return;
    }
    let n = ((len / target) - 1e-9).ceil().max(1.0) as usize;
    for k in 1..n {
        out.push(a + len * k as f64 / n as f64);
    }
    out.push(b);
}

/// Node positions of the beam `[start, end]` with breakpoints `stops` (ascending, inside it),
/// every interval cut into pieces no longer than `target`.
fn mesh_line(start: f64, stops: &[f64], end: f64, target: f64) -> Vec<f64> {
    let mut xs = vec![start];
    let mut last = start;
    for &s in stops.iter().chain(std::iter::once(&end)) {
        if s - last > 1e-12 {
            subdivide(last, s, target, &mut xs);
            last = s;
        }
    }
    xs
}

/// A linear functional of the track DOFs: `Σ coef · u[dof]`.
pub type Functional = Vec<(usize, f64)>;

/// A point on the rail: the DOFs of the element that contains it and the Hermite weights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RailPoint {
    pub dofs: [usize; 4],
    pub shape: [f64; 4],
}

/// Hermite cubic shape functions of an element of length `le` at local coordinate `xi ∈ [0,1]`:
/// `w(x) = N1 w1 + N2 θ1 + N3 w2 + N4 θ2`.
pub fn hermite(xi: f64, le: f64) -> [f64; 4] {
    let (x2, x3) = (xi * xi, xi * xi * xi);
    [
        1.0 - 3.0 * x2 + 2.0 * x3,
        le * (xi - 2.0 * x2 + x3),
        3.0 * x2 - 2.0 * x3,
        le * (x3 - x2),
    ]
}

/// Consistent mass and stiffness of a Hermite beam element (DOF order w1, θ1, w2, θ2).
fn beam_element(ei: f64, rho_a: f64, le: f64) -> ([[f64; 4]; 4], [[f64; 4]; 4]) {
    let l = le;
    let k = ei / (l * l * l);
    let ke = [
        [12.0 * k, 6.0 * l * k, -12.0 * k, 6.0 * l * k],
        [6.0 * l * k, 4.0 * l * l * k, -6.0 * l * k, 2.0 * l * l * k],
        [-12.0 * k, -6.0 * l * k, 12.0 * k, -6.0 * l * k],
        [6.0 * l * k, 2.0 * l * l * k, -6.0 * l * k, 4.0 * l * l * k],
    ];
    let m = rho_a * l / 420.0;
    let me = [
        [156.0 * m, 22.0 * l * m, 54.0 * m, -13.0 * l * m],
        [
            22.0 * l * m,
            4.0 * l * l * m,
            13.0 * l * m,
            -3.0 * l * l * m,
        ],
        [54.0 * m, 13.0 * l * m, 156.0 * m, -22.0 * l * m],
        [
            -13.0 * l * m,
            -3.0 * l * l * m,
            -22.0 * l * m,
            4.0 * l * l * m,
        ],
    ];
    (me, ke)
}

/// The nodes of one beam of a beam layer, or of all the masses of a mass layer:
/// `(x, global node)`, ascending in x.
#[derive(Clone, Debug, Default)]
struct Line {
    nodes: Vec<(f64, usize)>,
}

impl Line {
    /// The node at `x`, if there is one.
    fn node_at(&self, x: f64) -> Option<usize> {
        let i = self.nodes.partition_point(|n| n.0 < x - POSITION_TOLERANCE);
        self.nodes
            .get(i)
            .filter(|n| (n.0 - x).abs() <= POSITION_TOLERANCE)
            .map(|n| n.1)
    }

    /// Half the lengths of the elements on either side of node `i`, m.
    fn tributary(&self, i: usize) -> f64 {
        let n = &self.nodes;
        let left = if i > 0 { n[i].0 - n[i - 1].0 } else { 0.0 };
        let right = if i + 1 < n.len() {
            n[i + 1].0 - n[i].0
        } else {
            0.0
        };
        0.5 * (left + right)
    }
}

/// One spring–dashpot of the assembled track, between deflection DOFs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spring {
    /// m, position (of the upper node; of the pair's midpoint for a shear spring)
    pub x: f64,
    pub upper: usize,
    /// `None`: to the ground
    pub lower: Option<usize>,
    /// N/m
    pub stiffness: f64,
    /// N·s/m
    pub damping: f64,
    /// the beam of the upper layer the spring hangs from (0 on a mass layer)
    upper_line: usize,
}

/// The assembled track.
#[derive(Clone, Debug)]
pub struct TrackModel {
    pub layout: TrackLayout,
    pub mass: SymBanded<f64>,
    pub damping: SymBanded<f64>,
    pub stiffness: SymBanded<f64>,
    /// per DOF: layer index, position (m), and 0 for deflection / 1 for rotation
    pub dof_layer: Vec<usize>,
    pub dof_x: Vec<f64>,
    pub dof_kind: Vec<u8>,
    /// per DOF: which beam of its layer it belongs to (0 for a single beam and for masses)
    pub dof_line: Vec<usize>,
    /// DOFs held at zero by the rail end conditions
    pub constrained: Vec<bool>,
    /// per global node: its first DOF
    node_dof: Vec<usize>,
    /// per layer: its lines (a beam layer: one per beam; a mass layer: one)
    lines: Vec<Vec<Line>>,
    /// per spring set, in [`TrackLayout::spring_names`] order
    springs: Vec<Vec<Spring>>,
}

/// Positions where a beam layer must have nodes: breakpoints and discrete attachments.
fn required_points(layout: &TrackLayout, layer: usize, breakpoints: &[f64]) -> Vec<f64> {
    let mut xs: Vec<f64> = breakpoints.to_vec();
    for s in &layout.discrete {
        if s.upper == layer || s.lower == Some(layer) {
            xs.extend_from_slice(&s.positions);
        }
    }
    xs.sort_by(f64::total_cmp);
    xs.dedup_by(|a, b| (*a - *b).abs() <= POSITION_TOLERANCE);
    xs
}

/// The beam of `joints` that holds `x`: the one on the right at a joint, the last at the end.
fn beam_of(joints: &[f64], x: f64) -> usize {
    let n_beams = joints.len() - 1;
    joints
        .partition_point(|&j| j <= x + POSITION_TOLERANCE)
        .clamp(1, n_beams)
        - 1
}

impl TrackModel {
    /// Meshes `layout` and assembles `M`, `C`, `K`: nodes, beams, springs, rail ends.
    pub fn new(layout: &TrackLayout) -> Result<Self> {
        layout.validate()?;
        let mut model = Self::mesh(layout);
        let mut trip = Triplets::default();
        model.add_beams(&mut trip);
        model.add_springs(&mut trip)?;
        let mut matrices = trip.assemble(model.n_dof())?;
        model.apply_rail_ends(&mut matrices);
        [model.mass, model.damping, model.stiffness] = matrices;
        Ok(model)
    }

    /// Node positions of every line, numbered by (x, layer, beam) so the matrices are banded.
    fn mesh(layout: &TrackLayout) -> Self {
        let mut entries: Vec<(f64, usize, usize, usize)> = Vec::new(); // x, layer, line, local
        let mut lines: Vec<Vec<Line>> = Vec::with_capacity(layout.layers.len());
        for (i, layer) in layout.layers.iter().enumerate() {
            let positions: Vec<Vec<f64>> = match layer {
                TrackLayer::Beam(b) => {
                    let required = required_points(layout, i, &b.breakpoints);
                    b.joints
                        .windows(2)
                        .map(|w| {
                            let inner: Vec<f64> = required
                                .iter()
                                .copied()
                                .filter(|&x| {
                                    x > w[0] + POSITION_TOLERANCE && x < w[1] - POSITION_TOLERANCE
                                })
                                .collect();
                            mesh_line(w[0], &inner, w[1], b.element_length)
                        })
                        .collect()
                }
                TrackLayer::Masses(m) => vec![m.positions.clone()],
            };
            for (k, xs) in positions.iter().enumerate() {
                entries.extend(xs.iter().enumerate().map(|(local, &x)| (x, i, k, local)));
            }
            lines.push(
                positions
                    .iter()
                    .map(|xs| Line {
                        nodes: vec![(0.0, 0); xs.len()],
                    })
                    .collect(),
            );
        }
        entries.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
        let n_dof_guess = 2 * entries.len();
        let mut model = TrackModel {
            layout: layout.clone(),
            mass: SymBanded::zeros(0, 0),
            damping: SymBanded::zeros(0, 0),
            stiffness: SymBanded::zeros(0, 0),
            dof_layer: Vec::with_capacity(n_dof_guess),
            dof_x: Vec::with_capacity(n_dof_guess),
            dof_kind: Vec::with_capacity(n_dof_guess),
            dof_line: Vec::with_capacity(n_dof_guess),
            constrained: Vec::new(),
            node_dof: Vec::with_capacity(entries.len()),
            lines,
            springs: Vec::new(),
        };
        for (g, &(x, layer, line, local)) in entries.iter().enumerate() {
            model.lines[layer][line].nodes[local] = (x, g);
            model.node_dof.push(model.dof_x.len());
            let n_kinds = match layout.layers[layer] {
                TrackLayer::Beam(_) => 2,
                TrackLayer::Masses(_) => 1,
            };
            for kind in 0..n_kinds {
                model.dof_layer.push(layer);
                model.dof_x.push(x);
                model.dof_kind.push(kind);
                model.dof_line.push(line);
            }
        }
        model
    }

    /// Hermite beam elements along every beam of every beam layer, and the lumped masses.
    fn add_beams(&self, trip: &mut Triplets) {
        for (layer, lines) in self.layout.layers.iter().zip(&self.lines) {
            match layer {
                TrackLayer::Beam(b) => {
                    for line in lines {
                        for w in line.nodes.windows(2) {
                            let ((x1, n1), (x2, n2)) = (w[0], w[1]);
                            let (me, ke) =
                                beam_element(b.bending_stiffness, b.mass_per_length, x2 - x1);
                            let (d1, d2) = (self.node_dof[n1], self.node_dof[n2]);
                            trip.element([d1, d1 + 1, d2, d2 + 1], &me, &ke, b.stiffness_damping);
                        }
                    }
                }
                TrackLayer::Masses(m) => {
                    for &(_, node) in &lines[0].nodes {
                        let d = self.node_dof[node];
                        trip.0.push((d, d, m.mass, 0.0, 0.0));
                    }
                }
            }
        }
    }

    /// The global node of layer `layer` at `x` on beam `beam` (`None`: the beam holding `x`).
    fn node_at(&self, layer: usize, x: f64, beam: Option<usize>, set: &str) -> Result<usize> {
        let lines = &self.lines[layer];
        let line = match &self.layout.layers[layer] {
            TrackLayer::Beam(b) => beam.unwrap_or_else(|| beam_of(&b.joints, x)),
            TrackLayer::Masses(_) => 0,
        };
        lines[line].node_at(x).ok_or_else(|| {
            CoreError::invalid(
                &format!("track.{set}.positions"),
                format!(
                    "layer {:?} has no node at x = {x} m (a spring on a mass layer must sit at \
                     a mass; a distributed layer joins nodes at the same positions: give both \
                     beam layers the same joints and breakpoints)",
                    self.layout.layers[layer].name()
                ),
            )
        })
    }

    /// The beam of `layer` a spring at position index `p` of `positions` hangs from: on a
    /// joint, the beam on the left when the next position repeats it, else the one on the right.
    fn beam_for(&self, layer: usize, positions: &[f64], p: usize) -> Option<usize> {
        let TrackLayer::Beam(b) = &self.layout.layers[layer] else {
            return None;
        };
        let x = positions[p];
        let right = beam_of(&b.joints, x);
        let on_joint = right > 0 && (b.joints[right] - x).abs() <= POSITION_TOLERANCE;
        let repeated = positions
            .get(p + 1)
            .is_some_and(|&y| (y - x).abs() <= POSITION_TOLERANCE);
        Some(
            if on_joint && repeated && (p == 0 || (positions[p - 1] - x).abs() > POSITION_TOLERANCE)
            {
                right - 1
            } else {
                right
            },
        )
    }

    /// Discrete, distributed and shear springs, in that order (each set in layout order).
    fn add_springs(&mut self, trip: &mut Triplets) -> Result<()> {
        let layout = self.layout.clone();
        let mut springs = Vec::new();
        for s in &layout.discrete {
            let mut set = Vec::with_capacity(s.positions.len());
            for (p, &x) in s.positions.iter().enumerate() {
                let upper_beam = self.beam_for(s.upper, &s.positions, p);
                let a = self.node_at(s.upper, x, upper_beam, &s.name)?;
                let b = match s.lower {
                    Some(l) => {
                        Some(self.node_at(l, x, self.beam_for(l, &s.positions, p), &s.name)?)
                    }
                    None => None,
                };
                set.push(self.spring(
                    trip,
                    x,
                    a,
                    b,
                    s.stiffness,
                    s.damping,
                    upper_beam.unwrap_or(0),
                ));
            }
            springs.push(set);
        }
        for s in &layout.distributed {
            let mut set = Vec::new();
            let TrackLayer::Beam(upper) = &layout.layers[s.upper] else {
                unreachable!("validated: a distributed layer hangs from a beam layer");
            };
            for (k, line) in self.lines[s.upper].clone().iter().enumerate() {
                let mid = 0.5 * (upper.joints[k] + upper.joints[k + 1]);
                for (i, &(x, a)) in line.nodes.iter().enumerate() {
                    let trib = line.tributary(i);
                    let b = match s.lower {
                        Some(l) => {
                            let TrackLayer::Beam(lower) = &layout.layers[l] else {
                                unreachable!("validated: a distributed layer joins beam layers");
                            };
                            // the lower beam under this upper beam, if one spans it
                            let under = beam_of(&lower.joints, mid);
                            let beam = (x >= lower.joints[under] - POSITION_TOLERANCE
                                && x <= lower.joints[under + 1] + POSITION_TOLERANCE)
                                .then_some(under);
                            Some(self.node_at(l, x, beam, &s.name)?)
                        }
                        None => None,
                    };
                    let c = s.damping * trib + s.damping_per_node;
                    set.push(self.spring(trip, x, a, b, s.stiffness * trib, c, k));
                }
            }
            springs.push(set);
        }
        for s in &layout.shear {
            let nodes = self.lines[s.layer][0].nodes.clone();
            let set = nodes
                .windows(2)
                .map(|w| {
                    let x = 0.5 * (w[0].0 + w[1].0);
                    self.spring(trip, x, w[0].1, Some(w[1].1), s.stiffness, s.damping, 0)
                })
                .collect();
            springs.push(set);
        }
        self.springs = springs;
        Ok(())
    }

    /// Adds a spring–dashpot between the deflections of nodes `a` and `b` (`None`: ground).
    #[allow(clippy::too_many_arguments)]
    fn spring(
        &self,
        trip: &mut Triplets,
        x: f64,
        a: usize,
        b: Option<usize>,
        k: f64,
        c: f64,
        upper_line: usize,
    ) -> Spring {
        let (da, db) = (self.node_dof[a], b.map(|b| self.node_dof[b]));
        trip.spring(da, db, k, c);
        Spring {
            x,
            upper: da,
            lower: db,
            stiffness: k,
            damping: c,
            upper_line,
        }
    }

    /// Holds the rail end DOFs of the layout's `rail_end` at zero.
    fn apply_rail_ends(&mut self, [mass, damping, stiffness]: &mut [SymBanded<f64>; 3]) {
        let mut constrained = vec![false; mass.n()];
        let rail = &self.lines[RAIL][0].nodes;
        let ends = [rail[0].1, rail[rail.len() - 1].1];
        let held: &[usize] = match self.layout.rail_end {
            RailEnd::Free => &[],
            RailEnd::Pinned => &[0],
            RailEnd::Clamped => &[0, 1],
        };
        for node in ends {
            for &kind in held {
                let d = self.node_dof[node] + kind;
                constrained[d] = true;
                // K = 1, M = C = 0 and no load: the DOF stays exactly at zero (the mass factor
                // used by the rest start puts 1 on this diagonal)
                mass.isolate(d, 0.0);
                stiffness.isolate(d, 1.0);
                damping.isolate(d, 0.0);
            }
        }
        self.constrained = constrained;
    }

    pub fn n_dof(&self) -> usize {
        self.dof_x.len()
    }

    /// Track length, m.
    pub fn length(&self) -> f64 {
        self.layout.length()
    }

    /// Positions of the rail nodes, m.
    pub fn rail_nodes(&self) -> Vec<f64> {
        self.lines[RAIL][0].nodes.iter().map(|n| n.0).collect()
    }

    /// Element of beam `line` of a beam layer containing `x`, and its Hermite weights (masked
    /// at constrained DOFs).
    fn point_on(&self, line: &Line, x: f64) -> RailPoint {
        let nodes = &line.nodes;
        let e = nodes
            .partition_point(|n| n.0 <= x)
            .clamp(1, nodes.len() - 1)
            - 1;
        self.point_in(line, e, x)
    }

    /// The point at `x` of element `e` of `line` (the element whose nodes hold `x`, or the end
    /// element beyond the line's ends).
    fn point_in(&self, line: &Line, e: usize, x: f64) -> RailPoint {
        let nodes = &line.nodes;
        let ((x1, n1), (x2, n2)) = (nodes[e], nodes[e + 1]);
        let le = x2 - x1;
        let mut shape = hermite(((x - x1) / le).clamp(0.0, 1.0), le);
        let (d1, d2) = (self.node_dof[n1], self.node_dof[n2]);
        let dofs = [d1, d1 + 1, d2, d2 + 1];
        for (s, &d) in shape.iter_mut().zip(&dofs) {
            if self.constrained[d] {
                *s = 0.0;
            }
        }
        RailPoint { dofs, shape }
    }

    /// The rail point under a wheel at `x` (m); `x` must lie on the track.
    pub fn rail_point(&self, x: f64) -> RailPoint {
        self.point_on(&self.lines[RAIL][0], x)
    }

    /// [`Self::rail_point`], its element found by stepping from `element` (the wheel's element
    /// of the previous step, updated): a wheel moves less than an element a step, so this is a
    /// step or none where a search over the rail's nodes took a dozen unpredictable branches.
    pub fn rail_point_near(&self, x: f64, element: &mut usize) -> RailPoint {
        let line = &self.lines[RAIL][0];
        let (nodes, last) = (&line.nodes, line.nodes.len() - 2);
        // the last node at or before x, within the elements: as the search in `point_on`
        // (a NaN position gets the first element, as from the search)
        let mut e = if x.is_nan() { 0 } else { (*element).min(last) };
        while e > 0 && nodes[e].0 > x {
            e -= 1;
        }
        while e < last && nodes[e + 1].0 <= x {
            e += 1;
        }
        *element = e;
        self.point_in(line, e, x)
    }

    /// The beam (or, on a mass layer, the line of masses) of `layer` that holds `x`.
    fn line_of(&self, layer: usize, x: f64) -> usize {
        match &self.layout.layers[layer] {
            TrackLayer::Beam(b) => beam_of(&b.joints, x),
            TrackLayer::Masses(_) => 0,
        }
    }

    /// Deflection of layer `layer` at `x` as a functional of the DOFs: the beam's deflection
    /// there (on a joint, the beam on the right), or the nearest mass's.
    ///
    /// # Errors
    /// When `x` is outside the track (`name`: the parameter that set it).
    pub fn deflection_at(&self, layer: usize, x: f64, name: &str) -> Result<Functional> {
        if !(x >= 0.0 && x <= self.length()) {
            return Err(CoreError::invalid(
                name,
                format!("must be inside the track [0, {}] m, got {x}", self.length()),
            ));
        }
        let line = &self.lines[layer][self.line_of(layer, x)];
        Ok(match &self.layout.layers[layer] {
            TrackLayer::Beam(_) => {
                let pt = self.point_on(line, x);
                pt.dofs
                    .iter()
                    .zip(pt.shape)
                    .filter(|(_, s)| *s != 0.0)
                    .map(|(&d, s)| (d, s))
                    .collect()
            }
            TrackLayer::Masses(_) => {
                let &(_, node) = line
                    .nodes
                    .iter()
                    .min_by(|a, b| (a.0 - x).abs().total_cmp(&(b.0 - x).abs()))
                    .expect("validated: a mass layer has masses");
                vec![(self.node_dof[node], 1.0)]
            }
        })
    }

    /// The spring of set `set` ([`TrackLayout::spring_names`] order) nearest to `x` among
    /// those hanging from the beam of the upper layer that holds `x` (ties, such as the paper's
    /// mid-bay 61.875 m between two pads, go to the spring on the left).
    pub fn nearest_spring(&self, set: usize, x: f64) -> Option<&Spring> {
        let first = self.springs[set].first()?;
        let layer = self.dof_layer[first.upper];
        let line = self.line_of(layer, x);
        self.springs[set]
            .iter()
            .filter(|s| s.upper_line == line)
            .min_by(|a, b| (a.x - x).abs().total_cmp(&(b.x - x).abs()))
    }

    /// The dynamic stiffness `K + s C + s² M` (`s = iω` for harmonic motion `e^{iωt}`).
    // inlined into each instruction-set version of the steady start (`harmonic::unit_state`)
    #[inline(always)]
    pub fn dynamic_stiffness(&self, s: C64) -> Result<SymBanded<C64>> {
        let s2 = s * s;
        SymBanded::combine3(&self.stiffness, &self.damping, &self.mass, |k, c, m| {
            C64::new(k, 0.0) + s * c + s2 * m
        })
    }

    /// The springs of set `set`.
    pub fn springs(&self, set: usize) -> &[Spring] {
        &self.springs[set]
    }
}

/// Entries `(i, j, m, c, k)` of `M`, `C`, `K`, collected element by element, then banded.
#[derive(Default)]
struct Triplets(Vec<(usize, usize, f64, f64, f64)>);

impl Triplets {
    /// A beam element on `dofs`, damping `eta · K`.
    fn element(&mut self, dofs: [usize; 4], me: &[[f64; 4]; 4], ke: &[[f64; 4]; 4], eta: f64) {
        for a in 0..4 {
            for b in 0..4 {
                self.0
                    .push((dofs[a], dofs[b], me[a][b], eta * ke[a][b], ke[a][b]));
            }
        }
    }

    /// A spring–damper between DOFs `a` and `b` (`None`: ground).
    fn spring(&mut self, a: usize, b: Option<usize>, k: f64, c: f64) {
        self.0.push((a, a, 0.0, c, k));
        if let Some(b) = b {
            self.0.push((b, b, 0.0, c, k));
            self.0.push((a, b, 0.0, -c, -k));
            self.0.push((b, a, 0.0, -c, -k));
        }
    }

    /// Banded `(M, C, K)` of order `n`, the bandwidth that of the widest entry.
    fn assemble(&self, n: usize) -> Result<[SymBanded<f64>; 3]> {
        let kd = self.0.iter().map(|t| t.0.abs_diff(t.1)).max().unwrap_or(0);
        let [mut mass, mut damping, mut stiffness] = [0; 3].map(|_| SymBanded::zeros(n, kd));
        for &(i, j, m, c, k) in &self.0 {
            if i >= j {
                // each symmetric pair appears twice in the triplets: keep the lower one
                mass.add(i, j, m)?;
                damping.add(i, j, c)?;
                stiffness.add(i, j, k)?;
            }
        }
        Ok([mass, damping, stiffness])
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    use crate::paper::track as paper_params;

    fn paper() -> TrackLayout {
        paper_params().layout().unwrap()
    }

    #[test]
    fn paper_mesh_size_and_band() {
        let t = TrackModel::new(&paper()).unwrap();
        assert_eq!(t.springs(0).len(), 160);
        // rail nodes every 0.3125 m: 321; slab and roadbed: 10 nodes per slab each
        assert_eq!(t.n_dof(), 2 * (321 + 2 * 200));
        assert!(t.stiffness.kd() <= 12, "kd = {}", t.stiffness.kd());
    }

    #[test]
    fn layer_masses_equal_the_paper_values() {
        let p = paper_params();
        let t = TrackModel::new(&paper()).unwrap();
        for (layer, expected) in [
            (0usize, p.rail.mass_per_length * 100.0),
            (1, 2500.0 * 1.2 * 0.19 * 100.0),
            (2, 2500.0 * 1.4 * 0.3 * 100.0),
        ] {
            let mut total = 0.0;
            for (i, j, m) in t.mass.lower_entries() {
                let wi = t.dof_layer[i] == layer && t.dof_kind[i] == 0;
                let wj = t.dof_layer[j] == layer && t.dof_kind[j] == 0;
                if wi && wj {
                    total += if i == j { m } else { 2.0 * m };
                }
            }
            assert!(
                (total / expected - 1.0).abs() < 1e-12,
                "layer {layer}: {total} vs {expected}"
            );
        }
    }

    /// The element found by stepping from the last one is the searched one, for a wheel's
    /// steps, jumps either way and positions on nodes and beyond the rail's ends.
    #[test]
    fn the_rail_point_near_the_last_one_is_the_searched_one() {
        let t = TrackModel::new(&paper()).unwrap();
        let mut element = 0;
        let mut xs: Vec<f64> = (0..2000).map(|k| k as f64 * 0.0139).collect();
        xs.extend([
            99.9, 100.0, 3.125, 0.0, 50.0, 0.3125, 105.0, -1.0, 62.5, 61.875, 30.0,
        ]);
        xs.push(f64::NAN);
        for x in xs {
            let (near, searched) = (t.rail_point_near(x, &mut element), t.rail_point(x));
            assert_eq!(near.dofs, searched.dofs, "x = {x}");
            assert!(
                near.shape
                    .iter()
                    .zip(&searched.shape)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "x = {x}"
            );
        }
    }

    #[test]
    fn hermite_reproduces_cubics() {
        let le = 0.7;
        let f = |x: f64| 1.0 + 2.0 * x - 0.5 * x * x + 0.3 * x * x * x;
        let df = |x: f64| 2.0 - x + 0.9 * x * x;
        for k in 0..=10 {
            let xi = k as f64 / 10.0;
            let n = hermite(xi, le);
            let w = n[0] * f(0.0) + n[1] * df(0.0) + n[2] * f(le) + n[3] * df(le);
            assert!((w - f(xi * le)).abs() < 1e-12);
        }
    }

    /// A rail (0..6 m, 0.5 m elements) on two lumped masses per metre: sleepers on ballast.
    fn sleepers() -> TrackLayout {
        use crate::layout::{BeamLayer, DiscreteSprings, MassLayer, ShearSprings};
        let seats: Vec<f64> = (0..10).map(|k| 0.3 + 0.6 * k as f64).collect();
        TrackLayout {
            layers: vec![
                TrackLayer::Beam(BeamLayer {
                    name: "rail".into(),
                    bending_stiffness: 6.6e6,
                    mass_per_length: 60.0,
                    stiffness_damping: 0.0,
                    joints: vec![0.0, 6.0],
                    breakpoints: vec![],
                    element_length: 0.5,
                }),
                TrackLayer::Masses(MassLayer {
                    name: "sleeper".into(),
                    mass: 125.0,
                    positions: seats.clone(),
                }),
                TrackLayer::Masses(MassLayer {
                    name: "ballast".into(),
                    mass: 530.0,
                    positions: seats.clone(),
                }),
            ],
            discrete: vec![
                DiscreteSprings {
                    name: "pad".into(),
                    upper: 0,
                    lower: Some(1),
                    positions: seats.clone(),
                    stiffness: 6.5e7,
                    damping: 7.5e4,
                },
                DiscreteSprings {
                    name: "ballast".into(),
                    upper: 1,
                    lower: Some(2),
                    positions: seats.clone(),
                    stiffness: 1.4e8,
                    damping: 5.9e4,
                },
            ],
            distributed: vec![],
            shear: vec![ShearSprings {
                name: "shear".into(),
                layer: 2,
                stiffness: 7.8e7,
                damping: 8.0e4,
            }],
            rail_end: RailEnd::Free,
        }
    }

    #[test]
    fn masses_and_springs_of_a_ballasted_layout() {
        let t = TrackModel::new(&sleepers()).unwrap();
        // rail nodes at the seats and every ≤ 0.5 m between: 0, 0.3, 0.6, ... (21 nodes)
        assert_eq!(t.rail_nodes().len(), 21);
        assert_eq!(t.n_dof(), 2 * 21 + 10 + 10);
        let total: f64 = t
            .mass
            .lower_entries()
            .filter(|&(i, j, _)| t.dof_kind[i] == 0 && t.dof_kind[j] == 0)
            .map(|(i, j, m)| if i == j { m } else { 2.0 * m })
            .sum();
        let expected = 60.0 * 6.0 + 10.0 * (125.0 + 530.0);
        assert!(
            (total / expected - 1.0).abs() < 1e-12,
            "{total} vs {expected}"
        );
        // nine shear springs between ten ballast masses, mid-way between them
        let shear = t.springs(2);
        assert_eq!(shear.len(), 9);
        assert!((shear[0].x - 0.6).abs() < 1e-12);
        // the shear springs add K on the ballast DOFs only: the stiffness of a uniform
        // ballast translation is the pads' and ballast springs' (none to ground here: zero)
        let mut u = vec![0.0; t.n_dof()];
        for (d, l) in t.dof_layer.iter().enumerate() {
            if *l == 2 {
                u[d] = 1.0;
            }
        }
        let mut f = vec![0.0; t.n_dof()];
        t.stiffness.matvec(&u, &mut f);
        let on_ballast: f64 = (0..t.n_dof())
            .filter(|&d| t.dof_layer[d] == 2)
            .map(|d| f[d])
            .sum();
        assert!(
            (on_ballast / (10.0 * 1.4e8) - 1.0).abs() < 1e-12,
            "{on_ballast}"
        );
    }

    #[test]
    fn pads_on_a_joint_attach_once_to_each_slab() {
        // pads at the slab ends (first_offset 0, spacing dividing the slab): at each joint one
        // pad hangs from the slab on the left and one from the slab on the right
        let mut p = paper_params();
        p.rail_pad.first_offset = 0.0;
        p.n_slabs = 3;
        let t = TrackModel::new(&p.layout().unwrap()).unwrap();
        let at_joint: Vec<&Spring> = t
            .springs(0)
            .iter()
            .filter(|s| (s.x - 5.0).abs() < 1e-9)
            .collect();
        assert_eq!(at_joint.len(), 2);
        let lines: Vec<usize> = at_joint
            .iter()
            .map(|s| t.dof_line[s.lower.unwrap()])
            .collect();
        assert_eq!(lines, vec![0, 1]);
    }

    #[test]
    fn inconsistent_layouts_are_refused_by_name() {
        let mut l = sleepers();
        l.discrete[1].positions[3] += 0.1; // no mass there
        let e = TrackModel::new(&l).unwrap_err().to_string();
        assert!(
            e.starts_with("track.ballast.positions") && e.contains("no node"),
            "{e}"
        );

        let mut l = sleepers();
        l.shear[0].layer = 0; // the rail is a beam
        let e = TrackModel::new(&l).unwrap_err().to_string();
        assert!(e.starts_with("track.shear.layer"), "{e}");

        let mut l = sleepers();
        l.discrete[0].lower = Some(7);
        let e = TrackModel::new(&l).unwrap_err().to_string();
        assert!(e.starts_with("track.pad.lower"), "{e}");

        let mut l = sleepers();
        if let TrackLayer::Masses(m) = &mut l.layers[2] {
            m.name = "sleeper".into();
        }
        let e = TrackModel::new(&l).unwrap_err().to_string();
        assert!(e.contains("twice"), "{e}");

        let mut l = sleepers();
        l.layers.swap(0, 1);
        assert!(TrackModel::new(&l).is_err());
    }
}
