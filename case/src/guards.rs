//! Stability guards: the `[guards]` table of a case and the report of a tripped guard.
//!
//! Both solvers check their state after every step (`hvi_sph_solver::guards`,
//! `hvi_fem_solver::guards`). A violation stops the run with one line naming the particle,
//! node or element, its part and position, the step and the time; the run writes a last
//! ParaView frame of that state and a `FAILED` file, and the command exits non-zero.
//!
//! ```toml
//! [guards]
//! energy_growth = 0.02    # total energy may exceed its initial value by 2 %
//! dt_floor = 1.0e-6       # stable step below 1e-6 × the initial one stops the run
//! max_neighbours = 1000   # SPH neighbours within 2h of one particle
//! density_min = 1.0e-3    # SPH density below 1e-3 ρ0
//! density_max = 10.0      # SPH density above 10 ρ0
//! speed_factor = 2.0      # SPH or FE node speed above 2 (v_max + c_max) of t = 0
//! energy_error = 0.05     # energy balance worse than 5 % fails the run at its end
//! penetration = 0.75      # a particle 0.75 spacing behind a penalty face fails the run
//! ```
//!
//! Every limit is dimensionless. NaN or infinite positions, velocities, densities and
//! energies, and FE elements whose volume is no longer positive, always stop the run;
//! they have no setting.
use serde::{Deserialize, Serialize};

/// Limits of the stability guards (all dimensionless).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GuardSettings {
    /// Largest allowed growth of the SPH total energy (kinetic + internal + removed)
    /// over its value at the first step, as a fraction of that value. The leapfrog
    /// scheme with artificial viscosity only dissipates, so in a closed system the total
    /// can only drift by the time-integration error; growth beyond that is numerical
    /// instability. Checked only while no external force or prescribed velocity acts on
    /// the particles (the SPH solver cannot account for the work of coupling loads).
    /// Default 0.02. Measured largest growth of the shipped SPH cases: sibeaud-sph
    /// coarse (cfl 0.5) 0.0081, elastic-wave-sph 0.0057, flyer-plate-sph 0.0025; the
    /// unstable sibeaud-sph coarse at cfl 3 grows by 0.004 per step from the start,
    /// passes 0.02 near step 20 and reaches 0.031.
    pub energy_growth: f64,
    /// Floor of the stable time step as a fraction of the first stable step (both
    /// solvers). Default 1e-6: an explicit run whose step fell that far no longer
    /// advances.
    pub dt_floor: f64,
    /// Most neighbours one SPH particle may have within its kernel support. The initial
    /// lattice at h = 1.2 Δx gives about 57; h follows the density, so the count stays
    /// near that unless h is clamped at its bounds. Default 1000 (2h = 3.6 Δx at
    /// h_max_factor 1.5 and 3 ρ0 gives about 590).
    pub max_neighbours: u32,
    /// Lowest SPH density as a fraction of the material's reference density ρ0.
    /// Default 1e-3: continuity density of fragments in a debris cloud stays well above
    /// that; below it the particle has lost its volume to the integration.
    pub density_min: f64,
    /// Highest SPH density as a fraction of ρ0. Default 10: shock compression of metals
    /// at hypervelocity stays below 2 ρ0.
    pub density_max: f64,
    /// Bound on any SPH particle or FE node speed as a multiple of (largest initial speed + largest
    /// initial longitudinal sound speed). Default 2: no physical wave or jet outruns the
    /// impact speed plus the sound speed by a factor of two.
    pub speed_factor: f64,
    /// Largest energy-balance error a finished run may report (`energy.relative_error`
    /// of `metrics.json`, see [`energy_balance`]); a run beyond it writes its outputs
    /// and then fails (exit 1). Default 0.05. The shipped cases stay below 0.01
    /// (whipple-7.1 coarse 0.0015); mock-wall at `sph.cfl = 3` reaches 389.
    pub energy_error: f64,
    /// Deepest penetration of a particle behind a penalty face, in particle spacings
    /// (the finest of the penalty interfaces' parts), that a finished coupled run may
    /// report (`interface.max_penetration_m`); beyond it the run fails (exit 1), outputs
    /// kept. The contact layer is one spacing deep, so a particle that gets near its
    /// far side is passing through: mock-wall with the bar at 15 km/s reaches 0.999.
    /// Default 0.75. Measured: mock-wall 0.002, hybrid-plate 0.34, whipple-7.1 coarse
    /// 0.21 (0.083 mm).
    pub penetration: f64,
}

