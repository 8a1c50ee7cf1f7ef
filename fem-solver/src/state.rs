//! What the FE solver reports: parts, energies, stage times and gauge points.

use hvi_materials::Material;

/// One FE part as the solver sees it.
#[derive(Clone, Debug)]
pub struct SolverPart {
    pub name: String,
    pub material_name: String,
    pub material: Material,
}

/// Energy and momentum at one instant (J, kg m/s).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct EnergyState {
    /// Time of the state (s).
    pub time: f64,
    pub kinetic: f64,
    pub internal: f64,
    pub hourglass: f64,
    pub eroded: f64,
    /// Converted account of the hybrid zone (see [`crate::hybrid`]).
    #[serde(default)]
    pub converted: f64,
    /// Work done on the model by external nodal forces and the rigid wall.
    pub external_work: f64,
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
    pub name: String,
    pub point: [f64; 3],
    pub element: usize,
    pub node: usize,
}
