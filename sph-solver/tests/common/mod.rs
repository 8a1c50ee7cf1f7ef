//! Builders shared by the SPH integration tests.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use hvi_case::{Aabb, Shape, SphSettings, SymmetryPlane};
use hvi_materials::Material;
use hvi_sph_solver::Solver;
use hvi_sph_solver::particles::{Particles, fill_shape};

/// The project's material library.
pub fn library() -> BTreeMap<String, Material> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../cases/materials.toml");
    let text = std::fs::read_to_string(path).expect("material library");
    toml::from_str(&text).expect("material library parses")
}

/// A body: shape, velocity.
pub struct Body {
    pub shape: Shape,
    pub velocity: [f64; 3],
}

/// A solver over `bodies` of one material at spacing `dx`.
pub fn solver(
    material: &str,
    bodies: &[Body],
    dx: f64,
    symmetry: &[SymmetryPlane],
    deactivation: Option<Aabb>,
    threads: usize,
) -> Solver {
    let settings = SphSettings {
        spacing: Some(dx),
        ..SphSettings::default()
    };
    let particles = particles_of(material, bodies, dx, &settings, symmetry);
    let m = library()[material].clone();
    solver_of(
        particles,
        material,
        m,
        settings,
        symmetry,
        deactivation,
        threads,
    )
}

/// The particles of `bodies` (part i is body i) of one material on lattices of spacing
/// `dx`, with h0 = `settings.h_factor` · dx.
pub fn particles_of(
    material: &str,
    bodies: &[Body],
    dx: f64,
    settings: &SphSettings,
    symmetry: &[SymmetryPlane],
) -> Particles {
    let m = library()[material].clone();
    let mut particles = Particles::default();
    for (part, body) in bodies.iter().enumerate() {
        let lattice = fill_shape(&body.shape, dx, symmetry);
        for p in &lattice.points {
            particles.push(
                part as u16,
                0,
                &m,
                *p,
                body.velocity,
                m.density * lattice.volume_per_point,
                settings.h_factor * dx,
            );
        }
    }
    particles
}

/// A solver over `particles` of `material` (a library entry or a variant of one), named
/// `name`; part i is named `body{i}`.
pub fn solver_of(
    particles: Particles,
    name: &str,
    material: Material,
    settings: SphSettings,
    symmetry: &[SymmetryPlane],
    deactivation: Option<Aabb>,
    threads: usize,
) -> Solver {
    let parts = particles.part.iter().max().map_or(0, |&p| p as usize + 1);
    let names = (0..parts).map(|i| format!("body{i}")).collect();
    Solver::from_particles(
        particles,
        vec![material],
        vec![name.to_owned()],
        names,
        settings,
        symmetry.to_vec(),
        deactivation,
        threads,
    )
    .expect("solver")
}

pub fn cube(min: [f64; 3], size: [f64; 3]) -> Shape {
    Shape::Box {
        min,
        max: [min[0] + size[0], min[1] + size[1], min[2] + size[2]],
    }
}

/// A fresh, empty folder under the system's temporary folder, unique to this process
/// and call.
pub fn temp_dir(prefix: &str, name: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let d = std::env::temp_dir().join(format!(
        "{prefix}-{}-{}-{name}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// Every csv, vtp and pvd output of the run folder `out`, by name.
pub fn output_files(out: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(out)
        .expect("out")
        .map(|e| e.expect("entry").path())
        .filter(|p| {
            let name = p.file_name().unwrap().to_string_lossy();
            name.ends_with(".csv") || name.ends_with(".vtp") || name.ends_with(".pvd")
        })
        .map(|p| {
            let bytes = std::fs::read(&p).expect("read");
            (p.file_name().unwrap().to_string_lossy().into_owned(), bytes)
        })
        .collect();
    v.sort();
    v
}
