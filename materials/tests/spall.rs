//! Spall (LS-DYNA spall types 1 and 2) and the CFL wave speed.
use crate::common;

use hvi_materials::{Material, Spall};

fn al6061() -> Material {
    common::material("Al6061-T6")
}

/// Density giving the EOS pressure `target` at e = 0 (expansion branch: P = ρ0C²μ).
fn density_for_tension(m: &Material, target: f64) -> f64 {
    let hvi_materials::Eos::MieGruneisen(mg) = &m.eos else {
        unreachable!()
    };
    m.density * (1.0 + target / (m.density * mg.c * mg.c))
}

#[test]
fn pressure_cutoff_semantics() {
    let m = al6061();
    assert_eq!(m.spall, Spall::PressureCutoff { pressure: -1.2e9 });
    let mut p = m.initial_point();
    p.deviatoric = [1e8, -5e7, -5e7, 1e7, 0.0, 0.0];

    // Tension above the cut-off is carried, the point stays intact.
    let s = m.pressure(density_for_tension(&m, -1.0e9), 0.0, &mut p);
    assert!((s.pressure + 1.0e9).abs() < 1e3, "{s:?}");
    assert!(!p.failed);
    assert_ne!(p.deviatoric, [0.0; 6]);

    // Below the cut-off: failed, deviator zeroed, tension clamped to 0.
    let s = m.pressure(density_for_tension(&m, -1.3e9), 0.0, &mut p);
    assert!(p.failed);
    assert_eq!(p.deviatoric, [0.0; 6]);
    assert_eq!(s.pressure, 0.0);
    assert!(
        s.sound_speed > 5000.0,
        "bulk speed of the unclamped state: {s:?}"
    );

    // Failed stays failed: mild tension now gives 0, compression is carried in full.
    let s = m.pressure(density_for_tension(&m, -1e8), 0.0, &mut p);
    assert!(p.failed);
    assert_eq!(s.pressure, 0.0);
    let rho = m.density * 1.05;
    let mut fresh = m.initial_point();
    let intact = m.pressure(rho, 1e5, &mut fresh);
    let s = m.pressure(rho, 1e5, &mut p);
    assert!(p.failed && s.pressure > 0.0);
    assert_eq!(s, intact);
}

/// LS-DYNA spall type 2's detection: the largest principal stress −P + λ_max(S), not
/// the pressure, reaches the cut-off's magnitude.
#[test]
fn principal_stress_spall_fails_where_the_deviator_adds_to_the_tension() {
    let mut m = al6061();
    m.spall = Spall::PrincipalStress { pressure: -1.2e9 };
    let uniaxial = |y: f64| [2.0 * y / 3.0, -y / 3.0, -y / 3.0, 0.0, 0.0, 0.0];
    // Uniaxial strain in tension at yield (Y = 0.45 GPa): P = −1.0 GPa alone is above
    // the cut-off, σ_xx = 1.0 + 0.3 = 1.3 GPa is past it.
    let (mut pressure_only, mut principal) = (al6061().initial_point(), m.initial_point());
    pressure_only.deviatoric = uniaxial(0.45e9);
    principal.deviatoric = uniaxial(0.45e9);
    let rho = density_for_tension(&m, -1.0e9);
    al6061().pressure(rho, 0.0, &mut pressure_only);
    assert!(!pressure_only.failed, "the pressure cut-off carries it");
    let s = m.pressure(rho, 0.0, &mut principal);
    assert!(principal.failed && s.pressure == 0.0 && principal.deviatoric == [0.0; 6]);
    // Pure shear τ = 1.25 GPa at zero pressure: σ_max = τ.
    let mut shear = m.initial_point();
    shear.deviatoric = [0.0, 0.0, 0.0, 1.25e9, 0.0, 0.0];
    m.pressure(m.density, 0.0, &mut shear);
    assert!(shear.failed);
    // Just short of it, and the deviator pointing the other way (uniaxial compression
    // of the deviator, λ_max = Y/3): σ_max = 1.0 + 0.15 GPa, carried.
    for deviatoric in [[0.0, 0.0, 0.0, 1.15e9, 0.0, 0.0], uniaxial(-0.45e9)] {
        let mut p = m.initial_point();
        p.deviatoric = deviatoric;
        let pressure = if deviatoric[3] != 0.0 { 0.0 } else { -1.0e9 };
        let s = m.pressure(density_for_tension(&m, pressure), 0.0, &mut p);
        assert!(!p.failed, "{deviatoric:?}");
        assert!((s.pressure - pressure).abs() < 1e3, "{s:?}");
    }
}

