//! Progress in a scheduler's log: with standard error going to a pipe (not a terminal),
//! every run mode — SPH-only, FE-only and coupled — writes progress lines in one format
//! (simulated time of end time, step, dt, wall time, ETA), at the interval that
//! `HVI_PROGRESS_EVERY_S` sets, and a last line when the run ends; `--quiet` writes none.
use std::process::Command;

use hvi_e2e::{binary, scratch, workspace};

/// Runs `coupler run CASE` with stderr piped; returns stderr.
fn run_logged(case: &str, name: &str, extra: &[&str]) -> String {
    let out = scratch(name);
    let out_s = out.to_string_lossy().into_owned();
    let mut args = vec!["run", case, "--resolution", "coarse", "--out", &out_s];
    args.extend_from_slice(extra);
    let o = Command::new(binary("coupler"))
        .args(&args)
        .current_dir(workspace())
        .env("HVI_PROGRESS_EVERY_S", "0.000001")
        .output()
        .unwrap_or_else(|e| panic!("coupler: {e}"));
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(o.status.success(), "{case}: {stderr}");
    let _ = std::fs::remove_dir_all(&out);
    stderr
}

fn progress_lines(stderr: &str) -> Vec<&str> {
    stderr.lines().filter(|l| l.starts_with("t = ")).collect()
}

/// Every line reads `t = A / B µs  step N  dt X s  wall W s  ETA …`, the end time is
/// the case's, the steps grow, and the last line is at the end time.
fn check(case: &str, stderr: &str, t_end_us: f64) {
    let lines = progress_lines(stderr);
    assert!(
        lines.len() >= 2,
        "{case}: progress lines {lines:?} in {stderr}"
    );
    let mut last_step = 0;
    for line in &lines {
        let words: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(words[3], "/", "{line}");
        assert_eq!(words[5], "µs", "{line}");
        let end: f64 = words[4].parse().unwrap_or(f64::NAN);
        assert!((end - t_end_us).abs() < 1e-3, "{case}: end time in {line}");
        assert_eq!(words[6], "step", "{line}");
        let step: u64 = words[7].parse().unwrap_or(0);
        assert!(step >= last_step, "{case}: steps go back in {lines:?}");
        last_step = step;
        assert!(
            line.contains("  dt ") && line.contains(" s  wall ") && line.contains("  ETA "),
            "{line}"
        );
    }
    let final_time: f64 = lines[lines.len() - 1]
        .split_whitespace()
        .nth(2)
        .and_then(|t| t.parse().ok())
        .unwrap_or(f64::NAN);
    assert!(
        (final_time - t_end_us).abs() < 1e-3,
        "{case}: last line {}",
        lines[lines.len() - 1]
    );
}

#[test]
fn a_logged_run_of_each_kind_writes_progress_lines() {
    let sph = run_logged(
        "cases/elastic-wave-sph.toml",
        "progress-sph",
        &["--set", "time.end=0.5e-6", "--set", "time.measure=0.5e-6"],
    );
    check("elastic-wave-sph", &sph, 0.5);
    let fe = run_logged(
        "cases/elastic-wave-fe.toml",
        "progress-fe",
        &["--set", "time.end=0.5e-6", "--set", "time.measure=0.5e-6"],
    );
    check("elastic-wave-fe", &fe, 0.5);
    let coupled = run_logged(
        "cases/mock-wall.toml",
        "progress-coupled",
        &["--set", "time.end=0.5e-6", "--set", "time.measure=0.5e-6"],
    );
    check("mock-wall", &coupled, 0.5);
}

#[test]
fn a_quiet_run_writes_no_progress() {
    let stderr = run_logged(
        "cases/elastic-wave-fe.toml",
        "progress-quiet",
        &[
            "--quiet",
            "--set",
            "time.end=0.5e-6",
            "--set",
            "time.measure=0.5e-6",
        ],
    );
    assert!(progress_lines(&stderr).is_empty(), "{stderr}");
}
