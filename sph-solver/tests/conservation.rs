//! Conservation, determinism, symmetry and deactivation of the SPH solver.
use crate::common;

use common::{Body, cube, solver};
use hvi_case::{Aabb, Axis, EnergyEquation, Shape, Side, SphSettings, SymmetryPlane};
use hvi_materials::{Material, Spall};

fn impact_bodies(v: f64) -> Vec<Body> {
    vec![
        Body {
            shape: Shape::Sphere {
                center: [0.0, 0.0, -2.0e-3],
                radius: 2.0e-3,
            },
            velocity: [0.0, 0.0, v],
        },
        Body {
            shape: cube([-4.0e-3, -4.0e-3, 0.0], [8.0e-3, 8.0e-3, 1.0e-3]),
            velocity: [0.0, 0.0, 0.0],
        },
    ]
}

/// The symmetry planes x = 0 and y = 0 of a quarter model.
fn quarter_planes() -> [SymmetryPlane; 2] {
    [Axis::X, Axis::Y].map(|axis| SymmetryPlane {
        axis,
        position: 0.0,
        keep: Side::Above,
    })
}

/// Without boundaries the pair forces are antisymmetric: total momentum stays at its
/// initial value to round-off, and total energy is conserved to the time-integration error.
#[test]
fn momentum_conserved_to_round_off_and_energy_bounded() {
    let mut s = solver("Al6061-T6", &impact_bodies(3000.0), 0.4e-3, &[], None, 2);
    let p0 = s.momentum();
    let scale: f64 = s
        .particles
        .mass
        .iter()
        .zip(&s.particles.velocity)
        .map(|(m, v)| m * v[2].abs())
        .sum();
    let mut e0 = None;
    let mut last = None;
    for _ in 0..60 {
        let info = s.step(f64::INFINITY).expect("step");
        e0.get_or_insert(info.energies.total());
        last = Some(info.energies);
    }
    let p = s.momentum();
    for k in 0..3 {
        assert!(
            (p[k] - p0[k]).abs() <= 1e-12 * scale,
            "momentum {k}: {} vs {}",
            p[k],
            p0[k]
        );
    }
    let (e0, last) = (e0.expect("ran"), last.expect("ran"));
    let drift = (last.total() - e0).abs() / e0;
    assert!(drift < 0.01, "energy drift {drift}");
    assert!(
        last.internal > 0.01 * e0,
        "impact heats: internal {} of {}",
        last.internal,
        e0
    );
}

/// The result does not depend on the thread count (1 to 4), bit for bit.
#[test]
fn one_and_two_threads_are_bitwise_identical() {
    let planes = quarter_planes();
    let run = |threads, energy_equation| {
        let dx = 0.35e-3;
        let settings = SphSettings {
            spacing: Some(dx),
            energy_equation,
            ..SphSettings::default()
        };
        let bodies = impact_bodies(5000.0);
        let particles = common::particles_of("Al6061-T6", &bodies, dx, &settings, &planes);
        let mut s = common::solver_of(
            particles,
            "Al6061-T6",
            common::library()["Al6061-T6"].clone(),
            settings,
            &planes,
            None,
            threads,
        );
        for _ in 0..40 {
            s.step(f64::INFINITY).expect("step");
        }
        s.snapshot()
    };
    for energy_equation in [EnergyEquation::MidStep, EnergyEquation::Compatible] {
        let a = run(1, energy_equation);
        for threads in [2, 3, 4] {
            let b = run(threads, energy_equation);
            assert_eq!(a.position, b.position, "{threads} threads");
            assert_eq!(a.velocity, b.velocity, "{threads} threads");
            assert_eq!(a.density, b.density, "{threads} threads");
            assert_eq!(a.internal_energy, b.internal_energy, "{threads} threads");
            assert_eq!(a.von_mises, b.von_mises, "{threads} threads");
        }
    }
}

