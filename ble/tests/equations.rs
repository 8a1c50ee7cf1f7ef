//! The equations one by one: unit conversion, the regime formulas, F2*, the S/d = 30 gap,
//! the obliquity limit and the input checks.
use crate::common::{self, airbus_shield};

use hvi_ble::equations::{self, EquationInputs, PA_PER_KSI};
use hvi_ble::{
    BleError, Formulation, JscWhipple, ProjectileMass, Regime, WhippleShield, critical_diameter,
    perforates,
};

/// Equation inputs of pyBLOSSUM's fixture configuration (cm, g/cm³, ksi) at angle `deg`.
fn fixture_inputs(deg: f64) -> EquationInputs {
    EquationInputs {
        bumper_thickness_cm: 0.1,
        bumper_density_g_cm3: 2.77,
        rear_wall_thickness_cm: 0.2,
        rear_wall_yield_ksi: 72.954114,
        spacing_cm: 10.0,
        projectile_density_g_cm3: 2.7,
        cos_angle: deg.to_radians().cos(),
    }
}

#[test]
fn one_ksi_is_6_894757_mpa() {
    // 1 ksi = 1000 lbf / in² with lbf = 4.4482216152605 N and in = 0.0254 m.
    let exact = 1000.0 * 4.448_221_615_260_5 / (0.0254 * 0.0254);
    assert!(common::relative_difference(PA_PER_KSI, exact) < 1e-15);
    assert!(common::relative_difference(1.0e6 / PA_PER_KSI, 0.145038) < 2e-6);
}

#[test]
fn the_si_api_converts_to_the_equation_units() {
    // A ballistic-regime impact: d_c (m) is the ballistic equation in cm divided by 100.
    let shield = airbus_shield();
    let projectile = common::projectile(2780.0, 1500.0, 30.0);
    let limit = JscWhipple::default()
        .evaluate(&shield, &projectile)
        .unwrap();
    assert_eq!(limit.regime, Regime::Ballistic);
    let inputs = EquationInputs {
        bumper_thickness_cm: 0.08,
        bumper_density_g_cm3: 2.78,
        rear_wall_thickness_cm: 0.08,
        rear_wall_yield_ksi: 369.0e6 / PA_PER_KSI,
        spacing_cm: 6.0,
        projectile_density_g_cm3: 2.78,
        cos_angle: 30f64.to_radians().cos(),
    };
    let expected = equations::ballistic_diameter_cm(&inputs, 1.5) / 100.0;
    assert!(common::relative_difference(limit.critical_diameter_m, expected) < 1e-12);
}

#[test]
fn the_ballistic_equation_by_hand() {
    // t_w (σ/40)^½ + t_b = 0.2 × (72.954114/40)^½ + 0.1; 0.6 × 2.7^½ × 3^(2/3) at 0°, 3 km/s.
    let i = fixture_inputs(0.0);
    let numerator = 0.2 * (72.954114f64 / 40.0).sqrt() + 0.1;
    let denominator = 0.6 * 2.7f64.sqrt() * 3f64.powf(2.0 / 3.0);
    let expected = (numerator / denominator).powf(18.0 / 19.0);
    assert!(
        common::relative_difference(equations::ballistic_diameter_cm(&i, 3.0), expected) < 1e-14
    );
}

#[test]
fn the_constant_3_918_is_the_nno_equation_with_the_sphere_mass() {
    let derived = (0.16 * (std::f64::consts::PI / 6.0).cbrt()).powf(-2.0 / 3.0);
    assert!((derived - 3.918).abs() < 5e-4, "{derived}");
    // With F2* = 1, d_c = D_0 is exactly the diameter for which the NNO wall equals t_w.
    let i = fixture_inputs(30.0);
    let d0 = equations::hypervelocity_base_diameter_cm(&i, 9.0);
    let wall = equations::nno_wall_thickness_cm(&i, d0, 9.0, ProjectileMass::Sphere);
    assert!(common::relative_difference(wall, 0.2) < 2e-4, "{wall}");
}

