//! Helpers shared by the integration tests: case files in a scratch folder.
#![allow(dead_code)]
use std::path::{Path, PathBuf};

/// The workspace's `cases/` folder.
pub fn cases_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases")
}

/// A fresh scratch folder for test `name`, under Cargo's scratch folder for integration
/// tests (in `target/`, so that the runs' outputs do not pile up in the system's
/// temporary folder).
pub fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("fem-solver-test-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch folder");
    dir
}

/// Writes `body` as `NAME.toml` in a scratch folder with the workspace material library
/// and loads it.
pub fn load_case(name: &str, body: &str) -> hvi_case::LoadedCase {
    load_case_with(name, body, &[])
}

/// [`load_case`] with extra files (name, content) written beside the case.
pub fn load_case_with(name: &str, body: &str, files: &[(&str, String)]) -> hvi_case::LoadedCase {
    let dir = scratch(name);
    for (f, content) in files {
        std::fs::write(dir.join(f), content).expect("write extra file");
    }
    let lib = cases_dir().join("materials.toml");
    let text = format!(
        "name = \"{name}\"\nmaterial_library = {:?}\n{body}",
        lib.display().to_string()
    );
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).expect("write case");
    hvi_case::load(&path, None, &[]).unwrap_or_else(|e| panic!("{e}"))
}

/// `[time]` and a harmless `[metrics]` table for solver-level tests.
pub const FRAME: &str = r#"
[time]
end = 1.0e-6
measure = 1.0e-6
output_interval = 1.0e-6

[metrics]
kind = "taylor_bar"
part = "p"
axis = "z"
"#;