/// The energy-balance error of a run (dimensionless): the largest |E(t) − E₀| over the
/// run divided by |E₀| + W. E is the total energy of the model (kinetic, internal,
/// hourglass and removed energy, and the interfaces' stored and spent energy), E₀ its
/// value at the first step, and W the largest work external sources (a load history)
/// had done on it. A model that creates energy gets an error above 1 as soon as it has
/// more than doubled its energy; 0 when E₀ and W are both 0 and nothing changed.
pub fn energy_balance(max_error_j: f64, initial_j: f64, external_work_j: f64) -> f64 {
    let scale = initial_j.abs() + external_work_j.abs();
    if scale > 0.0 {
        max_error_j / scale
    } else if max_error_j == 0.0 {
        0.0
    } else {
        f64::INFINITY
    }
}

impl GuardSettings {
    /// The end-of-run energy guard: `Err` with one line when `relative` (from
    /// [`energy_balance`]) exceeds `energy_error` or is not a number.
    pub fn check_energy_balance(&self, relative: f64) -> Result<(), String> {
        if relative.abs() <= self.energy_error {
            Ok(())
        } else {
            Err(format!(
                "stability guard: energy balance error {relative:.3e} exceeds \
                 guards.energy_error = {}: the \
                 run created or lost energy (unstable step, or a contact that failed); \
                 frames and history kept",
                self.energy_error
            ))
        }
    }
}

impl Default for GuardSettings {
    fn default() -> Self {
        Self {
            energy_growth: 0.02,
            dt_floor: 1.0e-6,
            max_neighbours: 1000,
            density_min: 1.0e-3,
            density_max: 10.0,
            speed_factor: 2.0,
            energy_error: 0.05,
            penetration: 0.75,
        }
    }
}

/// The largest speed (m/s) any part of `case` starts with, SPH or FE: part velocities
/// and velocity-pulse amplitudes. The speed guards of both solvers take the larger of
/// this and their own largest initial speed, so that in a coupled run an FE target at
/// rest is bounded by the speed of the SPH projectile that strikes it (and the reverse).
pub fn largest_initial_speed(case: &crate::Case) -> f64 {
    let speed = |v: &[f64; 3], pulse: Option<f64>| {
        (v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
            .sqrt()
            .max(pulse.unwrap_or(0.0).abs())
    };
    let sph = case
        .parts
        .iter()
        .map(|p| speed(&p.velocity, p.velocity_pulse.as_ref().map(|v| v.amplitude)));
    let fem = case.fem.iter().flat_map(|f| {
        f.parts
            .iter()
            .map(|p| speed(&p.velocity, p.velocity_pulse.as_ref().map(|v| v.amplitude)))
    });
    sph.chain(fem).fold(0.0, f64::max)
}

/// Which guard tripped, with what it measured.
#[derive(Clone, Debug, PartialEq)]
pub enum GuardKind {
    /// A field that is NaN or infinite (`what` names it).
    NonFinite {
        /// Name of the field, e.g. `position` or `internal energy`.
        what: &'static str,
    },
    /// SPH density (kg/m³) not above `limit` = `density_min` · ρ0.
    DensityCollapse {
        /// Density measured (kg/m³).
        density: f64,
        /// Density floor (kg/m³).
        limit: f64,
    },
    /// SPH density (kg/m³) above `limit` = `density_max` · ρ0.
    DensityCap {
        /// Density measured (kg/m³).
        density: f64,
        /// Density cap (kg/m³).
        limit: f64,
    },
    /// SPH speed (m/s) above `limit` = `speed_factor` · (v_max + c_max) at t = 0.
    Speed {
        /// Speed measured, |v| (m/s).
        speed: f64,
        /// Speed bound (m/s).
        limit: f64,
    },
    /// Stable time step (s) below `limit` = `dt_floor` · the first stable step.
    TimeStep {
        /// Stable time step measured (s).
        dt: f64,
        /// Time-step floor (s).
        limit: f64,
    },
    /// Neighbour count above `limit` = `max_neighbours`.
    Neighbours {
        /// Neighbours counted (–).
        count: u32,
        /// Neighbour cap (–).
        limit: u32,
    },
    /// Total energy `total` (J) grew above `initial` · (1 + `limit`).
    EnergyGrowth {
        /// Total energy at the start (J).
        initial: f64,
        /// Total energy now (J).
        total: f64,
        /// Allowed relative growth (–), `energy_growth`.
        limit: f64,
    },
    /// An FE element whose volume (m³) is no longer positive.
    Inverted {
        /// Element volume (m³), ≤ 0.
        volume: f64,
    },
}

impl GuardKind {
    /// Short name of the guard, as in the message.
    pub fn name(&self) -> &'static str {
        match self {
            GuardKind::NonFinite { .. } => "non-finite state",
            GuardKind::DensityCollapse { .. } => "density collapse",
            GuardKind::DensityCap { .. } => "density cap",
            GuardKind::Speed { .. } => "speed",
            GuardKind::TimeStep { .. } => "time-step floor",
            GuardKind::Neighbours { .. } => "neighbour cap",
            GuardKind::EnergyGrowth { .. } => "energy growth",
            GuardKind::Inverted { .. } => "inverted element",
        }
    }
}

