//! Deviatoric update: radial return, elastic steps, melt, Jaumann objectivity, heating.
use crate::common;

use hvi_materials::tensor::{deviator, symmetric_part, to_matrix, von_mises};
use hvi_materials::{Heating, Material, Strength, StressPoint, Sym3, VelocityGradient};
use proptest::prelude::*;

/// Yield stress the update must use for this step (computed independently).
fn expected_yield(m: &Material, p: &StressPoint, l: &VelocityGradient, rho: f64, e: f64) -> f64 {
    let t = match m.heating {
        Heating::InternalEnergy => m.reference_temperature + e / m.specific_heat,
        Heating::ThermalEnergy => m.thermal_temperature(rho, e),
        Heating::PlasticWork => p.temperature,
    };
    let t_star = m.homologous_temperature(t);
    if t_star >= 1.0 {
        return 0.0;
    }
    let d = deviator(&symmetric_part(l));
    let rate = (2.0 / 3.0
        * (d[0] * d[0]
            + d[1] * d[1]
            + d[2] * d[2]
            + 2.0 * (d[3] * d[3] + d[4] * d[4] + d[5] * d[5])))
        .sqrt();
    match &m.strength {
        Strength::JohnsonCook(jc) => jc.flow_stress(p.plastic_strain, rate, t_star),
        Strength::ElasticPerfectlyPlastic { yield_stress } => *yield_stress,
        Strength::Elastic => f64::INFINITY,
        Strength::Hydrodynamic => 0.0,
    }
}

fn gradient() -> impl Strategy<Value = VelocityGradient> {
    prop::array::uniform3(prop::array::uniform3(-1e7..1e7f64))
}

fn stress() -> impl Strategy<Value = Sym3> {
    prop::array::uniform6(-8e8..8e8f64).prop_map(|s| deviator(&s))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn radial_return_never_leaves_the_yield_surface(
        name in prop::sample::select(vec!["Al6061-T6", "Al2024-T3", "OFHC-Cu", "epp"]),
        heating in prop::sample::select(vec![
            Heating::InternalEnergy, Heating::ThermalEnergy, Heating::PlasticWork,
        ]),
        l in gradient(),
        s in stress(),
        dt in 0.0..1e-6f64,
        eps in 0.0..3.0f64,
        temperature in 250.0..1500.0f64,
        e in -1e5..8e5f64,
        rho_ratio in 0.7..1.5f64,
    ) {
        let mut m = if name == "epp" {
            let mut m = common::material("Al6061-T6");
            m.strength = Strength::ElasticPerfectlyPlastic { yield_stress: 290e6 };
            m
        } else {
            common::material(name)
        };
        m.heating = heating;
        let mut p = StressPoint { deviatoric: s, plastic_strain: eps, temperature, damage: 0.0, failed: false };
        let before = p;
        let rho = m.density * rho_ratio;
        let sigma_y = expected_yield(&m, &p, &l, rho, e);
        let work = m.update_deviatoric(&mut p, &l, dt, rho, e, 0.0);

        let vm = von_mises(&p.deviatoric);
        prop_assert!(vm <= sigma_y * (1.0 + 1e-12), "σvm {vm} > σy {sigma_y}");
        prop_assert!(p.deviatoric.iter().all(|x| x.is_finite()));
        prop_assert!(p.deviatoric[0] + p.deviatoric[1] + p.deviatoric[2] <= 1e-9 * (1.0 + vm));
        prop_assert!(work >= 0.0 && work.is_finite());
        let d_eps = p.plastic_strain - before.plastic_strain;
        prop_assert!(d_eps >= 0.0);
        prop_assert!((work - sigma_y * d_eps / rho).abs() <= 1e-9 * work.max(1e-300));
        match m.heating {
            Heating::InternalEnergy => prop_assert_eq!(
                p.temperature, m.reference_temperature + e / m.specific_heat),
            Heating::ThermalEnergy => prop_assert_eq!(p.temperature, m.thermal_temperature(rho, e)),
            Heating::PlasticWork => prop_assert!(
                (p.temperature - before.temperature - work / m.specific_heat).abs()
                    <= 1e-9 * before.temperature),
        }
        if d_eps > 0.0 {
            // A plastic step ends on the surface.
            prop_assert!((vm - sigma_y).abs() <= 1e-12 * sigma_y.max(1.0), "{vm} vs {sigma_y}");
        }
    }
}

fn al6061() -> Material {
    common::material("Al6061-T6")
}

