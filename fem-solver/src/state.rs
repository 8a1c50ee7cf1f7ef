//! What the FE solver reports: parts, energies, stage times and gauge points.

use hvi_materials::Material;

/// One FE part as the solver sees it.
#[derive(Clone, Debug)]
pub struct SolverPart {
    /// Part name (`[[fem.parts]]` `name`).
    pub name: String,
    /// Name of the part's material in the library or `[materials]`.
    pub material_name: String,
    /// The part's material.
    pub material: Material,
}

/// Energy and momentum at one instant (J, kg m/s).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnergyState {
    /// Time of the state (s).
    pub time: f64,
    /// Kinetic energy ½ Σ m v^{n−½}·v^{n+½} (J), added mass included.
    pub kinetic: f64,
    /// Internal energy Σ m e of the standing elements (J).
    pub internal: f64,
    /// Hourglass energy: work of the hourglass forces (J).
    pub hourglass: f64,
    /// Eroded account: internal and hourglass energy of the elements when they eroded (J);
    /// elements of hybrid parts that became particles are not in it (see `converted`).
    pub eroded: f64,
    /// Converted account of the hybrid zone (see [`crate::hybrid`]).
    #[serde(default)]
    pub converted: f64,
    /// Work done on the model by external nodal forces and the rigid wall.
    pub external_work: f64,
    /// Linear momentum (kg m/s), global frame.
    pub momentum: [f64; 3],
}

impl EnergyState {
    /// kinetic + internal + hourglass + eroded + converted (J).
    pub fn total(&self) -> f64 {
        self.kinetic + self.internal + self.hourglass + self.eroded + self.converted
    }

    /// total − external work (J): constant in an exact solution.
    pub fn balance(&self) -> f64 {
        self.total() - self.external_work
    }
}

/// Wall time of the phases of one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepTimes {
    /// Nodal update: force gathering, velocity and position update, constraints, wall.
    pub nodes: std::time::Duration,
    /// Element forces: gather, kinematics (B operators, velocity gradient, length),
    /// stress divergence, time step.
    pub forces: std::time::Duration,
    /// Hourglass vectors, generalised stresses and forces.
    pub hourglass: std::time::Duration,
    /// Stress update: deviatoric update (materials), bulk viscosity, EOS, energy.
    pub stress: std::time::Duration,
}

impl StepTimes {
    /// Wall time of the whole step.
    pub fn total(&self) -> std::time::Duration {
        self.nodes + self.forces + self.hourglass + self.stress
    }
}

/// Wall time of the step's two phases and the element-steps they covered, accumulated
/// since the solver was built (a checkpoint does not keep them). Serialised as a coupled
/// run's `fem/timing.json`.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct StageTimes {
    /// Nodal update (s).
    pub node_update: f64,
    /// Element update: forces, hourglass control, stress update, time step (s).
    pub element_update: f64,
    /// Element-steps of the elements standing (not eroded) at the step.
    pub element_steps: u64,
    /// Those of them skipped at rest ([`crate::solver`]'s rest test).
    pub resting_element_steps: u64,
}

/// A gauge resolved to the element and node nearest its point.
#[derive(Clone, Debug)]
pub struct GaugePoint {
    /// Gauge name (`[[fem.gauges]]` `name`).
    pub name: String,
    /// The gauge's point (m).
    pub point: [f64; 3],
    /// Index of the element whose reference centroid is nearest the point.
    pub element: usize,
    /// Index of the node nearest the point.
    pub node: usize,
}
