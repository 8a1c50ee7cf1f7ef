//! Skipping quiet particles (`sph.skip_quiet`): a projectile striking one corner of a
//! plate leaves most of the plate at rest for most of the run. With the skip, particles
//! with nothing disturbed within two supports get no neighbour search and no pair sums.
//! With zero thresholds the skip is exact (their sums would be exact zeros): the run
//! writes the same history, gauges, frames and metrics, bit for bit, as the run that
//! computes everything, on 1 thread and on 2 — but round-off-sized values spread two
//! supports a step, so little is skipped. With the default thresholds (1 mm/s, 1 kPa)
//! far more is skipped and the results move by no more than those thresholds allow.

use crate::common;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use hvi_case::LoadedCase;
use hvi_protocol::checkpoint::CheckpointOptions;
use hvi_sph_solver::run::{RunOptions, run_case};

fn temp_dir(name: &str) -> PathBuf {
    common::temp_dir("sph-quiet-test", name)
}

/// A 1 mm Al cube at 3 km/s on the corner of a 16 × 16 × 1 mm plate (symmetry planes
/// x = 0 and y = 0 through the impact point), 1.2 µs: the plate's far side stays quiet.
/// The deactivation box removes the plate's last column of particles at the start.
fn case(dir: &Path, skip: bool, thresholds: &str) -> LoadedCase {
    let library = concat!(env!("CARGO_MANIFEST_DIR"), "/../cases/materials.toml");
    let text = format!(
        r#"
name = "quiet-corner"
material_library = "{library}"

[time]
end = 1.2e-6
output_interval = 0.4e-6
history_interval = 0.05e-6
measure = 1.2e-6

[sph]
spacing = 0.5e-3
skip_quiet = {skip}
{thresholds}

[[parts]]
name = "plate"
material = "Al6061-T6"
shape = {{ box = {{ min = [0.0, 0.0, 0.0], max = [16.0e-3, 16.0e-3, 1.0e-3] }} }}

[[parts]]
name = "projectile"
material = "Al6061-T6"
shape = {{ box = {{ min = [0.0, 0.0, -1.1e-3], max = [1.0e-3, 1.0e-3, -0.1e-3] }} }}
velocity = [0.0, 0.0, 3000.0]

# Cuts the plate's last column of particles off from the start: deactivated
# particles have no grid cell, and the skip must leave them alone.
[deactivation_box]
min = [-1.0e-3, -1.0e-3, -5.0e-3]
max = [15.7e-3, 20.0e-3, 5.0e-3]

[[symmetry]]
axis = "x"
position = 0.0

[[symmetry]]
axis = "y"
position = 0.0

[metrics]
kind = "debris_cloud"
projectile = "projectile"
target = "plate"
axis = "z"

[[sph.gauges]]
name = "near"
point = [2.0e-3, 0.25e-3, 0.5e-3]

[[sph.gauges]]
name = "far"
point = [12.0e-3, 0.25e-3, 0.5e-3]
"#
    );
    let path = dir.join("case.toml");
    std::fs::write(&path, text).expect("case file");
    hvi_case::load(&path, None, &[]).expect("case loads")
}

fn run(case: &LoadedCase, out: &Path, threads: usize) -> serde_json::Value {
    let options = RunOptions {
        out: out.to_owned(),
        threads,
        quiet: true,
        stop: Arc::new(AtomicBool::new(false)),
        checkpoint: CheckpointOptions::default(),
    };
    run_case(case, &options).expect("run");
    let text = std::fs::read_to_string(out.join("metrics.json")).expect("metrics.json");
    serde_json::from_str(&text).expect("json")
}

fn share(metrics: &serde_json::Value) -> f64 {
    metrics["diagnostics"]["quiet_particle_step_share"]
        .as_f64()
        .expect("share")
}

