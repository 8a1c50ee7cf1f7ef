//! `coupler ballistic-limit` end to end on a tiny all-SPH Whipple shield
//! (`tests/data/whipple-tiny.toml`, a few seconds a run): the bracket of each velocity
//! is a run that did not perforate and one that did, within the tolerance; the files are
//! written; a second invocation reuses every finished run.
use std::path::{Path, PathBuf};
use std::process::Command;

fn coupler(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_coupler"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap_or_else(|e| panic!("coupler: {e}"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hvi-ballistic-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// The rows of a CSV file as maps from column name to text.
fn rows(path: &Path) -> Vec<std::collections::BTreeMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    lines
        .map(|l| {
            header
                .iter()
                .zip(l.split(','))
                .map(|(k, v)| ((*k).to_owned(), v.to_owned()))
                .collect()
        })
        .collect()
}

#[test]
fn the_ballistic_limit_is_bracketed_by_a_miss_and_a_perforation_and_resumes() {
    let out = scratch("tiny");
    let out_s = out.to_string_lossy().into_owned();
    let args = [
        "ballistic-limit",
        "tests/data/whipple-tiny.toml",
        "--velocities",
        "4",
        "--tolerance",
        "0.25",
        "--jobs",
        "2",
        "--out",
        &out_s,
    ];
    let first = coupler(&args);
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    for file in [
        "ballistic_limit.csv",
        "tries.csv",
        "ballistic_limit.md",
        "ballistic_limit.png",
    ] {
        assert!(out.join(file).is_file(), "{file} missing");
    }
    let limits = rows(&out.join("ballistic_limit.csv"));
    assert_eq!(limits.len(), 1);
    let tries = rows(&out.join("tries.csv"));
    for l in &limits {
        let v = &l["velocity_km_s"];
        let ble: f64 = l["ble_critical_diameter_mm"].parse().unwrap();
        assert!(ble > 0.0, "{l:?}");
        assert_eq!(l["converged"], "true", "{l:?}");
        let (np, p): (f64, f64) = (
            l["no_perforation_mm"].parse().unwrap(),
            l["perforation_mm"].parse().unwrap(),
        );
        assert!(np < p && p - np <= 0.25 * 0.5 * (p + np) + 1e-4, "{l:?}");
        // The bracket's ends are runs of the study with those verdicts.
        for (d, verdict) in [(np, "false"), (p, "true")] {
            let t = tries
                .iter()
                .find(|t| {
                    &t["velocity_km_s"] == v
                        && (t["diameter_mm"].parse::<f64>().unwrap() - d).abs() < 1e-9
                })
                .unwrap_or_else(|| panic!("no try at {d} mm, {v} km/s"));
            assert_eq!(t["perforated"], verdict, "{t:?}");
            let metrics =
                std::fs::read_to_string(out.join(&t["dir"]).join("metrics.json")).unwrap();
            assert!(
                metrics.contains(&format!("\"rear_wall_perforated\": {verdict}")),
                "{}",
                t["dir"]
            );
        }
    }
    // Resumed: every run is found finished, none runs again, the same result.
    let second = coupler(&args);
    assert!(second.status.success());
    let text = String::from_utf8_lossy(&second.stdout);
    assert!(text.contains("0 new run(s)"), "{text}");
    assert_eq!(rows(&out.join("ballistic_limit.csv")), limits);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_case_without_a_whipple_verdict_is_refused_as_bad_input() {
    let out = scratch("refused");
    let o = coupler(&[
        "ballistic-limit",
        "../cases/sibeaud-sph.toml",
        "--velocities",
        "5",
        "--out",
        &out.to_string_lossy(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("whipple"), "{err}");
}

/// The study's plot marks the three Airbus tests, from the shipped cases beside the
/// case: their projectile diameters and speeds.
#[test]
fn the_airbus_tests_come_from_the_shipped_cases() {
    let case = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../cases/whipple-7.1.toml"
    ));
    let tests = hvi_coupler::ballistic::report::airbus_tests(case);
    let found: Vec<(f64, f64)> = tests
        .iter()
        .map(|t| (t.velocity_km_s, t.diameter_mm))
        .collect();
    assert_eq!(found.len(), 3, "{tests:?}");
    for (t, v) in found.iter().zip([2.9, 5.4, 7.1]) {
        assert!((t.0 - v).abs() < 1e-9 && t.1 > 0.0, "{tests:?}");
    }
}
