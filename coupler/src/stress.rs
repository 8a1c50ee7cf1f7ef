//! The stress-test suite (`coupler stress`): the framework pushed past the paper's
//! cases — impact speeds of 1 to 15 km/s, spacing from 3 particles through the plate to
//! fine, Courant numbers from 0.1 to the limit, a long elastic run, a cloud expanding
//! into vacuum, off-centre and oblique impacts — in SPH-only, FE-only and coupled form.
//!
//! Every variant runs as its own `coupler run` child process (so a panic, an abort or
//! a hang is caught as such and cannot take the suite down), with a wall-clock limit.
//! Each one must end in one of two acceptable ways:
//!
//! * **completed, physically bounded**: exit 0, the energy balance of `metrics.json`
//!   within [`ENERGY_LIMIT`], and no particle or node in any written ParaView frame
//!   faster than [`SPEED_BOUND_FACTOR`] × the fastest initial speed (a free surface at
//!   most doubles the particle velocity behind a shock, and the particle velocity of
//!   an impact is at most the impact speed);
//! * **stopped by a stability guard or rejected at load**: non-zero exit with a clear
//!   one-line message (a guard names what tripped, where and when).
//!
//! Anything else fails the variant: a panic, a time-out (hang), an unexplained error, an
//! energy error or a speed beyond the bounds of a run that claimed success.
use std::fmt::Write as _;
use std::io::Read as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

/// Largest accepted relative energy error of a completed run (issue 6: "energy
/// accounted within 2 %").
pub const ENERGY_LIMIT: f64 = 0.02;

/// Largest accepted energy drift of the long elastic runs (issue 6: 1e5 steps, drift
/// ≤ 1 %).
pub const ELASTIC_DRIFT_LIMIT: f64 = 0.01;

/// Bound on any speed in a completed run, as a multiple of the fastest initial speed.
pub const SPEED_BOUND_FACTOR: f64 = 2.0;

/// The text a stability guard puts in its message (`sph-solver` and `fem-solver`
/// guards), so the suite can tell a guard stop from another error.
pub const GUARD_MARKER: &str = "stability guard";

/// One variant of the suite: a case file run with overrides.
#[derive(Clone, Debug, PartialEq)]
pub struct StressVariant {
    /// Short unique name (also the output folder's name).
    pub name: String,
    /// Which solvers run it: `sph`, `fe` or `coupled`.
    pub form: &'static str,
    /// Case file, relative to the cases folder.
    pub case: &'static str,
    /// Resolution preset.
    pub resolution: Option<&'static str>,
    /// `--set` overrides.
    pub set: Vec<String>,
    /// Passes `--unsafe` (a Courant number above the load-time limit).
    pub allow_unsafe: bool,
    /// Speed scale of the case with its overrides (m/s): the fastest initial speed, or
    /// for a head-on collision the closing speed; the speed bound is
    /// [`SPEED_BOUND_FACTOR`] times this.
    pub initial_speed: f64,
    /// Largest accepted relative energy error if it completes ([`ENERGY_LIMIT`], or the
    /// 1 % drift limit of the long elastic runs).
    pub energy_limit: f64,
}

/// How a variant ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Exit 0 with bounded energy and speeds.
    Completed {
        /// |E_end − E_0| / E_0 from `metrics.json`.
        energy_error: f64,
        /// Fastest speed in any written frame (m/s).
        max_speed: f64,
        /// Steps taken.
        steps: u64,
    },
    /// Stopped through a stability guard, or rejected at load, with this message.
    Stopped {
        /// The run's one-line error.
        message: String,
    },
    /// Not acceptable: why.
    Failed {
        /// What went wrong (panic, hang, unbounded result, unclear error).
        reason: String,
    },
}

impl Outcome {
    /// Whether the variant ended acceptably.
    pub fn passed(&self) -> bool {
        !matches!(self, Outcome::Failed { .. })
    }
}

/// One finished variant.
#[derive(Clone, Debug)]
pub struct StressResult {
    /// The variant.
    pub variant: StressVariant,
    /// How it ended.
    pub outcome: Outcome,
    /// Wall time of its process (s).
    pub wall_s: f64,
}

fn variant(
    name: impl Into<String>,
    form: &'static str,
    case: &'static str,
    resolution: Option<&'static str>,
    set: &[String],
    initial_speed: f64,
) -> StressVariant {
    StressVariant {
        name: name.into(),
        form,
        case,
        resolution,
        set: set.to_vec(),
        allow_unsafe: false,
        initial_speed,
        energy_limit: ENERGY_LIMIT,
    }
}

