//! The holes with FE material counted, on frames built here: a quarter bumper of hex
//! elements with the elements round the axis eroded.
use std::path::PathBuf;

use hvi_analysis::metrics::WhippleTracker;
use hvi_case::{Axis, WhippleSettings};
use hvi_plot::vtk::DataArray;

use super::*;

/// Element edge in the plane, plate thickness, quarter plate size, density (SI).
const EDGE: f64 = 0.5e-3;
const THICKNESS: f64 = 0.8e-3;
const SIZE: f64 = 10.0e-3;
const DENSITY: f64 = 2780.0;
const SPACING: f64 = 0.2e-3;

fn plate(front: f64) -> PlateGeometry {
    PlateGeometry {
        axis: Axis::Z,
        front_face: front,
        rear_face: front + THICKNESS,
        areal_density: DENSITY * THICKNESS,
        impact_speed: 7100.0,
        center: [0.0, 0.0],
        spacing: SPACING,
    }
}

fn tracker() -> WhippleTracker {
    let settings = WhippleSettings {
        projectile: "projectile".into(),
        bumper: "bumper".into(),
        rear_wall: "rear-wall".into(),
        axis: Axis::Z,
        tail_fraction: 1e-3,
        hole_density_threshold: 0.5,
        slab_half_width: 1.0,
        hole_growth_tolerance: 0.02,
    };
    WhippleTracker::new(settings, plate(0.0), plate(60.8e-3), [0, 1, 2], 0.25)
}

/// One layer of `SIZE / EDGE` × `SIZE / EDGE` hexes on z ∈ [0, THICKNESS]; the
/// elements whose centre lies within `hole` (m) of the axis are eroded.
fn bumper_frame(hole: f64) -> Frame {
    let n = (SIZE / EDGE).round() as usize;
    let node = |i: usize, j: usize, k: usize| (k * (n + 1) + j) * (n + 1) + i;
    let mut points = vec![[0.0; 3]; 2 * (n + 1) * (n + 1)];
    for k in 0..2 {
        for j in 0..=n {
            for i in 0..=n {
                points[node(i, j, k)] = [i as f64 * EDGE, j as f64 * EDGE, k as f64 * THICKNESS];
            }
        }
    }
    let (mut connectivity, mut offsets, mut eroded) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..n {
        for i in 0..n {
            connectivity.extend([
                node(i, j, 0),
                node(i + 1, j, 0),
                node(i + 1, j + 1, 0),
                node(i, j + 1, 0),
                node(i, j, 1),
                node(i + 1, j, 1),
                node(i + 1, j + 1, 1),
                node(i, j + 1, 1),
            ]);
            offsets.push(connectivity.len());
            let r = ((i as f64 + 0.5) * EDGE).hypot((j as f64 + 0.5) * EDGE);
            eroded.push(if r < hole { 1.0 } else { 0.0 });
        }
    }
    let cells = offsets.len();
    Frame {
        path: PathBuf::from("fem_0000.vtu"),
        time: Some(0.0),
        points,
        point_data: Vec::new(),
        cell_data: vec![
            DataArray {
                name: "eroded".into(),
                components: 1,
                values: eroded,
            },
            DataArray {
                name: "part".into(),
                components: 1,
                values: vec![0.0; cells],
            },
        ],
        connectivity,
        offsets,
    }
}

/// A particle frame of one projectile particle far downrange.
fn particle_frame() -> Frame {
    let array = |name: &str, components: usize, values: Vec<f64>| DataArray {
        name: name.into(),
        components,
        values,
    };
    Frame {
        path: PathBuf::from("particles_0000.vtp"),
        time: Some(0.0),
        points: vec![[0.0, 0.0, 30.0e-3]],
        point_data: vec![
            array("part_id", 1, vec![0.0]),
            array("mass", 1, vec![1e-9]),
            array("smoothing_length", 1, vec![0.24e-3]),
            array("velocity", 3, vec![0.0, 0.0, 7000.0]),
        ],
        cell_data: Vec::new(),
        connectivity: Vec::new(),
        offsets: Vec::new(),
    }
}

fn holes(fe: &Frame) -> BTreeMap<String, f64> {
    let mut t = tracker();
    let elements = element_points(&bumper_frame(0.0), &[DENSITY; 400], &t.plates());
    with_frame(0.0, &particle_frame(), fe, &elements, |v| t.record(v)).expect("frame");
    t.to_map()
}

