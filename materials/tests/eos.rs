//! Mie–Grüneisen and linear EOS against the Rankine–Hugoniot relations and against finite
//! differences of themselves.
use crate::common;

use hvi_materials::{Eos, MieGruneisen};

fn mg(eos: &Eos) -> &MieGruneisen {
    match eos {
        Eos::MieGruneisen(mg) => mg,
        Eos::Linear { .. } => panic!("expected Mie–Grüneisen"),
    }
}

/// Hugoniot state of the EOS at compression μ: the pressure with e on the Rayleigh line
/// (e = ½ P η / ρ0), in closed form P = P_cold/(1 − (γ0 + aμ)η/2), and its energy.
fn hugoniot(eos: &Eos, rho0: f64, mu: f64) -> (f64, f64) {
    let p = mg(eos);
    let eta = mu / (1.0 + mu);
    let cold = eos.evaluate(rho0, rho0 * (1.0 + mu), 0.0).pressure;
    let pressure = cold / (1.0 - (p.gamma0 + p.a * mu) * eta / 2.0);
    (pressure, 0.5 * pressure * eta / rho0)
}

#[test]
fn mie_gruneisen_lies_on_the_us_up_hugoniot() {
    let al = common::material("Al6061-T6");
    let (rho0, p) = (al.density, mg(&al.eos).clone());
    for mu in [0.1, 0.2, 0.3] {
        let eta = mu / (1.0 + mu);
        let (pressure, e) = hugoniot(&al.eos, rho0, mu);

        // The closed form is the fixed point of P = EOS(ρ, ½Pη/ρ0).
        let mut fixed = 0.0;
        for _ in 0..200 {
            fixed = al
                .eos
                .evaluate(rho0, rho0 * (1.0 + mu), 0.5 * fixed * eta / rho0)
                .pressure;
        }
        let again = al.eos.evaluate(rho0, rho0 * (1.0 + mu), e).pressure;
        assert!(
            (fixed - pressure).abs() <= 1e-9 * pressure,
            "{fixed} vs {pressure}"
        );
        assert!(
            (again - pressure).abs() <= 1e-9 * pressure,
            "{again} vs {pressure}"
        );

        // Rankine–Hugoniot with Us = C + S1 up: P_H = ρ0C²η/(1 − S1η)².
        let exact = rho0 * p.c * p.c * eta / (1.0 - p.s1 * eta).powi(2);
        let err = (pressure - exact) / exact;
        println!(
            "μ = {mu}: P = {:.6} GPa, ρ0C²η/(1−S1η)² = {:.6} GPa, error {:+.3e}",
            pressure / 1e9,
            exact / 1e9,
            err
        );
        assert!(
            err.abs() < 5e-3,
            "μ = {mu}: {pressure} vs {exact} ({err:+e})"
        );

        // Mass and momentum jumps: P η = ρ0 up², Us = up/η, and Us = C + S1 up.
        let up = (pressure * eta / rho0).sqrt();
        let us = up / eta;
        let us_fit = p.c + p.s1 * up;
        println!("    up = {up:.3} m/s, Us = {us:.3} m/s, C + S1 up = {us_fit:.3} m/s");
        assert!((us - us_fit).abs() < 5e-3 * us_fit, "{us} vs {us_fit}");
        // Energy jump: e = ½ up².
        assert!((e - 0.5 * up * up).abs() < 1e-9 * e);
    }
}

#[test]
fn unsquared_denominator_would_miss_the_hugoniot() {
    // Guards the squared form: the paper's printed (unsquared) denominator is off by
    // several percent already at μ = 0.2, so a regression to it fails the test above.
    let al = common::material("Al6061-T6");
    let (rho0, p) = (al.density, mg(&al.eos).clone());
    let mu: f64 = 0.2;
    let (pressure, _) = hugoniot(&al.eos, rho0, mu);
    let den = 1.0 - (p.s1 - 1.0) * mu;
    let unsquared = pressure * den;
    let eta = mu / (1.0 + mu);
    let exact = rho0 * p.c * p.c * eta / (1.0 - p.s1 * eta).powi(2);
    assert!((unsquared - exact).abs() > 0.05 * exact);
}

#[test]
fn flyer_plate_hugoniot_pressure_at_one_km_per_s() {
    // docs/reference.md, Verification problems: symmetric Al 6061-T6 impact at 2 km/s:
    // up = 1 km/s, Us = 6.728 km/s, P = 18.19 GPa.
    let al = common::material("Al6061-T6");
    let p = mg(&al.eos);
    let up = 1000.0;
    let us = p.c + p.s1 * up;
    let eta = up / us;
    let rho = al.density / (1.0 - eta);
    let e = 0.5 * up * up; // Hugoniot energy jump
    let pressure = al.eos.evaluate(al.density, rho, e).pressure;
    let err = (pressure - 18.19e9) / 18.19e9;
    println!(
        "up = 1 km/s: Us = {us} m/s, P = {:.4} GPa (reference 18.19 GPa), error {err:+.3e}",
        pressure / 1e9
    );
    assert!(err.abs() < 5e-3, "{pressure}");
    assert!((us - 6728.0).abs() < 1e-9);
}

