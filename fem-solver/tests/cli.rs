//! The `fem-solver` binary: a run writes its outputs; a bad mesh file is one error line
//! naming the file and line, never a panic.
use crate::common;

use std::process::Command;

fn fem_solver() -> Command {
    Command::new(env!("CARGO_BIN_EXE_fem-solver"))
}

#[test]
fn run_writes_outputs_with_presets_overrides_and_threads() {
    let out = common::scratch("cli-run");
    let case = common::cases_dir().join("elastic-wave-fe.toml");
    let status = fem_solver()
        .args([
            "run",
            case.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args([
            "--resolution",
            "coarse",
            "--set",
            "time.end=1.0e-6",
            "--set",
            "time.measure=1.0e-6",
            "--threads",
            "2",
            "--quiet",
        ])
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(json["resolution"], "coarse");
    assert_eq!(json["elements"], 200);
    assert_eq!(json["threads"], 2);
    assert_eq!(json["t_end_s"], 1.0e-6);
    for f in [
        "history.csv",
        "gauges.csv",
        "fem.pvd",
        "fem_0000.vtu",
        "fem_0001.vtu",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let gauges = std::fs::read_to_string(out.join("gauges.csv")).unwrap();
    assert!(gauges.starts_with("t_s,near.pressure_pa,"));
}

#[test]
fn malformed_mesh_file_fails_with_file_and_line() {
    let dir = common::scratch("cli-bad-mesh");
    let mesh = "*KEYWORD\n*NODE\n1, 0, 0, 0\n2, 1, 0, 0\n*PART\np\n1, 1, 1\n*SECTION_SOLID\n1, 1\n*ELEMENT_SOLID\n1, 1, 1, 2, 3, 4, 5, 6, 7, 8\n*END\n";
    std::fs::write(dir.join("bad.k"), mesh).unwrap();
    let lib = common::cases_dir().join("materials.toml");
    let case = format!(
        "name = \"bad\"\nmaterial_library = {:?}\n{}\n[fem]\n[[fem.parts]]\nname = \"p\"\nmaterial = \"Al6061-T6\"\nmesh = {{ type = \"file\", path = \"bad.k\" }}\n",
        lib.display().to_string(),
        common::FRAME
    );
    let path = dir.join("bad.toml");
    std::fs::write(&path, case).unwrap();
    let out = fem_solver()
        .args([
            "run",
            path.to_str().unwrap(),
            "--out",
            dir.join("out").to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.k:11: ") && err.contains("node 3"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert!(!dir.join("out").join("metrics.json").exists());
}
