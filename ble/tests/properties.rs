//! Properties over random shields and impacts, for every option set: d_c is finite and
//! positive, continuous at the regime bounds, non-decreasing in the rear-wall thickness
//! and yield stress, the verdict is d ≥ d_c, the obliquity limit holds, and V_LV is the
//! fragmentation onset of the just-perforating projectile.
use proptest::prelude::*;

use crate::common;

use hvi_ble::equations;
use hvi_ble::{Formulation, JscWhipple, Projectile, ProjectileMass, ShatterOnset, WhippleShield};

/// Every combination of the options.
fn option_sets() -> Vec<JscWhipple> {
    let mut sets = Vec::new();
    for formulation in [
        Formulation::RyanChristiansen2011,
        Formulation::RyanSchonberg2024,
    ] {
        for projectile_mass in [ProjectileMass::Sphere, ProjectileMass::PyBlossum] {
            for shatter_onset in [ShatterOnset::Piekutowski, ShatterOnset::Capped] {
                sets.push(JscWhipple {
                    formulation,
                    projectile_mass,
                    shatter_onset,
                });
            }
        }
    }
    sets
}

/// Shields from thin foil bumpers to thick plates, metals from magnesium to steel.
fn shield() -> impl Strategy<Value = WhippleShield> {
    (
        0.1e-3..4.0e-3f64,
        1700.0..8000.0f64,
        0.3e-3..8.0e-3f64,
        1700.0..8000.0f64,
        100.0e6..900.0e6f64,
        10.0e-3..300.0e-3f64,
    )
        .prop_map(|(tb, rb, tw, rw, sigma, s)| WhippleShield {
            bumper_thickness_m: tb,
            bumper_density_kg_m3: rb,
            rear_wall_thickness_m: tw,
            rear_wall_density_kg_m3: rw,
            rear_wall_yield_stress_pa: sigma,
            spacing_m: s,
        })
}

/// Projectiles from 0.3 to 25 km/s at 0 to 90°.
fn projectile() -> impl Strategy<Value = Projectile> {
    (
        1000.0..8000.0f64,
        300.0..25000.0f64,
        0.0..std::f64::consts::FRAC_PI_2,
    )
        .prop_map(|(density, v, angle)| Projectile {
            density_kg_m3: density,
            velocity_m_s: v,
            impact_angle_rad: angle,
        })
}

/// d_c (m) of `ble` at speed `v` (m/s), the rest of `projectile` kept.
fn at_speed(ble: &JscWhipple, s: &WhippleShield, projectile: &Projectile, v: f64) -> f64 {
    let p = Projectile {
        velocity_m_s: v,
        ..*projectile
    };
    ble.critical_diameter_m(s, &p).unwrap()
}

