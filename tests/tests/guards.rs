//! Stability guards end to end: a run that goes unstable stops through a guard with one
//! line naming the particle or element, part, position, step and time, on stderr and in
//! `FAILED`, writes a last ParaView frame of that state, and exits non-zero; in a
//! coupled run the guard of a participant stops the master the same way.
use std::path::Path;

use hvi_e2e::{coupler, scratch};

/// The guard line of a failed run's stderr, checked against `FAILED`.
fn guard_line(stderr: &str, failed: &Path) -> String {
    let line = stderr
        .lines()
        .find(|l| l.contains("stability guard `"))
        .unwrap_or_else(|| panic!("no guard message in: {stderr}"))
        .to_owned();
    let recorded = std::fs::read_to_string(failed).unwrap_or_default();
    let start = line.find("stability guard `").unwrap_or(0);
    assert!(
        recorded.contains(&line[start..]),
        "FAILED holds the message: {recorded}"
    );
    line
}

/// The number after `key` in `line` (up to the next space, comma or quote).
fn number_after(line: &str, key: &str) -> f64 {
    let rest = &line[line
        .find(key)
        .unwrap_or_else(|| panic!("`{key}` in {line}"))
        + key.len()..];
    let end = rest.find([' ', ',', '"']).unwrap_or(rest.len());
    rest[..end]
        .parse()
        .unwrap_or_else(|e| panic!("`{}` after `{key}`: {e}", &rest[..end]))
}

/// Timestep of the last data set of a `.pvd` collection.
fn last_frame_time(pvd: &Path) -> f64 {
    let text = std::fs::read_to_string(pvd).unwrap_or_else(|e| panic!("{}: {e}", pvd.display()));
    let last = text
        .lines()
        .rfind(|l| l.contains("<DataSet"))
        .unwrap_or_else(|| panic!("no frame in {text}"));
    number_after(last, "timestep=\"")
}

/// Runs `coupler run ARGS --out OUT --quiet`, which must fail through a guard whose line
/// (on stderr and in `FAILED`) holds every one of `parts`; returns the line.
fn tripped(out: &Path, args: &[&str], parts: &[&str]) -> String {
    let out_s = out.to_string_lossy().into_owned();
    let mut all = vec!["run"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--out", &out_s, "--quiet"]);
    let o = coupler(&all);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "the run must fail: {stderr}");
    let line = guard_line(&stderr, &out.join("FAILED"));
    for part in parts {
        assert!(line.contains(part), "`{part}` in {line}");
    }
    line
}

/// The acceptance run of the guards: sibeaud-sph at Courant number 1.5 without
/// artificial viscosity, past the load-time check. The undamped shock gains energy step
/// by step and the energy guard stops it near step 35. (CFL 3 with the case's viscosity
/// was unstable until the deformation pass moved to the mid-step configuration; now the
/// force limit on the time step keeps it bounded, 0.7 % in 394 steps.) The run keeps
/// the mass form of the continuity equation, which the case had when this test was
/// written: with the case's volume form the undamped shock is already 2.3 % up at
/// step 2, so the run would not show the guard watching a growth over steps.
#[test]
fn unstable_sibeaud_stops_through_the_energy_guard() {
    let out = scratch("guard-sibeaud");
    let line = tripped(
        &out,
        &[
            "cases/sibeaud-sph.toml",
            "--resolution",
            "coarse",
            "--unsafe",
            "--set",
            "sph.cfl=1.5",
            "--set",
            "sph.viscosity_alpha=0",
            "--set",
            "sph.viscosity_beta=0",
            "--set",
            "sph.continuity=mass",
        ],
        &[
            "stability guard `energy growth` tripped at step ",
            ": particle ",
            " of part `",
            "` at (",
            ") m: total energy ",
            "(guards.energy_growth)",
        ],
    );
    assert!(
        line.contains("part `projectile`") || line.contains("part `plate`"),
        "{line}"
    );
    let step = number_after(&line, "tripped at step ");
    assert!(step > 5.0 && step < 60.0, "{line}");
    let time = number_after(&line, ", t = ");
    assert!(time > 0.0 && time < 2.0e-6, "{line}");
    let frame = last_frame_time(&out.join("particles.pvd"));
    assert!(
        (frame - time).abs() <= 1e-6 * time,
        "last frame at {frame} s is the offending state at {time} s"
    );
    assert!(!out.join("metrics.json").exists());
    let _ = std::fs::remove_dir_all(&out);
}

/// A guard inside the SPH participant stops a coupled run with the same message.
#[test]
fn guard_in_a_participant_stops_the_coupled_run() {
    let out = scratch("guard-coupled");
    let line = tripped(
        &out,
        &[
            "cases/interface-pulse.toml",
            "--set",
            "guards.max_neighbours=10",
        ],
        &[
            "sph-solver",
            "stability guard `neighbour cap` tripped at step 1,",
            ": particle ",
            " of part `",
            "(guards.max_neighbours)",
        ],
    );
    let time = number_after(&line, ", t = ");
    let frame = last_frame_time(&out.join("sph").join("particles.pvd"));
    assert!((frame - time).abs() <= 1e-6 * time, "{frame} vs {time}");
    let _ = std::fs::remove_dir_all(&out);
}

/// An FE-only run at three times the stable step inverts an element within a few steps.
#[test]
fn unstable_fe_run_stops_through_the_inverted_element_guard() {
    let out = scratch("guard-fe");
    let line = tripped(
        &out,
        &[
            "cases/elastic-wave-fe.toml",
            "--unsafe",
            "--set",
            "fem.cfl=3.0",
        ],
        &[
            "stability guard `inverted element` tripped at step ",
            ": element ",
            " of part `bar` at (",
            "is not positive (inverted or collapsed)",
        ],
    );
    let time = number_after(&line, ", t = ");
    let pvd = std::fs::read_dir(&out)
        .unwrap_or_else(|e| panic!("{}: {e}", out.display()))
        .filter_map(Result::ok)
        .map(|e| e.path())
        .find(|p| p.extension().is_some_and(|x| x == "pvd"))
        .unwrap_or_else(|| panic!("no .pvd in {}", out.display()));
    let frame = last_frame_time(&pvd);
    assert!((frame - time).abs() <= 1e-6 * time, "{frame} vs {time}");
    assert!(!out.join("metrics.json").exists());
    let _ = std::fs::remove_dir_all(&out);
}
