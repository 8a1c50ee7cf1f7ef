//! `checkpoint.bin` and restart of an SPH run: a run continued from a checkpoint
//! written halfway writes the same history, gauges, frames and metrics, bit for bit, as
//! the run that was never interrupted; a bad checkpoint is refused with an error naming
//! it.

use crate::common;

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use hvi_case::LoadedCase;
use hvi_protocol::checkpoint::{self, CheckpointOptions};
use hvi_sph_solver::run::{RunError, RunOptions, run_case};

fn temp_dir(name: &str) -> PathBuf {
    common::temp_dir("sph-restart-test", name)
}

/// A 4 × 4 × 3 mm Al block (384 particles) carrying a velocity pulse, reordered every
/// other step, with two gauges; `overrides` as `--set` values.
fn case(dir: &Path, overrides: &[&str]) -> LoadedCase {
    let library = concat!(env!("CARGO_MANIFEST_DIR"), "/../cases/materials.toml");
    let text = format!(
        r#"
name = "restart-block"
material_library = "{library}"

[time]
end = 1.0e-6
output_interval = 0.1e-6
history_interval = 0.03e-6
measure = 1.0e-6

[sph]
spacing = 0.5e-3
reorder_interval = 2

[[parts]]
name = "block"
material = "Al6061-T6"
shape = {{ box = {{ min = [0.0, 0.0, 0.0], max = [4.0e-3, 4.0e-3, 3.0e-3] }} }}
velocity = [0.0, 0.0, 50.0]
velocity_pulse = {{ axis = "z", center = 1.5e-3, width = 2.0e-3, amplitude = 5.0 }}

[metrics]
kind = "wave_speed"
part = "block"
axis = "z"

[[sph.gauges]]
name = "mid"
point = [2.0e-3, 2.0e-3, 1.5e-3]

[[sph.gauges]]
name = "top"
point = [2.0e-3, 2.0e-3, 2.9e-3]
"#
    );
    let path = dir.join("case.toml");
    std::fs::write(&path, text).expect("case file");
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    hvi_case::load(&path, None, &overrides).expect("case loads")
}

fn run(case: &LoadedCase, out: &Path, checkpoint: CheckpointOptions) -> Result<(), RunError> {
    let options = RunOptions {
        out: out.to_owned(),
        threads: 1,
        quiet: true,
        stop: Arc::new(AtomicBool::new(false)),
        checkpoint,
    };
    run_case(case, &options).map(|_| ())
}

/// The parts of `metrics.json` that do not depend on the wall clock.
fn physics(out: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(out.join("metrics.json")).expect("metrics.json");
    let v: serde_json::Value = serde_json::from_str(&text).expect("json");
    serde_json::json!([
        v["metrics"],
        v["energy"],
        v["steps"],
        v["t_end_s"],
        v["diagnostics"]["removed_particles"]
    ])
}

fn assert_same_outputs(a: &Path, b: &Path) {
    let (fa, fb) = (common::output_files(a), common::output_files(b));
    let names = |f: &[(String, Vec<u8>)]| f.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&fa), names(&fb));
    assert!(fa.iter().any(|f| f.0 == "gauges.csv"));
    for ((name, x), (_, y)) in fa.iter().zip(&fb) {
        assert!(
            x == y,
            "{name} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
    assert_eq!(physics(a), physics(b));
}

/// A run with checkpoints, and restarts from one in a fresh folder and in its own, give
/// the uninterrupted run's outputs bitwise.
fn assert_restart_is_bitwise(name: &str, overrides: &[&str]) {
    let root = temp_dir(name);
    let c = case(&root, overrides);
    let (whole, with_checkpoint, fresh) = (root.join("a"), root.join("b"), root.join("c"));
    run(&c, &whole, CheckpointOptions::default()).expect("uninterrupted run");
    let every = CheckpointOptions {
        every: Some(0.55e-6),
        restart: None,
    };
    run(&c, &with_checkpoint, every).expect("run with checkpoints");
    assert_same_outputs(&whole, &with_checkpoint);
    let file = with_checkpoint.join(checkpoint::FILE_NAME);
    let header = checkpoint::read_header(&file).expect("read");
    // A step boundary within round-off of the multiple counts as at it (`Cadence`).
    assert!(
        header.time >= 0.55e-6 * (1.0 - 1e-12) && header.time < 0.6e-6,
        "{header:?}"
    );
    assert_eq!(header.solver, "sph");

    // In a fresh folder: the outputs before the checkpoint come from its folder.
    let restart = |out: &Path| {
        run(
            &c,
            out,
            CheckpointOptions {
                every: None,
                restart: Some(file.clone()),
            },
        )
    };
    restart(&fresh).expect("restart in a fresh folder");
    assert_same_outputs(&whole, &fresh);
    // In the checkpoint's own folder: the files are cut back to the checkpoint.
    restart(&with_checkpoint).expect("restart in place");
    assert_same_outputs(&whole, &with_checkpoint);
    let _ = std::fs::remove_dir_all(root);
}

#[test]
fn restarted_run_is_bitwise_the_uninterrupted_one() {
    assert_restart_is_bitwise("bitwise", &[]);
}

/// The compatible energy equation keeps no state beyond the particles': its restart is
/// bitwise too.
#[test]
fn a_compatible_energy_run_restarts_bitwise() {
    assert_restart_is_bitwise("compatible", &["sph.energy_equation=compatible"]);
}

#[test]
fn bad_checkpoints_are_refused_naming_the_file() {
    let root = temp_dir("bad");
    let c = case(&root, &[]);
    let out = root.join("a");
    let every = CheckpointOptions {
        every: Some(0.3e-6),
        restart: None,
    };
    run(&c, &out, every).expect("run with checkpoints");
    let file = out.join(checkpoint::FILE_NAME);
    let refused = |case: &LoadedCase, path: &Path| {
        let e = run(
            case,
            &root.join("r"),
            CheckpointOptions {
                every: None,
                restart: Some(path.to_owned()),
            },
        )
        .expect_err("refused");
        let message = e.to_string();
        assert!(message.contains(&path.display().to_string()), "{message}");
        message
    };
    let other = case(&root, &["sph.cfl=0.25"]);
    assert!(refused(&other, &file).contains("other settings"));
    let bytes = std::fs::read(&file).expect("checkpoint");
    let cut = root.join("cut.bin");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).expect("write");
    assert!(refused(&c, &cut).contains("truncated"));
    let junk = root.join("junk.bin");
    std::fs::write(&junk, b"t,dt\n").expect("write");
    assert!(refused(&c, &junk).contains("not a checkpoint"));
    assert!(refused(&c, &root.join("missing.bin")).contains("missing.bin"));
    let _ = std::fs::remove_dir_all(root);
}
