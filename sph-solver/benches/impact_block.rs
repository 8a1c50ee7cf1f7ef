//! Throughput of the SPH step on a fixed impact block (~50k particles): a 6 mm Al sphere
//! at 5 km/s into a 28 × 28 × 4 mm Al 6061-T6 plate, full model, spacing 0.4 mm.
//! Reports particle-steps per second per thread (of wall time, and of the CPU time the
//! process's threads ran, which other jobs on a loaded machine inflate far less) and the
//! share of step time per stage.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use hvi_case::{Shape, SphSettings};
use hvi_materials::Material;
use hvi_sph_solver::Solver;
use hvi_sph_solver::particles::{Particles, fill_shape};

fn impact_block(threads: usize) -> Solver {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../cases/materials.toml");
    let lib: BTreeMap<String, Material> =
        toml::from_str(&std::fs::read_to_string(path).expect("material library"))
            .expect("library parses");
    let m = lib["Al6061-T6"].clone();
    let dx = 0.4e-3;
    let settings = SphSettings {
        spacing: Some(dx),
        ..SphSettings::default()
    };
    let bodies = [
        (
            Shape::Sphere {
                center: [0.0, 0.0, -3.0e-3],
                radius: 3.0e-3,
            },
            5000.0,
        ),
        (
            Shape::Box {
                min: [-14e-3, -14e-3, 0.0],
                max: [14e-3, 14e-3, 4e-3],
            },
            0.0,
        ),
    ];
    let mut particles = Particles::default();
    for (part, (shape, v)) in bodies.iter().enumerate() {
        let lattice = fill_shape(shape, dx, &[]);
        for p in &lattice.points {
            particles.push(
                part as u16,
                0,
                &m,
                *p,
                [0.0, 0.0, *v],
                m.density * lattice.volume_per_point,
                1.2 * dx,
            );
        }
    }
    let mut s = Solver::from_particles(
        particles,
        vec![m],
        vec!["Al6061-T6".into()],
        vec!["projectile".into(), "plate".into()],
        settings,
        Vec::new(),
        None,
        threads,
    )
    .expect("solver");
    for _ in 0..20 {
        s.step(f64::INFINITY).expect("warm-up step");
    }
    s
}

/// CPU time (s) that the threads of this process have run, from the scheduler's
/// per-thread statistics (`/proc/self/task/*/schedstat`, first field in ns); `None`
/// where those are not available.
fn process_cpu_seconds() -> Option<f64> {
    let mut total = 0u64;
    for task in std::fs::read_dir("/proc/self/task").ok()? {
        let stat = std::fs::read_to_string(task.ok()?.path().join("schedstat")).ok()?;
        total += stat.split_whitespace().next()?.parse::<u64>().ok()?;
    }
    Some(total as f64 * 1e-9)
}

fn bench(c: &mut Criterion) {
    let max_threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let mut group = c.benchmark_group("sph_step");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(10))
        .warm_up_time(Duration::from_secs(1));
    for threads in [1, max_threads] {
        let mut solver = impact_block(threads);
        let particles = solver.active_count();
        let before = *solver.stage_times();
        let cpu_before = process_cpu_seconds();
        let start = Instant::now();
        let mut steps = 0u64;
        group.bench_function(
            format!("impact_block_{particles}_particles_{threads}_threads"),
            |b| {
                b.iter(|| {
                    solver.step(f64::INFINITY).expect("step");
                    steps += 1;
                })
            },
        );
        let wall = start.elapsed().as_secs_f64();
        let cpu = process_cpu_seconds()
            .zip(cpu_before)
            .map(|(now, was)| now - was);
        let t = *solver.stage_times();
        let total = t.total() - before.total();
        let share = |now: f64, was: f64| 100.0 * (now - was) / total;
        let per_cpu = cpu.map_or("n/a".to_string(), |cpu| {
            format!("{:.3e}", particles as f64 * steps as f64 / cpu)
        });
        println!(
            "impact block: {particles} particles, {threads} thread(s): {:.3e} particle-steps/s per thread; \
             {per_cpu} particle-steps per CPU second; time shares: neighbour search {:.1} %, forces {:.1} %, stress update {:.1} %, integration {:.1} %",
            particles as f64 * steps as f64 / wall / threads as f64,
            share(t.neighbour_search, before.neighbour_search),
            share(t.forces, before.forces),
            share(t.stress_update, before.stress_update),
            share(t.integration, before.integration),
        );
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
