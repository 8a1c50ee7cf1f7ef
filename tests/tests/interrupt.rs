//! Ctrl-C (SIGINT), SIGTERM and SIGHUP stop a run cleanly: the process exits 130
//! within seconds, the output folder says why (`FAILED`, `run.json` ending
//! `interrupted`) and no metrics are presented as a result; a second signal still
//! writes `FAILED`. FE-only runs stop so too. The coupler removes the /dev/shm files of
//! dead runs on start, never a live run's.
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use hvi_e2e::{binary, scratch, workspace};

#[test]
fn sigint_stops_a_run_cleanly() {
    let out = scratch("interrupt");
    let mut child = Command::new(binary("coupler"))
        .args([
            "run",
            "cases/sibeaud-sph.toml",
            "--resolution",
            "coarse",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .current_dir(workspace())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("spawn coupler: {e}"));
    let started = Instant::now();
    while !out.join("particles_0000.vtp").exists() && started.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(50));
    }
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    assert!(kill.is_ok_and(|s| s.success()), "kill -INT");
    let signalled = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap_or(None) {
            break status;
        }
        assert!(
            signalled.elapsed() < Duration::from_secs(10),
            "run did not stop within 10 s of SIGINT"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(status.code(), Some(130), "exit 130 after an interrupt");
    let failed = std::fs::read_to_string(out.join("FAILED")).unwrap_or_default();
    assert!(
        failed.contains("interrupted at step"),
        "FAILED says why: {failed}"
    );
    assert!(
        !out.join("metrics.json").exists(),
        "no metrics from an interrupted run"
    );
    let _ = std::fs::remove_dir_all(&out);
}

/// Starts `coupler run ARGS --out OUT --quiet --threads 1`, waits for `frame` in OUT,
/// sends each of `signals`, and returns the exit code and standard error.
fn signalled(out: &Path, args: &[&str], frame: &str, signals: &[&str]) -> (Option<i32>, String) {
    let mut child = Command::new(binary("coupler"))
        .arg("run")
        .args(args)
        .args(["--quiet", "--threads", "1", "--out"])
        .arg(out)
        .current_dir(workspace())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("spawn coupler: {e}"));
    while !out.join(frame).exists() {
        assert!(
            child.try_wait().ok().flatten().is_none(),
            "the run ended before {frame}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    for signal in signals {
        let sent = Command::new("kill")
            .args([&format!("-{signal}"), &child.id().to_string()])
            .status();
        assert!(sent.is_ok_and(|s| s.success()), "kill -{signal}");
    }
    let output = child
        .wait_with_output()
        .unwrap_or_else(|e| panic!("wait: {e}"));
    (
        output.status.code(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

/// The folder of an interrupted run: FAILED, no result, run.json says so.
fn interrupted(out: &Path, code: Option<i32>, stderr: &str) {
    assert_eq!(code, Some(130), "{stderr}");
    assert!(out.join("FAILED").is_file(), "no FAILED: {stderr}");
    for result in ["metrics.json", "report.md"] {
        assert!(!out.join(result).exists(), "{result} of an interrupted run");
    }
    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap_or_default())
            .unwrap_or_default();
    assert_eq!(run["outcome"], "interrupted", "{run}");
    assert!(run["end"].is_string(), "{run}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

const SPH: [&str; 3] = ["cases/elastic-wave-sph.toml", "--resolution", "coarse"];

#[test]
fn sigterm_stops_an_sph_run_like_ctrl_c() {
    let out = scratch("sigterm-sph");
    let (code, stderr) = signalled(&out, &SPH, "particles_0000.vtp", &["TERM"]);
    interrupted(&out, code, &stderr);
    assert!(stderr.contains("interrupted at step"), "{stderr}");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn sighup_stops_an_fe_only_run_with_a_last_frame() {
    let out = scratch("sighup-fe");
    let long = [
        "cases/elastic-wave-fe.toml",
        "--resolution",
        "coarse",
        "--set",
        "time.end=1e-2",
        "--set",
        "time.output_interval=1e-3",
    ];
    let (code, stderr) = signalled(&out, &long, "fem_0000.vtu", &["HUP"]);
    interrupted(&out, code, &stderr);
    let failed = std::fs::read_to_string(out.join("FAILED")).unwrap_or_default();
    assert!(failed.contains("interrupted at step"), "{failed}");
    assert!(
        out.join("fem_0001.vtu").is_file(),
        "a last frame of the stop"
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_second_ctrl_c_still_writes_failed() {
    let out = scratch("second-sigint");
    let (code, stderr) = signalled(&out, &SPH, "particles_0000.vtp", &["INT", "INT"]);
    interrupted(&out, code, &stderr);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn the_coupler_removes_shared_memory_of_dead_runs_only() {
    let mut gone = Command::new("true")
        .spawn()
        .unwrap_or_else(|e| panic!("true: {e}"));
    let dead = gone.id();
    let _ = gone.wait();
    let base36 = |mut v: u32| {
        let mut d = Vec::new();
        loop {
            d.push(char::from_digit(v % 36, 36).unwrap_or('0'));
            v /= 36;
            if v == 0 {
                break;
            }
        }
        d.iter().rev().collect::<String>()
    };
    let file = |pid: u32| PathBuf::from(format!("/dev/shm/hvi_{}_e2etest_left.data", base36(pid)));
    let (dead_file, live_file) = (file(dead), file(std::process::id()));
    std::fs::write(&dead_file, "a killed run's").unwrap_or_else(|e| panic!("{e}"));
    std::fs::write(&live_file, "a live run's").unwrap_or_else(|e| panic!("{e}"));
    let out = scratch("dead-shm");
    let o = Command::new(binary("coupler"))
        .args([
            "run",
            "cases/elastic-wave-fe.toml",
            "--resolution",
            "coarse",
        ])
        .args(["--threads", "1", "--out"])
        .arg(&out)
        .current_dir(workspace())
        .output()
        .unwrap_or_else(|e| panic!("coupler: {e}"));
    let (live_kept, dead_gone) = (live_file.exists(), !dead_file.exists());
    let _ = std::fs::remove_file(&live_file);
    let _ = std::fs::remove_file(&dead_file);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(live_kept, "a live run's file was removed");
    assert!(dead_gone, "a dead run's file stayed");
    let _ = std::fs::remove_dir_all(&out);
}
