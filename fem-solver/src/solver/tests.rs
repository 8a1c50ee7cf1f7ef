//! Unit tests of the solver's element skipping.
use super::*;

/// A 12 × 12 × 4 Al plate whose corner x, y < 1.5 mm moves at 200 m/s in z: the rest
/// of the plate is untouched until the wave reaches it.
fn corner_impact(name: &str) -> FemSolver {
    let dir = std::env::temp_dir().join(format!("fem-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch folder");
    let lib = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases/materials.toml");
    let path = dir.join("corner.toml");
    let case = format!(
        r#"material_library = {:?}
name = "corner"
[time]
end = 1.0e-6
measure = 1.0e-6
output_interval = 1.0e-6
[metrics]
kind = "taylor_bar"
part = "plate"
axis = "z"
[fem]
hourglass = {{ form = "stiffness", coefficient = 0.05 }}
[[fem.parts]]
name = "plate"
material = "Al6061-T6"
mesh = {{ type = "box", min = [0.0, 0.0, 0.0], max = [0.012, 0.012, 0.004], elements = [12, 12, 4] }}
velocity_pulse = {{ axis = "x", center = 0.0, width = 0.003, amplitude = 200.0 }}
"#,
        lib.display().to_string()
    );
    std::fs::write(&path, case).expect("case file");
    let loaded = hvi_case::load(&path, None, &[]).expect("case");
    FemSolver::new(&loaded, 1).expect("solver")
}

#[test]
fn untouched_element_produces_zero_force_and_keeps_its_state() {
    let mut s = corner_impact("untouched");
    let far = (0..s.element_count())
        .max_by(|&a, &b| {
            let (ca, cb) = (
                s.element_reference_centroid(a),
                s.element_reference_centroid(b),
            );
            ca[0].total_cmp(&cb[0])
        })
        .expect("elements");
    let initial = (s.el.point[far], s.el.pressure[far], s.el.energy[far]);
    for _ in 0..2 {
        let dt = s.stable_dt();
        s.step(dt).expect("step");
        assert_eq!(s.el.force[far], [[0.0; 3]; 8]);
        assert_eq!(
            (s.el.point[far], s.el.pressure[far], s.el.energy[far]),
            initial
        );
    }
    assert!(s.el.rest[far], "the far element is recognised as at rest");
}

#[test]
fn skipping_elements_at_rest_is_exact() {
    let mut skip = corner_impact("skip");
    let mut full = corner_impact("full");
    let mut skipped = 0;
    for _ in 0..20 {
        let dt = skip.stable_dt();
        assert_eq!(dt.to_bits(), full.stable_dt().to_bits());
        skipped += skip.el.rest.iter().filter(|&&r| r).count();
        // Never at rest: every element takes the full update.
        full.el.rest.fill(false);
        skip.step(dt).expect("step");
        full.step(dt).expect("step");
        let bits =
            |v: &[[f64; 3]]| -> Vec<u64> { v.iter().flatten().map(|c| c.to_bits()).collect() };
        assert_eq!(bits(&skip.x), bits(&full.x));
        assert_eq!(bits(&skip.v), bits(&full.v));
        assert_eq!(skip.el.point, full.el.point);
        assert_eq!(skip.el.pressure, full.el.pressure);
        assert_eq!(skip.el.energy, full.el.energy);
        assert_eq!(skip.el.hourglass, full.el.hourglass);
        assert_eq!(skip.el.force, full.el.force);
        assert_eq!(skip.el.dt, full.el.dt);
        assert_eq!(skip.energy_state(), full.energy_state());
    }
    assert!(skipped > 0, "some elements were skipped");
}
