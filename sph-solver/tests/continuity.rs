//! The forms of the continuity equation in a homogeneous expansion, where one particle
//! is light among dense ones (a tenth of the lattice density, as the bumper's spray is
//! when it reaches a Whipple rear wall) or dense among light ones (a rear-wall particle
//! that the spray passes). The exact answer is the same dilatation rate for every
//! material point, ρ̇/ρ = −∇·v = −3ε for v = ε (x − x_c), whatever the density.
use crate::common;

use common::{Body, cube, library, particles_of, solver_of};
use hvi_case::{Continuity, SphSettings};

const DX: f64 = 0.4e-3;
/// Expansion rate ε (1/s): 16 m/s at the cube's faces.
const RATE: f64 = 1.0e4;
/// A fixed step (s), far below the stable one (≈ 4e-8 s), so that the particles hardly
/// move while the density is measured.
const DT: f64 = 1.0e-9;

/// Δ ln ρ over one density update of the particle nearest the centre of an 8 × 8 × 8
/// lattice of Al 2024-T3 in the expansion v = ε (x − x_c), over ε Δt; that particle
/// starts at `density_fraction` of ρ0 and the others at `neighbour_fraction` (all with
/// their lattice mass).
fn dilatation_over_rate(
    continuity: Continuity,
    density_fraction: f64,
    neighbour_fraction: f64,
) -> f64 {
    let settings = SphSettings {
        spacing: Some(DX),
        continuity,
        ..SphSettings::default()
    };
    let side = 8.0 * DX;
    let block = [Body {
        shape: cube([0.0; 3], [side; 3]),
        velocity: [0.0; 3],
    }];
    let mut particles = particles_of("Al2024-T3", &block, DX, &settings, &[]);
    let centre = [0.5 * side; 3];
    for (x, v) in particles.position.iter().zip(particles.velocity.iter_mut()) {
        *v = std::array::from_fn(|k| RATE * (x[k] - centre[k]));
    }
    let distance = |x: &[f64; 3]| (0..3).map(|k| (x[k] - centre[k]).powi(2)).sum::<f64>();
    let probe = (0..particles.len())
        .min_by(|&a, &b| {
            distance(&particles.position[a]).total_cmp(&distance(&particles.position[b]))
        })
        .expect("particles");
    for (i, (rho, point)) in particles
        .density
        .iter_mut()
        .zip(particles.stress.iter_mut())
        .enumerate()
    {
        let fraction = if i == probe {
            density_fraction
        } else {
            neighbour_fraction
        };
        *rho *= fraction;
        // Spalled, as spray is: no tension below ρ0.
        point.failed = fraction < 1.0;
    }
    particles.part[probe] = 1;
    let rho_start = particles.density[probe];
    let material = library()["Al2024-T3"].clone();
    let mut s = solver_of(particles, "Al2024-T3", material, settings, &[], None, 1);
    // The first step has no Δt^{n−½}: the density first moves in the second prepare.
    s.advance(DT).expect("step");
    s.prepare();
    let probe = s
        .particles
        .part
        .iter()
        .position(|&p| p == 1)
        .expect("probe");
    (s.particles.density[probe] / rho_start).ln() / (RATE * DT)
}

const FORMS: [Continuity; 3] = [
    Continuity::Mass,
    Continuity::Volume,
    Continuity::DenserVolume,
];

/// Every form gives −3ε in the uniform lattice (the lattice normalisation of the kernel
/// gradient makes the velocity gradient of a linear field exact there).
#[test]
fn every_form_gives_the_exact_dilatation_in_a_uniform_lattice() {
    for continuity in FORMS {
        let rate = dilatation_over_rate(continuity, 1.0, 1.0);
        assert!(
            (rate + 3.0).abs() < 3e-3,
            "{continuity:?}: Δln ρ/(ε Δt) = {rate}"
        );
    }
}

/// The volume form dilates the light particle at −3ε, like its neighbours. The mass
/// form adds each neighbour's mⱼ ΔW whatever ρᵢ is, so the light particle dilates ten
/// times too fast: the mechanism by which spray lost all its density on the way out of
/// the Whipple rear wall (cases/whipple-*.toml use the volume form).
#[test]
fn a_light_particle_dilates_with_its_neighbours_only_in_the_volume_form() {
    let volume = dilatation_over_rate(Continuity::Volume, 0.1, 1.0);
    assert!(
        (volume + 3.0).abs() < 3e-3,
        "volume form: Δln ρ/(ε Δt) = {volume}"
    );
    let mass = dilatation_over_rate(Continuity::Mass, 0.1, 1.0);
    assert!(
        (mass + 30.0).abs() < 0.3,
        "mass form: Δln ρ/(ε Δt) = {mass}"
    );
}

/// A dense particle among light ones: the volume form counts each light neighbour's
/// volume mⱼ/ρⱼ, ten times its share, and dilates the particle ten times too fast (so
/// spray passing the Whipple rear wall compressed a wall particle to 10 ρ0); the mass
/// form gets it right. The pair volume at the denser density is right both ways.
#[test]
fn only_the_pair_volume_at_the_denser_density_is_right_both_ways() {
    let dense_among_light = |form| dilatation_over_rate(form, 1.0, 0.1);
    let light_among_dense = |form| dilatation_over_rate(form, 0.1, 1.0);
    let volume = dense_among_light(Continuity::Volume);
    assert!((volume + 30.0).abs() < 0.3, "volume form: {volume}");
    let mass = dense_among_light(Continuity::Mass);
    assert!((mass + 3.0).abs() < 3e-3, "mass form: {mass}");
    for rate in [
        dense_among_light(Continuity::DenserVolume),
        light_among_dense(Continuity::DenserVolume),
    ] {
        assert!((rate + 3.0).abs() < 3e-3, "denser-volume form: {rate}");
    }
}