/// The variants of the suite. `quick` keeps every kind of abuse at sizes that run in
/// seconds (the test command runs it); the full suite adds finer spacing, the Courant
/// limit at every speed and the 1e5-step elastic runs.
pub fn variants(quick: bool) -> Vec<StressVariant> {
    let mut v = Vec::new();
    let speeds = [1.0e3, 5.0e3, 10.0e3, 15.0e3];
    let sph = "stress/impact-sph.toml";
    for speed in speeds {
        v.push(variant(
            format!("sph-speed-{}kms", speed / 1e3),
            "sph",
            sph,
            Some("very-coarse"),
            &[format!("parts.projectile.velocity=[0.0, 0.0, {speed}]")],
            speed,
        ));
    }
    let spacings: &[&str] = if quick {
        &["coarse"]
    } else {
        &["coarse", "fine"]
    };
    for resolution in spacings {
        v.push(variant(
            format!("sph-spacing-{resolution}"),
            "sph",
            sph,
            Some(resolution),
            &[],
            5.0e3,
        ));
    }
    for cfl in [0.1, 0.5, 1.0] {
        v.push(variant(
            format!("sph-cfl-{cfl}"),
            "sph",
            sph,
            Some("very-coarse"),
            &[format!("sph.cfl={cfl}")],
            5.0e3,
        ));
    }
    v.push(variant(
        "sph-off-centre",
        "sph",
        sph,
        Some("very-coarse"),
        &["parts.projectile.shape.sphere.center=[4.0e-3, 2.5e-3, -1.5e-3]".into()],
        5.0e3,
    ));
    let (s, c) = (
        5.0e3 * std::f64::consts::FRAC_1_SQRT_2,
        5.0e3 * std::f64::consts::FRAC_1_SQRT_2,
    );
    v.push(variant(
        "sph-oblique-45deg",
        "sph",
        sph,
        Some("very-coarse"),
        &[format!("parts.projectile.velocity=[{s}, 0.0, {c}]")],
        5.0e3,
    ));
    v.push(variant(
        "sph-expansion-into-vacuum",
        "sph",
        "stress/expansion-sph.toml",
        None,
        &[],
        // The closing speed, not the 5 km/s of each sphere: the contact rim of colliding
        // spheres jets (Walsh, Shreffler & Willig 1953). 24 of the 416 particles leave
        // at 11.07, 11.15 and 11.17 km/s at Courant numbers 0.3, 0.1 and 0.05, 2.2 times
        // a sphere's speed, and then coast; the scheme before the mid-step deformation
        // pass gave 11.2 km/s too, but its energy guard stopped the run first.
        10.0e3,
    ));
    let long = if quick { "1e4-steps" } else { "1e5-steps" };
    v.push(StressVariant {
        energy_limit: ELASTIC_DRIFT_LIMIT,
        ..variant(
            format!("sph-elastic-{long}"),
            "sph",
            "stress/elastic-long-sph.toml",
            Some(long),
            &[],
            2.0,
        )
    });
    for speed in speeds {
        v.push(variant(
            format!("fe-speed-{}kms", speed / 1e3),
            "fe",
            "stress/impact-fe.toml",
            None,
            &[format!("fem.parts.bar.velocity=[0.0, 0.0, {}]", -speed)],
            speed,
        ));
    }
    for cfl in [0.1, 1.0] {
        v.push(variant(
            format!("fe-cfl-{cfl}"),
            "fe",
            "stress/impact-fe.toml",
            None,
            &[format!("fem.cfl={cfl}")],
            1.0e3,
        ));
    }
    v.push(StressVariant {
        energy_limit: ELASTIC_DRIFT_LIMIT,
        ..variant(
            format!("fe-elastic-{long}"),
            "fe",
            "stress/elastic-long-fe.toml",
            Some(long),
            &[],
            2.0,
        )
    });
    for speed in speeds {
        v.push(variant(
            format!("coupled-speed-{}kms", speed / 1e3),
            "coupled",
            "interface-shock.toml",
            Some("coarse"),
            &[format!("parts.flyer.velocity=[0.0, 0.0, {speed}]")],
            speed,
        ));
    }
    let coupled_cfl: &[f64] = if quick { &[1.0] } else { &[0.1, 1.0] };
    for cfl in coupled_cfl {
        v.push(variant(
            format!("coupled-cfl-{cfl}"),
            "coupled",
            "interface-shock.toml",
            Some("coarse"),
            &[format!("sph.cfl={cfl}"), format!("fem.cfl={cfl}")],
            2.0e3,
        ));
    }
    v
}

