//! Read-only views of particle fields, handed to output writers and metrics so they do
//! not depend on how the solver stores its state. The SPH solver hands one out of each
//! snapshot of its particles (`hvi_sph_solver::Snapshot::view`); the coupler builds
//! one from a coupled run's frames, the FE material included.

/// The fields of the active particles at one instant (structure of arrays; all slices
/// have the same length).
#[derive(Clone, Copy, Debug)]
pub struct ParticleView<'a> {
    /// Simulation time (s).
    pub time: f64,
    /// Stable particle id (index at creation).
    pub id: &'a [u32],
    /// Part index into the case's `parts`.
    pub part: &'a [u16],
    /// Position (m).
    pub position: &'a [[f64; 3]],
    /// Velocity (m/s).
    pub velocity: &'a [[f64; 3]],
    /// Mass (kg).
    pub mass: &'a [f64],
    /// Density (kg/m³).
    pub density: &'a [f64],
    /// Smoothing length h (m).
    pub smoothing_length: &'a [f64],
    /// Pressure (Pa).
    pub pressure: &'a [f64],
    /// Von Mises equivalent stress (Pa).
    pub von_mises: &'a [f64],
    /// Effective plastic strain (–).
    pub plastic_strain: &'a [f64],
    /// Specific internal energy (J/kg).
    pub internal_energy: &'a [f64],
    /// Temperature (K).
    pub temperature: &'a [f64],
    /// Ductile damage D (–; 1 = failed by damage).
    pub damage: &'a [f64],
    /// Spalled or failed by damage (no tension, no deviatoric stress).
    pub failed: &'a [bool],
}

impl ParticleView<'_> {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.mass.len()
    }

    /// No particles.
    pub fn is_empty(&self) -> bool {
        self.mass.is_empty()
    }
}
