//! Cases for the unit tests.
use hvi_case::LoadedCase;

/// The case `body` (TOML after its `material_library` line, which names the project's
/// `cases/materials.toml`), written to a scratch folder as `<name>.toml` and loaded.
pub fn case_of(name: &str, body: &str) -> LoadedCase {
    let dir = std::env::temp_dir().join(format!("fem-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("scratch folder");
    let lib = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases/materials.toml");
    let path = dir.join(format!("{name}.toml"));
    let case = format!("material_library = {:?}\n{body}", lib.display().to_string());
    std::fs::write(&path, case).expect("case file");
    hvi_case::load(&path, None, &[]).expect("case")
}