#[test]
fn elastic_step_below_yield_is_two_g_d_dev_dt() {
    let m = al6061();
    let mut p = m.initial_point();
    let l = [[1e3, 2e2, -5e2], [-1e2, -3e2, 4e2], [7e2, 0.0, 5e2]];
    let dt = 1e-8;
    let work = m.update_deviatoric(&mut p, &l, dt, m.density, 0.0, 0.0);
    assert_eq!(work, 0.0);
    assert_eq!(p.plastic_strain, 0.0);
    let d = deviator(&symmetric_part(&l));
    for (i, (got, di)) in p.deviatoric.iter().zip(d).enumerate() {
        let want = 2.0 * m.shear_modulus * di * dt;
        assert!(
            (got - want).abs() <= 1e-13 * want.abs().max(1.0),
            "component {i}: {got} vs {want}"
        );
    }
    assert!(von_mises(&p.deviatoric) < 324.1e6);
}

#[test]
fn plastic_step_lands_on_the_surface_with_wilkins_increment() {
    let mut m = al6061();
    m.heating = Heating::PlasticWork;
    let mut p = m.initial_point();
    // Uniaxial-strain rate 1e5 /s for 1 µs: strain 0.1, far beyond yield (~0.5 %).
    let l = [[-1e5, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]];
    let dt = 1e-6;
    let sigma_y = expected_yield(&m, &p, &l, m.density, 0.0);
    let work = m.update_deviatoric(&mut p, &l, dt, m.density, 0.0, 0.0);
    let d = deviator(&symmetric_part(&l));
    let trial: Sym3 = d.map(|x| 2.0 * m.shear_modulus * x * dt);
    let j2 = von_mises(&trial);
    assert!((von_mises(&p.deviatoric) - sigma_y).abs() < 1e-9 * sigma_y);
    let d_eps = (j2 - sigma_y) / (3.0 * m.shear_modulus);
    assert!((p.plastic_strain - d_eps).abs() < 1e-12 * d_eps);
    // Direction kept (radial), magnitude scaled.
    for (got, t) in p.deviatoric.iter().zip(trial) {
        assert!((got - t * sigma_y / j2).abs() < 1e-12 * sigma_y);
    }
    assert!((work - sigma_y * d_eps / m.density).abs() < 1e-9 * work);
    let dt_heat = p.temperature - m.reference_temperature;
    assert!((dt_heat - work / m.specific_heat).abs() < 1e-9 * dt_heat);
    println!(
        "σy = {sigma_y:.4e} Pa, J2eq(trial) = {j2:.4e} Pa, Δεp = {d_eps:.5}, w = {work:.2} J/kg, ΔT = {dt_heat:.3} K"
    );
}

/// Taylor–Quinney: the same plastic step heats a β = 0.9 point by 0.9 of what it heats
/// a β = 1 point, and does not change the stress or the plastic work.
#[test]
fn the_taylor_quinney_fraction_of_the_plastic_work_heats() {
    let mut full = al6061();
    full.heating = Heating::PlasticWork;
    let partial = Material {
        taylor_quinney: 0.9,
        ..full.clone()
    };
    partial
        .validate()
        .expect("β = 0.9 with plastic-work heating");
    let l = [[-1e5, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]];
    let (mut p, mut q) = (full.initial_point(), partial.initial_point());
    let w_full = full.update_deviatoric(&mut p, &l, 1e-6, full.density, 0.0, 0.0);
    let w_partial = partial.update_deviatoric(&mut q, &l, 1e-6, full.density, 0.0, 0.0);
    assert!(w_full > 0.0);
    assert_eq!((w_full, p.deviatoric), (w_partial, q.deviatoric));
    let rise = |point: &StressPoint| point.temperature - full.reference_temperature;
    assert!((rise(&q) - 0.9 * rise(&p)).abs() <= 1e-12 * rise(&p));
    // The internal-energy heatings take all the plastic work: β ≠ 1 is refused.
    let refused = Material {
        heating: Heating::InternalEnergy,
        ..partial.clone()
    };
    assert_eq!(refused.validate().unwrap_err().key, "taylor_quinney");
    let out_of_range = Material {
        taylor_quinney: 1.2,
        ..partial
    };
    assert_eq!(out_of_range.validate().unwrap_err().key, "taylor_quinney");
}

