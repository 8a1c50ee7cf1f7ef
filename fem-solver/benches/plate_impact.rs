//! Element-steps per second on a 100 × 100 × 10 (100k element) Al 6061-T6 plate whose
//! centre is struck by a 1 km/s velocity pulse (plastic flow, shock, bulk viscosity,
//! stiffness hourglass control), for 1 and 2 threads, with the share of step time in
//! element forces (kinematics and nodal force assembly), hourglass control, stress update
//! (constitutive) and nodal update. The issue's target is ≥ 2e6 element-steps/s per core.
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use hvi_fem_solver::{FemSolver, StepTimes};

const CASE: &str = r#"
name = "bench-plate"
[time]
end = 1.0e-6
measure = 1.0e-6
output_interval = 1.0e-6
[metrics]
kind = "taylor_bar"
part = "plate"
axis = "z"
[fem]
hourglass = { form = "stiffness", coefficient = 0.05 }
[[fem.parts]]
name = "plate"
material = "Al6061-T6"
mesh = { type = "box", min = [0.0, 0.0, 0.0], max = [0.1, 0.1, 0.01], elements = [100, 100, 10] }
velocity_pulse = { axis = "z", center = 0.0, width = 0.012, amplitude = 1000.0 }
[[fem.constraints]]
type = "clamp"
node_set = "plate.xmax"
[[fem.constraints]]
type = "clamp"
node_set = "plate.ymax"
"#;

fn solver(threads: usize) -> FemSolver {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("fem-bench");
    std::fs::create_dir_all(&dir).expect("scratch folder");
    let lib = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases/materials.toml");
    let path = dir.join("plate.toml");
    std::fs::write(
        &path,
        format!("material_library = {:?}\n{CASE}", lib.display().to_string()),
    )
    .expect("case file");
    let loaded = hvi_case::load(&path, None, &[]).expect("bench case");
    let mut s = FemSolver::new(&loaded, threads).expect("solver");
    // Get the impact going before measuring.
    for _ in 0..5 {
        let dt = s.stable_dt();
        s.step(dt).expect("step");
    }
    s
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("plate_impact_100k");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(10))
        .warm_up_time(Duration::from_secs(2));
    for threads in [1, 2] {
        let mut s = solver(threads);
        let elements = s.element_count() as f64;
        group.throughput(criterion::Throughput::Elements(s.element_count() as u64));
        group.bench_function(format!("step_{threads}_threads"), |b| {
            b.iter(|| {
                let dt = s.stable_dt();
                s.step(dt).expect("step");
            })
        });
        // Element-steps/s per thread over a fixed number of plain steps, then the share of
        // each phase from profiled steps (their per-element timers slow them down, so
        // they are not used for the rate).
        let steps = 10;
        let start = Instant::now();
        for _ in 0..steps {
            let dt = s.stable_dt();
            s.step(dt).expect("step");
        }
        let rate = elements * steps as f64 / start.elapsed().as_secs_f64();
        let mut t = StepTimes::default();
        for _ in 0..3 {
            let dt = s.stable_dt();
            let p = s.step_timed(dt).expect("step");
            t.nodes += p.nodes;
            t.forces += p.forces;
            t.hourglass += p.hourglass;
            t.stress += p.stress;
        }
        let pct = |d: Duration| 100.0 * d.as_secs_f64() / t.total().as_secs_f64();
        eprintln!(
            "{threads} thread(s): {rate:.3e} element-steps/s ({:.3e} per thread); element forces {:.0} %, hourglass {:.0} %, stress update {:.0} %, nodal update {:.0} %",
            rate / threads as f64,
            pct(t.forces),
            pct(t.hourglass),
            pct(t.stress),
            pct(t.nodes),
        );
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
