//! Coupling cost: a two-layer SPH slab tied along its lower face to an FE plate
//! (`cases/bench-coupling.toml`), n × n interface particles, run for a few steps over
//! threads and over iceoryx2 shared memory. Reports per step the wall time, the part
//! spent outside the partners' own computation (transport, mapping, bookkeeping) and
//! its share, and that time per interface exchange (three round trips a step).
//!
//! `cargo bench -p hvi-coupler` measures 1e4 and 1e5 interface particles; run as a test
//! (`cargo test --benches`) it makes one small smoke run per transport.
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use hvi_coupler::coupled::run_coupled;
use hvi_coupler::launch::{LaunchSpec, Transport};
use hvi_coupler::master::MasterOptions;

fn measure(n: usize, transport: Transport, steps: usize) {
    let case = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../cases/bench-coupling.toml"
    ));
    let dx = 0.1e-3;
    let side = n as f64 * dx;
    // dt ≈ cfl · h / c ≈ 2.4 ns at this spacing.
    let end = steps as f64 * 2.4e-9;
    let set = vec![
        format!("parts[0].shape.box.max=[{side:e}, {side:e}, 0.2e-3]"),
        format!("fem.parts[0].mesh.max=[{side:e}, {side:e}, 0.0]"),
        format!("fem.parts[0].mesh.elements=[{n}, {n}, 1]"),
        format!("time.end={end:e}"),
        format!("time.measure={end:e}"),
    ];
    let out = std::env::temp_dir().join(format!("hvi-bench-coupling-{n}-{}", std::process::id()));
    let spec = LaunchSpec {
        case: case.clone(),
        resolution: None,
        set: set.clone(),
        allow_unsafe: false,
        threads: 1,
        out: out.clone(),
        deadline: Duration::from_secs(600),
    };
    let loaded = hvi_case::load(&case, None, &set).unwrap_or_else(|e| panic!("{e}"));
    let options = MasterOptions {
        progress: false,
        stop: Arc::new(AtomicBool::new(false)),
        checkpoint: Default::default(),
    };
    let s = run_coupled(&loaded, &spec, transport, &options).unwrap_or_else(|e| panic!("{e}"));
    let _ = std::fs::remove_dir_all(&out);
    let steps = s.run.steps.max(1) as f64;
    let wall = s.run.step_wall_s / steps;
    let coupling = s.run.coupling_s / steps;
    println!(
        "{:>8} interface particles  {:<7}  step {:>9.3} ms  coupling {:>8.3} ms/step  share {:>6.2} %  per exchange {:>8.3} ms",
        s.run.slaves,
        match transport {
            Transport::Threads => "threads",
            Transport::Shm => "shm",
        },
        wall * 1e3,
        coupling * 1e3,
        100.0 * coupling / wall,
        coupling / 3.0 * 1e3
    );
}

fn main() {
    let full = std::env::args().any(|a| a == "--bench");
    let sizes: &[usize] = if full { &[100, 316] } else { &[10] };
    let steps = if full { 6 } else { 2 };
    for &n in sizes {
        for transport in [Transport::Threads, Transport::Shm] {
            measure(n, transport, steps);
        }
    }
}