#[test]
fn each_element_is_cut_into_points_no_farther_apart_than_the_spacing_with_its_mass() {
    let t = tracker();
    let elements = element_points(&bumper_frame(0.0), &[DENSITY; 400], &t.plates());
    assert_eq!(
        elements.len(),
        400,
        "every element lies in the bumper's slab"
    );
    // 0.5 mm / 0.2 mm → 3 cuts in the plane, 0.8 mm / 0.2 mm → 4 through the plate.
    assert!(
        elements
            .iter()
            .all(|e| e.points.len() == 3 * 3 * 4 && e.part == 1)
    );
    let mass: f64 = elements.iter().flat_map(|e| &e.points).map(|p| p.1).sum();
    let expected = DENSITY * SIZE * SIZE * THICKNESS;
    assert!(
        (mass - expected).abs() <= 1e-12 * expected,
        "{mass} against {expected}"
    );
    assert!((elements[0].smoothing_length - 1.2 * 0.2e-3).abs() < 1e-15);
}

#[test]
fn the_standing_elements_give_the_hole_the_particles_alone_cannot_see() {
    // Intact: no hole.
    let intact = holes(&bumper_frame(0.0));
    assert_eq!(intact["bumper_hole_diameter_mm"], 0.0);
    // The elements within 3 mm eroded: a 6 mm hole, to an element's size.
    let open = holes(&bumper_frame(3.0e-3));
    let d = open["bumper_hole_diameter_mm"];
    assert!((d - 6.0).abs() <= 0.5, "hole diameter {d} mm");
    let e = open["bumper_hole_equivalent_diameter_mm"];
    assert!((e - 6.0).abs() <= 0.5, "equivalent diameter {e} mm");
    // Without the elements the bumper has no material in its slab, so no hole at all.
    let mut t = tracker();
    with_frame(0.0, &particle_frame(), &bumper_frame(3.0e-3), &[], |v| {
        t.record(v)
    })
    .expect("frame");
    assert!(!t.to_map().contains_key("bumper_hole_diameter_mm"));
}

#[test]
fn the_hole_sensitivity_is_taken_on_the_same_material_as_the_holes() {
    let mut t = tracker();
    let elements = element_points(&bumper_frame(0.0), &[DENSITY; 400], &t.plates());
    with_frame(
        0.0,
        &particle_frame(),
        &bumper_frame(3.0e-3),
        &elements,
        |v| {
            t.record(v);
            t.measure_sensitivity(v);
        },
    )
    .expect("frame");
    let holes = t.to_map();
    let table = t.hole_sensitivity();
    for setting in ["hole_density_threshold", "slab_half_width"] {
        let row = &table.parameters[setting].metrics["bumper_hole_diameter_mm"];
        assert_eq!(
            row.baseline,
            Some(holes["bumper_hole_diameter_mm"]),
            "{setting}"
        );
    }
    // A sharp-edged hole: the halved threshold finds its edge too. A higher threshold
    // can only close further out; at 100 % the annuli of the elements' points, which
    // scatter about the plate's areal density, close up to an element later (6.8 mm).
    let row = &table.parameters["hole_density_threshold"].metrics["bumper_hole_diameter_mm"];
    let (halved, baseline, doubled) = (row.halved, row.baseline, row.doubled);
    assert!(halved.is_some_and(|d| (d - 6.0).abs() <= 0.5), "{row:?}");
    assert!(halved <= baseline && baseline <= doubled, "{row:?}");
    assert!(
        table.parameters["hole_density_threshold"]
            .metrics
            .contains_key("bumper_hole_projected_diameter_mm")
    );
}

#[test]
fn a_quarter_zone_reaches_to_its_outer_edges_not_to_its_symmetry_planes() {
    let quarter = Shape::Box {
        min: [0.0, 0.0, 0.0],
        max: [16.0e-3, 12.0e-3, THICKNESS],
    };
    assert!((zone_reach(&quarter, &plate(0.0)) - 12.0e-3).abs() < 1e-15);
    let full = Shape::Box {
        min: [-16.0e-3, -20.0e-3, 0.0],
        max: [16.0e-3, 20.0e-3, THICKNESS],
    };
    assert!((zone_reach(&full, &plate(0.0)) - 16.0e-3).abs() < 1e-15);
}