impl std::fmt::Display for GuardKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GuardKind::NonFinite { what } => write!(f, "{what} is not finite"),
            GuardKind::DensityCollapse { density, limit } => write!(
                f,
                "density {density:.4e} kg/m³ is below the floor {limit:.4e} kg/m³ (guards.density_min × ρ0)"
            ),
            GuardKind::DensityCap { density, limit } => write!(
                f,
                "density {density:.4e} kg/m³ is above the cap {limit:.4e} kg/m³ (guards.density_max × ρ0)"
            ),
            GuardKind::Speed { speed, limit } => write!(
                f,
                "speed {speed:.4e} m/s is above the bound {limit:.4e} m/s (guards.speed_factor × (v_max + c_max) at t = 0)"
            ),
            GuardKind::TimeStep { dt, limit } => write!(
                f,
                "stable time step {dt:.4e} s is below the floor {limit:.4e} s (guards.dt_floor × the first step); this one limits it"
            ),
            GuardKind::Neighbours { count, limit } => write!(
                f,
                "{count} neighbours, above the cap of {limit} (guards.max_neighbours)"
            ),
            GuardKind::EnergyGrowth {
                initial,
                total,
                limit,
            } => write!(
                f,
                "total energy {total:.6e} J exceeds the initial {initial:.6e} J by {:.3} %, above the limit of {:.3} % (guards.energy_growth); this particle has the largest specific energy",
                100.0 * (total - initial) / initial.abs(),
                100.0 * limit
            ),
            GuardKind::Inverted { volume } => write!(
                f,
                "volume {volume:.4e} m³ is not positive (inverted or collapsed); reduce cfl or raise the hourglass coefficient"
            ),
        }
    }
}

/// What a guard names: an SPH particle, an FE node or an FE element, by its id.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Culprit {
    /// An SPH particle, by its particle id.
    Particle(u64),
    /// An FE node, by its mesh node id.
    Node(u64),
    /// An FE element, by its mesh element id.
    Element(u64),
}

impl std::fmt::Display for Culprit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Culprit::Particle(id) => write!(f, "particle {id}"),
            Culprit::Node(id) => write!(f, "node {id}"),
            Culprit::Element(id) => write!(f, "element {id}"),
        }
    }
}

/// A tripped guard: what, where and when. Displays as one line.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error(
    "stability guard `{}` tripped at step {step}, t = {time:.6e} s: {culprit} of part `{part}` at ({:.6e}, {:.6e}, {:.6e}) m: {kind}",
    kind.name(), position[0], position[1], position[2]
)]
pub struct GuardViolation {
    /// Which guard tripped, with the value it measured and its limit.
    pub kind: GuardKind,
    /// The particle, node or element that tripped it.
    pub culprit: Culprit,
    /// Name of the culprit's part.
    pub part: String,
    /// Position of the particle or node, or the element's centroid (m).
    pub position: [f64; 3],
    /// Step count of the offending state (steps taken since t = 0).
    pub step: u64,
    /// Time of the offending state (s).
    pub time: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn message_names_everything_on_one_line() {
        let v = GuardViolation {
            kind: GuardKind::EnergyGrowth {
                initial: 100.0,
                total: 103.0,
                limit: 0.02,
            },
            culprit: Culprit::Particle(42),
            part: "plate".into(),
            position: [1e-3, 0.0, -2e-3],
            step: 17,
            time: 2.5e-7,
        };
        let s = v.to_string();
        assert_eq!(
            s,
            "stability guard `energy growth` tripped at step 17, t = 2.500000e-7 s: particle 42 \
             of part `plate` at (1.000000e-3, 0.000000e0, -2.000000e-3) m: total energy \
             1.030000e2 J exceeds the initial 1.000000e2 J by 3.000 %, above the limit of \
             2.000 % (guards.energy_growth); this particle has the largest specific energy"
        );
    }

    #[test]
    fn table_defaults_and_partial_tables() {
        let g: GuardSettings = toml::from_str("energy_growth = 0.05").unwrap();
        assert_eq!(g.energy_growth, 0.05);
        assert_eq!(g.dt_floor, GuardSettings::default().dt_floor);
        assert!(toml::from_str::<GuardSettings>("energy = 1").is_err());
    }
}
