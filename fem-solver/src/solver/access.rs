//! Read access to the model's state, for outputs, metrics and the coupling participant.
use hvi_materials::StressPoint;
use hvi_materials::tensor::{cauchy, von_mises};

use super::{FemSolver, GaugePoint, SolverPart};
use crate::hybrid::ElementParticle;
use crate::mesh::Mesh;
use crate::state::{EnergyState, StageTimes};

impl FemSolver {
    /// Largest stable time step for the next [`step`](Self::step): cfl · min over the
    /// active elements of L_e / (Q + √(Q² + c²)) (s); infinite when every element eroded.
    pub fn stable_dt(&self) -> f64 {
        self.stable_dt
    }

    /// Current time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Worker threads of the element and node loops.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// The mesh as built (reference positions, connectivity, sets).
    pub fn mesh(&self) -> &Mesh {
        &self.mesh
    }

    /// The FE parts, in `[[fem.parts]]` order: the index is the value of
    /// [`element_parts`](Self::element_parts).
    pub fn parts(&self) -> &[SolverPart] {
        &self.parts
    }

    /// Reader warnings (skipped keywords, element types).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Node positions x^n (m).
    pub fn positions(&self) -> &[[f64; 3]] {
        &self.x
    }

    /// Node velocities v^{n−½} (m/s): the velocities of the last step.
    pub fn velocities(&self) -> &[[f64; 3]] {
        &self.v
    }

    /// Node velocities v^{n−½} (m/s), writable: to prescribe motion (a mock partner, a
    /// test) before the next [`step`](Self::step). Constrained components are zeroed
    /// again by the step.
    pub fn velocities_mut(&mut self) -> &mut [[f64; 3]] {
        &mut self.v
    }

    /// Lumped nodal masses (kg), without the added mass.
    pub fn nodal_masses(&self) -> &[f64] {
        &self.mass
    }

    /// Slave mass carried by each node (kg).
    pub fn added_masses(&self) -> &[f64] {
        &self.added_mass
    }

    /// External nodal forces (N) for the next step; they stay until changed.
    pub fn external_forces_mut(&mut self) -> &mut [[f64; 3]] {
        &mut self.f_ext
    }

    /// Mass added to the nodes (kg), e.g. tied SPH slaves; it takes part in the
    /// acceleration and the kinetic energy.
    pub fn added_mass_mut(&mut self) -> &mut [f64] {
        &mut self.added_mass
    }

    /// A named face-segment set (quads with outward normal, node indices).
    pub fn segment_set(&self, name: &str) -> Option<&[[u32; 4]]> {
        self.mesh.segment_sets.get(name).map(Vec::as_slice)
    }

    /// A named node set (node indices).
    pub fn node_set(&self, name: &str) -> Option<&[u32]> {
        self.mesh.node_sets.get(name).map(Vec::as_slice)
    }

    /// The gauges, resolved to elements and nodes.
    pub fn gauges(&self) -> &[GaugePoint] {
        &self.gauges
    }

    /// Wall time of the steps' phases and their element-steps, since the solver was
    /// built.
    pub fn stage_times(&self) -> &StageTimes {
        &self.times
    }

    /// Energy and momentum at the start of the last step (t^n of that step), or `None`
    /// before the first step.
    pub fn energy_state(&self) -> Option<EnergyState> {
        self.last_state
    }

    /// Elements eroded so far (converted ones included).
    pub fn eroded_count(&self) -> usize {
        self.eroded_count
    }

    /// Elements of hybrid parts that turned into particles so far.
    pub fn converted_count(&self) -> usize {
        self.converted_count
    }

    /// The particles of the elements converted since the last call (by the last step).
    pub fn take_emitted(&mut self) -> Vec<ElementParticle> {
        std::mem::take(&mut self.emitted)
    }

    /// Number of elements, eroded ones included.
    pub fn element_count(&self) -> usize {
        self.el.conn.len()
    }

    /// Connectivity of each element: its 8 node indices in the order of [`crate::hex8::NATURAL`].
    pub fn element_nodes(&self) -> &[[u32; 8]] {
        &self.el.conn
    }

