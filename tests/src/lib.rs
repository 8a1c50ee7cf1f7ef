//! Helpers for the end-to-end tests: locate the workspace binaries and run them.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The workspace root.
pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

/// Path of a workspace binary built in the same profile as this test
/// (`cargo test --workspace` builds them all before any test runs).
pub fn binary(name: &str) -> PathBuf {
    let exe = std::env::current_exe().unwrap_or_default();
    let profile_dir = exe
        .parent()
        .and_then(Path::parent)
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let path = profile_dir.join(name);
    assert!(
        path.exists(),
        "{} not built: run the tests with `cargo test --release --workspace`",
        path.display()
    );
    path
}

/// Runs `coupler` with `args` in the workspace root.
pub fn coupler(args: &[&str]) -> Output {
    Command::new(binary("coupler"))
        .args(args)
        .current_dir(workspace())
        .output()
        .unwrap_or_else(|e| panic!("coupler: {e}"))
}

/// A fresh empty folder under the system temp dir.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("hvi-e2e-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    dir
}

/// `metrics.json` of a finished run.
pub fn metrics(out: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(out.join("metrics.json"))
        .unwrap_or_else(|e| panic!("{}: {e}", out.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("metrics.json: {e}"))
}

/// A metric value and its signed error against the reference (percent).
pub fn metric(m: &serde_json::Value, name: &str) -> (f64, Option<f64>) {
    let value = m["metrics"][name]
        .as_f64()
        .unwrap_or_else(|| panic!("metric {name} missing in {m}"));
    (value, m["error_pct"][name].as_f64())
}

/// `cases/hybrid-joint.toml` with its bonded penalty tie replaced by a tied interface on
/// the same slaves, written into `dir` (the material library by its absolute path);
/// returns the case file.
pub fn tied_joint(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(workspace().join("cases/hybrid-joint.toml"))
        .unwrap_or_else(|e| panic!("cases/hybrid-joint.toml: {e}"));
    let bonded = "type = \"penalty\"\nbonded = true\nsph_parts = [\"plate-sph\"]";
    assert!(text.contains(bonded), "the joint's bonded tie moved");
    let library = workspace().join("cases/materials.toml");
    let text = format!(
        "material_library = \"{}\"\n{}",
        library.display(),
        text.replace(bonded, "type = \"tied\"\nsph_part = \"plate-sph\"")
    );
    let case = dir.join("hybrid-joint-tied.toml");
    std::fs::write(&case, text).unwrap_or_else(|e| panic!("{}: {e}", case.display()));
    case
}
