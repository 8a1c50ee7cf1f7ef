//! Element-level acceptance tests through the solver's public API: the patch test, the
//! hourglass mode, lumped mass, thread-count independence and the keyword-file vs
//! generated-mesh identity.
use crate::common;

use common::{FRAME, load_case, load_case_with};
use hvi_fem_solver::FemSolver;
use hvi_fem_solver::hex8::GAMMA;
use hvi_fem_solver::mesh::{generate, keyword};

/// A 3×3×3 box whose interior nodes are moved off the grid, as a keyword file.
fn distorted_box() -> String {
    let mut m = generate::block([0.0; 3], [3e-3; 3], [3, 3, 3], [1.0; 3], None).unwrap();
    let mut k = 0.0;
    for p in &mut m.positions {
        let interior = p.iter().all(|&c| c > 1e-6 && c < 3e-3 - 1e-6);
        if interior {
            k += 1.0;
            p[0] += 0.21e-3 * (k * 1.7f64).sin();
            p[1] += 0.17e-3 * (k * 2.3f64).cos();
            p[2] -= 0.19e-3 * (k * 0.9f64).sin();
        }
    }
    assert!(m.find_bad_element().is_none());
    keyword::write(&m, "distorted")
}

fn patch_solver(form: &str) -> FemSolver {
    let body = format!(
        "{FRAME}\n[fem]\nhourglass = {{ form = \"{form}\", coefficient = 0.1 }}\n[[fem.parts]]\nname = \"p\"\nmaterial = \"Al6061-T6-elastic\"\nmesh = {{ type = \"file\", path = \"distorted.k\" }}\n"
    );
    let loaded = load_case_with(
        &format!("patch-{form}"),
        &body,
        &[("distorted.k", distorted_box())],
    );
    FemSolver::new(&loaded, 1).unwrap()
}

#[test]
fn patch_test_uniform_strain_gives_uniform_stress() {
    for form in ["viscous", "stiffness"] {
        let mut s = patch_solver(form);
        // v = G x with a general (non-symmetric) gradient G (1/s).
        // Strain increments of order 1e-4 per step, so that μ = V0/V − 1 is not lost to
        // cancellation.
        let g = [
            [3e4, -1.2e4, 0.7e4],
            [0.4e4, -2.5e4, 0.9e4],
            [-0.6e4, 1.1e4, 1.8e4],
        ];
        let x: Vec<[f64; 3]> = s.positions().to_vec();
        for (v, p) in s.velocities_mut().iter_mut().zip(&x) {
            for i in 0..3 {
                v[i] = (0..3).map(|j| g[i][j] * p[j]).sum();
            }
        }
        let dt = 1e-9;
        s.step(dt).unwrap();
        let first = s.element_stress(0);
        let scale = first.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        assert!(scale > 1e6, "the field strains the elements: {first:?}");
        for e in 1..s.element_count() {
            let st = s.element_stress(e);
            for c in 0..6 {
                assert!(
                    (st[c] - first[c]).abs() <= 1e-9 * scale,
                    "{form}: element {e} component {c}: {} vs {}",
                    st[c],
                    first[c]
                );
            }
        }
        // Uniform stress, linear velocity: no net force on an interior node, so its
        // velocity keeps the linear field through the next step.
        let before: Vec<[f64; 3]> = s.velocities().to_vec();
        s.step(dt).unwrap();
        let interior: Vec<usize> = (0..x.len())
            .filter(|&n| x[n].iter().all(|&c| c > 1e-6 && c < 3e-3 - 1e-6))
            .collect();
        assert_eq!(interior.len(), 8);
        // The velocity change one unbalanced element force σ h² would cause, for scale.
        let h: f64 = 1e-3;
        let unbalanced = scale * h * h * dt / s.nodal_masses()[interior[0]];
        for &n in &interior {
            for (i, b) in before[n].iter().enumerate() {
                let dv = s.velocities()[n][i] - b;
                assert!(
                    dv.abs() < 1e-9 * unbalanced,
                    "{form}: interior node {n} accelerated: {dv} (scale {unbalanced})"
                );
            }
        }
    }
}

