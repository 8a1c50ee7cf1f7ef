//! The verdict of a Whipple run beside the ballistic-limit equation's (docs/reference.md,
//! "Rear-wall perforation" and "The BLE beside each run"): the simulation's
//! `rear_wall_perforated` ([`super::perforation`]) and the NASA JSC Whipple BLE's
//! (Ryan & Christiansen 2011, [`hvi_ble`]) for the run's own shield, projectile, speed
//! and obliquity.
use serde::{Deserialize, Serialize};

use hvi_ble::{BallisticLimit, Projectile, WhippleShield};

use super::perforation::Perforation;

/// The BLE's inputs of a run, taken from its case.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BleInputs {
    /// The shield (bumper and rear wall thickness and material, the gap).
    pub shield: WhippleShield,
    /// The projectile's density, speed and obliquity.
    pub projectile: Projectile,
    /// The projectile's diameter (m): a sphere's, or the equal-volume sphere's.
    pub diameter_m: f64,
}

/// What metrics.json's `verdict` holds.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Verdict {
    /// The simulation's verdict at the last frame: an open column of the rear wall or
    /// detached spall. `None` when the rear wall was not judged.
    pub rear_wall_perforated: Option<bool>,
    /// The primary cloud's front reached the rear wall before the run ended; `false`: the
    /// run was too short for a verdict on the wall (it stands as measured).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cloud_reached_rear_wall: Option<bool>,
    /// What perforated it: `through-hole or crack`, `detached spall`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub failure_modes: Vec<String>,
    /// First frame time at which the wall was perforated (µs).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_perforated_time_us: Option<f64>,
    /// Projectile diameter (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub projectile_diameter_mm: Option<f64>,
    /// The BLE's critical diameter for the run's shield and impact (mm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ble_critical_diameter_mm: Option<f64>,
    /// The BLE's velocity regime (`ballistic`, `shatter`, `hypervelocity`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ble_regime: Option<String>,
    /// The BLE's verdict for the run's projectile, d ≥ d_c.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ble_perforated: Option<bool>,
    /// Simulation and BLE give the same verdict.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub agrees_with_ble: Option<bool>,
    /// Why the BLE was not evaluated (a rear wall without a yield stress…).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ble_unavailable: Option<String>,
}

impl Verdict {
    /// The verdict of `last` (the rear wall at the last frame), `first_perforated_s` and
    /// the BLE's for `ble` (or why it has none).
    pub fn new(
        last: Option<&Perforation>,
        first_perforated_s: Option<f64>,
        ble: Result<&BleInputs, &str>,
    ) -> Self {
        let mut v = Verdict {
            rear_wall_perforated: last.map(Perforation::perforated),
            first_perforated_time_us: first_perforated_s.map(|t| t * 1e6),
            ..Verdict::default()
        };
        if let Some(p) = last {
            if p.open_columns > 0 {
                v.failure_modes.push("through-hole or crack".into());
            }
            if p.detached_spall_particles > 0 {
                v.failure_modes.push("detached spall".into());
            }
        }
        match ble {
            Ok(inputs) => {
                v.projectile_diameter_mm = Some(inputs.diameter_m * 1e3);
                match ble_limit(inputs) {
                    Ok(limit) => {
                        let d_c = limit.critical_diameter_m;
                        let perforated = inputs.diameter_m >= d_c;
                        v.ble_critical_diameter_mm = Some(d_c * 1e3);
                        v.ble_regime = serde_json::to_value(limit.regime)
                            .ok()
                            .and_then(|r| r.as_str().map(str::to_owned));
                        v.ble_perforated = Some(perforated);
                        v.agrees_with_ble = v.rear_wall_perforated.map(|s| s == perforated);
                    }
                    Err(e) => v.ble_unavailable = Some(e.to_string()),
                }
            }
            Err(why) => v.ble_unavailable = Some(why.to_owned()),
        }
        v
    }

    /// The numbers of the verdict, for the metrics map: `ble_critical_diameter_mm`,
    /// `projectile_diameter_mm`, and `projectile_to_critical_diameter` (d / d_c).
    pub fn insert_into(&self, map: &mut std::collections::BTreeMap<String, f64>) {
        if let Some(d) = self.ble_critical_diameter_mm {
            map.insert("ble_critical_diameter_mm".into(), d);
            if let Some(p) = self.projectile_diameter_mm {
                map.insert("projectile_to_critical_diameter".into(), p / d);
            }
        }
        if let Some(p) = self.projectile_diameter_mm {
            map.insert("projectile_diameter_mm".into(), p);
        }
    }
}