/// Largest relative difference between the numbers of two JSON values of one shape.
fn worst_relative(a: &serde_json::Value, b: &serde_json::Value) -> f64 {
    use serde_json::Value;
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().expect("x"), y.as_f64().expect("y"));
            (x - y).abs() / x.abs().max(y.abs()).max(f64::MIN_POSITIVE)
        }
        (Value::Object(x), Value::Object(y)) => {
            assert_eq!(x.len(), y.len(), "{a} vs {b}");
            x.iter()
                .map(|(k, v)| worst_relative(v, &y[k]))
                .fold(0.0, f64::max)
        }
        (Value::Array(x), Value::Array(y)) => {
            assert_eq!(x.len(), y.len(), "{a} vs {b}");
            x.iter()
                .zip(y)
                .map(|(u, v)| worst_relative(u, v))
                .fold(0.0, f64::max)
        }
        _ => {
            assert_eq!(a, b);
            0.0
        }
    }
}

/// Columns of a csv file as numbers, by header name.
fn columns(path: &Path) -> Vec<(String, Vec<f64>)> {
    let text = std::fs::read_to_string(path).expect("csv");
    let mut lines = text.lines();
    let names: Vec<String> = lines
        .next()
        .expect("header")
        .split(',')
        .map(String::from)
        .collect();
    let mut cols: Vec<(String, Vec<f64>)> = names.into_iter().map(|n| (n, Vec::new())).collect();
    for line in lines {
        for (c, v) in cols.iter_mut().zip(line.split(',')) {
            c.1.push(v.parse().expect("number"));
        }
    }
    cols
}

#[test]
fn the_exact_skip_changes_no_bit_of_the_results() {
    let root = temp_dir("bitwise");
    let full = run(&case(&root, false, ""), &root.join("full"), 1);
    assert_eq!(share(&full), 0.0);
    let skipping = case(&root, true, "quiet_velocity = 0.0\nquiet_stress = 0.0");
    for threads in [1, 2] {
        let out = root.join(format!("skip-{threads}"));
        let skipped = run(&skipping, &out, threads);
        assert!(share(&skipped) > 0.0, "nothing was skipped");
        let (a, b) = (
            common::output_files(&root.join("full")),
            common::output_files(&out),
        );
        assert_eq!(a.len(), b.len());
        assert!(a.iter().any(|f| f.0 == "gauges.csv"));
        for ((name, x), (_, y)) in a.iter().zip(&b) {
            assert!(x == y, "{name} differs with the skip on {threads} threads");
        }
        for key in ["metrics", "energy", "steps", "t_end_s"] {
            assert_eq!(full[key], skipped[key], "{key}");
        }
    }
    let _ = std::fs::remove_dir_all(root);
}

#[test]
fn the_default_thresholds_skip_much_and_move_the_results_by_little() {
    let root = temp_dir("thresholds");
    let full = run(&case(&root, false, ""), &root.join("full"), 1);
    let skipped = run(&case(&root, true, ""), &root.join("skip"), 2);
    let share = share(&skipped);
    assert!(share > 0.2, "only {share} of the particle-steps were quiet");
    let moved = worst_relative(&full["metrics"], &skipped["metrics"]);
    assert!(moved <= 1e-6, "the metrics moved by {moved:e} (relative)");
    assert_eq!(full["steps"], skipped["steps"]);
    for name in ["history.csv", "gauges.csv"] {
        let (a, b) = (
            columns(&root.join("full").join(name)),
            columns(&root.join("skip").join(name)),
        );
        assert_eq!(a.len(), b.len());
        for ((column, x), (_, y)) in a.iter().zip(&b) {
            assert_eq!(x.len(), y.len(), "{name} {column}");
            let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let worst = x
                .iter()
                .zip(y)
                .fold(0.0f64, |m, (u, v)| m.max((u - v).abs()));
            assert!(
                worst <= 1e-6 * scale,
                "{name} {column}: differs by {worst:e} of {scale:e}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(root);
}