fn single_element(form: &str) -> FemSolver {
    let body = format!(
        "{FRAME}\n[fem]\nhourglass = {{ form = \"{form}\", coefficient = 0.1 }}\n[[fem.parts]]\nname = \"p\"\nmaterial = \"Al6061-T6-elastic\"\nmesh = {{ type = \"box\", min = [0.0, 0.0, 0.0], max = [1e-3, 1e-3, 1e-3], elements = [1, 1, 1] }}\n"
    );
    FemSolver::new(&load_case(&format!("hourglass-{form}"), &body), 1).unwrap()
}

#[test]
fn hourglass_mode_is_resisted_only_by_hourglass_forces() {
    for form in ["viscous", "stiffness"] {
        for (alpha, gamma) in GAMMA.iter().enumerate() {
            let mut s = single_element(form);
            // Pure hourglass velocity mode along z: v_z = a Γ_α at the nodes.
            let a = 1.0;
            let conn = s.element_nodes()[0];
            for (&n, g) in conn.iter().zip(gamma) {
                s.velocities_mut()[n as usize] = [0.0, 0.0, a * g];
            }
            let dt = 1e-9;
            s.step(dt).unwrap();
            // The one-point element sees no strain: no stress at all.
            let st = s.element_stress(0);
            assert!(
                st.iter().all(|c| c.abs() < 1e-3),
                "{form} Γ{alpha}: stress {st:?}"
            );
            let v_mode = |s: &FemSolver| -> f64 {
                conn.iter()
                    .zip(gamma)
                    .map(|(&n, g)| s.velocities()[n as usize][2] * g)
                    .sum::<f64>()
                    / 8.0
            };
            let before = v_mode(&s);
            s.step(dt).unwrap();
            let after = v_mode(&s);
            // Hourglass forces oppose the mode, and they are the only forces.
            assert!(
                after < before,
                "{form} Γ{alpha}: mode not resisted ({before} → {after})"
            );
            let e = s.energy_state().unwrap();
            assert!(
                e.hourglass > 0.0 && e.internal.abs() < 1e-6 * e.hourglass,
                "{form} Γ{alpha}: {e:?}"
            );
            // A rigid translation next to it feels no hourglass force.
            let mut t = single_element(form);
            for v in t.velocities_mut() {
                *v = [3.0, -2.0, 1.0];
            }
            t.step(dt).unwrap();
            t.step(dt).unwrap();
            assert!(t.velocities().iter().all(|v| (v[0] - 3.0).abs() < 1e-12
                && (v[1] + 2.0).abs() < 1e-12
                && (v[2] - 1.0).abs() < 1e-12));
        }
    }
}

#[test]
fn lumped_mass_equals_part_mass() {
    let body = format!(
        "{FRAME}\n[fem]\n[[fem.parts]]\nname = \"p\"\nmaterial = \"OFHC-Cu\"\nmesh = {{ type = \"box\", min = [0.0, 0.0, 0.0], max = [2e-3, 3e-3, 1e-3], elements = [4, 5, 3], grading = [2.0, 0.5, 1.0] }}\n\
         [[fem.parts]]\nname = \"q\"\nmaterial = \"Al6061-T6\"\nmesh = {{ type = \"cylinder\", base = [0.0, 0.0, 5e-3], axis = \"z\", radius = 1e-3, length = 2e-3, elements_square = 3, elements_radial = 2, elements_axial = 4 }}\n"
    );
    let s = FemSolver::new(&load_case("mass", &body), 1).unwrap();
    let total: f64 = s.nodal_masses().iter().sum();
    let box_mass = 8960.0 * 2e-3 * 3e-3 * 1e-3;
    let cyl_volume: f64 = (0..s.element_count())
        .filter(|&e| s.element_parts()[e] == 1)
        .map(|e| s.element_volume(e))
        .sum();
    let expected = box_mass + 2703.0 * cyl_volume;
    assert!(
        (total - expected).abs() < 1e-12 * expected,
        "{total} vs {expected}"
    );
    let elements: f64 = (0..s.element_count()).map(|e| s.element_mass(e)).sum();
    assert!((total - elements).abs() < 1e-12 * expected);
}

/// A clamped plate hit over a patch by a velocity pulse, with enough elements for
/// several work chunks.
const PLATE: &str = r#"
[fem]
hourglass = { form = "stiffness", coefficient = 0.05 }
[[fem.parts]]
name = "p"
material = "Al6061-T6"
mesh = { type = "box", min = [0.0, 0.0, 0.0], max = [20e-3, 20e-3, 2e-3], elements = [24, 24, 3] }
velocity_pulse = { axis = "z", center = 1e-3, width = 4e-3, amplitude = 300.0 }
[[fem.constraints]]
type = "clamp"
node_set = "p.xmax"
[[fem.constraints]]
type = "symmetry"
axis = "x"
position = 0.0
"#;