/// A half model with a symmetry plane reproduces the full model's particles.
#[test]
fn symmetry_plane_matches_full_model() {
    let bodies = |_| {
        vec![
            Body {
                shape: cube([-1.6e-3, -1.2e-3, -2.0e-3], [3.2e-3, 2.4e-3, 2.0e-3]),
                velocity: [0.0, 0.0, 2000.0],
            },
            Body {
                shape: cube([-4.0e-3, -4.0e-3, 0.0], [8.0e-3, 8.0e-3, 1.2e-3]),
                velocity: [0.0, 0.0, 0.0],
            },
        ]
    };
    let plane = [SymmetryPlane {
        axis: Axis::X,
        position: 0.0,
        keep: Side::Above,
    }];
    let mut full = solver("Al6061-T6", &bodies(()), 0.4e-3, &[], None, 2);
    let mut half = solver("Al6061-T6", &bodies(()), 0.4e-3, &plane, None, 2);
    for _ in 0..30 {
        let dt = full.step(f64::INFINITY).expect("full").dt;
        half.prepare();
        half.advance(dt).expect("half");
    }
    let f = full.snapshot();
    let h = half.snapshot();
    let mut worst: f64 = 0.0;
    for (i, ph) in h.position.iter().enumerate() {
        let j = f
            .position
            .iter()
            .enumerate()
            .min_by(|a, b| {
                let d = |p: &[f64; 3]| (0..3).map(|k| (p[k] - ph[k]).powi(2)).sum::<f64>();
                d(a.1).total_cmp(&d(b.1))
            })
            .map(|(j, _)| j)
            .expect("full model has particles");
        for k in 0..3 {
            worst = worst.max((f.velocity[j][k] - h.velocity[i][k]).abs());
        }
    }
    assert!(
        worst < 1e-6 * 2000.0,
        "largest velocity difference {worst} m/s"
    );
}

/// Particles leaving the deactivation box stop moving and take their mass, momentum and
/// energy into the removed account: the totals are unchanged.
#[test]
fn deactivation_box_removes_and_accounts() {
    let bodies = [Body {
        shape: cube([0.0, 0.0, 0.0], [2.0e-3, 2.0e-3, 2.0e-3]),
        velocity: [0.0, 0.0, 500.0],
    }];
    let b = Aabb {
        min: [-1.0; 3],
        max: [1.0, 1.0, 2.5e-3],
    };
    let mut s = solver("Al6061-T6", &bodies, 0.5e-3, &[], Some(b), 1);
    let first = s.step(f64::INFINITY).expect("step").energies;
    let mut last = first;
    for _ in 0..400 {
        last = s.step(f64::INFINITY).expect("step").energies;
    }
    let created = 4 * 4 * 4;
    assert!(s.removed().count > 0, "some particles left the box");
    assert_eq!(s.removed().count + s.active_count(), created);
    assert!((last.mass - first.mass).abs() <= 1e-12 * first.mass);
    assert!((last.momentum[2] - first.momentum[2]).abs() <= 1e-9 * first.momentum[2]);
    assert!((last.total() - first.total()).abs() <= 1e-3 * first.total());
    let snap = s.snapshot();
    assert!(snap.position.iter().all(|p| p[2] <= 2.5e-3));
}

/// Relative energy error of the sphere-on-plate impact at `v` (m/s) after 0.4 µs, at
/// Courant number `cfl`.
fn impact_energy_error(
    v: f64,
    cfl: f64,
    energy_equation: EnergyEquation,
    symmetry: &[SymmetryPlane],
) -> f64 {
    let material = common::library()["Al6061-T6"].clone();
    impact_energy_error_of(material, v, cfl, energy_equation, symmetry, 0.4e-6)
}

