//! The fault campaign (`coupler stress --faults`): signals, a second run into a held
//! folder and damaged checkpoints, each with 0 panics, 0 hangs, 0 leaks and 0 data lost.
use hvi_e2e::{coupler, scratch};

/// Runs `coupler stress --faults ARGS` and checks that every row of its table is ok.
fn campaign(name: &str, args: &[&str], kinds: &[&str]) {
    let out = scratch(name);
    let out_s = out.to_str().expect("utf-8 path");
    let mut all = vec!["stress", "--faults", "--timeout-s", "600", "--out", out_s];
    all.extend_from_slice(args);
    let o = coupler(&all);
    let table = std::fs::read_to_string(out.join("faults.md")).unwrap_or_default();
    assert!(
        o.status.success(),
        "{}\n{table}",
        String::from_utf8_lossy(&o.stderr)
    );
    let rows: Vec<&str> = table
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| case"))
        .collect();
    for kind in kinds {
        assert!(
            rows.iter().any(|r| r.contains(&format!("| {kind} |"))),
            "{kind}\n{table}"
        );
    }
    assert!(rows.iter().all(|r| r.ends_with("| ok |")), "{table}");
    assert!(
        rows.iter()
            .any(|r| r.starts_with("| **total**") && r.contains("| 0 | 0 | 0 | 0 | ok |")),
        "{table}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn the_quick_fault_campaign_has_no_panic_hang_leak_or_loss() {
    campaign(
        "faults-quick",
        &["--quick"],
        &["signal", "concurrency", "bit-flip"],
    );
}

#[test]
fn a_flipped_byte_in_any_checkpoint_file_is_refused() {
    campaign("faults-bit-flip", &["--only", "bit-flip"], &["bit-flip"]);
}

#[test]
fn a_killed_coupled_run_leaves_nothing_the_next_run_does_not_clean() {
    campaign("faults-kill", &["--only", "kill-coupled"], &["kill"]);
}
