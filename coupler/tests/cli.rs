//! The `coupler` binary answers its basic commands. (This integration test also makes
//! `cargo test --workspace` build the binary that the end-to-end tests in `tests/` run.)
use std::process::Command;

fn coupler(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_coupler"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .output()
        .unwrap_or_else(|e| panic!("coupler: {e}"))
}

#[test]
fn check_prints_the_scene() {
    let o = coupler(&["check", "cases/flyer-plate-sph.toml"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("flyer") && text.contains("target") && text.contains("particles"),
        "{text}"
    );
}

#[test]
fn missing_case_file_is_one_line_error() {
    let o = coupler(&["check", "cases/no-such-case.toml"]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("no-such-case.toml"), "{err}");
}

/// `coupler check CASE | head` and the like: standard output closed before the first
/// line is written (a pipe whose reader has gone) ends the command normally, not with
/// a panic about a broken pipe.
#[test]
fn a_closed_standard_output_is_not_a_panic() {
    let (reader, writer) = std::io::pipe().expect("pipe");
    drop(reader);
    let o = Command::new(env!("CARGO_BIN_EXE_coupler"))
        .args(["check", "cases/flyer-plate-sph.toml"])
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .stdout(writer)
        .stderr(std::process::Stdio::piped())
        .output()
        .unwrap_or_else(|e| panic!("coupler: {e}"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success() && !err.contains("panicked"), "{err}");
}