/// [`impact_energy_error`] of an Al 6061-T6 variant `material`, after `end` (s).
fn impact_energy_error_of(
    material: Material,
    v: f64,
    cfl: f64,
    energy_equation: EnergyEquation,
    symmetry: &[SymmetryPlane],
    end: f64,
) -> f64 {
    let dx = 0.4e-3;
    let settings = SphSettings {
        spacing: Some(dx),
        cfl,
        energy_equation,
        ..SphSettings::default()
    };
    let bodies = impact_bodies(v);
    let particles = common::particles_of("Al6061-T6", &bodies, dx, &settings, symmetry);
    let mut s = common::solver_of(
        particles,
        "Al6061-T6",
        material,
        settings,
        symmetry,
        None,
        2,
    );
    let mut e0 = None;
    let mut total = 0.0;
    while s.time() < end * (1.0 - 1e-12) {
        let info = s.advance_towards(end - s.time()).expect("step");
        e0.get_or_insert(info.energies.total());
        total = info.energies.total();
    }
    let e0 = e0.expect("ran");
    (total - e0) / e0
}

/// The strain rate and the stress work are taken on the mid-step configuration
/// x^{n−½}, where the central-difference kick's work balances them; with the gradients
/// at xⁿ every particle a shock crosses gained energy in proportion to Δt.
#[test]
fn a_shock_gains_no_energy_from_the_time_step() {
    let coarse = impact_energy_error(3000.0, 0.5, EnergyEquation::MidStep, &[]);
    let fine = impact_energy_error(3000.0, 0.25, EnergyEquation::MidStep, &[]);
    println!("impact energy error: {coarse:+.3e} at CFL 0.5, {fine:+.3e} at 0.25");
    // Measured −2.5e-3 and −1.3e-3; the gradients at xⁿ gave +7.8e-3 and +4.0e-3.
    assert!(coarse.abs() < 4e-3, "CFL 0.5: {coarse:+.3e}");
    assert!(
        fine.abs() < 0.6 * coarse.abs(),
        "CFL 0.25: {fine:+.3e} vs {coarse:+.3e}"
    );
}

/// A pressure-limited point (LS-DYNA spall type 1) carries tension at the limit and no
/// further. The energy equation's predicted pressure must carry the same limit as the
/// forces' pressure, or every step of held tension books work that no force did: with
/// the raw EOS pressure there, this impact gained 2.2 % of its energy by 0.8 µs (the
/// solver's energy guard stopped it), and a 2.9 km/s Whipple bumper's energy balance
/// read 2.2 %. With the limit the error is the time integration's, as with the cut-off.
#[test]
fn a_pressure_limited_tension_books_the_work_its_forces_do() {
    let cutoff = common::library()["Al6061-T6"].clone();
    let mut limited = cutoff.clone();
    limited.spall = Spall::PressureLimit { pressure: -1.2e9 };
    let end = 1.0e-6;
    let errors = [cutoff, limited]
        .map(|m| impact_energy_error_of(m, 3000.0, 0.5, EnergyEquation::MidStep, &[], end));
    println!(
        "energy error: cut-off {:+.3e}, limit {:+.3e}",
        errors[0], errors[1]
    );
    assert!(errors[0].abs() < 4e-3, "cut-off: {:+.3e}", errors[0]);
    assert!(errors[1].abs() < 4e-3, "limit: {:+.3e}", errors[1]);
}

/// The compatible energy equation books each kick's work pair by pair, so kinetic plus
/// internal energy is constant to round-off at any step, across the shocks, the
/// artificial stress of the plate's tensile rear and the mirrored ghosts of a quarter
/// model alike.
#[test]
fn the_compatible_energy_equation_books_the_kicks_work_to_round_off() {
    let planes = quarter_planes();
    for (v, cfl, symmetry) in [
        (3000.0, 0.5, &planes[..0]),
        (5000.0, 0.5, &planes[..]),
        (5000.0, 0.25, &planes[..]),
    ] {
        let error = impact_energy_error(v, cfl, EnergyEquation::Compatible, symmetry);
        println!(
            "{v} m/s, CFL {cfl}, {} planes: energy error {error:+.3e}",
            symmetry.len()
        );
        assert!(error.abs() < 1e-12, "{v} m/s, CFL {cfl}: {error:+.3e}");
    }
}
