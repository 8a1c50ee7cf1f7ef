//! Inputs that used to panic, spin or abort on an allocation (issue 31 part B, items 1
//! and 2): `coupler check` and `coupler run` refuse them with exit 2 and one line that
//! gives the numbers, before allocating anything.
use hvi_e2e::{coupler, scratch, workspace};

/// Runs the coupler with `args` and returns its one stderr line, asserting exit 2.
fn refused(args: &[&str]) -> String {
    let o = coupler(args);
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{args:?}; stderr: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "one line: {stderr}");
    stderr
}

fn case(name: &str) -> String {
    workspace()
        .join("cases")
        .join(name)
        .to_string_lossy()
        .into_owned()
}

/// Item 1: a part that yields no particles panicked in the SPH guards (exit 101).
#[test]
fn a_part_without_particles_is_refused_naming_it() {
    let sph = case("sibeaud-sph.toml");
    let out = scratch("limits-empty-part").join("out");
    let out = out.to_string_lossy();
    let tiny = "parts.projectile.shape.sphere.radius=1e-9";
    let behind = "parts.projectile.shape.sphere.center=[-1.0, 0.0, 0.0]";
    for set in [tiny, behind] {
        for args in [
            vec!["check", &sph, "--set", set],
            vec!["run", &sph, "--set", set, "--quiet", "--out", &out],
        ] {
            let line = refused(&args);
            assert!(line.contains("`projectile` yields no particles"), "{line}");
        }
    }
}

/// Item 1: `--deadline-s 1e300` panicked converting to a Duration.
#[test]
fn an_absurd_deadline_is_refused() {
    let mock = case("mock-wall.toml");
    let out = scratch("limits-deadline").join("out");
    let out = out.to_string_lossy();
    for deadline in ["1e300", "inf", "0", "-5"] {
        let option = format!("--deadline-s={deadline}");
        let line = refused(&["run", &mock, &option, "--quiet", "--out", &out]);
        assert!(line.contains("--deadline-s must be"), "{line}");
    }
}

/// Item 2: spacings and meshes far beyond the machine spun at 100 % CPU or aborted on
/// an allocation of 1.5e14 bytes; now refused from the analytic counts.
#[test]
fn a_model_beyond_the_memory_is_refused_before_allocating() {
    let out = scratch("limits-memory").join("out");
    let out = out.to_string_lossy();
    let huge = [
        (case("sibeaud-sph.toml"), "sph.spacing=1e-7"),
        (case("elastic-wave-sph.toml"), "sph.spacing=1e-7"),
        (
            case("flyer-plate-fe.toml"),
            "fem.parts[0].mesh.elements=[100000,100000,100000]",
        ),
    ];
    for (file, set) in &huge {
        for args in [
            vec!["check", file, "--set", set],
            vec!["run", file, "--set", set, "--quiet", "--out", &out],
        ] {
            let line = refused(&args);
            assert!(
                line.contains("of memory") && line.contains("--max-memory"),
                "{line}"
            );
        }
    }
    // A small case under a limit given on the command line.
    let line = refused(&["check", &case("mock-wall.toml"), "--max-memory", "1k"]);
    assert!(line.contains("more than --max-memory, 1.000e3 B"), "{line}");
    let line = refused(&["check", &case("mock-wall.toml"), "--max-disk", "1k"]);
    assert!(line.contains("more than --max-disk"), "{line}");
    let ok = coupler(&["check", &case("mock-wall.toml"), "--max-memory", "1G"]);
    assert!(ok.status.success());
}

/// Item 2: `time.output_interval=1e-12` was accepted (3.6 million frames).
#[test]
fn too_many_frames_are_refused() {
    let line = refused(&[
        "check",
        &case("sibeaud-sph.toml"),
        "--set",
        "time.output_interval=1e-12",
    ]);
    assert!(
        line.contains("frames") && line.contains("above the limit of 10000"),
        "{line}"
    );
}

/// Item 2: `--threads 100000` spent minutes spawning threads.
#[test]
fn too_many_threads_are_refused() {
    let out = scratch("limits-threads").join("out");
    let line = refused(&[
        "run",
        &case("mock-wall.toml"),
        "--threads",
        "100000",
        "--quiet",
        "--out",
        &out.to_string_lossy(),
    ]);
    assert!(
        line.contains("per core") && line.contains("at most"),
        "{line}"
    );
}

/// Item 2: an absurdly stiff material made `check` print 18446744073709551615 steps.
#[test]
fn an_absurd_step_count_is_refused() {
    let dir = scratch("limits-stiff");
    let text = r#"name = "stiff"
[time]
end = 2.0e-6
measure = 1.0e-6
output_interval = 1.0e-6
[sph]
spacing = 0.5e-3
[[parts]]
name = "block"
material = "stiff"
shape = { box = { min = [0.0, 0.0, 0.0], max = [2.0e-3, 2.0e-3, 2.0e-3] } }
[materials.stiff]
density = 2700.0
shear_modulus = 1.0e40
specific_heat = 900.0
reference_temperature = 293.0
eos = { type = "linear", bulk_modulus = 1.0e40 }
strength = { type = "elastic" }
[metrics]
kind = "wave_speed"
part = "block"
"#;
    let file = dir.join("stiff.toml");
    std::fs::write(&file, text).unwrap_or_else(|e| panic!("{e}"));
    let line = refused(&["check", &file.to_string_lossy()]);
    assert!(line.contains("steps, more than 1e9"), "{line}");
}

/// Item 2: `check` prints the estimates it refuses by.
#[test]
fn check_prints_memory_disk_and_wall_time_estimates() {
    let o = coupler(&["check", &case("sibeaud-sph.toml")]);
    assert!(o.status.success());
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("estimates: peak memory") && stdout.contains("wall time about"),
        "{stdout}"
    );
}

/// Item 4: `check` exited 0 on an unknown `fe_segments` name that `run` rejected, and
/// that error had no line.
#[test]
fn an_unknown_fe_segment_set_is_refused_by_check_with_its_line() {
    let file = case("interface-pulse.toml");
    let set = "interfaces[0].fe_segments=nope";
    let line = refused(&["check", &file, "--set", set]);
    assert!(
        line.contains("key `interfaces[0].fe_segments`")
            && line.contains("no FE segment set named `nope`")
            && line.contains("(from --set interfaces[0].fe_segments=nope)"),
        "{line}"
    );
    let text = std::fs::read_to_string(&file).unwrap_or_else(|e| panic!("{e}"));
    let dir = scratch("limits-fe-segments");
    let bad = dir.join("interface-pulse.toml");
    let written = text.replacen("fe_segments = \"", "fe_segments = \"nope", 1);
    let at = written
        .lines()
        .position(|l| l.contains("fe_segments = \"nope"))
        .map(|i| i + 1);
    std::fs::write(&bad, &written).unwrap_or_else(|e| panic!("{e}"));
    std::fs::copy(
        workspace().join("cases/materials.toml"),
        dir.join("materials.toml"),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let line = refused(&["check", &bad.to_string_lossy()]);
    let expect = format!(
        "interface-pulse.toml:{}: key `interfaces[0].fe_segments`",
        at.unwrap_or(0)
    );
    assert!(line.contains(&expect), "{line}");
}