proptest! {
    #[test]
    fn the_critical_diameter_is_finite_and_positive(s in shield(), p in projectile()) {
        for ble in option_sets() {
            let d = ble.critical_diameter_m(&s, &p).unwrap();
            prop_assert!(d.is_finite() && d > 0.0, "{ble:?}: {d}");
        }
    }

    #[test]
    fn the_critical_diameter_is_continuous_at_both_regime_bounds(s in shield(), p in projectile()) {
        for ble in option_sets() {
            let t = ble.transitions(&s, p.density_kg_m3, p.impact_angle_rad).unwrap();
            prop_assume!(t.low_velocity_m_s < t.hypervelocity_m_s);
            for bound in [t.low_velocity_m_s, t.hypervelocity_m_s] {
                let below = at_speed(&ble, &s, &p, bound * (1.0 - 1e-10));
                let above = at_speed(&ble, &s, &p, bound * (1.0 + 1e-10));
                prop_assert!(
                    common::relative_difference(above, below) < 1e-7,
                    "{ble:?} at {bound} m/s: {below} → {above}"
                );
            }
        }
    }

    #[test]
    fn a_thicker_or_stronger_rear_wall_raises_the_critical_diameter(
        s in shield(),
        p in projectile(),
        factor in 1.0..3.0f64,
    ) {
        for ble in option_sets() {
            let d = ble.critical_diameter_m(&s, &p).unwrap();
            let thicker = WhippleShield { rear_wall_thickness_m: s.rear_wall_thickness_m * factor, ..s };
            let stronger = WhippleShield { rear_wall_yield_stress_pa: s.rear_wall_yield_stress_pa * factor, ..s };
            for (name, changed) in [("thickness", thicker), ("yield", stronger)] {
                let d_changed = ble.critical_diameter_m(&changed, &p).unwrap();
                prop_assert!(d_changed >= d * (1.0 - 1e-12), "{ble:?}, {name} × {factor}: {d} → {d_changed}");
            }
        }
    }

    #[test]
    fn the_verdict_is_d_at_least_d_c(s in shield(), p in projectile(), scale in 0.2..5.0f64) {
        for ble in option_sets() {
            let d_c = ble.critical_diameter_m(&s, &p).unwrap();
            prop_assert!(ble.perforates(&s, &p, d_c).unwrap());
            prop_assert!(!ble.perforates(&s, &p, d_c * (1.0 - 1e-12)).unwrap());
            prop_assert_eq!(ble.perforates(&s, &p, d_c * scale).unwrap(), scale >= 1.0);
        }
    }

    #[test]
    fn obliquities_beyond_65_degrees_count_as_65(s in shield(), p in projectile(), extra in 0.0..25.0f64) {
        for ble in option_sets() {
            let at = |deg: f64| {
                ble.critical_diameter_m(&s, &Projectile { impact_angle_rad: deg.to_radians(), ..p }).unwrap()
            };
            prop_assert_eq!(at(65.0 + extra), at(65.0));
        }
    }

    #[test]
    fn the_ballistic_regime_ends_at_the_fragmentation_onset(s in shield(), p in projectile()) {
        // With the Piekutowski onset, V_LV is the first speed at which the projectile that
        // just perforates by the ballistic equation fragments: V cos θ ≥ V_sh(t_b/d_c).
        let ble = JscWhipple::default();
        let t = ble.transitions(&s, p.density_kg_m3, p.impact_angle_rad).unwrap();
        prop_assume!(t.low_velocity_m_s < t.hypervelocity_m_s);
        let cos = t.effective_angle_rad.cos();
        let inputs = equations::EquationInputs {
            bumper_thickness_cm: s.bumper_thickness_m * 100.0,
            bumper_density_g_cm3: s.bumper_density_kg_m3 / 1000.0,
            rear_wall_thickness_cm: s.rear_wall_thickness_m * 100.0,
            rear_wall_yield_ksi: s.rear_wall_yield_stress_pa / equations::PA_PER_KSI,
            spacing_cm: s.spacing_m * 100.0,
            projectile_density_g_cm3: p.density_kg_m3 / 1000.0,
            cos_angle: cos,
        };
        let fragments = |v: f64| {
            let d_cm = equations::ballistic_diameter_cm(&inputs, v / 1000.0);
            v * cos >= 1000.0 * equations::shatter_onset_normal_velocity_km_s(inputs.bumper_thickness_cm / d_cm)
        };
        prop_assert!(!fragments(t.low_velocity_m_s * (1.0 - 1e-9)));
        prop_assert!(fragments(t.low_velocity_m_s * (1.0 + 1e-9)));
        prop_assert!(t.low_velocity_m_s * cos >= 2600.0 * (1.0 - 1e-12));
    }

    #[test]
    fn in_the_ballistic_regime_a_faster_projectile_needs_to_be_smaller(s in shield(), p in projectile()) {
        for ble in option_sets() {
            let t = ble.transitions(&s, p.density_kg_m3, p.impact_angle_rad).unwrap();
            let v = p.velocity_m_s.min(t.low_velocity_m_s);
            let d = at_speed(&ble, &s, &p, v);
            let d_slower = at_speed(&ble, &s, &p, 0.9 * v);
            prop_assert!(d_slower > d);
        }
    }
}
