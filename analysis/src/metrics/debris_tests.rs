//! Tests of the debris-cloud metrics on synthetic particle sets.
use super::*;
use crate::metrics::sensitivity::sensitivity;
use crate::metrics::test_support::Particles;
use approx::assert_relative_eq;

fn settings() -> DebrisCloudSettings {
    DebrisCloudSettings {
        projectile: "projectile".into(),
        target: "plate".into(),
        axis: Axis::Z,
        tail_fraction: 1e-3,
        hole_density_threshold: 0.5,
        slab_half_width: 1.0,
        contact_time: None,
        fe_gauges: Vec::new(),
        arrival_threshold: 0.1,
    }
}

/// A 2 mm plate at z ∈ [0, 2 mm], debris downrange.
fn geometry(spacing: f64, areal_density: f64) -> PlateGeometry {
    PlateGeometry {
        axis: Axis::Z,
        front_face: 0.0,
        rear_face: 2e-3,
        areal_density,
        impact_speed: 6000.0,
        center: [0.0, 0.0],
        spacing,
    }
}

/// Debris on a line along the axis, z ∈ (rear, rear + 100 mm), v linear in z.
#[test]
fn uniform_line_gives_known_length_velocity_and_fast_fraction() {
    let n = 1000;
    let dz = 1e-4;
    let g = geometry(dz, 1.0);
    let mut p = Particles::default();
    // Plate particles at and before the rear face are not debris.
    p.push(0, [0.0, 0.0, 1e-3], [0.0; 3], 1.0, 1.2 * dz);
    p.push(0, [0.0, 0.0, 2e-3], [0.0; 3], 1.0, 1.2 * dz);
    for i in 0..n {
        let s = (i as f64 + 0.5) * dz;
        let v = 6000.0 * (i as f64 + 0.5) / n as f64;
        p.push(
            1,
            [0.0, 0.0, g.rear_face + s],
            [0.0, 0.0, v],
            1e-6,
            1.2 * dz,
        );
    }
    let m = debris_cloud(&p.view(), &g, &settings(), 1.0);
    assert_eq!(m.debris_particles, n);
    assert_relative_eq!(m.cloud_length_mm.unwrap(), 99.9, epsilon = 1e-9);
    // Particles within 1.2 dz of the front: at 99.85 and 99.95 mm.
    assert_eq!(m.front_samples, 2);
    assert_relative_eq!(m.front_velocity_km_s.unwrap(), 6.0 * 0.999, epsilon = 1e-9);
    // v > 5400 m/s ⇔ i ≥ 900: 100 of 1000.
    assert_relative_eq!(
        m.mass_fraction_above_90pct_velocity.unwrap(),
        0.1,
        epsilon = 1e-12
    );
    // Histogram: all mass in bins, 50 bins to 6.6 km/s; 100 particles per 600 m/s.
    let h = &m.histogram;
    assert_eq!(h.mass_kg.len(), HISTOGRAM_BINS);
    assert_relative_eq!(h.mass_kg.iter().sum::<f64>(), 1e-3, epsilon = 1e-15);
    assert_relative_eq!(h.mass_kg[0], 22.0 * 1e-6, epsilon = 1e-15); // v < 132 m/s
    assert_eq!(h.above_kg, 0.0);
    assert_eq!(h.mass_kg[HISTOGRAM_BINS - 1], 0.0);
}

/// Debris spread uniformly along a radial line: D = 2 × 0.999 R.
#[test]
fn uniform_radial_line_gives_known_diameter() {
    let n = 2000;
    let r_max = 0.04;
    let g = PlateGeometry {
        center: [0.01, -0.02],
        ..geometry(1e-4, 1.0)
    };
    let mut p = Particles::default();
    for i in 0..n {
        let r = (i as f64 + 0.5) / n as f64 * r_max;
        // Along the diagonal of the plane about the (offset) impact axis.
        let (x, y) = (0.01 + r / 2f64.sqrt(), -0.02 + r / 2f64.sqrt());
        p.push(0, [x, y, 0.05], [0.0, 0.0, 3000.0], 1e-6, 1e-4);
    }
    let m = debris_cloud(&p.view(), &g, &settings(), 1.0);
    assert_relative_eq!(
        m.max_diameter_mm.unwrap(),
        2.0 * 0.999 * 40.0,
        epsilon = 1e-9
    );
    assert_relative_eq!(m.mass_fraction_above_90pct_velocity.unwrap(), 0.0);
}

/// A plate of `layers` particle layers on a lattice of spacing `dx`, filling
/// |x|, |y| < half_size (or x, y > 0 for a quarter), with a circular hole of radius
/// `hole` about the axis.
fn holed_plate(dx: f64, half_size: f64, hole: f64, layers: usize, quarter: bool) -> Particles {
    let mut p = Particles::default();
    let n = (half_size / dx).round() as i64;
    let m = 2703.0 * dx * dx * dx;
    let lo = if quarter { 0 } else { -n };
    for i in lo..n {
        for j in lo..n {
            let (x, y) = ((i as f64 + 0.5) * dx, (j as f64 + 0.5) * dx);
            if x.hypot(y) < hole {
                continue;
            }
            for k in 0..layers {
                p.push(0, [x, y, (k as f64 + 0.5) * dx], [0.0; 3], m, 1.2 * dx);
            }
        }
    }
    p
}