#[test]
fn one_and_two_threads_are_bitwise_identical() {
    let loaded = load_case("threads", &format!("{FRAME}{PLATE}"));
    let mut one = FemSolver::new(&loaded, 1).unwrap();
    let mut two = FemSolver::new(&loaded, 2).unwrap();
    assert!(one.element_count() > 1024 && one.positions().len() > 2048);
    for _ in 0..60 {
        let dt = one.stable_dt();
        assert_eq!(dt.to_bits(), two.stable_dt().to_bits());
        one.step(dt).unwrap();
        two.step(dt).unwrap();
    }
    assert_eq!(one.positions(), two.positions());
    assert_eq!(one.velocities(), two.velocities());
    assert_eq!(one.energy_state(), two.energy_state());
    assert!(one.energy_state().unwrap().internal > 0.0);
}

#[test]
fn keyword_plate_and_generated_plate_give_identical_histories() {
    let file = common::cases_dir().join("meshes/plate.k");
    let generated = load_case("plate-generated", &format!("{FRAME}{PLATE}"));
    let from_file = load_case(
        "plate-keyword",
        &format!("{FRAME}{}", PLATE.replace(
            "mesh = { type = \"box\", min = [0.0, 0.0, 0.0], max = [20e-3, 20e-3, 2e-3], elements = [24, 24, 3] }",
            &format!("mesh = {{ type = \"file\", path = {:?} }}", file.display().to_string()),
        )),
    );
    let mut a = FemSolver::new(&generated, 1).unwrap();
    let mut b = FemSolver::new(&from_file, 1).unwrap();
    assert_eq!(a.mesh().positions, b.mesh().positions);
    assert_eq!(a.mesh().elements, b.mesh().elements);
    for _ in 0..40 {
        let dt = a.stable_dt();
        assert_eq!(dt.to_bits(), b.stable_dt().to_bits());
        a.step(dt).unwrap();
        b.step(dt).unwrap();
        assert_eq!(a.energy_state(), b.energy_state());
    }
    assert_eq!(a.positions(), b.positions());
}

#[test]
fn erosion_keeps_mass_and_moves_energy_to_the_eroded_account() {
    let case = PLATE
        .replace(
            "coefficient = 0.05 }\n",
            "coefficient = 0.05 }\ncfl = 0.45\n",
        )
        .replace(
            "[[fem.parts]]",
            std::env::var("EROSION")
                .as_deref()
                .unwrap_or("erosion = { plastic_strain = 0.01 }\n[[fem.parts]]"),
        );
    let mut s = FemSolver::new(&load_case("erosion", &format!("{FRAME}{case}")), 1).unwrap();
    let mass: f64 = s.nodal_masses().iter().sum();
    for _ in 0..300 {
        let dt = s.stable_dt();
        s.step(dt).unwrap();
    }
    let e = s.energy_state().unwrap();
    assert!(s.eroded_count() > 0, "no element eroded: {e:?}");
    assert!(e.eroded > 0.0);
    let eroded: Vec<usize> = (0..s.element_count())
        .filter(|&k| s.element_eroded()[k])
        .collect();
    assert_eq!(eroded.len(), s.eroded_count());
    assert!(
        eroded
            .iter()
            .all(|&k| s.element_points()[k].plastic_strain >= 0.01)
    );
    let now: f64 = s.nodal_masses().iter().sum();
    assert_eq!(mass.to_bits(), now.to_bits());
    // The balance still closes with the eroded energy counted (at a Courant number of
    // 0.45: this violent case loses 2 % at 0.9 even without erosion, a time
    // discretisation error that falls to 0.15 % at 0.45).
    let first = {
        let mut t = FemSolver::new(&load_case("erosion-0", &format!("{FRAME}{case}")), 1).unwrap();
        let dt = t.stable_dt();
        t.step(dt).unwrap();
        t.energy_state().unwrap()
    };
    let err = (e.balance() - first.balance()).abs() / first.balance();
    eprintln!("DEBUG {e:?} {first:?}");
    assert!(err < 0.01, "energy balance error {:.3} %", 100.0 * err);
}
