//! A run owns its output folder: a folder that holds files is refused unless `--force`
//! clears it or `--restart` continues it; a folder held by a running run is refused
//! naming its pid, and the lock of a dead run is taken over; a refused restart changes
//! nothing; a run that fails leaves `FAILED` and no earlier result; every run writes
//! `run.json`. The same for `coupler run`, `sph-solver run` and `fem-solver run`.
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Duration;

use hvi_e2e::{binary, coupler, scratch, workspace};

const FE: [&str; 7] = [
    "run",
    "cases/elastic-wave-fe.toml",
    "--resolution",
    "coarse",
    "--quiet",
    "--threads",
    "1",
];

fn fe(out: &Path, extra: &[&str]) -> Output {
    let mut args: Vec<&str> = FE.to_vec();
    let out = out.to_str().expect("utf-8 path");
    args.extend_from_slice(&["--out", out]);
    args.extend_from_slice(extra);
    coupler(&args)
}

/// Exit 2 with one `error:` line that contains every needle.
fn refused(o: &Output, needles: &[&str]) {
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error:")).collect();
    assert_eq!(errors.len(), 1, "{stderr}");
    for needle in needles {
        assert!(errors[0].contains(needle), "{needle}: {stderr}");
    }
}

/// Every file below `dir` with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut files = BTreeMap::new();
    let mut stack = vec![dir.to_owned()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let path = e.path();
            if path.is_dir() {
                stack.push(path);
            } else {
                files.insert(path.clone(), std::fs::read(&path).unwrap_or_default());
            }
        }
    }
    files
}

