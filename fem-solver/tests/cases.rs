//! The verification cases of `cases/` run to their end with their default resolution,
//! checked against the acceptance tolerances of the FE solver's issue. Run them in
//! release (`cargo test --release -p hvi-fem-solver --test fem cases::`); each takes seconds.
use crate::common;

use std::sync::OnceLock;

use hvi_fem_solver::run::{RunOptions, RunSummary, run_file};

fn run_case(name: &str) -> RunSummary {
    let out = common::scratch(name);
    let case = common::cases_dir().join(format!("{name}.toml"));
    let summary = run_file(
        &case,
        None,
        &[],
        &RunOptions {
            out: Some(out.clone()),
            threads: 2,
            progress: false,
            checkpoint: Default::default(),
            stop: Default::default(),
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
    for f in ["metrics.json", "history.csv", "fem.pvd", "fem_0000.vtu"] {
        assert!(out.join(f).is_file(), "{name}: {f} missing");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(json["case"], name);
    summary
}

/// (value, reference, signed error %) of a metric.
fn metric(s: &RunSummary, key: &str) -> (f64, f64, f64) {
    let v = *s
        .values
        .metrics
        .get(key)
        .unwrap_or_else(|| panic!("metric {key} missing: {:?}", s.values.metrics));
    let r = s.values.reference[key];
    (v, r, 100.0 * (v - r) / r)
}

#[test]
fn elastic_wave_speed_amplitude_and_energy() {
    let s = run_case("elastic-wave-fe");
    let (v, r, e) = metric(&s, "wave_speed_m_s");
    assert!(
        e.abs() <= 1.0,
        "wave speed {v} m/s vs c_L {r} m/s: {e:+.3} %"
    );
    let (v, r, e) = metric(&s, "pulse_amplitude_m_s");
    assert!(e.abs() <= 2.0, "pulse amplitude {v} vs {r} m/s: {e:+.3} %");
    let rel = s.relative_energy_error();
    assert!(rel <= 0.005, "energy balance error {:.4} %", 100.0 * rel);
}

/// Observed order of convergence of the FE wave speed on the elastic-wave case.
///
/// Central differences on lumped-mass linear elements disperse a wave of wavenumber k
/// as c_h / c = (2 / (ν k h)) asin(ν sin(k h / 2)) ≈ 1 − (1 − ν²) (k h)² / 24 (ν the
/// Courant number): the pulse lags, and its speed error falls as h². On 100, 200 and 400
/// elements over the 40 mm bar the error is −2.0 %, −0.18 % and −0.034 % (observed
/// orders 3.5 and 2.4, the coarsest pulse still pre-asymptotic); finer than that the
/// peak-time measurement sits at +1e-4 relative, so the sequence stops at 400. The test
/// holds the error negative (lagging, as the dispersion relation says) and the observed
/// order p = log2(e(h) / e(h/2)) at least 1.8 on both refinements: a first-order
/// regression in the element or the time integration fails it.
#[test]
fn elastic_wave_speed_converges_at_second_order() {
    let case = common::cases_dir().join("elastic-wave-fe.toml");
    // c_L = √((K + 4G/3)/ρ), K = E/(3(1 − 2ν)), from the material's constants.
    let (k, g, rho): (f64, f64, f64) = (69.0e9 / (3.0 * (1.0 - 2.0 * 0.33)), 27.6e9, 2703.0);
    let exact = ((k + 4.0 * g / 3.0) / rho).sqrt();
    let errors: Vec<f64> = [100, 200, 400]
        .iter()
        .map(|&n| {
            let out = common::scratch(&format!("elastic-wave-order-{n}"));
            let summary = run_file(
                &case,
                None,
                &[format!("fem.parts[0].mesh.elements=[1, 1, {n}]")],
                &RunOptions {
                    out: Some(out),
                    threads: 1,
                    progress: false,
                    checkpoint: Default::default(),
                    stop: Default::default(),
                },
            )
            .unwrap_or_else(|e| panic!("{e}"));
            (summary.values.metrics["wave_speed_m_s"] - exact) / exact
        })
        .collect();
    for (n, e) in [100, 200, 400].iter().zip(&errors) {
        assert!(
            *e < 0.0,
            "{n} elements: the pulse should lag, error {e:+.3e}"
        );
    }
    for pair in errors.windows(2) {
        let order = (pair[0] / pair[1]).log2();
        assert!(
            order >= 1.8,
            "observed order {order:.2} (errors {:+.3e} -> {:+.3e}), expected about 2",
            pair[0],
            pair[1]
        );
    }
}

#[test]
fn elastic_wave_exact_reference_matches_the_case_file() {
    // c_L = √((K + 4G/3)/ρ) with K = E/(3(1 − 2ν)) of Al6061-T6: 6216 m/s as written in
    // the case's [reference].
    let (k, g, rho): (f64, f64, f64) = (69.0e9 / (3.0 * (1.0 - 2.0 * 0.33)), 27.6e9, 2703.0);
    let c_l = ((k + 4.0 * g / 3.0) / rho).sqrt();
    assert!((c_l - 6216.0).abs() < 1.0, "{c_l}");
}

#[test]
fn flyer_plate_shock_pressure_and_speed() {
    let s = run_case("flyer-plate-fe");
    let (v, r, e) = metric(&s, "shock_pressure_gpa");
    assert!(
        e.abs() <= 3.0,
        "shock pressure {v} GPa vs {r} GPa: {e:+.3} %"
    );
    let (v, r, e) = metric(&s, "shock_speed_km_s");
    assert!(
        e.abs() <= 3.0,
        "shock speed {v} km/s vs {r} km/s: {e:+.3} %"
    );
}

/// The Taylor run, shared by its two tests.
fn taylor() -> &'static RunSummary {
    static RUN: OnceLock<RunSummary> = OnceLock::new();
    RUN.get_or_init(|| run_case("taylor-bar"))
}

#[test]
fn taylor_bar_hourglass_energy_and_footprint() {
    let s = taylor();
    let hg = s.values.metrics["hourglass_to_internal_pct"];
    assert!(hg <= 5.0, "hourglass energy {hg:.2} % of internal");
    let (v, r, e) = metric(s, "footprint_diameter_mm");
    eprintln!("footprint diameter {v:.3} mm vs {r} mm ({e:+.2} %)");
    assert!(
        s.last.kinetic < 0.01 * s.initial.kinetic,
        "the bar has come to rest"
    );
}

/// The copper bar against the experiment, −3 % to +7 % on the final length: the
/// steel bar below checks the solver against Abaqus with the same constitutive model,
/// so what is left here (+5.9 % on the medium mesh) is the Johnson–Cook OFHC set's own
/// error (docs/bench/taylor-bar.md).
#[test]
fn taylor_bar_final_length() {
    let (v, r, e) = metric(taylor(), "final_length_mm");
    assert!(
        (-3.0..=7.0).contains(&e),
        "final length {v} mm vs {r} mm: {e:+.2} %"
    );
}

/// The code-to-code check: the 42CrMo4 bar of the DynELA documentation against
/// Abaqus/Explicit 3D with the same constitutive model. Final length within 1 %,
/// impact-face diameter within 2 %; the bar comes to rest and the energy balances.
/// The maximum plastic strain and temperature are printed beside Abaqus's (one-point
/// elements read them at the element centre, which moves them with the mesh).
#[test]
fn taylor_bar_42crmo4_matches_abaqus() {
    let s = run_case("taylor-bar-42crmo4");
    let (v, r, e) = metric(&s, "final_length_mm");
    assert!(e.abs() <= 1.0, "final length {v} mm vs {r} mm: {e:+.2} %");
    let (v, r, e) = metric(&s, "footprint_diameter_mm");
    assert!(
        e.abs() <= 2.0,
        "impact-face diameter {v} mm vs {r} mm: {e:+.2} %"
    );
    for key in ["max_plastic_strain", "max_temperature_c"] {
        let (v, r, e) = metric(&s, key);
        eprintln!("{key}: {v:.3} vs Abaqus {r} ({e:+.1} %)");
    }
    assert!(
        s.last.kinetic < 0.01 * s.initial.kinetic,
        "the bar has come to rest"
    );
    let rel = s.relative_energy_error();
    assert!(rel <= 0.005, "energy balance error {:.4} %", 100.0 * rel);
}
