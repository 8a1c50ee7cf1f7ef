//! `coupler run --checkpoint-every` and `--restart`: a run continued from its
//! checkpoint writes the same outputs, byte for byte, as the uninterrupted run, for an
//! FE-only case and for coupled cases (over threads and over shared memory, into a
//! fresh folder and in place); a checkpoint of other settings, of another case or of
//! another kind of run is refused with one clear line naming the file. A restart may
//! set a later end (and measurement time), to run a case further.
use std::path::{Path, PathBuf};

use hvi_e2e::{coupler, metrics, scratch, tied_joint};

const CASE: [&str; 7] = [
    "run",
    "cases/elastic-wave-fe.toml",
    "--resolution",
    "coarse",
    "--quiet",
    "--threads",
    "1",
];

fn run(extra: &[&str], out: &Path) -> std::process::Output {
    let mut args: Vec<&str> = CASE.to_vec();
    args.extend_from_slice(extra);
    let out = out.to_str().expect("utf-8 path");
    args.extend_from_slice(&["--out", out]);
    coupler(&args)
}

fn ok(output: std::process::Output) {
    assert!(
        output.status.success(),
        "coupler failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
}

/// Exit code 2 with one `error:` line that contains `needle`.
fn refused(output: std::process::Output, needle: &str) {
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error:")).collect();
    assert_eq!(errors.len(), 1, "{stderr}");
    assert!(errors[0].contains(needle), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
}

#[test]
fn restart_from_a_checkpoint_continues_bitwise() {
    let root = scratch("restart");
    let (whole, checkpointed, resumed) = (root.join("a"), root.join("b"), root.join("c"));
    ok(run(&[], &whole));
    ok(run(&["--checkpoint-every", "1.7e-6"], &checkpointed));
    let file = checkpointed.join("checkpoint.bin");
    let file_arg = file.to_str().expect("utf-8 path");
    ok(run(&["--restart", file_arg], &resumed));
    for name in ["history.csv", "gauges.csv", "fem.pvd"] {
        let a = std::fs::read(whole.join(name)).expect(name);
        let c = std::fs::read(resumed.join(name)).expect(name);
        assert!(a == c, "{name} of the restarted run differs");
    }
    let (a, c) = (metrics(&whole), metrics(&resumed));
    assert_eq!(a["metrics"], c["metrics"]);
    assert_eq!(a["energy"], c["energy"]);
    assert_eq!(a["steps"], c["steps"]);

    let mut args: Vec<&str> = CASE.to_vec();
    args[3] = "medium";
    let other = root.join("other");
    let other_arg = other.to_str().expect("utf-8 path");
    args.extend_from_slice(&["--restart", file_arg, "--out", other_arg]);
    refused(coupler(&args), "checkpoint.bin");
    // A coupled run does not continue an FE-only checkpoint.
    let coupled = [
        "run",
        "cases/interface-pulse.toml",
        "--resolution",
        "coarse",
        "--quiet",
        "--restart",
        file_arg,
        "--out",
        other_arg,
    ];
    refused(
        coupler(&coupled),
        "checkpoint.bin: checkpoint of a `fem` run",
    );
    let _ = std::fs::remove_dir_all(&root);
}

/// `coupler run CASE --resolution coarse --threads 1 --quiet --transport T EXTRA --out OUT`.
fn coupled(case: &str, transport: &str, extra: &[&str], out: &Path) -> std::process::Output {
    let mut args = vec![
        "run",
        case,
        "--resolution",
        "coarse",
        "--threads",
        "1",
        "--quiet",
        "--transport",
        transport,
    ];
    args.extend_from_slice(extra);
    args.extend_from_slice(&["--out", out.to_str().expect("utf-8 path")]);
    coupler(&args)
}

/// Every output file below `dir` (relative path, bytes), sorted; the checkpoint files,
/// the run's metrics.json and report.md and the partners' timing.json (which hold
/// wall-clock times) left out.
fn outputs(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    fn walk(root: &Path, dir: &Path, found: &mut Vec<(PathBuf, Vec<u8>)>) {
        for e in std::fs::read_dir(dir).expect("folder").flatten() {
            let (path, name) = (e.path(), e.file_name());
            let timed = dir == root
                && (name == "metrics.json" || name == "report.md" || name == "run.json");
            if path.is_dir() {
                walk(root, &path, found);
            } else if name != "checkpoint.bin" && name != "timing.json" && !timed {
                let rel = path.strip_prefix(root).expect("below root").to_owned();
                found.push((rel, std::fs::read(&path).expect("file")));
            }
        }
    }
    let mut found = Vec::new();
    walk(dir, dir, &mut found);
    found.sort();
    found
}

/// `metrics.json` without the fields that describe the run rather than its physics.
fn physics(out: &Path) -> serde_json::Value {
    let mut m = metrics(out);
    for key in ["wall_s", "transport", "timing"] {
        m.as_object_mut().map(|o| o.remove(key));
    }
    m
}

/// Asserts that the run in `b` wrote what the run in `a` wrote, byte for byte.
fn same_outputs(a: &Path, b: &Path, what: &str) {
    let (x, y) = (outputs(a), outputs(b));
    let names = |v: &[(PathBuf, Vec<u8>)]| v.iter().map(|f| f.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&x), names(&y), "{what}: other files");
    for ((name, p), (_, q)) in x.iter().zip(&y) {
        assert!(p == q, "{what}: {} differs", name.display());
    }
    assert_eq!(physics(a), physics(b), "{what}: metrics.json");
}

/// Runs `case` whole, with a checkpoint at `every` (on `transport`), restarted from it
/// into a fresh folder (threads) and in place (`transport`): all three write what the
/// whole run wrote. Returns the files compared.
fn restarts_bitwise(case: &str, every: &str, transport: &str) -> usize {
    let stem = Path::new(case)
        .file_stem()
        .unwrap_or_default()
        .to_string_lossy();
    let root = scratch(&format!("coupled-restart-{stem}-{transport}"));
    let (whole, checkpointed, fresh) = (root.join("whole"), root.join("ckpt"), root.join("fresh"));
    ok(coupled(case, "threads", &[], &whole));
    ok(coupled(
        case,
        transport,
        &["--checkpoint-every", every],
        &checkpointed,
    ));
    same_outputs(&whole, &checkpointed, "with checkpoints");
    let file = checkpointed.join("checkpoint.bin");
    assert!(file.is_file(), "no coupled checkpoint written");
    let file = file.to_str().expect("utf-8 path");
    ok(coupled(case, "threads", &["--restart", file], &fresh));
    same_outputs(&whole, &fresh, "restarted into a fresh folder");
    // In place: the files of the finished run are cut back to the checkpoint.
    ok(coupled(
        case,
        transport,
        &["--restart", file],
        &checkpointed,
    ));
    same_outputs(&whole, &checkpointed, "restarted in place");
    let files = outputs(&whole).len();
    let _ = std::fs::remove_dir_all(&root);
    files
}

#[test]
fn a_coupled_sph_fe_run_restarts_bitwise() {
    // One checkpoint at 2.5 µs of 4.5 µs; frames at 3 and 4.5 µs come after it.
    let files = restarts_bitwise("cases/interface-pulse.toml", "2.5e-6", "threads");
    assert!(files >= 12, "{files} files compared");
}

#[test]
fn a_coupled_run_over_shared_memory_restarts_bitwise() {
    restarts_bitwise("cases/interface-pulse.toml", "2.5e-6", "shm");
}

#[test]
fn a_hybrid_run_restarts_bitwise_with_the_crater_wall_it_uncovered() {
    // The checkpoint at 0.6 µs of 1 µs falls after the first conversions: the restored
    // run must rebuild the contact surface from the restored elements, and its springs
    // (stiffness, unloaded gap) and released bonds from the checkpoint.
    restarts_bitwise("cases/hybrid-plate.toml", "0.6e-6", "threads");
    restarts_bitwise("cases/hybrid-joint.toml", "0.6e-6", "threads");
    // The tied joint: the restored run must keep the slaves released before the
    // checkpoint free, with their mass off the nodes.
    let dir = scratch("coupled-restart-tied-joint-case");
    let tied = tied_joint(&dir);
    restarts_bitwise(tied.to_str().expect("utf-8 path"), "0.6e-6", "threads");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_coupled_run_against_a_mock_restarts_bitwise() {
    restarts_bitwise("cases/mock-wall.toml", "2.2e-6", "threads");
}

/// The rows of `history.csv` in `dir`, header first.
fn history_rows(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("history.csv"))
        .expect("history.csv")
        .lines()
        .map(str::to_owned)
        .collect()
}

#[test]
fn a_coupled_run_goes_on_from_its_checkpoint_to_a_later_end() {
    let root = scratch("coupled-restart-later-end");
    let (whole, short, longer) = (root.join("whole"), root.join("short"), root.join("longer"));
    let case = "cases/interface-pulse.toml";
    // The case runs to 4.5 µs; the short run stops at 2.8 µs, its checkpoint at 2.5 µs.
    ok(coupled(case, "threads", &[], &whole));
    let stop = ["--set", "time.end=2.8e-6", "--set", "time.measure=2.8e-6"];
    let mut args = stop.to_vec();
    args.extend_from_slice(&["--checkpoint-every", "2.5e-6"]);
    ok(coupled(case, "threads", &args, &short));
    let file = short.join("checkpoint.bin");
    let file = file.to_str().expect("utf-8 path");
    ok(coupled(case, "threads", &["--restart", file], &longer));
    // The continued run holds the short run's rows up to the checkpoint and ends at the
    // case's end.
    let (s, l) = (history_rows(&short), history_rows(&longer));
    let kept = l.iter().zip(&s).take_while(|(a, b)| a == b).count();
    let time = |row: &str| -> f64 { row.split(',').next().unwrap_or("").parse().unwrap_or(0.0) };
    assert!(
        kept > 1 && (time(&l[kept - 1]) - 2.5e-6).abs() < 0.1e-6,
        "{kept} rows kept"
    );
    assert!((time(&l[l.len() - 1]) - 4.5e-6).abs() < 1e-12);
    // Its physics is the whole run's: the steps differ only in their last digits (each
    // run sizes them to land on its own end time): 1.2e-4 apart at most, measured.
    let (a, b) = (metrics(&whole), metrics(&longer));
    for k in [
        "incident_stress_mpa",
        "reflection_coefficient",
        "transmission_coefficient",
    ] {
        let (x, y) = (a["metrics"][k].as_f64(), b["metrics"][k].as_f64());
        let (Some(x), Some(y)) = (x, y) else {
            panic!("{k}: {x:?} {y:?}")
        };
        assert!((y - x).abs() <= 1e-3 * x.abs(), "{k}: {y} against {x}");
    }
    // An end before the checkpoint leaves nothing to run.
    let mut early = vec!["--restart", file, "--set", "time.end=2e-6"];
    early.extend_from_slice(&["--set", "time.measure=2e-6"]);
    refused(
        coupled(case, "threads", &early, &root.join("early")),
        "nothing left to run",
    );
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn a_restart_that_measures_later_takes_the_measurement_again() {
    let root = scratch("restart-measure-later");
    let run = |extra: &[&str], out: &Path| {
        let mut args = vec![
            "run",
            "cases/sibeaud-sph.toml",
            "--resolution",
            "coarse",
            "--quiet",
            "--threads",
            "1",
            "--set",
            "time.output_interval=1.0e-6",
            "--set",
            "time.end=2.5e-6",
        ];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--out", out.to_str().expect("utf-8 path")]);
        coupler(&args)
    };
    let (whole, early, later) = (root.join("whole"), root.join("early"), root.join("later"));
    ok(run(&["--set", "time.measure=2.3e-6"], &whole));
    // Measured at 1.5 µs, checkpoint at 2 µs: after the measurement.
    let at_early = ["--set", "time.measure=1.5e-6", "--checkpoint-every", "2e-6"];
    ok(run(&at_early, &early));
    let file = early.join("checkpoint.bin");
    let file = file.to_str().expect("utf-8 path");
    ok(run(
        &["--set", "time.measure=2.3e-6", "--restart", file],
        &later,
    ));
    let (w, e, l) = (metrics(&whole), metrics(&early), metrics(&later));
    let value = |m: &serde_json::Value, k: &str| m["metrics"][k].as_f64().unwrap_or(f64::NAN);
    // The early run's cloud is 6 mm long at 1.5 µs, the others' 10.5 mm at 2.3 µs.
    let length = "debris_cloud_length_mm";
    assert!(value(&l, length) > 1.5 * value(&e, length), "{l}");
    // The measurement taken again agrees with the whole run's (their steps differ in
    // the last digits; measured: 0.08 % on the crater, the rest to the printed digits).
    for k in [
        length,
        "debris_cloud_front_velocity_km_s",
        "debris_cloud_max_diameter_mm",
        "crater_diameter_mm",
    ] {
        let (x, y) = (value(&w, k), value(&l, k));
        assert!((y - x).abs() <= 0.01 * x.abs(), "{k}: {y} against {x}");
    }
    // A measurement time the checkpoint passed without measuring there is refused.
    refused(
        run(
            &["--set", "time.measure=1.0e-6", "--restart", file],
            &root.join("refused"),
        ),
        "restart from an earlier checkpoint",
    );
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn a_coupled_restart_refuses_other_checkpoints_naming_the_file() {
    let root = scratch("coupled-restart-refused");
    let pulse = root.join("pulse");
    ok(coupled(
        "cases/interface-pulse.toml",
        "threads",
        &["--checkpoint-every", "2.5e-6"],
        &pulse,
    ));
    let file = pulse.join("checkpoint.bin");
    let file_arg = file.to_str().expect("utf-8 path");
    let other = root.join("other");
    // Another case.
    refused(
        coupled(
            "cases/mock-wall.toml",
            "threads",
            &["--restart", file_arg],
            &other,
        ),
        "checkpoint.bin: checkpoint of case `interface-pulse`",
    );
    // An SPH-only or FE-only run does not continue a coupled checkpoint.
    let mut args: Vec<&str> = CASE.to_vec();
    args.extend_from_slice(&["--restart", file_arg]);
    args.extend_from_slice(&["--out", other.to_str().expect("utf-8 path")]);
    refused(coupler(&args), "checkpoint of a `coupled` run");
    // A partner's part missing.
    std::fs::remove_file(pulse.join("fem").join("checkpoint.bin")).expect("fem part");
    refused(
        coupled(
            "cases/interface-pulse.toml",
            "threads",
            &["--restart", file_arg],
            &other,
        ),
        "fem/checkpoint.bin",
    );
    // Not a checkpoint at all.
    let junk = pulse.join("history.csv");
    refused(
        coupled(
            "cases/interface-pulse.toml",
            "threads",
            &["--restart", junk.to_str().expect("utf-8 path")],
            &other,
        ),
        "history.csv: not a checkpoint file",
    );
    let _ = std::fs::remove_dir_all(&root);
}