#[test]
fn hole_in_plate_gives_known_diameter_full_and_quarter_alike() {
    let dx = 1e-4;
    let layers = 20; // 2 mm plate
    let hole = 9.45e-3; // 18.9 mm diameter
    let areal = 2703.0 * layers as f64 * dx;
    let g = geometry(dx, areal);
    let full = holed_plate(dx, 0.02, hole, layers, false);
    let quarter = holed_plate(dx, 0.02, hole, layers, true);
    let mf = crater(&full.view(), &g, &settings(), 1.0);
    let mq = crater(&quarter.view(), &g, &settings(), 0.25);
    let d = mf.diameter_mm.unwrap();
    let d_eq = mf.equivalent_diameter_mm.unwrap();
    // Within a quarter of the spacing on the diameter.
    assert!(
        (d - 18.9).abs() < 0.25 * dx * 1e3 * 2.0,
        "annulus diameter {d}"
    );
    assert!(
        (d_eq - 18.9).abs() < 0.25 * dx * 1e3 * 2.0,
        "equivalent diameter {d_eq}"
    );
    let ext = mf.max_extent_mm.unwrap();
    assert!((ext - 18.9).abs() < 2.0 * dx * 1e3, "max extent {ext}");
    // The quarter model sees the same annulus densities and a quarter of the bins.
    assert_relative_eq!(mq.diameter_mm.unwrap(), d, epsilon = 1e-9);
    assert_relative_eq!(mq.equivalent_diameter_mm.unwrap(), d_eq, epsilon = 1e-9);
    assert_relative_eq!(mq.max_extent_mm.unwrap(), ext, epsilon = 1e-9);
    assert_eq!(mf.slab_particles, 4 * mq.slab_particles);
}

/// Two particle layers through the plate: an open-area bin holding one layer holds half
/// the plate's areal mass, the threshold exactly. It is closed even when the masses'
/// round-off puts it a hair below (here 1e-12), as the six digits of a frame's masses or
/// ρ·w³ against ρ·t·w²/2 do. (The annuli are left out: on a lattice as coarse as their
/// width, the share of a half-density ring that an annulus holds scatters about 50 %.)
#[test]
fn a_bin_at_the_threshold_exactly_is_closed_whatever_the_round_off() {
    let dx = 0.25e-3;
    let g = PlateGeometry {
        rear_face: 2.0 * dx,
        ..geometry(dx, 2703.0 * 2.0 * dx)
    };
    let plate = holed_plate(dx, 12.0e-3, 3.0e-3, 2, true);
    let mut p = Particles::default();
    for (i, x) in plate.position.iter().enumerate() {
        // Between r = 3 and 6 mm only the lower layer is left.
        if x[0].hypot(x[1]) < 6.0e-3 && x[2] > dx {
            continue;
        }
        let m = plate.mass[i] * (1.0 - 1e-12);
        p.push(0, *x, plate.velocity[i], m, plate.smoothing_length[i]);
    }
    let m = crater(&p.view(), &g, &settings(), 0.25);
    let d_eq = m.equivalent_diameter_mm.unwrap();
    assert!(
        (d_eq - 6.0).abs() <= 2.0 * dx * 1e3,
        "equivalent diameter {d_eq}"
    );
    let extent = m.max_extent_mm.unwrap();
    assert!(
        (extent - 6.0).abs() <= 4.0 * dx * 1e3,
        "max extent {extent}"
    );
}

#[test]
fn intact_plate_has_zero_hole_and_far_openings_do_not_count() {
    let dx = 2e-4;
    let layers = 10;
    let areal = 2703.0 * layers as f64 * dx;
    let g = geometry(dx, areal);
    let full = holed_plate(dx, 0.01, 0.0, layers, false);
    // Knock out a patch far from the impact point: not connected, must not count.
    let far = |x: &[f64; 3]| x[0] > 0.005 && x[0] < 0.007 && x[1] > 0.005 && x[1] < 0.007;
    let mut p = Particles::default();
    for (i, x) in full.position.iter().enumerate() {
        if !far(x) {
            p.push(
                0,
                *x,
                full.velocity[i],
                full.mass[i],
                full.smoothing_length[i],
            );
        }
    }
    assert!(p.mass.len() < full.mass.len());
    let m = crater(&p.view(), &g, &settings(), 1.0);
    assert_eq!(m.diameter_mm, Some(0.0));
    assert_eq!(m.equivalent_diameter_mm, Some(0.0));
    assert_eq!(m.max_extent_mm, Some(0.0));
}

