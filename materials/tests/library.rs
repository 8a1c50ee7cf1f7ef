//! The material library parses, validates and holds the numbers it claims.
use crate::common;

use hvi_materials::{Eos, Heating, Material, MieGruneisen, Spall, Strength};

#[test]
fn library_parses_and_every_material_validates() {
    let lib = common::library();
    for name in [
        "Al6061-T6",
        "Al6061-T6-elastic",
        "Al2024-T3",
        "OFHC-Cu",
        "42CrMo4",
    ] {
        let m = lib.get(name).unwrap_or_else(|| panic!("{name} missing"));
        assert!(!m.source.trim().is_empty(), "{name}: empty source");
        m.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    for (name, m) in &lib {
        m.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}

/// Only 42CrMo4 converts less than all the plastic work to heat; the others take their
/// temperature from the internal energy (β = 1 by default).
#[test]
fn the_taylor_quinney_coefficients_of_the_library() {
    let lib = common::library();
    for (name, m) in &lib {
        let expected = if name == "42CrMo4" { 0.9 } else { 1.0 };
        assert_eq!(m.taylor_quinney, expected, "{name}");
    }
    let steel = &lib["42CrMo4"];
    assert_eq!(steel.heating, Heating::PlasticWork);
    let (e, nu) = (steel.youngs_modulus.unwrap(), steel.poissons_ratio.unwrap());
    let Eos::Linear { bulk_modulus } = steel.eos else {
        panic!("linear EOS expected")
    };
    assert!((bulk_modulus - e / (3.0 * (1.0 - 2.0 * nu))).abs() < 1e-6 * bulk_modulus);
    assert!((steel.shear_modulus - e / (2.0 * (1.0 + nu))).abs() < 1e-6 * steel.shear_modulus);
}

#[test]
fn library_holds_the_reference_numbers() {
    let lib = common::library();
    let al = &lib["Al6061-T6"];
    assert_eq!(
        (al.density, al.shear_modulus, al.specific_heat),
        (2703.0, 27.6e9, 875.0)
    );
    assert_eq!(
        (al.reference_temperature, al.melt_temperature),
        (273.0, Some(792.0))
    );
    assert_eq!(
        al.eos,
        Eos::MieGruneisen(MieGruneisen {
            c: 5328.0,
            s1: 1.4,
            s2: 0.0,
            s3: 0.0,
            gamma0: 1.97,
            a: 0.48
        })
    );
    assert_eq!(al.spall, Spall::PressureCutoff { pressure: -1.2e9 });
    assert_eq!(al.heating, Heating::InternalEnergy);

    let el = &lib["Al6061-T6-elastic"];
    let Eos::Linear { bulk_modulus } = el.eos else {
        panic!("linear EOS expected")
    };
    let k = el.youngs_modulus.unwrap() / (3.0 * (1.0 - 2.0 * el.poissons_ratio.unwrap()));
    assert!((bulk_modulus - k).abs() < 1e-9 * k, "{bulk_modulus} vs {k}");
    assert_eq!(el.strength, al.strength);
    assert_eq!(
        (
            el.density,
            el.shear_modulus,
            el.youngs_modulus,
            el.poissons_ratio
        ),
        (
            al.density,
            al.shear_modulus,
            al.youngs_modulus,
            al.poissons_ratio
        )
    );

    let a2 = &lib["Al2024-T3"];
    let Strength::JohnsonCook(jc) = &a2.strength else {
        panic!()
    };
    assert_eq!(
        (jc.a, jc.b, jc.n, jc.c, jc.m),
        (369e6, 684e6, 0.73, 0.0083, 1.7)
    );
    assert_eq!(a2.spall, Spall::PressureCutoff { pressure: -1.2e9 });
    assert!(a2.source.contains("assumed"));

    let cu = &lib["OFHC-Cu"];
    assert_eq!(cu.spall, Spall::None);
    let Strength::JohnsonCook(jc) = &cu.strength else {
        panic!()
    };
    assert_eq!(
        (jc.a, jc.b, jc.n, jc.c, jc.m),
        (90e6, 292e6, 0.31, 0.025, 1.09)
    );
    // E and ν are derived from K = 129 GPa; check they give it back.
    let k = cu.youngs_modulus.unwrap() / (3.0 * (1.0 - 2.0 * cu.poissons_ratio.unwrap()));
    assert!((k - 129e9).abs() < 5e-3 * 129e9, "{k}");
}

#[test]
fn initial_point_and_homologous_temperature() {
    let al = common::material("Al6061-T6");
    let p = al.initial_point();
    assert_eq!(p.deviatoric, [0.0; 6]);
    assert_eq!(
        (p.plastic_strain, p.temperature, p.failed),
        (0.0, 273.0, false)
    );
    assert_eq!(al.homologous_temperature(273.0), 0.0);
    assert_eq!(al.homologous_temperature(200.0), 0.0);
    assert!((al.homologous_temperature(532.5) - 0.5).abs() < 1e-15);
    assert_eq!(al.homologous_temperature(792.0), 1.0);
    let mut no_melt = al.clone();
    no_melt.melt_temperature = None;
    assert_eq!(no_melt.homologous_temperature(5000.0), 0.0);
}

fn rejected(edit: impl FnOnce(&mut Material)) -> String {
    let mut m = common::material("Al6061-T6");
    edit(&mut m);
    let err = m.validate().expect_err("must be rejected");
    assert!(err.to_string().contains(&err.key), "{err}");
    err.key
}

#[test]
fn validation_names_the_offending_key() {
    assert_eq!(rejected(|m| m.density = 0.0), "density");
    assert_eq!(rejected(|m| m.density = f64::NAN), "density");
    assert_eq!(rejected(|m| m.shear_modulus = -1.0), "shear_modulus");
    assert_eq!(rejected(|m| m.specific_heat = 0.0), "specific_heat");
    assert_eq!(
        rejected(|m| m.reference_temperature = -5.0),
        "reference_temperature"
    );
    assert_eq!(
        rejected(|m| m.melt_temperature = Some(200.0)),
        "melt_temperature"
    );
    assert_eq!(rejected(|m| m.poissons_ratio = Some(0.5)), "poissons_ratio");
    assert_eq!(rejected(|m| m.youngs_modulus = Some(0.0)), "youngs_modulus");
    let mg = |f: fn(&mut MieGruneisen)| {
        move |m: &mut Material| {
            if let Eos::MieGruneisen(p) = &mut m.eos {
                f(p)
            }
        }
    };
    assert_eq!(rejected(mg(|p| p.c = -5328.0)), "eos.c");
    assert_eq!(rejected(mg(|p| p.s1 = f64::INFINITY)), "eos.s1");
    assert_eq!(rejected(mg(|p| p.gamma0 = -1.0)), "eos.gamma0");
    assert_eq!(rejected(mg(|p| p.a = f64::NAN)), "eos.a");
    assert_eq!(
        rejected(|m| m.eos = Eos::Linear { bulk_modulus: 0.0 }),
        "eos.bulk_modulus"
    );
    let jc = |f: fn(&mut hvi_materials::JohnsonCook)| {
        move |m: &mut Material| {
            if let Strength::JohnsonCook(p) = &mut m.strength {
                f(p)
            }
        }
    };
    assert_eq!(rejected(jc(|p| p.a = -1.0)), "strength.a");
    assert_eq!(rejected(jc(|p| p.n = 0.0)), "strength.n");
    assert_eq!(rejected(jc(|p| p.m = -1.0)), "strength.m");
    assert_eq!(
        rejected(jc(|p| p.reference_strain_rate = 0.0)),
        "strength.reference_strain_rate"
    );
    assert_eq!(
        rejected(|m| m.strength = Strength::ElasticPerfectlyPlastic { yield_stress: -1.0 }),
        "strength.yield_stress"
    );
    assert_eq!(
        rejected(|m| m.spall = Spall::PressureCutoff { pressure: 1e9 }),
        "spall.pressure"
    );
    assert_eq!(
        rejected(|m| m.spall = Spall::PrincipalStress { pressure: 0.0 }),
        "spall.pressure"
    );
    assert_eq!(
        rejected(|m| m.spall = Spall::PressureLimit { pressure: f64::NAN }),
        "spall.pressure"
    );
    // A fluid may have G = 0.
    let mut fluid = common::material("Al6061-T6");
    fluid.strength = Strength::Hydrodynamic;
    fluid.shear_modulus = 0.0;
    fluid.validate().unwrap();
}

#[test]
fn unknown_fields_and_tags_are_rejected() {
    let good = std::fs::read_to_string(common::LIBRARY).unwrap();
    let bad = good.replacen("s1 = 1.4,", "s1 = 1.4, s4 = 0.0,", 1);
    assert_ne!(bad, good);
    assert!(toml::from_str::<std::collections::BTreeMap<String, Material>>(&bad).is_err());
    let bad = good.replacen("type = \"mie_gruneisen\"", "type = \"tillotson\"", 1);
    assert!(toml::from_str::<std::collections::BTreeMap<String, Material>>(&bad).is_err());
}