#[test]
fn f2_star_runs_from_the_shield_ratio_to_one() {
    let mut i = fixture_inputs(0.0);
    let (d, v) = (0.5, 7.0);
    for formulation in [
        Formulation::RyanChristiansen2011,
        Formulation::RyanSchonberg2024,
    ] {
        for mass in [ProjectileMass::Sphere, ProjectileMass::PyBlossum] {
            let crit = equations::critical_bumper_ratio(&i, d, formulation);
            let r = equations::shield_ratio(&i, d, v, mass);
            // No bumper: F2* = r_S/D.
            i.bumper_thickness_cm = 1e-12;
            let bare = equations::f2_star(&i, d, v, formulation, mass);
            assert!(common::relative_difference(bare, r) < 1e-9);
            // The critical bumper and thicker: 1; just below it: 1 + O(ε²).
            for ratio in [1.0, 1.5, 4.0] {
                i.bumper_thickness_cm = ratio * crit * d;
                assert_eq!(equations::f2_star(&i, d, v, formulation, mass), 1.0);
            }
            i.bumper_thickness_cm = (1.0 - 1e-4) * crit * d;
            let below = equations::f2_star(&i, d, v, formulation, mass);
            assert!((below - 1.0).abs() < 1e-6 * r, "{below}");
            // Half the critical bumper: the quadratic form.
            i.bumper_thickness_cm = 0.5 * crit * d;
            let half = equations::f2_star(&i, d, v, formulation, mass);
            let quadratic = r - 2.0 * 0.5 * (r - 1.0) + 0.25 * (r - 1.0);
            assert!(common::relative_difference(half, quadratic) < 1e-12);
            i.bumper_thickness_cm = 0.1;
        }
    }
}

#[test]
fn the_shield_ratio_does_not_depend_on_the_yield_stress_and_scales_with_the_mass() {
    let mut i = fixture_inputs(20.0);
    let r = equations::shield_ratio(&i, 0.4, 7.0, ProjectileMass::Sphere);
    let r_pyblossum = equations::shield_ratio(&i, 0.4, 7.0, ProjectileMass::PyBlossum);
    assert!(common::relative_difference(r_pyblossum / r, (4.0f64 / 3.0).cbrt()) < 1e-12);
    i.rear_wall_yield_ksi *= 3.0;
    let r_strong = equations::shield_ratio(&i, 0.4, 7.0, ProjectileMass::Sphere);
    assert!(common::relative_difference(r_strong, r) < 1e-12);
}

#[test]
fn the_critical_bumper_ratio_of_each_formulation() {
    let i = fixture_inputs(0.0); // S = 10 cm, ρ_p/ρ_b = 2.7/2.77
    let original =
        |d: f64| equations::critical_bumper_ratio(&i, d, Formulation::RyanChristiansen2011);
    let modified = |d: f64| equations::critical_bumper_ratio(&i, d, Formulation::RyanSchonberg2024);
    let density_ratio = 2.7 / 2.77;
    assert_eq!(original(10.0 / 30.0), 0.20); // S/d = 30 is the far side
    assert_eq!(original(10.0 / 29.999), 0.25);
    assert_eq!(original(10.0 / 40.0), 0.20);
    assert!(common::relative_difference(modified(10.0 / 40.0), 0.20 * density_ratio) < 1e-15);
    assert!(common::relative_difference(modified(10.0 / 15.0), 0.25 * density_ratio) < 1e-15);
    assert!(common::relative_difference(modified(10.0 / 22.5), 0.225 * density_ratio) < 1e-12);
    // Continuous at S/d = 15 and 30.
    for ratio in [15.0, 30.0] {
        let (below, above) = (
            modified(10.0 / (ratio * (1.0 - 1e-12))),
            modified(10.0 / (ratio * (1.0 + 1e-12))),
        );
        assert!((below - above).abs() < 1e-10, "{ratio}: {below} {above}");
    }
}

#[test]
fn a_thick_bumper_leaves_the_undrated_hypervelocity_equation() {
    // t_b/d ≥ 0.25 everywhere: F2* = 1 and d_c = D_0 ∝ (V cos θ)^(−2/3).
    let mut i = fixture_inputs(30.0);
    i.bumper_thickness_cm = 0.5;
    for formulation in [
        Formulation::RyanChristiansen2011,
        Formulation::RyanSchonberg2024,
    ] {
        let at = |v: f64| {
            equations::hypervelocity_diameter_cm(&i, v, v, formulation, ProjectileMass::Sphere)
        };
        let d0 = equations::hypervelocity_base_diameter_cm(&i, 10.0);
        assert!(common::relative_difference(at(10.0), d0) < 1e-14);
        assert!(common::relative_difference(at(20.0) / at(10.0), 0.5f64.powf(2.0 / 3.0)) < 1e-13);
    }
}

