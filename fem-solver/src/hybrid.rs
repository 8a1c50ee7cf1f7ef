//! The hybrid zone (docs/design.md, Coupling): an eroding element of a `hybrid` part becomes
//! one SPH particle instead of being lost.
//!
//! # Conversion of element e at t^{n+1}
//!
//! The element contributed m_e/8 of lumped mass to each of its 8 nodes; that mass leaves
//! the nodes (their velocities stay, so the momentum of the mass that remains is
//! untouched) and becomes the particle:
//!
//! ```text
//! m_p = m_e                                  (mass, exactly what the nodes lose)
//! v_p = Σ_a (m_e/8) v_a^{n+½} / m_p          (momentum of the removed nodal mass)
//! x_p = Σ_a x_a^{n+1} / 8                    (centroid)
//! ρ_p = m_e / V_e,  h_p = h_factor · V_e^{1/3}  (h0 = h_factor · dx of SPH, dx the edge)
//! e_p, S_p, ε̄p, T, p, c, failed  = the element's
//! ```
//!
//! Averaging the 8 nodal velocities loses the kinetic energy of their motion relative to
//! v_p, `ΔK = Σ_a ½ (m_e/8) |v_a|² − ½ m_p |v_p|² = Σ_a ½ (m_e/8) |v_a − v_p|² ≥ 0`;
//! it goes to the solver's *converted* energy account, with the element's hourglass
//! energy (which no particle can carry), so `kinetic + internal + hourglass + eroded +
//! converted` (FE) plus the particles' energy stays the model's total.
use hvi_materials::StressPoint;

/// The particle an element turns into, in the FE solver's terms (the participant sends
/// it as a [`hvi_protocol::NewParticle`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElementParticle {
    /// The element it was.
    pub element: usize,
    /// The SPH part it joins (index into the case's `parts`).
    pub sph_part: usize,
    /// kg.
    pub mass: f64,
    /// x^{n+1} (m).
    pub position: [f64; 3],
    /// v^{n+½} (m/s).
    pub velocity: [f64; 3],
    /// J/kg.
    pub internal_energy: f64,
    /// kg/m³.
    pub density: f64,
    /// m.
    pub smoothing_length: f64,
    /// Deviatoric stress, plastic strain, temperature, failure.
    pub point: StressPoint,
    /// Pa.
    pub pressure: f64,
    /// Longitudinal wave speed (m/s).
    pub sound_speed: f64,
}

/// The element state that [`convert`] reads.
#[derive(Clone, Copy, Debug)]
pub struct ElementAtErosion<'a> {
    /// Element index.
    pub element: usize,
    /// The SPH part the particle joins (index into the case's `parts`).
    pub sph_part: usize,
    /// Element mass m_e (kg).
    pub mass: f64,
    /// Element volume V_e at the last update (m³).
    pub volume: f64,
    /// Specific internal energy e (J/kg).
    pub energy: f64,
    /// Material state: deviatoric stress, plastic strain, temperature, damage, failure.
    pub point: &'a StressPoint,
    /// EOS pressure (Pa), compression positive.
    pub pressure: f64,
    /// Longitudinal wave speed (m/s).
    pub sound_speed: f64,
    /// The 8 nodes' x^{n+1}.
    pub positions: [[f64; 3]; 8],
    /// The 8 nodes' v^{n+½}.
    pub velocities: [[f64; 3]; 8],
}

/// The particle of `e` and the kinetic energy ΔK ≥ 0 that averaging its nodes' velocities
/// loses (J); see the module documentation. `h_factor` is the SPH h/dx.
pub fn convert(e: &ElementAtErosion<'_>, h_factor: f64) -> (ElementParticle, f64) {
    let m_node = e.mass / 8.0;
    let mut momentum = [0.0; 3];
    let mut centroid = [0.0; 3];
    let mut kinetic = 0.0;
    for a in 0..8 {
        for k in 0..3 {
            momentum[k] += m_node * e.velocities[a][k];
            centroid[k] += 0.125 * e.positions[a][k];
            kinetic += 0.5 * m_node * e.velocities[a][k] * e.velocities[a][k];
        }
    }
    let velocity = momentum.map(|p| p / e.mass);
    let kept = 0.5
        * e.mass
        * (velocity[0] * velocity[0] + velocity[1] * velocity[1] + velocity[2] * velocity[2]);
    let particle = ElementParticle {
        element: e.element,
        sph_part: e.sph_part,
        mass: e.mass,
        position: centroid,
        velocity,
        internal_energy: e.energy,
        density: e.mass / e.volume,
        smoothing_length: h_factor * e.volume.cbrt(),
        point: *e.point,
        pressure: e.pressure,
        sound_speed: e.sound_speed,
    };
    (particle, (kinetic - kept).max(0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_particle_carries_the_element_state_mass_and_momentum() {
        let point = StressPoint {
            deviatoric: [1.0e8, -4.0e7, -6.0e7, 2.0e7, -1.0e7, 3.0e6],
            plastic_strain: 0.37,
            temperature: 512.0,
            damage: 0.0,
            failed: true,
        };
        let mut positions = [[0.0; 3]; 8];
        let mut velocities = [[0.0; 3]; 8];
        for a in 0..8 {
            positions[a] = [
                1e-3 * (a & 1) as f64,
                1e-3 * ((a >> 1) & 1) as f64,
                1e-3 * ((a >> 2) & 1) as f64,
            ];
            velocities[a] = [100.0 + 7.0 * a as f64, -30.0 * a as f64, 1000.0 - a as f64];
        }
        let e = ElementAtErosion {
            element: 17,
            sph_part: 2,
            mass: 2.7e-6,
            volume: 1.0e-9,
            energy: 4.2e5,
            point: &point,
            pressure: -3.0e8,
            sound_speed: 6.4e3,
            positions,
            velocities,
        };
        let (p, lost) = convert(&e, 1.2);
        assert_eq!((p.element, p.sph_part, p.mass), (17, 2, 2.7e-6));
        assert_eq!(
            p.point, point,
            "stress, plastic strain, temperature, failure"
        );
        assert_eq!(
            (p.internal_energy, p.pressure, p.sound_speed),
            (4.2e5, -3.0e8, 6.4e3)
        );
        assert!((p.density - 2700.0).abs() < 1e-9);
        assert!((p.smoothing_length - 1.2e-3).abs() < 1e-15);
        for k in 0..3 {
            assert!((p.position[k] - 0.5e-3).abs() < 1e-18);
            let nodal: f64 = velocities.iter().map(|v| e.mass / 8.0 * v[k]).sum();
            assert!((p.mass * p.velocity[k] - nodal).abs() <= 1e-15 * nodal.abs().max(1e-9));
        }
        // ΔK = Σ ½ (m/8) |v_a − v_p|².
        let relative: f64 = velocities
            .iter()
            .map(|v| {
                (0..3)
                    .map(|k| 0.5 * e.mass / 8.0 * (v[k] - p.velocity[k]).powi(2))
                    .sum::<f64>()
            })
            .sum();
        assert!(lost > 0.0);
        assert!((lost - relative).abs() <= 1e-9 * relative);
    }
}
