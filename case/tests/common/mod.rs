//! Fixtures for the loader tests: a case and a small material library written to a
//! fresh directory under the system temp dir.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use hvi_case::{CaseError, LoadedCase};

/// A small library: one Mie–Grüneisen/Johnson–Cook metal, one linear-elastic one.
pub const MATERIALS: &str = r#"# test material library
[al]
source = "test values"
density = 2700.0
shear_modulus = 26.0e9
specific_heat = 900.0
reference_temperature = 293.0
melt_temperature = 900.0
eos = { type = "mie_gruneisen", c = 5350.0, s1 = 1.34, gamma0 = 2.0, a = 0.48 }
strength = { type = "johnson_cook", a = 2.65e8, b = 4.26e8, n = 0.34, c = 0.015, m = 1.0 }
spall = { type = "pressure_cutoff", pressure = -1.2e9 }

[steel]
density = 7850.0
shear_modulus = 80.0e9
specific_heat = 460.0
reference_temperature = 293.0

[steel.eos]
type = "linear"
bulk_modulus = 1.6e11

[steel.strength]
type = "elastic"
"#;

/// A minimal valid SPH case: a sphere onto a plate. No `sph.cfl`, no `sph.spacing`.
pub const CASE: &str = r#"name = "mini"
description = "sphere on plate"

[time]
end = 10e-6
output_interval = 1e-6
measure = 5e-6

[sph]
h_factor = 1.2

[[parts]]
name = "projectile"
material = "al"
velocity = [0.0, 0.0, 6000.0]
spacing = 4e-4
shape = { sphere = { center = [0.0, 0.0, -2e-3], radius = 1e-3 } }

[[parts]]
name = "plate"
material = "steel"
spacing = 2e-4
shape = { box = { min = [-5e-3, -5e-3, 0.0], max = [5e-3, 5e-3, 1e-3] } }

[[symmetry]]
axis = "x"

[[symmetry]]
axis = "y"

[metrics]
kind = "debris_cloud"
projectile = "projectile"
target = "plate"

[resolutions.coarse]
"parts.plate.spacing" = 4e-4

[resolutions.fine]
"parts.plate.spacing" = 1e-4
"parts.projectile.spacing" = 1e-4
"sph.h_factor" = 1.3

[reference]
front_speed_km_s = 6.0
"#;

/// A case file in its own temporary directory, removed on drop; derefs to the case path.
#[derive(Debug)]
pub struct Fixture {
    dir: PathBuf,
    path: PathBuf,
}

impl std::ops::Deref for Fixture {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.path
    }
}

impl Drop for Fixture {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Writes `case` (as `case.toml`) and [`MATERIALS`] (as `materials.toml`) into a fresh
/// directory named after `tag`.
pub fn write_case(tag: &str, case: &str) -> Fixture {
    write_files(tag, case, Some(MATERIALS))
}

/// Like [`write_case`], with a chosen library (none: no `materials.toml`).
pub fn write_files(tag: &str, case: &str, library: Option<&str>) -> Fixture {
    let dir = std::env::temp_dir().join(format!("hvi-case-test-{}-{tag}", std::process::id()));
    if dir.exists() {
        std::fs::remove_dir_all(&dir).unwrap();
    }
    std::fs::create_dir_all(&dir).unwrap();
    if let Some(lib) = library {
        std::fs::write(dir.join("materials.toml"), lib).unwrap();
    }
    let path = dir.join("case.toml");
    std::fs::write(&path, case).unwrap();
    Fixture { dir, path }
}

/// [`CASE`] with `from` replaced by `to` (which must occur exactly once).
pub fn edit(from: &str, to: &str) -> String {
    edit_text(CASE, from, to)
}

pub fn edit_text(text: &str, from: &str, to: &str) -> String {
    assert_eq!(
        text.matches(from).count(),
        1,
        "fixture edit `{from}` not unique"
    );
    text.replacen(from, to, 1)
}

/// 1-based line of the only line of `text` containing `needle`.
pub fn line(text: &str, needle: &str) -> usize {
    let lines: Vec<usize> = text
        .lines()
        .enumerate()
        .filter(|(_, l)| l.contains(needle))
        .map(|(i, _)| i + 1)
        .collect();
    assert_eq!(lines.len(), 1, "`{needle}` is on lines {lines:?}");
    lines[0]
}

/// 1-based line of the `n`-th (from 0) line of `text` that equals `exact`.
pub fn nth_line(text: &str, exact: &str, n: usize) -> usize {
    text.lines()
        .enumerate()
        .filter(|(_, l)| *l == exact)
        .map(|(i, _)| i + 1)
        .nth(n)
        .unwrap_or_else(|| panic!("no line {n} equal to `{exact}`"))
}

pub fn sets(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| (*s).to_owned()).collect()
}

/// The error of a load that must fail; also checks the one-line display format.
pub fn fails(result: Result<LoadedCase, CaseError>) -> CaseError {
    let err = match result {
        Ok(_) => panic!("the case loaded but should have failed"),
        Err(e) => e,
    };
    let shown = err.to_string();
    assert!(!shown.contains('\n'), "multi-line error: {shown:?}");
    let mut expected = err.file.display().to_string();
    if let Some(l) = err.line {
        expected.push_str(&format!(":{l}"));
    }
    if let Some(k) = &err.key {
        expected.push_str(&format!(": key `{k}`"));
    }
    expected.push_str(&format!(": {}", err.message));
    assert_eq!(shown, expected);
    err
}

/// Asserts the error's file, key and line.
pub fn assert_at(err: &CaseError, file: &Path, key: Option<&str>, line: Option<usize>) {
    assert_eq!(err.file, file, "file of: {err}");
    assert_eq!(err.key.as_deref(), key, "key of: {err}");
    assert_eq!(err.line, line, "line of: {err}");
}

/// Asserts the message contains every one of `parts`.
pub fn assert_says(err: &CaseError, parts: &[&str]) {
    for p in parts {
        assert!(err.message.contains(p), "`{p}` not in: {err}");
    }
}