#[test]
fn the_hypervelocity_diameter_solves_its_implicit_equation() {
    for (deg, v) in [(0.0, 7.0), (0.0, 15.0), (45.0, 12.0), (65.0, 20.0)] {
        let i = fixture_inputs(deg);
        for formulation in [
            Formulation::RyanChristiansen2011,
            Formulation::RyanSchonberg2024,
        ] {
            for mass in [ProjectileMass::Sphere, ProjectileMass::PyBlossum] {
                let d = equations::hypervelocity_diameter_cm(&i, v, v, formulation, mass);
                let f2 = equations::f2_star(&i, d, v, formulation, mass);
                let rhs = f2.powf(-2.0 / 3.0) * equations::hypervelocity_base_diameter_cm(&i, v);
                assert!(
                    common::relative_difference(d, rhs) < 1e-12,
                    "{deg} deg {v} km/s {formulation:?} {mass:?}: {d} vs {rhs}"
                );
            }
        }
    }
}

#[test]
fn the_gap_at_s_over_d_30_gives_s_over_30() {
    // pyBLOSSUM's test_reported_whipple_geometry_hits_the_diameter_gap: t_b = 0.065 cm,
    // t_w = 0.28 cm, S = 12.42 cm, σ = 40 ksi, ρ_p = 2.8, ρ_b = 2.7 g/cm³, 60°, 15 km/s;
    // pyBLOSSUM raises "no diameter root at the standoff/diameter = 30 switch (0.414 cm)".
    let i = EquationInputs {
        bumper_thickness_cm: 0.065,
        bumper_density_g_cm3: 2.7,
        rear_wall_thickness_cm: 0.28,
        rear_wall_yield_ksi: 40.0,
        spacing_cm: 12.42,
        projectile_density_g_cm3: 2.8,
        cos_angle: 0.5,
    };
    let v_hv = 14.0;
    let original = Formulation::RyanChristiansen2011;
    let d =
        equations::hypervelocity_diameter_cm(&i, 15.0, v_hv, original, ProjectileMass::PyBlossum);
    assert!(common::relative_difference(d, 12.42 / 30.0) < 1e-15, "{d}");
    // No root: F2*(d)^(−2/3) D_0 is above d just below the switch (no perforation) and
    // below d just above it (perforation).
    let d0 = equations::hypervelocity_base_diameter_cm(&i, 15.0);
    let predicted = |d: f64| {
        equations::f2_star(&i, d, v_hv, original, ProjectileMass::PyBlossum).powf(-2.0 / 3.0) * d0
    };
    let (below, above) = (d * (1.0 - 1e-12), d * (1.0 + 1e-12));
    assert!(predicted(below) > below);
    assert!(predicted(above) < above);
    // With the sphere mass r_S/D is 1.10 times smaller, and this impact has a root above S/30.
    let sphere =
        equations::hypervelocity_diameter_cm(&i, 15.0, v_hv, original, ProjectileMass::Sphere);
    let f2_sphere = equations::f2_star(&i, sphere, v_hv, original, ProjectileMass::Sphere);
    assert!(sphere > 12.42 / 30.0);
    assert!(common::relative_difference(sphere, f2_sphere.powf(-2.0 / 3.0) * d0) < 1e-12);
    // Through the SI API the verdict flips at S/30.
    let shield = WhippleShield {
        bumper_thickness_m: 0.065e-2,
        bumper_density_kg_m3: 2700.0,
        rear_wall_thickness_m: 0.28e-2,
        rear_wall_density_kg_m3: 2700.0,
        rear_wall_yield_stress_pa: 40.0 * PA_PER_KSI,
        spacing_m: 12.42e-2,
    };
    let projectile = common::projectile(2800.0, 15000.0, 60.0);
    let ble = JscWhipple::pyblossum(Formulation::RyanChristiansen2011);
    let d_c = ble.critical_diameter_m(&shield, &projectile).unwrap();
    assert!(common::relative_difference(d_c, 0.1242 / 30.0) < 1e-12);
    assert!(ble.perforates(&shield, &projectile, d_c).unwrap());
    assert!(
        !ble.perforates(&shield, &projectile, d_c * (1.0 - 1e-9))
            .unwrap()
    );
}