#[test]
fn empty_debris_gives_absent_metrics_without_nan() {
    let dx = 2e-4;
    let layers = 10;
    let g = geometry(dx, 2703.0 * layers as f64 * dx);
    let p = holed_plate(dx, 0.005, 0.001, layers, false);
    let mut pv = p.clone();
    // Shift the plate fully before the rear face: z ∈ (0, 2 mm).
    for x in &mut pv.position {
        x[2] = x[2].min(1.99e-3);
    }
    let m = debris_cloud(&pv.view(), &g, &settings(), 1.0);
    assert_eq!(m.debris_particles, 0);
    assert!(m.cloud_length_mm.is_none() && m.front_velocity_km_s.is_none());
    assert!(m.max_diameter_mm.is_none() && m.mass_fraction_above_90pct_velocity.is_none());
    let map = m.to_map();
    assert!(!map.contains_key(DEBRIS_CLOUD_LENGTH_MM));
    assert!(!map.contains_key(DEBRIS_MASS_G));
    assert!(map.contains_key("crater_diameter_mm"));
    assert!(map.values().all(|v| v.is_finite()));
    // Nothing at all.
    let none = Particles::default();
    let m = debris_cloud(&none.view(), &g, &settings(), 0.25);
    assert!(m.to_map().is_empty());
    let s = sensitivity(&none.view(), &g, &settings(), 0.25);
    assert_eq!(s.parameters.len(), 3);
}

#[test]
fn sensitivity_baseline_matches_and_tail_changes_front() {
    let n = 1000;
    let dz = 1e-4;
    let g = geometry(dz, 1.0);
    let mut p = Particles::default();
    for i in 0..n {
        let s = (i as f64 + 0.5) * dz;
        p.push(
            1,
            [0.0, 0.0, g.rear_face + s],
            [0.0, 0.0, 5000.0],
            1e-6,
            1.2 * dz,
        );
    }
    let st = settings();
    let m = debris_cloud(&p.view(), &g, &st, 1.0);
    let s = sensitivity(&p.view(), &g, &st, 1.0);
    let tail = &s.parameters["tail_fraction"];
    assert_eq!(tail.baseline_setting, 1e-3);
    let len = tail.metrics[DEBRIS_CLOUD_LENGTH_MM];
    assert_eq!(len.baseline, m.cloud_length_mm);
    assert_relative_eq!(len.halved.unwrap(), 99.95, epsilon = 1e-9);
    assert_relative_eq!(len.doubled.unwrap(), 99.8, epsilon = 1e-9);
    assert_relative_eq!(
        len.max_change_pct().unwrap(),
        0.1 / 99.9 * 100.0,
        epsilon = 1e-9
    );
    assert!(
        s.parameters["slab_half_width"]
            .metrics
            .contains_key("crater_diameter_mm")
    );
    let mut s2 = s.clone();
    s2.rename_metric("crater_diameter_mm", "rear_wall_hole_diameter_mm");
    assert!(
        s2.parameters["hole_density_threshold"]
            .metrics
            .contains_key("rear_wall_hole_diameter_mm")
    );
}

#[test]
fn front_speed_from_two_measurements() {
    let g = geometry(1e-4, 1.0);
    let mut p = Particles::default();
    for i in 0..100 {
        p.push(
            0,
            [0.0, 0.0, 0.01 + i as f64 * 1e-4],
            [0.0, 0.0, 4000.0],
            1e-6,
            1e-4,
        );
    }
    let a = debris_cloud(&p.view(), &g, &settings(), 1.0);
    p.time = 1e-6;
    for x in &mut p.position {
        x[2] += 4e-3;
    }
    let b = debris_cloud(&p.view(), &g, &settings(), 1.0);
    assert_relative_eq!(front_speed_km_s(&a, &b).unwrap(), 4.0, epsilon = 1e-9);
}

/// Sibeaud's 81.1 mm at 16 µs behind a 2 mm plate: the front has travelled 83.1 mm
/// from the impacted face since contact, 5.19 km/s on average, whatever the front's
/// material moves at when measured (here 4.8 km/s).
#[test]
fn the_mean_front_speed_counts_from_the_impacted_face_at_contact() {
    let g = geometry(1e-4, 1.0);
    let mut p = Particles::default();
    for i in 0..1000 {
        let z = 2e-3 + 81.1e-3 * (i as f64 + 0.5) / 1000.0;
        p.push(0, [0.0, 0.0, z], [0.0, 0.0, 4800.0], 1e-6, 1e-4);
    }
    p.time = 16.5e-6;
    let m = debris_cloud(&p.view(), &g, &settings(), 1.0);
    let z_front = m.z_front_m.unwrap();
    let mean = mean_front_speed_km_s(&m, &g, 0.5e-6).unwrap();
    assert_relative_eq!(mean, z_front / 16e-6 * 1e-3, max_relative = 1e-12);
    assert!(mean > 5.18 && mean < 5.2, "{mean}");
    assert!(mean_front_speed_km_s(&m, &g, 16.5e-6).is_none());
}

#[test]
fn validate_rejects_bad_geometry() {
    let g = geometry(1e-4, 1.0);
    assert!(g.validate(0.25).is_ok());
    assert!(g.validate(0.0).is_err());
    assert!(PlateGeometry { spacing: 0.0, ..g }.validate(1.0).is_err());
    assert!(
        PlateGeometry {
            rear_face: -1.0,
            ..g
        }
        .validate(1.0)
        .is_err()
    );
}
