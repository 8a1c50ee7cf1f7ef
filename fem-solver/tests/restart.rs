//! `checkpoint.bin` and restart of an FE run: continued from a checkpoint written
//! halfway, a run writes the same history, gauges, frames and metrics, bit for bit, as
//! the run that was never interrupted.
use crate::common;

use std::path::{Path, PathBuf};

use hvi_fem_solver::run::{RunOptions, run};
use hvi_protocol::checkpoint::{self, CheckpointOptions};

fn options(out: &Path, checkpoint: CheckpointOptions) -> RunOptions {
    RunOptions {
        out: Some(out.to_owned()),
        threads: 2,
        progress: false,
        checkpoint,
        stop: Default::default(),
    }
}

/// The parts of `metrics.json` that do not depend on the wall clock.
fn physics(out: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(out.join("metrics.json")).expect("metrics.json");
    let v: serde_json::Value = serde_json::from_str(&text).expect("json");
    serde_json::json!([v["metrics"], v["energy"], v["steps"], v["eroded_elements"]])
}

/// Every CSV, frame and collection file, by name.
fn files(out: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(out)
        .expect("out")
        .map(|e| e.expect("entry").path())
        .filter(|p| {
            p.extension()
                .is_some_and(|x| x == "csv" || x == "vtu" || x == "pvd")
        })
        .map(|p| {
            let bytes = std::fs::read(&p).expect("read");
            (p.file_name().unwrap().to_string_lossy().into_owned(), bytes)
        })
        .collect();
    v.sort();
    v
}

fn assert_same_outputs(a: &Path, b: &Path) {
    let (fa, fb) = (files(a), files(b));
    let names = |f: &[(String, Vec<u8>)]| f.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&fa), names(&fb));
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

/// Runs case `name` (with `set`) whole, with a checkpoint at `every`, and continued
/// from that checkpoint in a fresh folder and in its own; all four agree bitwise.
fn check_restart(name: &str, resolution: Option<&str>, set: &[String], every: f64) {
    let root = common::scratch(&format!("restart-{name}"));
    let case = common::cases_dir().join(format!("{name}.toml"));
    let loaded = hvi_case::load(&case, resolution, set).expect("case");
    let dirs: Vec<PathBuf> = ["whole", "checkpointed", "fresh"]
        .iter()
        .map(|d| root.join(d))
        .collect();
    let whole = run(&loaded, &options(&dirs[0], CheckpointOptions::default())).expect("run");
    let with = CheckpointOptions {
        every: Some(every),
        restart: None,
    };
    run(&loaded, &options(&dirs[1], with)).expect("run with checkpoints");
    assert_same_outputs(&dirs[0], &dirs[1]);
    let file = dirs[1].join(checkpoint::FILE_NAME);
    let header = checkpoint::read_header(&file).expect("checkpoint");
    assert_eq!(header.solver, "fem");
    assert!(
        header.step > 0 && header.step < whole.steps,
        "checkpoint at step {} of {}",
        header.step,
        whole.steps
    );
    let restart = CheckpointOptions {
        every: None,
        restart: Some(file),
    };
    for dir in [&dirs[2], &dirs[1]] {
        let resumed = run(&loaded, &options(dir, restart.clone())).expect("restart");
        assert_eq!(resumed.steps, whole.steps);
        assert_same_outputs(&dirs[0], dir);
    }
    let other = hvi_case::load(&case, resolution, &["fem.cfl=0.5".to_string()]).expect("case");
    let e = run(&other, &options(&root.join("other"), restart)).expect_err("other settings");
    assert!(e.to_string().contains("checkpoint.bin"), "{e}");
    let _ = std::fs::remove_dir_all(root);
}

#[test]
fn elastic_wave_restart_is_bitwise() {
    check_restart("elastic-wave-fe", Some("coarse"), &[], 1.7e-6);
}

#[test]
fn taylor_bar_restart_is_bitwise() {
    check_restart(
        "taylor-bar",
        Some("coarse"),
        &["time.end=6e-6".to_string(), "time.measure=6e-6".to_string()],
        2.5e-6,
    );
}
