//! What the solver reports about its state: balances, removed material, stage times,
//! step results and owned snapshots of the particle fields.

use hvi_analysis::{MetricsReport, ParticleView};

/// Mass, momentum and energy carried away by deactivated particles.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Removed {
    /// Particles deactivated (left the deactivation box).
    pub count: usize,
    /// Their mass (kg).
    pub mass: f64,
    /// Their momentum Σ m v at deactivation (kg m/s).
    pub momentum: [f64; 3],
    /// Their kinetic energy Σ ½ m |v|² at deactivation (J).
    pub kinetic: f64,
    /// Their internal energy Σ m e at deactivation (J).
    pub internal: f64,
}

/// Global balances at one instant (J, kg m/s, kg). Prescribed particles (coupled
/// slaves, see [`crate::Solver::prescribe`]) count in `internal` and `active` only:
/// their mass, momentum and kinetic energy are the structure's that carries them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energies {
    /// Simulation time of the balances (s).
    pub time: f64,
    /// Kinetic energy of the free active particles: ½ m |v̄ⁿ|² with v̄ⁿ the mean of the
    /// step's two half-step velocities, or ½ m |v^{n+½}|² under the compatible energy
    /// equation (`hvi_case::EnergyEquation`), whose internal energy is booked at n + ½.
    pub kinetic: f64,
    /// Internal energy of all active particles (at n, or n + ½ as `kinetic`).
    pub internal: f64,
    /// Kinetic plus internal energy of deactivated material.
    pub removed: f64,
    /// Momentum of the free active plus removed material.
    pub momentum: [f64; 3],
    /// Mass of the free active plus removed material.
    pub mass: f64,
    /// Active particles, prescribed ones included.
    pub active: usize,
}

impl Energies {
    /// Total energy: kinetic + internal + removed (J).
    pub fn total(&self) -> f64 {
        self.kinetic + self.internal + self.removed
    }
}

/// Wall time spent in each stage of the step, accumulated since the solver was built (s).
/// Serialised as a coupled run's `sph/timing.json`.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct StageTimes {
    /// Packing, symmetry ghosts, counting sort into cells, neighbour list, reordering.
    pub neighbour_search: f64,
    /// The pair passes: deformation rates, forces, and the work pass of the compatible
    /// energy equation.
    pub forces: f64,
    /// Density, energy, smoothing length, the deviatoric stress update, EOS and spall.
    pub stress_update: f64,
    /// Kick, drift, boundaries, deactivation, balances, time step.
    pub integration: f64,
    /// Particle-steps of those steps: the particles each neighbour search took in,
    /// quiet ones included (for throughput in particle-steps per second).
    pub particle_steps: u64,
}

impl StageTimes {
    /// Wall time of all four stages (s).
    pub fn total(&self) -> f64 {
        self.neighbour_search + self.forces + self.stress_update + self.integration
    }

    /// Adds to `report`'s diagnostics where the step's wall time went: the seconds of
    /// each stage (`time_<stage>_s`), their shares of the stages' total
    /// (`time_share_<stage>`), and the particle-steps they covered (`particle_steps`).
    pub fn add_to(&self, report: &mut MetricsReport) {
        let total = self.total().max(f64::MIN_POSITIVE);
        for (stage, s) in [
            ("neighbour_search", self.neighbour_search),
            ("forces", self.forces),
            ("stress_update", self.stress_update),
            ("integration", self.integration),
        ] {
            report.add_diagnostic(format!("time_{stage}_s"), s);
            report.add_diagnostic(format!("time_share_{stage}"), s / total);
        }
        report.add_diagnostic("particle_steps", self.particle_steps as f64);
    }
}

/// What one step did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepInfo {
    /// The step's time step dt = t^{n+1} − tⁿ (s).
    pub dt: f64,
    /// Balances at the start of the step (time n, velocities at n).
    pub energies: Energies,
    /// Largest neighbour count of any particle.
    pub max_neighbours: u32,
}

/// Owned copy of the active particles' fields, for outputs and metrics.
#[derive(Clone, Debug, Default)]
pub struct Snapshot {
    /// Simulation time of the copy (s).
    pub time: f64,
    /// Stable particle id (creation index).
    pub id: Vec<u32>,
    /// Part index into the case's `parts`.
    pub part: Vec<u16>,
    /// Position (m).
    pub position: Vec<[f64; 3]>,
    /// Velocity (m/s).
    pub velocity: Vec<[f64; 3]>,
    /// Mass (kg).
    pub mass: Vec<f64>,
    /// Density (kg/m³).
    pub density: Vec<f64>,
    /// Smoothing length h (m).
    pub smoothing_length: Vec<f64>,
    /// Pressure (Pa).
    pub pressure: Vec<f64>,
    /// Von Mises equivalent stress (Pa).
    pub von_mises: Vec<f64>,
    /// Effective plastic strain (–).
    pub plastic_strain: Vec<f64>,
    /// Specific internal energy (J/kg).
    pub internal_energy: Vec<f64>,
    /// Temperature (K).
    pub temperature: Vec<f64>,
    /// Ductile damage D (–; 1 = failed by damage).
    pub damage: Vec<f64>,
    /// Spalled or failed by damage (no tension, no deviatoric stress).
    pub failed: Vec<bool>,
}

impl Snapshot {
    /// Borrows the copy as the [`ParticleView`] the metrics and outputs read.
    pub fn view(&self) -> ParticleView<'_> {
        ParticleView {
            time: self.time,
            id: &self.id,
            part: &self.part,
            position: &self.position,
            velocity: &self.velocity,
            mass: &self.mass,
            density: &self.density,
            smoothing_length: &self.smoothing_length,
            pressure: &self.pressure,
            von_mises: &self.von_mises,
            plastic_strain: &self.plastic_strain,
            internal_energy: &self.internal_energy,
            temperature: &self.temperature,
            damage: &self.damage,
            failed: &self.failed,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stage_times_give_seconds_shares_that_sum_to_one_and_particle_steps() {
        let mut r = MetricsReport::new("c", "r");
        StageTimes {
            neighbour_search: 1.0,
            forces: 2.0,
            stress_update: 0.5,
            integration: 0.5,
            particle_steps: 1200,
        }
        .add_to(&mut r);
        let d = &r.diagnostics;
        assert_eq!(d["time_forces_s"], 2.0);
        assert_eq!(d["time_share_forces"], 0.5);
        assert_eq!(d["particle_steps"], 1200.0);
        let shares: f64 = d
            .iter()
            .filter(|(k, _)| k.starts_with("time_share_"))
            .map(|(_, v)| v)
            .sum();
        assert_eq!(shares, 1.0);
    }
}