#[test]
fn molten_points_carry_no_deviatoric_stress() {
    let m = al6061();
    let tm = m.melt_temperature.unwrap();
    let e_melt = m.specific_heat * (tm - m.reference_temperature);
    let l = [[1e4, 3e3, 0.0], [0.0, -2e4, 0.0], [0.0, 0.0, 1e4]];
    let mut p = m.initial_point();
    p.deviatoric = [1e8, -5e7, -5e7, 2e7, 0.0, 0.0];
    p.plastic_strain = 0.2;
    // Just below melt the point still has strength…
    let mut q = p;
    m.update_deviatoric(&mut q, &l, 1e-8, m.density, 0.99 * e_melt, 0.0);
    assert!(von_mises(&q.deviatoric) > 0.0);
    // …at and above it none, and no plastic strain is added.
    for e in [e_melt, 1.5 * e_melt, 1e7] {
        let mut q = p;
        let w = m.update_deviatoric(&mut q, &l, 1e-8, m.density, e, 0.0);
        assert_eq!(q.deviatoric, [0.0; 6], "e = {e}");
        assert_eq!(q.plastic_strain, 0.2);
        assert_eq!(w, 0.0);
        assert!(q.temperature >= tm * (1.0 - 1e-12));
    }
    // Same through plastic-work heating with a carried temperature above melt.
    let mut pw = m.clone();
    pw.heating = Heating::PlasticWork;
    let mut q = p;
    q.temperature = tm + 1.0;
    pw.update_deviatoric(&mut q, &l, 1e-8, m.density, 0.0, 0.0);
    assert_eq!(q.deviatoric, [0.0; 6]);
    // And for an elastic–perfectly plastic material.
    let mut epp = m.clone();
    epp.strength = Strength::ElasticPerfectlyPlastic { yield_stress: 1e9 };
    let mut q = p;
    epp.update_deviatoric(&mut q, &l, 1e-8, m.density, 2.0 * e_melt, 0.0);
    assert_eq!(q.deviatoric, [0.0; 6]);
}

#[test]
fn hydrodynamic_and_elastic_strength() {
    let mut m = al6061();
    m.strength = Strength::Hydrodynamic;
    let l = [[1e5, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]];
    let mut p = m.initial_point();
    p.deviatoric = [1e8, -5e7, -5e7, 0.0, 0.0, 0.0];
    assert_eq!(
        m.update_deviatoric(&mut p, &l, 1e-6, m.density, 0.0, 0.0),
        0.0
    );
    assert_eq!(p.deviatoric, [0.0; 6]);

    m.strength = Strength::Elastic;
    let mut p = m.initial_point();
    assert_eq!(
        m.update_deviatoric(&mut p, &l, 1e-6, m.density, 0.0, 0.0),
        0.0
    );
    let want = 2.0 * m.shear_modulus * (2.0 / 3.0) * 1e5 * 1e-6;
    assert!((p.deviatoric[0] - want).abs() < 1e-9 * want);
    assert!(von_mises(&p.deviatoric) > 1e9, "elastic never yields");
    assert_eq!(p.plastic_strain, 0.0);
}

/// R S Rᵀ for a rotation by `angle` about z.
fn rotate_z(s: &Sym3, angle: f64) -> [[f64; 3]; 3] {
    let (sn, cs) = angle.sin_cos();
    let r = [[cs, -sn, 0.0], [sn, cs, 0.0], [0.0, 0.0, 1.0]];
    let a = to_matrix(s);
    let mut out = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            for k in 0..3 {
                for l in 0..3 {
                    out[i][j] += r[i][k] * a[k][l] * r[j][l];
                }
            }
        }
    }
    out
}