/// LS-DYNA spall type 1: the tension is limited to the cut-off and the point keeps its
/// strength, at any tension and for all time.
#[test]
fn pressure_limit_caps_the_tension_and_never_fails() {
    let mut m = al6061();
    m.spall = Spall::PressureLimit { pressure: -1.2e9 };
    let deviatoric = [1e8, -5e7, -5e7, 1e7, 0.0, 0.0];
    let mut unlimited = al6061();
    unlimited.spall = Spall::None;
    let mut p = m.initial_point();
    p.deviatoric = deviatoric;
    for (tension, carried) in [
        (-1.0e9, -1.0e9),
        (-1.3e9, -1.2e9),
        (-5e9, -1.2e9),
        (-1e8, -1e8),
    ] {
        let rho = density_for_tension(&m, tension);
        let s = m.pressure(rho, 0.0, &mut p);
        assert!((s.pressure - carried).abs() < 1e3, "{tension}: {s:?}");
        assert_eq!(
            m.limit_tension(tension, &p),
            carried,
            "the predictor's limit"
        );
        let free = unlimited.pressure(rho, 0.0, &mut unlimited.initial_point());
        assert_eq!(
            s.sound_speed, free.sound_speed,
            "bulk speed of the unlimited state"
        );
        assert!(!p.failed);
        assert_eq!(p.deviatoric, deviatoric);
    }
    let rho = m.density * 1.05;
    let s = m.pressure(rho, 1e5, &mut p);
    assert_eq!(
        s,
        al6061().pressure(rho, 1e5, &mut al6061().initial_point())
    );
}

/// The limit a predicted pressure gets: none for an intact point under a cut-off (it
/// fails where [`Material::pressure`] detects it), none in compression, no tension once
/// failed.
#[test]
fn limit_tension_detects_nothing_and_follows_the_point() {
    let cutoff = al6061();
    let mut p = cutoff.initial_point();
    assert_eq!(cutoff.limit_tension(-5e9, &p), -5e9);
    assert_eq!(cutoff.limit_tension(3e9, &p), 3e9);
    assert!(!p.failed);
    p.failed = true;
    assert_eq!(cutoff.limit_tension(-5e9, &p), 0.0);
    assert_eq!(cutoff.limit_tension(3e9, &p), 3e9);
    let mut limited = al6061();
    limited.spall = Spall::PressureLimit { pressure: -1.2e9 };
    assert_eq!(limited.limit_tension(-5e9, &p), 0.0, "failed by damage");
}

#[test]
fn no_spall_carries_any_tension() {
    let mut m = al6061();
    m.spall = Spall::None;
    let mut p = m.initial_point();
    let s = m.pressure(density_for_tension(&m, -5e9), 0.0, &mut p);
    assert!((s.pressure + 5e9).abs() < 1e3);
    assert!(!p.failed);
}

#[test]
fn longitudinal_speed_of_the_elastic_verification_material() {
    // docs/reference.md, Elastic wave in a bar: c_L = √((K + 4G/3)/ρ) with K from E and ν.
    let m = common::material("Al6061-T6-elastic");
    let (e, nu) = (m.youngs_modulus.unwrap(), m.poissons_ratio.unwrap());
    let k = e / (3.0 * (1.0 - 2.0 * nu));
    let mut p = m.initial_point();
    let bulk = m.pressure(m.density, 0.0, &mut p);
    let c_l = m.longitudinal_wave_speed(bulk.sound_speed, m.density);
    let exact = ((k + 4.0 * m.shear_modulus / 3.0) / m.density).sqrt();
    println!("Al6061-T6-elastic: c_L = {c_l:.3} m/s, exact {exact:.3} m/s");
    assert!((c_l - exact).abs() < 1e-9 * exact);
    // Mie–Grüneisen version at the reference state: √(C² + 4G/(3ρ0)).
    let m = common::material("Al6061-T6");
    let c_l = m.longitudinal_wave_speed(5328.0, m.density);
    assert!((c_l - (5328.0f64.powi(2) + 4.0 * 27.6e9 / (3.0 * 2703.0)).sqrt()).abs() < 1e-9);
}
