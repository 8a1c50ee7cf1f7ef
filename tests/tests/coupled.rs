//! Coupled runs through the `coupler` binary: the same physics over threads and over
//! shared memory, and a killed or hung participant process stopping the run with a
//! message and no leftover shared-memory files.
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use hvi_e2e::{binary, coupler, scratch, workspace};

/// `metrics.json` without the fields that describe the run rather than its physics.
fn physics(out: &Path) -> serde_json::Value {
    let mut m = hvi_e2e::metrics(out);
    for key in ["wall_s", "transport", "timing"] {
        m.as_object_mut().map(|o| o.remove(key));
    }
    m
}

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn base36(mut v: u32) -> String {
    let mut d = Vec::new();
    loop {
        d.push(char::from_digit(v % 36, 36).unwrap_or('0'));
        v /= 36;
        if v == 0 {
            break;
        }
    }
    d.iter().rev().collect()
}

/// Shared-memory files and iceoryx2 folders of the runs of coupler process `pid`.
fn leftovers(pid: u32) -> Vec<String> {
    let prefix = format!("hvi_{}_", base36(pid));
    let mut out = Vec::new();
    for dir in ["/dev/shm", "/tmp/iceoryx2"] {
        if let Ok(entries) = std::fs::read_dir(dir) {
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                if name.starts_with(&prefix) {
                    out.push(format!("{dir}/{name}"));
                }
            }
        }
    }
    out
}

