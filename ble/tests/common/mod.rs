//! Shared helpers: example shields, the pyBLOSSUM data files and relative differences.

use std::collections::BTreeMap;
use std::path::PathBuf;

use hvi_ble::{Projectile, WhippleShield, equations::PA_PER_KSI};

/// The Airbus Whipple shield of cases/whipple-*.toml: 0.8 mm Al 2024-T3 bumper, 60 mm gap,
/// 0.8 mm Al 2024-T3 rear wall (yield taken as the Johnson–Cook A, 369 MPa).
pub fn airbus_shield() -> WhippleShield {
    WhippleShield {
        bumper_thickness_m: 0.8e-3,
        bumper_density_kg_m3: 2780.0,
        rear_wall_thickness_m: 0.8e-3,
        rear_wall_density_kg_m3: 2780.0,
        rear_wall_yield_stress_pa: 369.0e6,
        spacing_m: 60.0e-3,
    }
}

/// A projectile of `density` (kg/m³) at `velocity` (m/s) and `angle_deg` (degrees).
pub fn projectile(density: f64, velocity: f64, angle_deg: f64) -> Projectile {
    Projectile {
        density_kg_m3: density,
        velocity_m_s: velocity,
        impact_angle_rad: angle_deg.to_radians(),
    }
}

/// |a − b| / |b|.
pub fn relative_difference(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// Path of a file under tests/data.
fn data_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// The data rows of a CSV file under tests/data (comment lines `#` and the header dropped),
/// each split at commas.
pub fn csv_rows(name: &str) -> Vec<Vec<String>> {
    let path = data_path(name);
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    text.lines()
        .filter(|line| !line.starts_with('#') && !line.trim().is_empty())
        .skip(1)
        .map(|line| {
            line.split(',')
                .map(|field| field.trim().to_string())
                .collect()
        })
        .collect()
}

/// Parses a number of a data file.
pub fn number(field: &str) -> f64 {
    field
        .parse()
        .unwrap_or_else(|e| panic!("not a number: {field:?} ({e})"))
}

/// A pyBLOSSUM configuration (tests/data/pyblossum_whipple_cases.csv) converted to SI.
#[derive(Debug, Clone, Copy)]
pub struct PyBlossumCase {
    /// Impact angle (degrees), `None` where it varies per point.
    pub angle_deg: Option<f64>,
    /// Projectile density (kg/m³).
    pub projectile_density_kg_m3: f64,
    /// The shield.
    pub shield: WhippleShield,
}

/// The pyBLOSSUM configurations by case id.
pub fn pyblossum_cases() -> BTreeMap<String, PyBlossumCase> {
    csv_rows("pyblossum_whipple_cases.csv")
        .into_iter()
        .map(|row| {
            let yield_pa = match row[9].as_str() {
                "MPa" => number(&row[8]) * 1.0e6,
                "ksi" => number(&row[8]) * PA_PER_KSI,
                unit => panic!("unknown yield unit {unit}"),
            };
            let case = PyBlossumCase {
                angle_deg: (!row[1].is_empty()).then(|| number(&row[1])),
                projectile_density_kg_m3: number(&row[2]) * 1000.0,
                shield: WhippleShield {
                    bumper_thickness_m: number(&row[3]) / 100.0,
                    bumper_density_kg_m3: number(&row[4]) * 1000.0,
                    spacing_m: number(&row[5]) / 100.0,
                    rear_wall_thickness_m: number(&row[6]) / 100.0,
                    rear_wall_density_kg_m3: number(&row[7]) * 1000.0,
                    rear_wall_yield_stress_pa: yield_pa,
                },
            };
            (row[0].clone(), case)
        })
        .collect()
}