#[test]
fn a_finished_folder_is_refused_by_every_run_and_force_clears_it() {
    let out = scratch("folder-refused");
    let o = fe(&out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let before = snapshot(&out);
    let name = out.to_str().expect("utf-8 path");
    // Another case into it (the old mock-wall-into-Sibeaud mix-up), and each binary.
    refused(
        &coupler(&["run", "cases/mock-wall.toml", "--quiet", "--out", name]),
        &[name, "not empty", "--force"],
    );
    for exe in ["sph-solver", "fem-solver"] {
        let case = if exe == "sph-solver" {
            "cases/elastic-wave-sph.toml"
        } else {
            "cases/elastic-wave-fe.toml"
        };
        let o = Command::new(binary(exe))
            .args(["run", case, "--quiet", "--out", name])
            .current_dir(workspace())
            .output()
            .unwrap_or_else(|e| panic!("{exe}: {e}"));
        refused(&o, &[name, "not empty"]);
    }
    assert!(snapshot(&out) == before, "a refused run changed the folder");
    std::fs::write(out.join("stale_frame_0099.vtu"), "old").expect("stale file");
    let o = fe(&out, &["--force"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!out.join("stale_frame_0099.vtu").exists(), "--force clears");
    assert!(out.join("metrics.json").is_file());
    refused(&fe(&out, &["--force", "--restart", "x.bin"]), &["--force"]);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_refused_restart_changes_nothing() {
    let out = scratch("folder-refused-restart");
    let sph = out.join("sph");
    let sph_s = sph.to_str().expect("utf-8 path");
    let short = [
        "run",
        "cases/elastic-wave-sph.toml",
        "--resolution",
        "coarse",
        "--quiet",
        "--threads",
        "1",
        "--set",
        "time.end=4e-7",
        "--set",
        "time.measure=4e-7",
        "--out",
        sph_s,
    ];
    let o = coupler(&short);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let before = snapshot(&sph);
    let missing = sph.join("no-such-checkpoint.bin");
    let missing_s = missing.to_str().expect("utf-8 path");
    let mut restart = short.to_vec();
    restart.extend_from_slice(&["--restart", missing_s]);
    refused(&coupler(&restart), &["no-such-checkpoint.bin"]);
    assert!(
        snapshot(&sph) == before,
        "the refused restart changed the folder"
    );
    assert!(sph.join("metrics.json").is_file() && !sph.join("FAILED").exists());
    // Into a folder that was not there: it is not left behind.
    let fresh = out.join("fresh");
    let fresh_s = fresh.to_str().expect("utf-8 path");
    let mut into_fresh = short.to_vec();
    into_fresh.pop();
    into_fresh.extend_from_slice(&[fresh_s, "--restart", missing_s]);
    refused(&coupler(&into_fresh), &["no-such-checkpoint.bin"]);
    assert!(!fresh.exists(), "a refused restart created its folder");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_restart_does_not_write_into_another_runs_folder() {
    let root = scratch("folder-foreign-restart");
    let (a, b) = (root.join("a"), root.join("b"));
    for (dir, extra) in [(&a, &["--checkpoint-every", "1.7e-6"][..]), (&b, &[][..])] {
        let o = fe(dir, extra);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let before = snapshot(&b);
    let file = a.join("checkpoint.bin");
    let file_s = file.to_str().expect("utf-8 path");
    let b_s = b.to_str().expect("utf-8 path");
    refused(
        &fe(&b, &["--restart", file_s]),
        &[b_s, "not the folder of the checkpoint"],
    );
    assert!(
        snapshot(&b) == before,
        "the refused restart changed the folder"
    );
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn an_interrupted_restart_in_place_leaves_failed_and_no_old_result() {
    let out = scratch("folder-failed-restart");
    let o = fe(&out, &["--checkpoint-every", "1.7e-6"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("metrics.json").is_file() && out.join("report.md").is_file());
    let file = out.join("checkpoint.bin");
    // A later end, and stopped with SIGTERM once it steps past the first run's frames.
    let mut child = Command::new(binary("coupler"))
        .args(FE)
        .args(["--set", "time.end=5e-3"])
        .arg("--restart")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .current_dir(workspace())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("coupler: {e}"));
    while out.join("metrics.json").exists() || !out.join("run.json").is_file() {
        assert!(
            child.try_wait().ok().flatten().is_none(),
            "the restart ended"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let sent = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status();
    assert!(sent.is_ok_and(|s| s.success()));
    let status = child.wait().unwrap_or_else(|e| panic!("wait: {e}"));
    assert_eq!(status.code(), Some(130));
    assert!(out.join("FAILED").is_file());
    for old in ["metrics.json", "report.md", "plots"] {
        assert!(
            !out.join(old).exists(),
            "{old} of the earlier run beside FAILED"
        );
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_second_run_into_a_held_folder_is_refused_with_the_first_runs_pid() {
    let out = scratch("folder-held");
    let mut first = Command::new(binary("coupler"))
        .args([
            "run",
            "cases/elastic-wave-sph.toml",
            "--resolution",
            "coarse",
            "--quiet",
            "--threads",
            "1",
            "--out",
        ])
        .arg(&out)
        .current_dir(workspace())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("coupler: {e}"));
    let pid = first.id();
    while !out.join("particles_0000.vtp").exists() {
        assert!(
            first.try_wait().ok().flatten().is_none(),
            "the first run ended"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let before = std::fs::read(out.join("run.json")).unwrap_or_default();
    let name = out.to_str().expect("utf-8 path");
    refused(&fe(&out, &[]), &[name, &format!("pid {pid}")]);
    refused(&fe(&out, &["--force"]), &[&format!("pid {pid}")]);
    assert!(
        !out.join("fem.pvd").exists(),
        "the second run wrote into the folder"
    );
    assert_eq!(
        std::fs::read(out.join("run.json")).unwrap_or_default(),
        before
    );
    let _ = Command::new("kill")
        .args(["-TERM", &pid.to_string()])
        .status();
    let _ = first.wait();
    // The first run's rows are whole: nobody else wrote into its history.
    let history = std::fs::read_to_string(out.join("history.csv")).unwrap_or_default();
    let fields = history.lines().next().map_or(0, |l| l.split(',').count());
    assert!(history.lines().all(|l| l.split(',').count() == fields));
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn the_lock_of_a_dead_run_is_taken_over() {
    let out = scratch("folder-stale-lock");
    let mut gone = Command::new("true")
        .spawn()
        .unwrap_or_else(|e| panic!("true: {e}"));
    let dead = gone.id();
    let _ = gone.wait();
    std::fs::write(out.join(".hvi.lock"), format!("{dead}\n")).expect("lock file");
    let o = fe(&out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        !out.join(".hvi.lock").exists(),
        "the lock goes with the run"
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn every_run_writes_run_json() {
    let out = scratch("folder-run-json");
    let o = fe(
        &out,
        &["--set", "time.end=2.9e-6", "--set", "time.measure=2.9e-6"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap_or_default())
            .unwrap_or_default();
    assert!(
        run["version"]
            .as_str()
            .is_some_and(|v| v.starts_with(env!("CARGO_PKG_VERSION"))),
        "{run}"
    );
    let command: Vec<&str> = run["command"]
        .as_array()
        .map(|a| a.iter().filter_map(|v| v.as_str()).collect())
        .unwrap_or_default();
    assert!(command.contains(&"time.end=2.9e-6"), "{run}");
    assert_eq!(run["set"][0], "time.end=2.9e-6");
    assert_eq!(run["case"]["time"]["end"], 2.9e-6, "the resolved case");
    assert_eq!(run["resolution"], "coarse");
    assert_eq!(run["threads"], 1);
    assert_eq!(run["transport"], "none");
    assert!(run["machine"]["cores"].as_u64().is_some_and(|n| n >= 1));
    assert!(run["machine"]["hostname"].is_string());
    assert!(run["start"].as_str().is_some_and(|s| s.ends_with('Z')));
    assert!(run["end"].as_str().is_some_and(|s| s.ends_with('Z')));
    assert_eq!(run["outcome"], "done");
    let _ = std::fs::remove_dir_all(&out);
}