/// Runs `case` at the coarse resolution over threads and over shared memory and checks
/// that the physics is bitwise the same; returns the metrics.
fn same_physics(case: &str, files: &[&str]) -> serde_json::Value {
    let mut outs = Vec::new();
    for transport in ["threads", "shm"] {
        let stem = Path::new(case)
            .file_stem()
            .unwrap_or_default()
            .to_string_lossy();
        let out = scratch(&format!("same-{stem}-{transport}"));
        let o = coupler(&[
            "run",
            case,
            "--resolution",
            "coarse",
            "--threads",
            "1",
            "--quiet",
            "--transport",
            transport,
            "--out",
            out.to_str().unwrap_or_default(),
        ]);
        assert!(
            o.status.success(),
            "{transport}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        outs.push(out);
    }
    let (a, b) = (&outs[0], &outs[1]);
    for file in files {
        assert!(
            read(&a.join(file)) == read(&b.join(file)),
            "{case}: {file} differs"
        );
    }
    let m = physics(a);
    assert_eq!(m, physics(b), "{case}");
    for out in outs {
        let _ = std::fs::remove_dir_all(out);
    }
    m
}

#[test]
fn threads_and_shared_memory_give_bitwise_identical_physics() {
    let m = same_physics(
        "cases/interface-pulse.toml",
        &[
            "history.csv",
            "interface.csv",
            "sph/history.csv",
            "fem/history.csv",
        ],
    );
    assert!(m["metrics"]["transmission_coefficient"].is_number(), "{m}");
}

#[test]
fn the_mock_wall_plays_the_same_over_threads_and_as_a_process() {
    let m = same_physics(
        "cases/mock-wall.toml",
        &["history.csv", "interface.csv", "sph/history.csv"],
    );
    assert!(
        m["metrics"]["momentum_ratio"]
            .as_f64()
            .is_some_and(|r| r < -0.9),
        "{m}"
    );
}

#[test]
fn one_two_and_four_threads_give_bitwise_identical_coupled_physics() {
    let files = [
        "history.csv",
        "interface.csv",
        "sph/history.csv",
        "fem/history.csv",
        "fem/gauges.csv",
    ];
    let mut runs = Vec::new();
    for threads in ["1", "2", "4"] {
        let out = scratch(&format!("threads-interface-pulse-{threads}"));
        let o = coupler(&[
            "run",
            "cases/interface-pulse.toml",
            "--resolution",
            "coarse",
            "--threads",
            threads,
            "--quiet",
            "--out",
            out.to_str().unwrap_or_default(),
        ]);
        assert!(
            o.status.success(),
            "{threads} threads: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let mut m = physics(&out);
        m.as_object_mut().map(|o| o.remove("threads"));
        runs.push((threads, out, m));
    }
    let (_, first, m1) = &runs[0];
    for (threads, out, m) in &runs[1..] {
        for file in files {
            assert!(
                read(&first.join(file)) == read(&out.join(file)),
                "{file} differs between 1 and {threads} threads"
            );
        }
        assert_eq!(m1, m, "metrics differ between 1 and {threads} threads");
    }
    for (_, out, _) in runs {
        let _ = std::fs::remove_dir_all(out);
    }
}

/// Children of `pid` whose command line starts with `program`.
fn child_of(pid: u32, program: &str) -> Option<u32> {
    for e in std::fs::read_dir("/proc").ok()?.flatten() {
        let Ok(child) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let stat = std::fs::read_to_string(format!("/proc/{child}/stat")).unwrap_or_default();
        // Fields after the parenthesised name: state, ppid, ...
        let after = stat.rsplit_once(')').map(|(_, r)| r).unwrap_or_default();
        let ppid: Option<u32> = after.split_whitespace().nth(1).and_then(|p| p.parse().ok());
        let cmdline = std::fs::read(format!("/proc/{child}/cmdline")).unwrap_or_default();
        let first = cmdline.split(|&b| b == 0).next().unwrap_or_default();
        if ppid == Some(pid) && String::from_utf8_lossy(first).ends_with(program) {
            return Some(child);
        }
    }
    None
}

/// Starts a shared-memory run of interface-pulse, waits until it is stepping, sends
/// `signal` to the participant `victim`, and returns (seconds to exit, exit code,
/// stderr, leftover files).
fn disturb(
    victim: &str,
    signal: &str,
    deadline_s: &str,
) -> (f64, Option<i32>, String, Vec<String>) {
    let out = scratch(&format!("{victim}-{signal}"));
    let mut child = Command::new(binary("coupler"))
        .args([
            "run",
            "cases/interface-pulse.toml",
            "--resolution",
            "medium",
            "--threads",
            "1",
            "--quiet",
            "--transport",
            "shm",
            "--deadline-s",
            deadline_s,
            "--out",
        ])
        .arg(&out)
        .current_dir(workspace())
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("coupler: {e}"));
    let pid = child.id();
    let start = Instant::now();
    // Stepping: the coupler's buffered interface rows have reached the file.
    let target = loop {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the run never started stepping"
        );
        assert!(
            child.try_wait().ok().flatten().is_none(),
            "the run ended early"
        );
        let stepping = std::fs::metadata(out.join("interface.csv")).is_ok_and(|m| m.len() > 0);
        if stepping && let Some(p) = child_of(pid, victim) {
            break p;
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let status = Command::new("kill")
        .args([signal, &target.to_string()])
        .status()
        .unwrap_or_else(|e| panic!("kill: {e}"));
    assert!(status.success());
    let sent = Instant::now();
    let code = loop {
        if let Some(s) = child.try_wait().unwrap_or_default() {
            break s.code();
        }
        assert!(
            sent.elapsed() < Duration::from_secs(30),
            "coupler hangs after {signal}"
        );
        std::thread::sleep(Duration::from_millis(10));
    };
    let waited = sent.elapsed().as_secs_f64();
    let mut err = String::new();
    if let Some(mut e) = child.stderr.take() {
        use std::io::Read;
        let _ = e.read_to_string(&mut err);
    }
    let left = leftovers(pid);
    let _ = std::fs::remove_dir_all(out);
    (waited, code, err, left)
}

#[test]
fn a_killed_participant_stops_the_run_within_two_seconds() {
    for victim in ["sph-solver", "fem-solver"] {
        let (waited, code, err, left) = disturb(victim, "-KILL", "120");
        assert!(waited < 2.0, "{victim}: coupler took {waited:.2} s to stop");
        assert_eq!(code, Some(1), "{victim}: {err}");
        assert!(
            err.contains(victim) && err.contains("step"),
            "{victim}: {err}"
        );
        assert!(err.contains("SIGKILL"), "{victim}: {err}");
        assert!(left.is_empty(), "{victim}: left behind {left:?}");
    }
}

#[test]
fn a_hung_participant_is_stopped_at_its_deadline() {
    let (waited, code, err, left) = disturb("fem-solver", "-STOP", "1");
    assert!(
        waited < 1.0 + 2.0,
        "coupler took {waited:.2} s past a 1 s deadline"
    );
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("fem-solver") && err.contains("deadline"),
        "{err}"
    );
    assert!(left.is_empty(), "left behind {left:?}");
}

#[test]
fn ctrl_c_stops_a_shared_memory_run_cleanly() {
    let out = scratch("coupled-interrupt");
    let mut child = Command::new(binary("coupler"))
        .args([
            "run",
            "cases/interface-pulse.toml",
            "--threads",
            "1",
            "--quiet",
            "--transport",
            "shm",
            "--out",
        ])
        .arg(&out)
        .current_dir(workspace())
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("coupler: {e}"));
    let pid = child.id();
    let start = Instant::now();
    while !std::fs::metadata(out.join("interface.csv")).is_ok_and(|m| m.len() > 0) {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the run never started stepping"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let sent = Command::new("kill")
        .args(["-INT", &pid.to_string()])
        .status()
        .unwrap_or_else(|e| panic!("kill: {e}"));
    assert!(sent.success());
    let status = child.wait().unwrap_or_else(|e| panic!("wait: {e}"));
    let mut err = String::new();
    if let Some(mut e) = child.stderr.take() {
        use std::io::Read;
        let _ = e.read_to_string(&mut err);
    }
    assert_eq!(status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted at step"), "{err}");
    assert!(out.join("FAILED").is_file() && !out.join("metrics.json").exists());
    assert!(child_of(pid, "sph-solver").is_none() && child_of(pid, "fem-solver").is_none());
    assert!(
        leftovers(pid).is_empty(),
        "left behind {:?}",
        leftovers(pid)
    );
    let _ = std::fs::remove_dir_all(out);
}