/// Fastest speed (m/s) in the `velocity` point arrays of the ASCII ParaView frames
/// (`.vtp`, `.vtu`) in `dir` and its sub-folders (a coupled run writes each solver's
/// frames in its own); 0 when there are none, NaN when any speed is NaN.
pub fn max_frame_speed(dir: &Path) -> std::io::Result<f64> {
    let mut fastest: f64 = 0.0;
    let mut folders = vec![dir.to_path_buf()];
    while let Some(folder) = folders.pop() {
        for entry in std::fs::read_dir(&folder)? {
            let path = entry?.path();
            if path.is_dir() {
                folders.push(path);
                continue;
            }
            if !matches!(
                path.extension().and_then(|e| e.to_str()),
                Some("vtp" | "vtu")
            ) {
                continue;
            }
            for speed in velocity_arrays(&std::fs::read_to_string(&path)?) {
                if speed.is_nan() {
                    return Ok(f64::NAN);
                }
                fastest = fastest.max(speed);
            }
        }
    }
    Ok(fastest)
}

/// The speeds of every `Name="velocity"` data array (three components a tuple) in a
/// VTK XML document written in ASCII.
fn velocity_arrays(text: &str) -> Vec<f64> {
    let mut speeds = Vec::new();
    let mut rest = text;
    while let Some(at) = rest.find("Name=\"velocity\"") {
        rest = &rest[at..];
        let Some(open) = rest.find('>') else { break };
        let body = &rest[open + 1..];
        let end = body.find("</DataArray>").unwrap_or(body.len());
        let values: Vec<f64> = body[..end]
            .split_whitespace()
            .map(|t| t.parse::<f64>().unwrap_or(f64::NAN))
            .collect();
        speeds.extend(
            values
                .chunks_exact(3)
                .map(|v| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()),
        );
        rest = &body[end..];
    }
    speeds
}

/// The standard output and error of variant `v`'s run: `out/NAME.stdout.txt` and
/// `out/NAME.stderr.txt`, beside its output folder (which the run owns and wants empty).
fn log_files(out: &Path, v: &StressVariant) -> [PathBuf; 2] {
    ["stdout", "stderr"].map(|s| out.join(format!("{}.{s}.txt", v.name)))
}

/// Runs one variant as `exe run …` with output in `out/NAME`, killed after `limit`.
pub fn run_variant(
    exe: &Path,
    cases: &Path,
    out: &Path,
    v: &StressVariant,
    limit: Duration,
) -> StressResult {
    let dir = out.join(&v.name);
    let _ = std::fs::remove_dir_all(&dir);
    for log in log_files(out, v) {
        let _ = std::fs::remove_file(log);
    }
    let start = Instant::now();
    let outcome = match launch(exe, cases, &dir, v, limit) {
        Ok(outcome) => outcome,
        Err(e) => Outcome::Failed {
            reason: format!("could not run `{}`: {e}", exe.display()),
        },
    };
    StressResult {
        variant: v.clone(),
        outcome,
        wall_s: start.elapsed().as_secs_f64(),
    }
}

