//! What a case will build, without running it (`coupler check`).

use hvi_case::LoadedCase;

use crate::particles::fill_shape;

/// One part as it will be built.
#[derive(Clone, Debug, PartialEq)]
pub struct PartSummary {
    /// Part name (the case's `[[parts]]`).
    pub name: String,
    /// Material name (a key of the case's `[materials]`).
    pub material: String,
    /// Shape kind (`sphere`, `box`, `cylinder`).
    pub shape: &'static str,
    /// Particle spacing (m).
    pub spacing: f64,
    /// Particles the part's lattice fills its shape with.
    pub particles: usize,
    /// Mass in the model (kg).
    pub mass: f64,
    /// Initial speed (m/s).
    pub speed: f64,
}

/// The scene of an SPH case with rough cost estimates.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneSummary {
    /// Every part, in the case's order.
    pub parts: Vec<PartSummary>,
    /// Particles of all parts.
    pub particles: usize,
    /// Estimated time step (s): cfl · h0 / ((c_L + v_max)(1 + 1.2 α) + 1.2 β v_max), with
    /// c_L the longitudinal wave speed at rest; shocks raise c, so the real step is smaller.
    pub estimated_dt: f64,
    /// Estimated step count, ⌈t_end / `estimated_dt`⌉ (0 when no step can be estimated).
    pub estimated_steps: u64,
    /// Estimated peak memory (bytes): about 1.2 kB per particle for the fields, the
    /// packed neighbour data and a neighbour list of ~60, plus symmetry ghosts.
    pub estimated_memory: u64,
}

const BYTES_PER_PARTICLE: f64 = 1200.0;

/// Summarises the SPH side of `case`.
pub fn summarise(case: &LoadedCase) -> SceneSummary {
    let c = &case.case;
    let mut parts = Vec::new();
    let mut dt = f64::INFINITY;
    for (i, part) in c.parts.iter().enumerate() {
        let spacing = case.part_spacing(i);
        let lattice = fill_shape(&part.shape, spacing, &c.symmetry);
        let material = case.material_of(i);
        let speed = part.velocity.iter().map(|v| v * v).sum::<f64>().sqrt();
        parts.push(PartSummary {
            name: part.name.clone(),
            material: part.material.clone(),
            shape: match part.shape {
                hvi_case::Shape::Sphere { .. } => "sphere",
                hvi_case::Shape::Box { .. } => "box",
                hvi_case::Shape::Cylinder { .. } => "cylinder",
            },
            spacing,
            particles: lattice.points.len(),
            mass: material.density * lattice.volume_per_point * lattice.points.len() as f64,
            speed,
        });
        let v_max = c
            .parts
            .iter()
            .map(|p| p.velocity.iter().map(|v| v * v).sum::<f64>().sqrt())
            .fold(0.0, f64::max);
        let rest = material
            .eos
            .evaluate(material.density, material.density, 0.0);
        let c_l = material.longitudinal_wave_speed(rest.sound_speed, material.density);
        let s = &c.sph;
        let part_dt = s.cfl * s.h_factor * spacing
            / ((c_l + v_max) * (1.0 + 1.2 * s.viscosity_alpha) + 1.2 * s.viscosity_beta * v_max);
        dt = dt.min(part_dt);
    }
    let particles = parts.iter().map(|p| p.particles).sum();
    let steps = if dt.is_finite() && dt > 0.0 {
        (c.time.end / dt).ceil() as u64
    } else {
        0
    };
    let ghost_factor = 1.0 + 0.3 * (!c.symmetry.is_empty()) as u8 as f64;
    SceneSummary {
        parts,
        particles,
        estimated_dt: dt,
        estimated_steps: steps,
        estimated_memory: (particles as f64 * BYTES_PER_PARTICLE * ghost_factor) as u64,
    }
}
