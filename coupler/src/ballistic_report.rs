//! What `coupler ballistic-limit` writes: `ballistic_limit.csv`, `tries.csv`,
//! `ballistic_limit.md` and `ballistic_limit.png` (d_c(V) with the BLE curve, the
//! Airbus tests and the bracketing runs).
use std::path::Path;

use hvi_plot::{LineChart, Series};

use super::{Limit, Projectile, StudyError, io};

/// An Airbus test of the shipped cases: speed (km/s), projectile diameter (mm), name.
#[derive(Clone, Debug, PartialEq)]
pub struct Test {
    /// Impact speed (km/s).
    pub velocity_km_s: f64,
    /// Projectile diameter (mm).
    pub diameter_mm: f64,
    /// The case's name.
    pub name: String,
}

/// The Airbus tests `whipple-2.9/5.4/7.1.toml` found beside `case` (all three
/// perforated the rear wall): their projectile diameters and speeds.
pub fn airbus_tests(case: &Path) -> Vec<Test> {
    let dir = case.parent().unwrap_or(Path::new("."));
    ["2.9", "5.4", "7.1"]
        .iter()
        .filter_map(|v| {
            let path = dir.join(format!("whipple-{v}.toml"));
            let loaded = hvi_case::load_with(
                &path,
                None,
                &[],
                &hvi_case::LoadOptions { allow_unsafe: true },
            )
            .ok()?;
            let p = Projectile::of(&loaded).ok()?;
            Some(Test {
                velocity_km_s: p.ble.projectile.velocity_m_s * 1e-3,
                diameter_mm: p.ble.diameter_m * 1e3,
                name: loaded.case.name,
            })
        })
        .collect()
}

fn opt(x: Option<f64>) -> String {
    x.map(|x| format!("{x:.4}")).unwrap_or_default()
}

/// `ballistic_limit.csv`: a row per velocity.
pub fn limits_csv(limits: &[Limit]) -> String {
    let mut s = String::from(
        "velocity_km_s,ble_critical_diameter_mm,no_perforation_mm,perforation_mm,\
         critical_diameter_mm,tries,converged\n",
    );
    for l in limits {
        s.push_str(&format!(
            "{},{:.4},{},{},{},{},{}\n",
            l.velocity_km_s,
            l.ble_mm,
            opt(l.no_perforation_mm),
            opt(l.perforation_mm),
            opt(l.critical_mm()),
            l.tries.len(),
            l.converged
        ));
    }
    s
}

/// `tries.csv`: every run of the study.
pub fn tries_csv(limits: &[Limit]) -> String {
    let mut s = String::from("velocity_km_s,diameter_mm,perforated,reused,dir\n");
    for t in limits.iter().flat_map(|l| &l.tries) {
        s.push_str(&format!(
            "{},{:.4},{},{},{}\n",
            t.velocity_km_s,
            t.diameter_mm,
            t.perforated,
            t.reused,
            t.dir.file_name().unwrap_or_default().to_string_lossy()
        ));
    }
    s
}

/// `ballistic_limit.md`: the table and the tries.
pub fn markdown(case: &str, tolerance: f64, limits: &[Limit], tests: &[Test]) -> String {
    let mut s = format!(
        "# Ballistic limit of {case}\n\nPer velocity, the projectile diameter bisected \
         between a run that did not perforate the rear wall (NP) and one that did (P), to \
         a bracket within {:.1} % of its midpoint (docs/cli.md, `coupler \
         ballistic-limit`); the BLE is the JSC Whipple equation (Ryan & Christiansen \
         2011).\n\n| V (km/s) | BLE d_c (mm) | largest NP (mm) | smallest P (mm) | \
         simulation d_c (mm) | sim / BLE | tries | converged |\n|---:|---:|---:|---:|---:|---:|---:|---|\n",
        100.0 * tolerance
    );
    for l in limits {
        let ratio = l.critical_mm().map(|d| d / l.ble_mm);
        s.push_str(&format!(
            "| {} | {:.3} | {} | {} | {} | {} | {} | {} |\n",
            l.velocity_km_s,
            l.ble_mm,
            opt(l.no_perforation_mm),
            opt(l.perforation_mm),
            opt(l.critical_mm()),
            ratio.map(|r| format!("{r:.3}")).unwrap_or_default(),
            l.tries.len(),
            if l.converged { "yes" } else { "no" }
        ));
    }
    if !tests.is_empty() {
        s.push_str("\nAirbus tests (all perforated the rear wall):");
        for t in tests {
            s.push_str(&format!(
                " {} ({} mm at {} km/s);",
                t.name, t.diameter_mm, t.velocity_km_s
            ));
        }
        s.pop();
        s.push_str(".\n");
    }
    s.push_str("\n## Tries\n\n| V (km/s) | d (mm) | verdict | reused | folder |\n|---:|---:|---|---|---|\n");
    for t in limits.iter().flat_map(|l| &l.tries) {
        s.push_str(&format!(
            "| {} | {:.4} | {} | {} | `{}` |\n",
            t.velocity_km_s,
            t.diameter_mm,
            if t.perforated { "P" } else { "NP" },
            if t.reused { "yes" } else { "no" },
            t.dir.file_name().unwrap_or_default().to_string_lossy()
        ));
    }
    s
}

