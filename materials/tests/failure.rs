//! Ductile failure: Johnson–Cook failure strain, damage accumulation to failure under a
//! constant triaxiality, and what a failed point still carries.
use crate::common;

use hvi_materials::tensor::von_mises;
use hvi_materials::{Failure, Material, Spall, Strength};

/// Johnson & Cook (1985), Table 2: 2024-T351.
fn johnson_cook_2024() -> Failure {
    Failure::JohnsonCook {
        d1: 0.13,
        d2: 0.13,
        d3: -1.5,
        d4: 0.011,
        d5: 0.0,
        reference_strain_rate: 1.0,
    }
}

/// Elastic–perfectly plastic Al 6061-T6 (σy = 290 MPa), no spall, with `failure`.
fn epp(failure: Failure) -> Material {
    let mut m = common::material("Al6061-T6");
    m.strength = Strength::ElasticPerfectlyPlastic {
        yield_stress: 290e6,
    };
    m.spall = Spall::None;
    m.failure = failure;
    m
}

#[test]
fn johnson_cook_failure_strain_follows_the_formula() {
    let f = johnson_cook_2024();
    let sigma = 300e6;
    // No mean stress, quasi-static, cold: D1 + D2.
    let at = |p: f64, rate: f64| f.failure_strain(p, sigma, rate, 0.0).expect("a strain");
    assert!((at(0.0, 1.0) - 0.26).abs() < 1e-15);
    // Uniaxial tension, σ* = 1/3 (P = −σ/3): tension lowers the failure strain.
    let tension = 0.13 + 0.13 * (-0.5f64).exp();
    assert!((at(-sigma / 3.0, 1.0) - tension).abs() < 1e-14);
    // Compression raises it.
    assert!(at(sigma, 1.0) > 0.26);
    // Rate: 1 + D4 ln(ε̇/ε̇0); below ε̇0 no reduction.
    assert!((at(0.0, 1e4) - 0.26 * (1.0 + 0.011 * 1e4f64.ln())).abs() < 1e-14);
    assert_eq!(at(0.0, 1e-3), at(0.0, 1.0));
    // D5 and T*.
    let hot = Failure::JohnsonCook {
        d1: 0.13,
        d2: 0.13,
        d3: -1.5,
        d4: 0.0,
        d5: 0.5,
        reference_strain_rate: 1.0,
    };
    let eps = hot.failure_strain(0.0, sigma, 1.0, 0.4).expect("a strain");
    assert!((eps - 0.26 * 1.2).abs() < 1e-14);
    assert_eq!(Failure::None.failure_strain(0.0, sigma, 1.0, 0.0), None);
}

/// Pure shear at constant rate under a constant pressure `pressure`; returns the plastic
/// strain at the step that failed the point and the strain increment of one step.
fn shear_to_failure(m: &Material, pressure: f64) -> (f64, f64) {
    let gamma_rate = 1e4;
    let l = [[0.0, gamma_rate, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]];
    let dt = 1e-7;
    let mut p = m.initial_point();
    let mut before = 0.0;
    for _ in 0..100_000 {
        before = p.plastic_strain;
        m.update_deviatoric(&mut p, &l, dt, m.density, 0.0, pressure);
        if p.failed {
            assert_eq!(p.deviatoric, [0.0; 6]);
            assert!(p.damage >= 1.0);
            return (p.plastic_strain, p.plastic_strain - before);
        }
        assert!(p.damage < 1.0);
        assert!(von_mises(&p.deviatoric) <= 290e6 * (1.0 + 1e-12));
    }
    panic!("never failed; plastic strain {before}");
}

#[test]
fn a_constant_failure_strain_fails_the_point_when_the_plastic_strain_reaches_it() {
    let m = epp(Failure::PlasticStrain { strain: 0.2 });
    let (eps, step) = shear_to_failure(&m, 0.0);
    assert!(eps >= 0.2 && eps - step < 0.2, "failed at ε̄p = {eps}");
}

#[test]
fn johnson_cook_damage_under_constant_triaxiality_fails_at_the_failure_strain() {
    let m = epp(johnson_cook_2024());
    // σ_eq = σy = 290 MPa after the return; the shear rate's ε̇ = γ̇/√3.
    let rate = 1e4 / 3f64.sqrt();
    for pressure in [-145e6, 0.0, 290e6] {
        let want = m
            .failure
            .failure_strain(pressure, 290e6, rate, 0.0)
            .expect("a strain");
        let (eps, step) = shear_to_failure(&m, pressure);
        assert!(
            eps >= want * (1.0 - 1e-9) && eps - step < want,
            "P = {pressure}: failed at ε̄p = {eps}, ε_f = {want}"
        );
    }
}

#[test]
fn a_point_failed_by_damage_carries_no_tension_but_compression() {
    let m = epp(Failure::PlasticStrain { strain: 0.2 });
    let mut p = m.initial_point();
    p.failed = true;
    let stretched = m.pressure(0.99 * m.density, 0.0, &mut p);
    assert_eq!(stretched.pressure, 0.0);
    let squeezed = m.pressure(1.01 * m.density, 0.0, &mut p);
    assert!(squeezed.pressure > 0.0);
    // Unfailed, the same material carries the tension (it has no spall cut-off).
    let mut q = m.initial_point();
    assert!(m.pressure(0.99 * m.density, 0.0, &mut q).pressure < 0.0);
}

#[test]
fn failure_parameters_out_of_range_name_their_key() {
    let key = |f: Failure| epp(f).validate().map_err(|e| e.key);
    assert_eq!(key(johnson_cook_2024()), Ok(()));
    assert_eq!(
        key(Failure::PlasticStrain { strain: 0.0 }),
        Err("failure.strain".to_owned())
    );
    let jc = |d1: f64, d2: f64, d5: f64| Failure::JohnsonCook {
        d1,
        d2,
        d3: -1.5,
        d4: 0.011,
        d5,
        reference_strain_rate: 1.0,
    };
    assert_eq!(key(jc(0.0, 0.0, 0.0)), Err("failure.d2".to_owned()));
    assert_eq!(key(jc(-0.1, 0.3, 0.0)), Err("failure.d1".to_owned()));
    assert_eq!(key(jc(0.13, 0.13, -1.0)), Err("failure.d5".to_owned()));
}

#[test]
fn failure_reads_from_toml() {
    let text = r#"
        density = 2780.0
        shear_modulus = 28.6e9
        specific_heat = 875.0
        reference_temperature = 293.0
        eos = { type = "linear", bulk_modulus = 70e9 }
        strength = { type = "elastic_perfectly_plastic", yield_stress = 300e6 }
        failure = { type = "johnson_cook", d1 = 0.13, d2 = 0.13, d3 = -1.5, d4 = 0.011, d5 = 0.0, reference_strain_rate = 1.0 }
    "#;
    let m: Material = toml::from_str(text).expect("parse");
    assert_eq!(m.failure, johnson_cook_2024());
    let without: Material =
        toml::from_str(&text.replace("failure =", "# failure =")).expect("parse");
    assert_eq!(without.failure, Failure::None);
}