#[test]
fn a_thin_bumper_moves_the_shatter_onset_up() {
    // 0.2 mm bumper before a 3 mm wall: at 2.6 km/s the ballistic d_c is 2.1 mm, t_b/d < 0.16.
    let shield = WhippleShield {
        bumper_thickness_m: 0.2e-3,
        rear_wall_thickness_m: 3.0e-3,
        ..airbus_shield()
    };
    let t = JscWhipple::default()
        .transitions(&shield, 2780.0, 0.0)
        .unwrap();
    let capped = JscWhipple::pyblossum(Formulation::RyanChristiansen2011)
        .transitions(&shield, 2780.0, 0.0)
        .unwrap();
    assert_eq!(capped.low_velocity_m_s, 2600.0);
    assert!(t.low_velocity_m_s > 2700.0, "{}", t.low_velocity_m_s);
    // At V_LV the just-perforating projectile is at its fragmentation onset.
    let d = critical_diameter(
        &shield,
        &common::projectile(2780.0, t.low_velocity_m_s, 0.0),
    )
    .unwrap();
    let onset = equations::shatter_onset_normal_velocity_km_s(0.2e-3 / d) * 1000.0;
    assert!(common::relative_difference(onset, t.low_velocity_m_s) < 1e-9);
}

#[test]
fn the_regimes_and_their_bounds_scale_with_the_obliquity() {
    let shield = airbus_shield();
    for deg in [0.0f64, 30.0, 60.0] {
        let t = JscWhipple::default()
            .transitions(&shield, 2780.0, deg.to_radians())
            .unwrap();
        let cos = deg.to_radians().cos();
        assert!(common::relative_difference(t.hypervelocity_m_s, 7000.0 / cos) < 1e-12);
        assert!(common::relative_difference(t.low_velocity_m_s, 2600.0 / cos) < 1e-12);
        for (v, regime) in [
            (0.5 * t.low_velocity_m_s, Regime::Ballistic),
            (t.low_velocity_m_s, Regime::Ballistic),
            (
                0.5 * (t.low_velocity_m_s + t.hypervelocity_m_s),
                Regime::Shatter,
            ),
            (t.hypervelocity_m_s, Regime::Hypervelocity),
            (2.0 * t.hypervelocity_m_s, Regime::Hypervelocity),
        ] {
            let limit = JscWhipple::default()
                .evaluate(&shield, &common::projectile(2780.0, v, deg))
                .unwrap();
            assert_eq!(limit.regime, regime, "{deg} deg, {v} m/s");
        }
    }
}

#[test]
fn beyond_65_degrees_the_equation_is_evaluated_at_65() {
    let shield = airbus_shield();
    for v in [2000.0, 8000.0, 20000.0] {
        let at_65 = critical_diameter(&shield, &common::projectile(2780.0, v, 65.0)).unwrap();
        for deg in [70.0, 80.0, 90.0] {
            let d = critical_diameter(&shield, &common::projectile(2780.0, v, deg)).unwrap();
            assert_eq!(d, at_65);
        }
    }
}

#[test]
fn the_airbus_shield_is_perforated_by_the_5_mm_spheres_of_the_tests() {
    let shield = airbus_shield();
    for v in [2900.0, 5400.0, 7100.0] {
        let projectile = common::projectile(2780.0, v, 0.0);
        let d_c = critical_diameter(&shield, &projectile).unwrap();
        assert!(d_c > 0.5e-3 && d_c < 5.0e-3, "{v} m/s: {d_c} m");
        assert!(perforates(&shield, &projectile, 5.0e-3).unwrap());
        assert!(!perforates(&shield, &projectile, 0.5e-3).unwrap());
    }
}

#[test]
fn invalid_inputs_are_reported() {
    let shield = airbus_shield();
    let projectile = common::projectile(2780.0, 7000.0, 0.0);
    let bad_shields = [
        WhippleShield {
            bumper_thickness_m: 0.0,
            ..shield
        },
        WhippleShield {
            bumper_density_kg_m3: -1.0,
            ..shield
        },
        WhippleShield {
            rear_wall_thickness_m: f64::NAN,
            ..shield
        },
        WhippleShield {
            rear_wall_density_kg_m3: 0.0,
            ..shield
        },
        WhippleShield {
            rear_wall_yield_stress_pa: f64::INFINITY,
            ..shield
        },
        WhippleShield {
            spacing_m: -0.06,
            ..shield
        },
    ];
    for bad in bad_shields {
        assert!(matches!(
            critical_diameter(&bad, &projectile),
            Err(BleError::InvalidInput { .. })
        ));
    }
    for bad in [
        common::projectile(0.0, 7000.0, 0.0),
        common::projectile(2780.0, 0.0, 0.0),
        common::projectile(2780.0, 7000.0, -1.0),
        common::projectile(2780.0, 7000.0, 91.0),
        common::projectile(2780.0, f64::NAN, 0.0),
    ] {
        let error = critical_diameter(&shield, &bad).unwrap_err();
        assert!(error.to_string().contains("invalid"), "{error}");
    }
    assert!(perforates(&shield, &projectile, -1.0e-3).is_err());
}