    /// Part index of each element.
    pub fn element_parts(&self) -> &[u32] {
        &self.el.part
    }

    /// EOS pressure of each element (Pa), compression positive.
    pub fn element_pressure(&self) -> &[f64] {
        &self.el.pressure
    }

    /// Whether each element has eroded (converted ones included).
    pub fn element_eroded(&self) -> &[bool] {
        &self.el.eroded
    }

    /// Material state (deviatoric stress, plastic strain, temperature, spall flag).
    pub fn element_points(&self) -> &[StressPoint] {
        &self.el.point
    }

    /// Cauchy stress σ = S − (P + q) I of element `e` (Pa), Voigt order.
    pub fn element_stress(&self, e: usize) -> [f64; 6] {
        cauchy(
            &self.el.point[e].deviatoric,
            self.el.pressure[e] + self.el.viscosity[e],
        )
    }

    /// Von Mises stress of element `e` (Pa).
    pub fn element_von_mises(&self, e: usize) -> f64 {
        von_mises(&self.el.point[e].deviatoric)
    }

    /// Element volume (m³) at the last update.
    pub fn element_volume(&self, e: usize) -> f64 {
        self.el.volume[e]
    }

    /// Element mass (kg).
    pub fn element_mass(&self, e: usize) -> f64 {
        self.el.mass[e]
    }

    /// Element count, mass and bounding box of each of the model's first `parts` parts,
    /// from the current node positions: what `coupler check` prints, so that a deck
    /// in millimetres read as metres shows at once (a box 1000× too large, a mass 10⁹×).
    pub fn part_extents(&self, parts: usize) -> Vec<PartExtent> {
        let mut extents = vec![PartExtent::default(); parts];
        for (e, nodes) in self.el.conn.iter().enumerate() {
            let Some(extent) = extents.get_mut(self.el.part[e] as usize) else {
                continue;
            };
            extent.elements += 1;
            extent.mass += self.el.mass[e];
            for &n in nodes {
                let x = self.x[n as usize];
                for k in 0..3 {
                    extent.min[k] = extent.min[k].min(x[k]);
                    extent.max[k] = extent.max[k].max(x[k]);
                }
            }
        }
        extents
    }

    /// Centroid of element `e` in the reference (initial) configuration (m).
    pub fn element_reference_centroid(&self, e: usize) -> [f64; 3] {
        let mut c = [0.0; 3];
        for &n in &self.el.conn[e] {
            for i in 0..3 {
                c[i] += self.mesh.positions[n as usize][i] / 8.0;
            }
        }
        c
    }

    /// Whether the elements of part `part` turn into particles when they erode.
    pub fn part_is_hybrid(&self, part: usize) -> bool {
        self.hybrid.get(part).is_some_and(Option::is_some)
    }

    /// Index of the part called `name`.
    pub fn part_index(&self, name: &str) -> Option<usize> {
        self.parts.iter().position(|p| p.name == name)
    }
}

/// What one FE part holds: see [`FemSolver::part_extents`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PartExtent {
    /// Number of elements.
    pub elements: usize,
    /// Total element mass (kg).
    pub mass: f64,
    /// Smallest node coordinates (m).
    pub min: [f64; 3],
    /// Largest node coordinates (m).
    pub max: [f64; 3],
}

impl Default for PartExtent {
    fn default() -> Self {
        Self {
            elements: 0,
            mass: 0.0,
            min: [f64::INFINITY; 3],
            max: [f64::NEG_INFINITY; 3],
        }
    }
}

impl PartExtent {
    /// The box as `[x0, y0, z0] .. [x1, y1, z1]` in millimetres (`empty` without
    /// elements).
    pub fn box_mm(&self) -> String {
        if self.elements == 0 {
            return "empty".to_owned();
        }
        let mm = |v: [f64; 3]| format!("[{:.4}, {:.4}, {:.4}]", v[0] * 1e3, v[1] * 1e3, v[2] * 1e3);
        format!("{} .. {}", mm(self.min), mm(self.max))
    }
}
