//! Agreement with pyBLOSSUM within 0.2 % at every stored velocity of its JSC-family Whipple
//! curves (validation/baselines.csv) and of its single-point solver fixture, with the
//! pyBLOSSUM options ([`JscWhipple::pyblossum`]). The differences that the equations'
//! own options make against the same data are printed (`--nocapture`) for the crate docs.
use std::collections::BTreeMap;

use crate::common::{self, PyBlossumCase};

use hvi_ble::{Formulation, JscWhipple};

/// The tolerance of the issue: 0.2 %.
const TOLERANCE: f64 = 2.0e-3;

/// One stored point: configuration, angle, velocity (km/s) and pyBLOSSUM's d_c (cm).
struct Point {
    case: PyBlossumCase,
    angle_deg: f64,
    velocity_km_s: f64,
    diameter_cm: f64,
}

/// d_c (cm) of this crate at a stored point.
fn critical_diameter_cm(ble: &JscWhipple, point: &Point) -> f64 {
    let projectile = common::projectile(
        point.case.projectile_density_kg_m3,
        point.velocity_km_s * 1000.0,
        point.angle_deg,
    );
    ble.critical_diameter_m(&point.case.shield, &projectile)
        .expect("valid pyBLOSSUM configuration")
        * 100.0
}

/// Largest relative difference over `points` and where it is.
fn max_difference(ble: &JscWhipple, points: &[Point]) -> (f64, f64, f64) {
    points
        .iter()
        .map(|p| {
            let d = critical_diameter_cm(ble, p);
            (
                common::relative_difference(d, p.diameter_cm),
                p.angle_deg,
                p.velocity_km_s,
            )
        })
        .fold((0.0, 0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a })
}

/// Checks every point within the tolerance and prints the comparison.
fn compare(label: &str, formulation: Formulation, points: &[Point]) {
    let pyblossum = JscWhipple::pyblossum(formulation);
    for p in points {
        let d = critical_diameter_cm(&pyblossum, p);
        let difference = common::relative_difference(d, p.diameter_cm);
        assert!(
            difference <= TOLERANCE,
            "{label} at {} deg, {} km/s: d_c = {d} cm, pyBLOSSUM {} cm ({:.3} %)",
            p.angle_deg,
            p.velocity_km_s,
            p.diameter_cm,
            100.0 * difference
        );
    }
    let (worst, angle, velocity) = max_difference(&pyblossum, points);
    let own = JscWhipple {
        formulation,
        ..JscWhipple::default()
    };
    let (own_worst, own_angle, own_velocity) = max_difference(&own, points);
    println!(
        "{label}: {} velocities, max difference {:.3} % ({angle} deg, {velocity} km/s) with the \
         pyBLOSSUM options, {:.3} % ({own_angle} deg, {own_velocity} km/s) with the sphere mass \
         and the Piekutowski onset",
        points.len(),
        100.0 * worst,
        100.0 * own_worst
    );
}

#[test]
fn the_modified_ble_reproduces_the_stored_pyblossum_whipple_curves() {
    let cases = common::pyblossum_cases();
    let mut curves: BTreeMap<String, Vec<Point>> = BTreeMap::new();
    for row in common::csv_rows("pyblossum_whipple_baselines.csv") {
        let case = cases[&row[0]];
        curves.entry(row[0].clone()).or_default().push(Point {
            case,
            angle_deg: case.angle_deg.expect("a curve has one angle"),
            velocity_km_s: common::number(&row[1]),
            diameter_cm: common::number(&row[2]),
        });
    }
    assert_eq!(
        curves.keys().collect::<Vec<_>>(),
        ["whipple_C", "whipple_D"]
    );
    for (id, points) in &curves {
        assert_eq!(points.len(), 150, "{id}: the 150 velocities 0.1–15 km/s");
        compare(id, Formulation::RyanSchonberg2024, points);
    }
}

#[test]
fn both_formulations_reproduce_the_pyblossum_solver_fixture() {
    let case = common::pyblossum_cases()["fixture"];
    let mut by_model: BTreeMap<String, Vec<Point>> = BTreeMap::new();
    for row in common::csv_rows("pyblossum_whipple_fixture.csv") {
        by_model.entry(row[0].clone()).or_default().push(Point {
            case,
            angle_deg: common::number(&row[1]),
            velocity_km_s: common::number(&row[2]),
            diameter_cm: common::number(&row[3]),
        });
    }
    assert_eq!(by_model.len(), 2);
    for (model, formulation) in [
        ("JSCwhipple_performance", Formulation::RyanChristiansen2011),
        ("modJSCwhipple_performance", Formulation::RyanSchonberg2024),
    ] {
        let points = &by_model[model];
        assert_eq!(points.len(), 15, "{model}: 3 angles × 5 velocities");
        compare(model, formulation, points);
    }
}

#[test]
fn the_pyblossum_regime_bounds_of_the_stored_curves_are_reproduced() {
    // whipple_C (0°): ballistic up to 2.6 km/s, hypervelocity from 7 km/s; whipple_D (45°):
    // 2.6/cos 45° = 3.677 and 7/cos 45° = 9.899 km/s. Both have t_b/d_LV ≥ 0.16, so the
    // Piekutowski onset gives the same V_LV as pyBLOSSUM's 2.6 km/s / cos θ.
    let cases = common::pyblossum_cases();
    for (id, v_lv, v_hv) in [
        ("whipple_C", 2600.0, 7000.0),
        ("whipple_D", 2600.0 * 2f64.sqrt(), 7000.0 * 2f64.sqrt()),
    ] {
        let case = cases[id];
        let angle = case.angle_deg.unwrap().to_radians();
        for ble in [
            JscWhipple::pyblossum(Formulation::RyanSchonberg2024),
            JscWhipple::RYAN_SCHONBERG_2024,
        ] {
            let t = ble
                .transitions(&case.shield, case.projectile_density_kg_m3, angle)
                .unwrap();
            assert!(
                common::relative_difference(t.low_velocity_m_s, v_lv) < 1e-12,
                "{id}"
            );
            assert!(
                common::relative_difference(t.hypervelocity_m_s, v_hv) < 1e-12,
                "{id}"
            );
        }
    }
}