/// Central difference of P along de = (P/ρ²) dρ, the isentrope through (ρ, e).
fn isentropic_fd_c2(eos: &Eos, rho0: f64, rho: f64, e: f64) -> f64 {
    let p = eos.evaluate(rho0, rho, e).pressure;
    let h = 1e-5 * rho;
    let de = p / (rho * rho) * h;
    let plus = eos.evaluate(rho0, rho + h, e + de).pressure;
    let minus = eos.evaluate(rho0, rho - h, e - de).pressure;
    (plus - minus) / (2.0 * h)
}

#[test]
fn analytic_sound_speed_matches_finite_difference_on_both_branches() {
    let lib = common::library();
    for name in ["Al6061-T6", "Al2024-T3", "OFHC-Cu"] {
        let m = &lib[name];
        let c = mg(&m.eos).c;
        for ratio in [0.8, 0.9, 0.97, 1.03, 1.1, 1.3, 1.6, 2.0] {
            for e in [0.0, 2e5, 3e6] {
                let rho = m.density * ratio;
                let s = m.eos.evaluate(m.density, rho, e);
                let fd = isentropic_fd_c2(&m.eos, m.density, rho, e);
                assert!(
                    fd > (0.01 * c).powi(2),
                    "{name} {ratio} {e}: state below floor"
                );
                let c2 = s.sound_speed * s.sound_speed;
                assert!(
                    (c2 - fd).abs() < 1e-6 * fd,
                    "{name} ρ/ρ0 = {ratio}, e = {e}: analytic c² {c2} vs FD {fd}"
                );
            }
        }
        let s = m.eos.evaluate(m.density, m.density, 0.0);
        assert!((s.sound_speed - c).abs() < 1e-9 * c, "{name}: {s:?}");
        assert_eq!(s.pressure, 0.0);
    }
}

/// The LS-DYNA reference curve ρ0C²μ[1 + (1 − γ0/2)μ − (a/2)μ²]/D² with D unclamped.
fn ls_dyna_cold(m: &MieGruneisen, rho0: f64, mu: f64) -> f64 {
    let den = 1.0
        - (m.s1 - 1.0) * mu
        - m.s2 * mu * mu / (1.0 + mu)
        - m.s3 * mu.powi(3) / (1.0 + mu).powi(2);
    rho0 * m.c * m.c * mu * (1.0 + (1.0 - 0.5 * m.gamma0) * mu - 0.5 * m.a * mu * mu) / (den * den)
}

/// A pressure that falls under compression lets material collapse. Every library
/// material's pressure rises with ρ at fixed e out to 10 ρ0, follows the LS-DYNA form
/// up to its peak and continues from it without a jump.
#[test]
fn pressure_never_falls_under_compression() {
    for (name, m) in common::library() {
        let Eos::MieGruneisen(form) = &m.eos else {
            continue;
        };
        for e in [0.0, 3e6] {
            let mut last = f64::NEG_INFINITY;
            let mut followed_the_form_to = 0.0;
            for i in 0..=9000 {
                let mu = i as f64 * 1e-3;
                let p = m
                    .eos
                    .evaluate(m.density, m.density * (1.0 + mu), e)
                    .pressure;
                assert!(
                    p >= last,
                    "{name}, e = {e}: P falls from {last} to {p} at μ = {mu}"
                );
                let ls_dyna =
                    ls_dyna_cold(form, m.density, mu) + (form.gamma0 + form.a * mu) * m.density * e;
                if (p - ls_dyna).abs() <= 1e-12 * p.abs().max(1.0)
                    && followed_the_form_to >= mu - 1.5e-3
                {
                    followed_the_form_to = mu;
                }
                last = p;
            }
            // Al 2024-T3's curve peaks at μ = 1.62, 6061-T6's at 1.80 (a = 0.48); copper's
            // rises to its denominator's clamp near μ = 2.04.
            assert!(
                followed_the_form_to > 1.5,
                "{name}: LS-DYNA form only to μ = {followed_the_form_to}"
            );
        }
    }
}

#[test]
fn sound_speed_floor_in_strong_expansion() {
    let al = common::material("Al6061-T6");
    let c = mg(&al.eos).c;
    // Deep tension with negative energy: the raw c² is negative; the floor applies.
    let s = al.eos.evaluate(al.density, 0.1 * al.density, -5e6);
    assert!(s.sound_speed.is_finite());
    assert!((s.sound_speed - 0.01 * c).abs() < 1e-9 * c, "{s:?}");
}

#[test]
fn linear_eos_is_k_mu() {
    let m = common::material("Al6061-T6-elastic");
    let Eos::Linear { bulk_modulus: k } = m.eos else {
        panic!("Al6061-T6-elastic must use the linear EOS");
    };
    for ratio in [0.99, 1.0, 1.002] {
        let s = m.eos.evaluate(m.density, m.density * ratio, 1e6);
        assert!((s.pressure - k * (ratio - 1.0)).abs() <= 1e-6 * k * 1e-3);
        let c2 = k / (m.density * ratio);
        assert!((s.sound_speed * s.sound_speed - c2).abs() < 1e-12 * c2);
    }
}