#[test]
fn jaumann_rate_is_objective_under_pure_spin() {
    // Rigid rotation about z at ω: v = ω × x, L = [[0, −ω, 0], [ω, 0, 0], [0, 0, 0]].
    let m = al6061();
    let omega = 1e5;
    let l = [[0.0, -omega, 0.0], [omega, 0.0, 0.0], [0.0, 0.0, 0.0]];
    let s0: Sym3 = [2e8, -1e8, -1e8, 5e7, 3e7, -2e7];
    let vm0 = von_mises(&s0);
    assert!(vm0 < 324.1e6, "stay elastic");

    // One step: S changes only by the rotation terms, |S| preserved to O((ω dt)²).
    let mut p = m.initial_point();
    p.deviatoric = s0;
    let dt = 1e-9;
    m.update_deviatoric(&mut p, &l, dt, m.density, 0.0, 0.0);
    assert_ne!(p.deviatoric, s0);
    let rel = von_mises(&p.deviatoric) / vm0 - 1.0;
    // |S*|² = |S|² + dt²|WS − SW|² and |WS − SW| ≤ 2ω|S|.
    assert!(rel >= 0.0 && rel < 2.0 * (omega * dt).powi(2), "{rel}");
    assert_eq!(p.plastic_strain, 0.0);

    // A quarter turn in 20 000 steps: S follows R S Rᵀ (first-order in ω dt).
    let steps = 20_000;
    let dt = std::f64::consts::FRAC_PI_2 / omega / steps as f64;
    let mut p = m.initial_point();
    p.deviatoric = s0;
    for _ in 0..steps {
        m.update_deviatoric(&mut p, &l, dt, m.density, 0.0, 0.0);
    }
    let want = rotate_z(&s0, std::f64::consts::FRAC_PI_2);
    let got = to_matrix(&p.deviatoric);
    for i in 0..3 {
        for j in 0..3 {
            assert!(
                (got[i][j] - want[i][j]).abs() < 2e-4 * vm0,
                "({i},{j}): {} vs {}",
                got[i][j],
                want[i][j]
            );
        }
    }
    // xx and yy swapped: the uniaxial part has turned with the body.
    assert!((p.deviatoric[1] - s0[0]).abs() < 2e-4 * vm0);
    let drift = von_mises(&p.deviatoric) / vm0 - 1.0;
    println!("quarter turn, {steps} steps: von Mises drift {drift:.3e}");
    // Explicit (forward-Euler) Jaumann grows |S| by at most 2(ω dt)² per step.
    let bound = 2.0 * (omega * dt).powi(2) * steps as f64;
    assert!((0.0..bound).contains(&drift), "{drift} vs {bound}");
}

#[test]
fn failed_points_have_no_deviatoric_stress() {
    let m = al6061();
    let mut p = m.initial_point();
    p.failed = true;
    p.deviatoric = [1e8, -5e7, -5e7, 0.0, 0.0, 0.0];
    let l = [[1e5, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]];
    assert_eq!(
        m.update_deviatoric(&mut p, &l, 1e-7, m.density, 0.0, 0.0),
        0.0
    );
    assert_eq!(p.deviatoric, [0.0; 6]);
    assert_eq!(p.plastic_strain, 0.0);
}

#[test]
fn thermal_energy_heating_does_not_count_the_energy_of_compression_as_heat() {
    let mut m = common::material("Al2024-T3");
    m.heating = Heating::ThermalEnergy;
    let eos = match &m.eos {
        hvi_materials::Eos::MieGruneisen(mg) => mg.clone(),
        hvi_materials::Eos::Linear { .. } => unreachable!("Al2024-T3 is Mie–Grüneisen"),
    };
    // The Hugoniot state of Al on Al at 2.9 km/s: up = 1.45 km/s, Us = C + S1·up,
    // ρ = ρ0 Us/(Us − up), e = up²/2 (Rankine–Hugoniot).
    let up = 1450.0;
    let us = eos.c + eos.s1 * up;
    let rho = m.density * us / (us - up);
    let e = 0.5 * up * up;
    let hugoniot = m.thermal_temperature(rho, e);
    let internal = m.reference_temperature + e / m.specific_heat;
    // The shock's entropy heats: above the isentrope's temperature, below T0 + e/cp.
    let (e_s, ratio) = m.eos.reference_isentrope(m.density, rho);
    let isentrope = m.reference_temperature * ratio;
    assert!(
        e_s > 0.5 * e && e_s < e,
        "e_s = {e_s} J/kg against e = {e} J/kg"
    );
    assert!(isentrope > m.reference_temperature && hugoniot > isentrope);
    assert!(hugoniot < m.melt_temperature.unwrap() && internal > 1400.0);
    println!(
        "29 GPa Hugoniot: T = {hugoniot:.0} K (isentrope {isentrope:.0} K), T0 + e/cp = {internal:.0} K"
    );
    // At the reference density the two forms agree, and a point on the isentrope stays
    // at the isentrope's temperature.
    assert_eq!(m.thermal_temperature(m.density, e), internal);
    assert_eq!(m.thermal_temperature(rho, e_s), isentrope);
    // The strength follows: at 29 GPa the point keeps part of its yield stress, where
    // T0 + e/cp melts it.
    let l = [[-1e6, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]];
    let mut p = m.initial_point();
    m.update_deviatoric(&mut p, &l, 1e-7, rho, e, 3e10);
    assert!(von_mises(&p.deviatoric) > 0.0);
    m.heating = Heating::InternalEnergy;
    let mut q = m.initial_point();
    m.update_deviatoric(&mut q, &l, 1e-7, rho, e, 3e10);
    assert_eq!(q.deviatoric, [0.0; 6]);
}