/// The BLE of `inputs`: the JSC Whipple equation as Ryan & Christiansen (2011) give it.
pub fn ble_limit(inputs: &BleInputs) -> Result<BallisticLimit, hvi_ble::BleError> {
    hvi_ble::JscWhipple::default().evaluate(&inputs.shield, &inputs.projectile)
}

/// `yes`/`no`/`—` for a report.
pub fn yes_no(v: Option<bool>) -> &'static str {
    match v {
        Some(true) => "yes",
        Some(false) => "no",
        None => "—",
    }
}

/// The `## Verdict` section of a report.
pub fn verdict_md(v: &Verdict) -> String {
    let num = |x: Option<f64>| x.map_or_else(|| "—".to_owned(), |x| format!("{x:.3}"));
    let mut s = String::from("## Verdict\n\n| | |\n|---|---|\n");
    s.push_str(&format!(
        "| rear wall perforated (simulation) | **{}**{} |\n",
        yes_no(v.rear_wall_perforated),
        if v.failure_modes.is_empty() {
            String::new()
        } else {
            format!(" ({})", v.failure_modes.join(", "))
        }
    ));
    if v.cloud_reached_rear_wall == Some(false) {
        s.push_str(
            "| note | the debris cloud had not reached the rear wall when the run ended |\n",
        );
    }
    if let Some(t) = v.first_perforated_time_us {
        s.push_str(&format!("| first perforated at | {t:.2} µs |\n"));
    }
    s.push_str(&format!(
        "| projectile diameter | {} mm |\n| BLE critical diameter (JSC Whipple, Ryan & Christiansen 2011) | {} mm{} |\n",
        num(v.projectile_diameter_mm),
        num(v.ble_critical_diameter_mm),
        v.ble_regime
            .as_ref()
            .map(|r| format!(", {r} regime"))
            .unwrap_or_default()
    ));
    s.push_str(&format!(
        "| BLE verdict | {} |\n| simulation agrees with the BLE | {} |\n",
        yes_no(v.ble_perforated),
        yes_no(v.agrees_with_ble)
    ));
    if let Some(why) = &v.ble_unavailable {
        s.push_str(&format!("| BLE not evaluated | {why} |\n"));
    }
    s.push('\n');
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The Airbus shield (0.8 mm Al 2024-T3 bumper and rear wall, 60 mm gap) and a 5 mm
    /// Al sphere at 7.1 km/s, normal.
    fn airbus(diameter_m: f64) -> BleInputs {
        BleInputs {
            shield: WhippleShield {
                bumper_thickness_m: 0.8e-3,
                bumper_density_kg_m3: 2780.0,
                rear_wall_thickness_m: 0.8e-3,
                rear_wall_density_kg_m3: 2780.0,
                rear_wall_yield_stress_pa: 369.0e6,
                spacing_m: 60.0e-3,
            },
            projectile: Projectile {
                density_kg_m3: 2780.0,
                velocity_m_s: 7100.0,
                impact_angle_rad: 0.0,
            },
            diameter_m,
        }
    }

    #[test]
    fn the_verdict_sets_the_simulation_beside_the_ble() {
        let holed = Perforation {
            open_columns: 3,
            ..Perforation::default()
        };
        let v = Verdict::new(Some(&holed), Some(8e-6), Ok(&airbus(5e-3)));
        assert_eq!(v.rear_wall_perforated, Some(true));
        assert_eq!(v.failure_modes, ["through-hole or crack"]);
        assert_eq!(v.ble_perforated, Some(true));
        assert_eq!(v.agrees_with_ble, Some(true));
        let d_c = v.ble_critical_diameter_mm.unwrap();
        assert!(d_c > 1.0 && d_c < 5.0, "{d_c} mm");
        // A projectile below d_c that the simulation says perforates: they disagree.
        let small = Verdict::new(Some(&holed), None, Ok(&airbus(0.5 * d_c * 1e-3)));
        assert_eq!(
            (small.ble_perforated, small.agrees_with_ble),
            (Some(false), Some(false))
        );
        // An intact wall and no BLE (no yield stress): only the simulation's verdict.
        let none = Verdict::new(Some(&Perforation::default()), None, Err("no yield stress"));
        assert_eq!(none.rear_wall_perforated, Some(false));
        assert_eq!((none.ble_perforated, none.agrees_with_ble), (None, None));
        assert_eq!(none.ble_unavailable.as_deref(), Some("no yield stress"));
        assert!(verdict_md(&v).contains("| rear wall perforated (simulation) | **yes**"));
    }
}