fn launch(
    exe: &Path,
    cases: &Path,
    dir: &Path,
    v: &StressVariant,
    limit: Duration,
) -> std::io::Result<Outcome> {
    let out = dir.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(out)?;
    let [stdout_log, stderr_log] = log_files(out, v);
    let mut command = Command::new(exe);
    command
        .arg("run")
        .arg(cases.join(v.case))
        .arg("--out")
        .arg(dir)
        .args(["--quiet", "--threads", "1"])
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&stdout_log)?)
        .stderr(std::fs::File::create(&stderr_log)?);
    if let Some(r) = v.resolution {
        command.args(["--resolution", r]);
    }
    for s in &v.set {
        command.arg("--set").arg(s);
    }
    if v.allow_unsafe {
        command.arg("--unsafe");
    }
    let mut child = command.spawn()?;
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait()? {
            break Some(status);
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut stderr = String::new();
    std::fs::File::open(&stderr_log)?.read_to_string(&mut stderr)?;
    let Some(status) = status else {
        return Ok(Outcome::Failed {
            reason: format!("no answer within {:.0} s (hang)", limit.as_secs_f64()),
        });
    };
    if stderr.contains("panicked") {
        let line = stderr
            .lines()
            .find(|l| l.contains("panicked"))
            .unwrap_or("");
        return Ok(Outcome::Failed {
            reason: format!("panic: {line}"),
        });
    }
    if !status.success() {
        let message = stderr
            .lines()
            .rev()
            .find(|l| l.starts_with("error:"))
            .unwrap_or("")
            .trim()
            .to_string();
        let clear = message.contains(GUARD_MARKER) || status.code() == Some(2);
        return Ok(if clear {
            Outcome::Stopped { message }
        } else {
            Outcome::Failed {
                reason: format!("exit {status} without a guard message: {message}"),
            }
        });
    }
    let json: Value = match std::fs::read_to_string(dir.join("metrics.json"))
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
    {
        Some(json) => json,
        None => {
            return Ok(Outcome::Failed {
                reason: "exit 0 but no readable metrics.json".into(),
            });
        }
    };
    let energy_error = json["energy"]["relative_error"]
        .as_f64()
        .unwrap_or(f64::NAN);
    let steps = json["steps"].as_u64().unwrap_or(0);
    let max_speed = max_frame_speed(dir)?;
    let bound = SPEED_BOUND_FACTOR * v.initial_speed;
    // NaN fails both bounds.
    let within = |x: f64, limit: f64| x.abs() <= limit;
    Ok(if !within(energy_error, v.energy_limit) {
        Outcome::Failed {
            reason: format!(
                "completed with energy error {:.2} % (limit {:.0} %) and no guard stop",
                100.0 * energy_error,
                100.0 * v.energy_limit
            ),
        }
    } else if !within(max_speed, bound) {
        Outcome::Failed {
            reason: format!(
                "completed with a speed of {max_speed:.1} m/s above the bound {bound:.1} m/s"
            ),
        }
    } else {
        Outcome::Completed {
            energy_error,
            max_speed,
            steps,
        }
    })
}

/// The results as a Markdown table, one row a variant.
pub fn table(results: &[StressResult]) -> String {
    let mut s = String::from(
        "| variant | form | outcome | steps | energy error % | max speed / bound | wall s | message |\n\
         |---|---|---|---:|---:|---:|---:|---|\n",
    );
    for r in results {
        let bound = SPEED_BOUND_FACTOR * r.variant.initial_speed;
        let (outcome, steps, energy, speed, message) = match &r.outcome {
            Outcome::Completed {
                energy_error,
                max_speed,
                steps,
            } => (
                "completed",
                steps.to_string(),
                format!("{:.3}", 100.0 * energy_error),
                format!("{:.3}", max_speed / bound),
                String::new(),
            ),
            Outcome::Stopped { message } => (
                "stopped",
                String::new(),
                String::new(),
                String::new(),
                message.replace('|', "\\|"),
            ),
            Outcome::Failed { reason } => (
                "**FAILED**",
                String::new(),
                String::new(),
                String::new(),
                reason.replace('|', "\\|"),
            ),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {outcome} | {steps} | {energy} | {speed} | {:.1} | {message} |",
            r.variant.name, r.variant.form, r.wall_s
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn velocity_arrays_give_speeds_of_every_tuple() {
        let doc = "<DataArray type=\"Float64\" Name=\"pressure\" format=\"ascii\">1 2 3</DataArray>\n\
                   <DataArray type=\"Float64\" Name=\"velocity\" NumberOfComponents=\"3\" format=\"ascii\">\n\
                   3 4 0 0 0 -2\n</DataArray>";
        assert_eq!(velocity_arrays(doc), vec![5.0, 2.0]);
        assert!(velocity_arrays("Name=\"velocity\">1 nan 0</DataArray>")[0].is_nan());
    }

    #[test]
    fn variant_names_are_unique_and_every_form_is_covered() {
        for quick in [true, false] {
            let v = variants(quick);
            let mut names: Vec<&str> = v.iter().map(|x| x.name.as_str()).collect();
            names.sort_unstable();
            names.dedup();
            assert_eq!(names.len(), v.len());
            for form in ["sph", "fe", "coupled"] {
                assert!(v.iter().any(|x| x.form == form));
            }
        }
        assert!(variants(false).len() > variants(true).len());
    }
}