/// Points drawn as lone markers: each followed by a gap, so no line joins them.
fn markers(name: &str, points: impl Iterator<Item = (f64, f64)>) -> Series {
    Series {
        name: name.to_owned(),
        points: points.flat_map(|p| [p, (f64::NAN, f64::NAN)]).collect(),
    }
}

/// `ballistic_limit.png`: the BLE's d_c(V) from 1 to 10 km/s (or the study's range),
/// the simulation's d_c, its P and NP runs, and the Airbus tests.
pub fn plot(
    path: &Path,
    case: &str,
    projectile: &Projectile,
    limits: &[Limit],
    tests: &[Test],
) -> Result<(), StudyError> {
    let top = limits
        .iter()
        .map(|l| l.velocity_km_s)
        .chain(tests.iter().map(|t| t.velocity_km_s))
        .fold(10.0_f64, f64::max);
    let ble = (0..=60)
        .filter_map(|k| {
            let v = 1.0 + (top - 1.0) * k as f64 / 60.0;
            projectile.ble_mm(v).ok().map(|d| (v, d))
        })
        .collect();
    let tries = || limits.iter().flat_map(|l| &l.tries);
    let series = vec![
        Series {
            name: "BLE (JSC Whipple)".into(),
            points: ble,
        },
        markers(
            "simulation d_c",
            limits
                .iter()
                .filter_map(|l| Some((l.velocity_km_s, l.critical_mm()?))),
        ),
        markers(
            "P (perforated)",
            tries()
                .filter(|t| t.perforated)
                .map(|t| (t.velocity_km_s, t.diameter_mm)),
        ),
        markers(
            "NP (not perforated)",
            tries()
                .filter(|t| !t.perforated)
                .map(|t| (t.velocity_km_s, t.diameter_mm)),
        ),
        markers(
            "Airbus tests (P)",
            tests.iter().map(|t| (t.velocity_km_s, t.diameter_mm)),
        ),
    ];
    hvi_plot::line_chart(
        path,
        &LineChart {
            title: format!("Ballistic limit — {case}"),
            x_label: "impact speed V (km/s)".into(),
            y_label: "projectile diameter (mm)".into(),
            series,
            markers: true,
            ..Default::default()
        },
    )
    .map_err(|e| StudyError::Plot(e.to_string()))
}

/// Writes the study's files into `out`.
pub fn write(
    out: &Path,
    case: &str,
    tolerance: f64,
    projectile: &Projectile,
    limits: &[Limit],
    tests: &[Test],
) -> Result<(), StudyError> {
    let put = |name: &str, text: String| {
        let path = out.join(name);
        std::fs::write(&path, text).map_err(io(&path))
    };
    put("ballistic_limit.csv", limits_csv(limits))?;
    put("tries.csv", tries_csv(limits))?;
    put(
        "ballistic_limit.md",
        markdown(case, tolerance, limits, tests),
    )?;
    plot(
        &out.join("ballistic_limit.png"),
        case,
        projectile,
        limits,
        tests,
    )
}
