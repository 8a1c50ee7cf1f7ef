//! The SPH verification cases against their exact answers, through `coupler run`.
use hvi_e2e::{coupler, metric, metrics, scratch};

fn run(case: &str, name: &str, extra: &[&str]) -> serde_json::Value {
    let out = scratch(name);
    let out_s = out.to_string_lossy().into_owned();
    let mut args = vec!["run", case, "--out", &out_s, "--quiet"];
    args.extend_from_slice(extra);
    let o = coupler(&args);
    assert!(
        o.status.success(),
        "{case}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let m = metrics(&out);
    let _ = std::fs::remove_dir_all(&out);
    m
}

/// Symmetric flyer plate at 2 km/s: shock pressure and speed within 3 % of
/// P = 18.19 GPa and Us = 6.728 km/s.
#[test]
fn flyer_plate_sph_matches_hugoniot() {
    let m = run("cases/flyer-plate-sph.toml", "flyer", &[]);
    assert_hugoniot(&m);
    let energy = m["energy"]["relative_error"].as_f64().unwrap_or(f64::NAN);
    assert!(energy.abs() <= 0.02, "energy balance {energy}");
}

/// The same flyer plate with the compatible energy equation: the same shock state, and
/// the energy the kicks take out of the flyer all in the internal energy, to round-off.
#[test]
fn flyer_plate_sph_with_compatible_energy_matches_hugoniot_and_conserves_energy() {
    let m = run(
        "cases/flyer-plate-sph.toml",
        "flyer-compatible",
        &["--set", "sph.energy_equation=compatible"],
    );
    assert_hugoniot(&m);
    let energy = m["energy"]["relative_error"].as_f64().unwrap_or(f64::NAN);
    assert!(energy.abs() <= 1e-12, "energy balance {energy}");
}

fn assert_hugoniot(m: &serde_json::Value) {
    let (p, p_err) = metric(m, "shock_pressure_gpa");
    let (us, us_err) = metric(m, "shock_speed_km_s");
    assert!(
        p_err.is_some_and(|e| e.abs() <= 3.0),
        "shock pressure {p} GPa ({p_err:?} %)"
    );
    assert!(
        us_err.is_some_and(|e| e.abs() <= 3.0),
        "shock speed {us} km/s ({us_err:?} %)"
    );
    let (up, _) = metric(m, "shock_particle_velocity_km_s");
    assert!(
        (up - 1.0).abs() <= 0.03,
        "particle velocity {up} km/s, exact 1"
    );
}

/// Low-amplitude pulse in a uniaxial-strain bar: wave speed within 2 % of c_L.
#[test]
fn elastic_wave_sph_runs_at_longitudinal_speed() {
    let m = run("cases/elastic-wave-sph.toml", "wave", &[]);
    let (c, err) = metric(&m, "wave_speed_m_s");
    assert!(
        err.is_some_and(|e| e.abs() <= 2.0),
        "wave speed {c} m/s ({err:?} %)"
    );
    let energy = m["energy"]["relative_error"].as_f64().unwrap_or(f64::NAN);
    assert!(energy.abs() <= 0.01, "energy balance {energy}");
}
