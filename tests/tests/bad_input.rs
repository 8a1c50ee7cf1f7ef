//! Malformed case files: `coupler run` and `coupler check` exit non-zero with one line
//! that names the file, the key and the line, and never panic or leave results behind.
use hvi_e2e::{coupler, scratch, workspace};

const GOOD: &str = r#"name = "bad-input"
material_library = "LIBRARY"

[time]
end = 2.0e-6
measure = 1.0e-6
output_interval = 1.0e-6

[sph]
spacing = 0.5e-3

[[parts]]
name = "projectile"
material = "Al6061-T6"
shape = { sphere = { center = [0.0, 0.0, -2.0e-3], radius = 2.0e-3 } }
velocity = [0.0, 0.0, 3000.0]

[[parts]]
name = "plate"
material = "Al6061-T6"
shape = { box = { min = [-5.0e-3, -5.0e-3, 0.0], max = [5.0e-3, 5.0e-3, 1.0e-3] } }

[metrics]
kind = "debris_cloud"
projectile = "projectile"
target = "plate"
"#;

/// Writes `text` (with the library path filled in) and runs both commands on it;
/// returns the single stderr line of `run`.
fn rejected(name: &str, text: &str, expect_key: &str, expect_line: Option<usize>) -> String {
    let dir = scratch(name);
    let library = workspace().join("cases/materials.toml");
    let case = dir.join(format!("{name}.toml"));
    std::fs::write(&case, text.replace("LIBRARY", &library.to_string_lossy()))
        .unwrap_or_else(|e| panic!("{e}"));
    let out = dir.join("out");
    let (case_s, out_s) = (
        case.to_string_lossy().into_owned(),
        out.to_string_lossy().into_owned(),
    );
    let mut line = String::new();
    for args in [
        vec!["run", &case_s, "--out", &out_s, "--quiet"],
        vec!["check", &case_s],
    ] {
        let o = coupler(&args);
        let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(
            o.status.code(),
            Some(2),
            "{args:?} exit code; stderr: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "one line: {stderr}");
        assert!(
            stderr.contains(&format!("{name}.toml")),
            "names the file: {stderr}"
        );
        assert!(
            stderr.contains(&format!("`{expect_key}`")),
            "names key {expect_key}: {stderr}"
        );
        if let Some(l) = expect_line {
            assert!(
                stderr.contains(&format!("{name}.toml:{l}:")),
                "names line {l}: {stderr}"
            );
        }
        line = stderr;
    }
    assert!(
        !out.join("metrics.json").exists(),
        "no result for a rejected case"
    );
    let _ = std::fs::remove_dir_all(&dir);
    line
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .map(|i| i + 1)
        .unwrap_or_else(|| panic!("{needle} not in fixture"))
}

#[test]
fn good_fixture_is_accepted() {
    let dir = scratch("good");
    let case = dir.join("good.toml");
    let library = workspace().join("cases/materials.toml");
    std::fs::write(&case, GOOD.replace("LIBRARY", &library.to_string_lossy()))
        .unwrap_or_else(|e| panic!("{e}"));
    let o = coupler(&["check", &case.to_string_lossy()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn unknown_key() {
    let text = GOOD.replace("spacing = 0.5e-3", "spacing = 0.5e-3\nsmoothing = 2.0");
    rejected(
        "unknown_key",
        &text,
        "sph.smoothing",
        Some(line_of(&text, "smoothing")),
    );
}

#[test]
fn wrong_type() {
    let text = GOOD.replace("end = 2.0e-6", "end = \"soon\"");
    rejected(
        "wrong_type",
        &text,
        "time.end",
        Some(line_of(&text, "soon")),
    );
}

#[test]
fn negative_spacing() {
    let text = GOOD.replace("spacing = 0.5e-3", "spacing = -0.5e-3");
    rejected(
        "negative_spacing",
        &text,
        "sph.spacing",
        Some(line_of(&text, "-0.5e-3")),
    );
}

#[test]
fn unknown_material() {
    let text = GOOD.replacen("material = \"Al6061-T6\"", "material = \"unobtainium\"", 1);
    let msg = rejected(
        "unknown_material",
        &text,
        "parts[0].material",
        Some(line_of(&text, "unobtainium")),
    );
    assert!(msg.contains("unobtainium"), "{msg}");
}

#[test]
fn end_time_before_measurement_time() {
    let text = GOOD.replace("end = 2.0e-6", "end = 0.5e-6");
    rejected(
        "end_before_measure",
        &text,
        "time.measure",
        Some(line_of(&text, "measure =")),
    );
}
