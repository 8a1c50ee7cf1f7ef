//! Blow-ups are not reported as success (issue 31 part B, item 3): the energy balance
//! is relative to the initial energy plus the work done on the model, a run beyond
//! `guards.energy_error` fails with exit 1 (FAILED, frames and history kept, no
//! metrics.json), and so does a
//! coupled run whose particles got through a penalty face.
use hvi_e2e::{coupler, metrics, scratch, workspace};

/// Runs mock-wall at its coarse preset with `sets`; returns the exit code, the last
/// stderr line and `energy.relative_error` of metrics.json.
fn mock_wall(tag: &str, extra: &[&str]) -> (Option<i32>, String, f64) {
    let out = scratch(tag).join("out");
    let case = workspace().join("cases/mock-wall.toml");
    let (case, out_s) = (case.to_string_lossy(), out.to_string_lossy());
    let mut args = vec![
        "run",
        &case,
        "--resolution",
        "coarse",
        "--quiet",
        "--out",
        &out_s,
    ];
    args.extend_from_slice(extra);
    let o = coupler(&args);
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!stderr.contains("panicked"), "{stderr}");
    let last = stderr.trim_end().lines().last().unwrap_or("").to_owned();
    let energy = if o.status.success() {
        metrics(&out)["energy"]["relative_error"]
            .as_f64()
            .unwrap_or(f64::NAN)
    } else {
        // A failed run leaves FAILED with its message and nothing that looks like a
        // result (no metrics.json): the balance is read from the guard's message.
        assert!(
            out.join("FAILED").is_file(),
            "no FAILED in {}",
            out.display()
        );
        assert!(
            !out.join("metrics.json").exists(),
            "a failed run left metrics.json"
        );
        last.split("energy balance error ")
            .nth(1)
            .and_then(|rest| rest.split_whitespace().next())
            .and_then(|v| v.parse().ok())
            .unwrap_or(f64::NAN)
    };
    (o.status.code(), last, energy)
}

/// At `sph.cfl = 3` the energy grows 389-fold; the report said "energy balance 1.02"
/// (the error over the largest energy seen) and exited 0.
#[test]
fn an_unstable_coupled_run_fails_with_its_energy_growth() {
    let (code, line, energy) = mock_wall("energy-cfl3", &["--unsafe", "--set", "sph.cfl=3.0"]);
    assert_eq!(code, Some(1), "{line}");
    assert!(energy > 100.0, "energy balance {energy}");
    assert!(
        line.contains("exceeds guards.energy_error = 0.05"),
        "{line}"
    );
}

/// At 15 km/s the bar went through the wall and the run exited 0.
#[test]
fn a_bar_through_the_wall_fails() {
    let fast = "parts[0].velocity=[0,0,-15000]";
    let (code, line, energy) = mock_wall("energy-fast", &["--set", fast]);
    assert_eq!(code, Some(1), "{line}");
    assert!(energy > 0.05, "energy balance {energy}");
    // With the energy guard loosened, the penetration guard catches it.
    let loose = ["--set", fast, "--set", "guards.energy_error=10"];
    let (code, line, _) = mock_wall("energy-fast-loose", &loose);
    assert_eq!(code, Some(1), "{line}");
    assert!(line.contains("behind a penalty face"), "{line}");
}

/// The stable run stays far inside the limit and exits 0.
#[test]
fn the_stable_mock_wall_passes_the_energy_guard() {
    let (code, line, energy) = mock_wall("energy-stable", &[]);
    assert_eq!(code, Some(0), "{line}");
    assert!(energy.abs() < 0.01, "energy balance {energy}");
}
