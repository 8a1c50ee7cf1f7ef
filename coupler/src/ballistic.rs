//! `coupler ballistic-limit`: the simulation's ballistic limit d_c(V) of a Whipple case,
//! beside the BLE's (docs/cli.md, docs/reference.md "The BLE beside each run").
//!
//! For each velocity the projectile diameter is bisected between a run that does not
//! perforate the rear wall (NP) and one that does (P), until the bracket is narrower
//! than `tolerance` times its midpoint. Each try is an ordinary `coupler run` (a child
//! process) of the case with the projectile sphere scaled (radius d/2, its front point
//! kept where it was, so that it still touches the bumper at t = 0) and its speed set
//! along its original direction, through `--set`; everything else is the case's. The
//! run goes into `OUT/v<V>_d<D>/` (V in km/s, D in mm to 0.1 µm, the diameter used), and
//! a folder whose `metrics.json` holds a verdict is reused: an interrupted study
//! resumes where it stopped.
//!
//! The first bracket is 0.7 and 1.4 times the BLE's d_c; a bracket end with the wrong
//! verdict moves out by the same factor, at most [`MAX_WIDENINGS`] times. No try is
//! smaller than [`MIN_SPACINGS`] particle spacings of the projectile (fewer particles
//! across than that is no sphere): a velocity whose smallest try perforates reports its
//! d_c as below that size, unbracketed. Velocities run
//! side by side, at most `jobs` tries at a time, each with `threads` worker threads.
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::{Condvar, Mutex};

use hvi_analysis::metrics::verdict::{BleInputs, ble_limit};
use hvi_case::{LoadOptions, LoadedCase, MetricsSettings, Shape};

/// Widenings of the first bracket, at either end, before a velocity gives up.
pub const MAX_WIDENINGS: usize = 4;
/// The smallest projectile diameter tried, in the projectile's particle spacings.
pub const MIN_SPACINGS: f64 = 4.0;
/// Lower end of the first bracket, over the BLE's d_c.
pub const LOW_START: f64 = 0.7;
/// Upper end of the first bracket, over the BLE's d_c.
pub const HIGH_START: f64 = 1.4;

/// What a study is asked to run.
#[derive(Clone, Debug)]
pub struct StudySpec {
    /// The `coupler` executable that runs each try.
    pub exe: PathBuf,
    /// The case file (a Whipple case with a sphere projectile).
    pub case: PathBuf,
    /// Resolution preset of every try.
    pub resolution: Option<String>,
    /// `--set KEY=VALUE` overrides passed to every try (before the projectile's).
    pub set: Vec<String>,
    /// Impact speeds (km/s).
    pub velocities_km_s: Vec<f64>,
    /// Relative width of the final bracket, (P − NP) / midpoint.
    pub tolerance: f64,
    /// Tries at a time.
    pub jobs: usize,
    /// Worker threads of each try.
    pub threads: usize,
    /// Output folder.
    pub out: PathBuf,
}

/// Why a study stopped.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The case cannot be studied as written (not a Whipple case, no sphere…).
    #[error("{0}")]
    Case(String),
    /// A file or folder could not be written or read, or a try could not start.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file, folder or executable concerned.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A try's `coupler run` failed or wrote no verdict.
    #[error("try v = {velocity_km_s} km/s, d = {diameter_mm} mm: {message}; see {}", log.display())]
    Try {
        /// Its speed (km/s).
        velocity_km_s: f64,
        /// Its diameter (mm).
        diameter_mm: f64,
        /// What went wrong.
        message: String,
        /// Its log.
        log: PathBuf,
    },
    /// The plot could not be drawn.
    #[error("{0}")]
    Plot(String),
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> StudyError + '_ {
    move |source| StudyError::Io {
        path: path.to_owned(),
        source,
    }
}

/// One run of the study.
#[derive(Clone, Debug, PartialEq)]
pub struct Try {
    /// Impact speed (km/s).
    pub velocity_km_s: f64,
    /// Projectile diameter (mm).
    pub diameter_mm: f64,
    /// The run's verdict.
    pub perforated: bool,
    /// Its folder.
    pub dir: PathBuf,
    /// Found finished in its folder, not run again.
    pub reused: bool,
}

/// One velocity's ballistic limit.
#[derive(Clone, Debug, PartialEq)]
pub struct Limit {
    /// Impact speed (km/s).
    pub velocity_km_s: f64,
    /// The BLE's critical diameter (mm).
    pub ble_mm: f64,
    /// Largest diameter that did not perforate (mm).
    pub no_perforation_mm: Option<f64>,
    /// Smallest diameter that perforated (mm).
    pub perforation_mm: Option<f64>,
    /// The bracket is within the tolerance.
    pub converged: bool,
    /// The tries, in the order run.
    pub tries: Vec<Try>,
}

impl Limit {
    /// The simulation's d_c, the bracket's midpoint (mm).
    pub fn critical_mm(&self) -> Option<f64> {
        Some(0.5 * (self.no_perforation_mm? + self.perforation_mm?))
    }
}

/// The case's projectile: part name, sphere centre (m), radius (m), unit direction of
/// its velocity; and the BLE's inputs.
#[derive(Clone, Debug)]
pub struct Projectile {
    name: String,
    center: [f64; 3],
    radius: f64,
    direction: [f64; 3],
    ble: BleInputs,
    /// Smallest diameter tried (mm).
    min_mm: f64,
}

impl Projectile {
    /// The sphere projectile of a Whipple case.
    pub fn of(case: &LoadedCase) -> Result<Self, StudyError> {
        let c = &case.case;
        let MetricsSettings::Whipple(m) = &c.metrics else {
            return Err(StudyError::Case(format!(
                "case `{}`: ballistic-limit needs [metrics] kind = \"whipple\"",
                c.name
            )));
        };
        let index = case.part_index(&m.projectile).ok_or_else(|| {
            StudyError::Case(format!("case `{}`: no part `{}`", c.name, m.projectile))
        })?;
        let part = &c.parts[index];
        let Shape::Sphere { center, radius } = part.shape else {
            return Err(StudyError::Case(format!(
                "case `{}`: part `{}` is not a sphere; ballistic-limit scales a sphere",
                c.name, part.name
            )));
        };
        let speed = part.velocity.iter().map(|v| v * v).sum::<f64>().sqrt();
        if speed <= 0.0 || !speed.is_finite() {
            return Err(StudyError::Case(format!(
                "case `{}`: part `{}` does not move",
                c.name, part.name
            )));
        }
        let ble = hvi_analysis::whipple_ble_inputs(case)
            .map_err(|e| StudyError::Case(e.to_string()))?
            .ok_or_else(|| StudyError::Case(format!("case `{}`: no BLE inputs", c.name)))?;
        Ok(Self {
            name: part.name.clone(),
            center,
            radius,
            direction: part.velocity.map(|v| v / speed),
            ble,
            min_mm: round_mm(MIN_SPACINGS * case.part_spacing(index) * 1e3),
        })
    }

    /// The BLE's critical diameter at `velocity_km_s` (mm).
    pub fn ble_mm(&self, velocity_km_s: f64) -> Result<f64, StudyError> {
        let mut inputs = self.ble;
        inputs.projectile.velocity_m_s = velocity_km_s * 1e3;
        ble_limit(&inputs)
            .map(|l| l.critical_diameter_m * 1e3)
            .map_err(|e| StudyError::Case(format!("BLE at {velocity_km_s} km/s: {e}")))
    }

    /// The `--set` overrides of a try: the sphere of diameter `diameter_mm`, its front
    /// point where the case has it, at `velocity_km_s` along the case's direction.
    pub fn overrides(&self, velocity_km_s: f64, diameter_mm: f64) -> Vec<String> {
        let r = 0.5 * diameter_mm * 1e-3;
        let center: [f64; 3] =
            std::array::from_fn(|k| self.center[k] + (self.radius - r) * self.direction[k]);
        let velocity = self.direction.map(|u| u * velocity_km_s * 1e3);
        let list = |x: [f64; 3]| format!("[{:?}, {:?}, {:?}]", x[0], x[1], x[2]);
        let p = &self.name;
        vec![
            format!("parts.{p}.shape.sphere.radius={r:?}"),
            format!("parts.{p}.shape.sphere.center={}", list(center)),
            format!("parts.{p}.velocity={}", list(velocity)),
        ]
    }
}

/// A diameter rounded to 0.1 µm (mm), the precision of the folder names.
fn round_mm(d: f64) -> f64 {
    (d * 1e4).round() / 1e4
}

/// The folder of a try.
pub fn try_dir(out: &Path, velocity_km_s: f64, diameter_mm: f64) -> PathBuf {
    out.join(format!("v{velocity_km_s}_d{diameter_mm:.4}"))
}

/// The verdict in a finished run's `metrics.json`, if it holds one.
pub fn finished_verdict(dir: &Path) -> Option<bool> {
    let text = std::fs::read_to_string(dir.join("metrics.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v["verdict"]["rear_wall_perforated"].as_bool()
}

/// A counting gate: at most `n` tries at a time.
struct Gate {
    free: Mutex<usize>,
    wake: Condvar,
}

impl Gate {
    fn new(n: usize) -> Self {
        Self {
            free: Mutex::new(n.max(1)),
            wake: Condvar::new(),
        }
    }

    fn run<T>(&self, f: impl FnOnce() -> T) -> T {
        {
            let mut free = self.free.lock().unwrap_or_else(|e| e.into_inner());
            while *free == 0 {
                free = self.wake.wait(free).unwrap_or_else(|e| e.into_inner());
            }
            *free -= 1;
        }
        let result = f();
        *self.free.lock().unwrap_or_else(|e| e.into_inner()) += 1;
        self.wake.notify_one();
        result
    }
}

/// Runs (or reuses) the try at `velocity_km_s`, `diameter_mm`.
fn run_try(
    spec: &StudySpec,
    projectile: &Projectile,
    gate: &Gate,
    velocity_km_s: f64,
    diameter_mm: f64,
) -> Result<Try, StudyError> {
    let dir = try_dir(&spec.out, velocity_km_s, diameter_mm);
    let done = |perforated, reused| Try {
        velocity_km_s,
        diameter_mm,
        perforated,
        dir: dir.clone(),
        reused,
    };
    if let Some(perforated) = finished_verdict(&dir) {
        return Ok(done(perforated, true));
    }
    // The run owns its folder (a non-empty one is refused): the log goes beside it, and
    // an unfinished try left by an interrupted study is cleared with --force.
    std::fs::create_dir_all(&spec.out).map_err(io(&spec.out))?;
    let log = PathBuf::from(format!("{}.log", dir.display()));
    let status = gate.run(|| {
        let file = std::fs::File::create(&log).map_err(io(&log))?;
        let err = file.try_clone().map_err(io(&log))?;
        let mut cmd = Command::new(&spec.exe);
        cmd.arg("run").arg(&spec.case);
        if let Some(r) = &spec.resolution {
            cmd.args(["--resolution", r]);
        }
        for s in spec
            .set
            .iter()
            .cloned()
            .chain(projectile.overrides(velocity_km_s, diameter_mm))
        {
            cmd.arg("--set").arg(s);
        }
        cmd.args([
            "--threads",
            &spec.threads.to_string(),
            "--quiet",
            "--force",
            "--out",
        ])
        .arg(&dir)
        .stdin(Stdio::null())
        .stdout(file)
        .stderr(err);
        cmd.status().map_err(io(&spec.exe))
    })?;
    let failed = |message: String| StudyError::Try {
        velocity_km_s,
        diameter_mm,
        message,
        log: log.clone(),
    };
    if !status.success() {
        return Err(failed(format!("the run failed ({status})")));
    }
    let perforated = finished_verdict(&dir)
        .ok_or_else(|| failed("its metrics.json holds no verdict".to_owned()))?;
    Ok(done(perforated, false))
}

/// One velocity's bisection.
fn study_velocity(
    spec: &StudySpec,
    projectile: &Projectile,
    gate: &Gate,
    velocity_km_s: f64,
) -> Result<Limit, StudyError> {
    let ble_mm = projectile.ble_mm(velocity_km_s)?;
    let mut tries = Vec::new();
    let floor = projectile.min_mm;
    let mut low = round_mm(LOW_START * ble_mm).max(floor);
    let mut high = round_mm(HIGH_START * ble_mm).max(round_mm(low * HIGH_START / LOW_START));
    let (first_low, first_high) = std::thread::scope(|s| {
        let a = s.spawn(|| run_try(spec, projectile, gate, velocity_km_s, low));
        let b = run_try(spec, projectile, gate, velocity_km_s, high);
        (a.join().unwrap_or_else(|e| std::panic::resume_unwind(e)), b)
    });
    let (mut low_try, mut high_try) = (first_low?, first_high?);
    tries.extend([low_try.clone(), high_try.clone()]);
    let factor = HIGH_START / LOW_START;
    for _ in 0..MAX_WIDENINGS {
        if !low_try.perforated || low <= floor {
            break;
        }
        (high, high_try) = (low, low_try);
        low = round_mm(low / factor).max(floor);
        low_try = run_try(spec, projectile, gate, velocity_km_s, low)?;
        tries.push(low_try.clone());
    }
    for _ in 0..MAX_WIDENINGS {
        if high_try.perforated {
            break;
        }
        (low, low_try) = (high, high_try);
        high = round_mm(high * factor);
        high_try = run_try(spec, projectile, gate, velocity_km_s, high)?;
        tries.push(high_try.clone());
    }
    let bracketed = !low_try.perforated && high_try.perforated;
    while bracketed && high - low > spec.tolerance * 0.5 * (high + low) {
        let mid = round_mm(0.5 * (low + high));
        if mid <= low || mid >= high {
            break;
        }
        let t = run_try(spec, projectile, gate, velocity_km_s, mid)?;
        if t.perforated {
            high = mid;
        } else {
            low = mid;
        }
        tries.push(t);
    }
    Ok(Limit {
        velocity_km_s,
        ble_mm,
        no_perforation_mm: bracketed.then_some(low),
        perforation_mm: bracketed.then_some(high),
        converged: bracketed && high - low <= spec.tolerance * 0.5 * (high + low),
        tries,
    })
}

/// Runs the study: every velocity side by side, within `jobs` tries at a time.
pub fn run_study(spec: &StudySpec, projectile: &Projectile) -> Result<Vec<Limit>, StudyError> {
    std::fs::create_dir_all(&spec.out).map_err(io(&spec.out))?;
    let gate = Gate::new(spec.jobs);
    std::thread::scope(|s| {
        let handles: Vec<_> = spec
            .velocities_km_s
            .iter()
            .map(|&v| {
                let gate = &gate;
                s.spawn(move || study_velocity(spec, projectile, gate, v))
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect()
    })
}

/// Loads a case for the study (the stability checks as `coupler run` makes them).
pub fn load(spec: &StudySpec) -> Result<LoadedCase, StudyError> {
    hvi_case::load_with(
        &spec.case,
        spec.resolution.as_deref(),
        &spec.set,
        &LoadOptions {
            allow_unsafe: false,
        },
    )
    .map_err(|e| StudyError::Case(e.to_string()))
}

#[path = "ballistic_report.rs"]
pub mod report;

#[cfg(test)]
mod tests {
    use super::*;

    fn projectile() -> Projectile {
        let ble = BleInputs {
            shield: hvi_ble::WhippleShield {
                bumper_thickness_m: 0.8e-3,
                bumper_density_kg_m3: 2780.0,
                rear_wall_thickness_m: 0.8e-3,
                rear_wall_density_kg_m3: 2780.0,
                rear_wall_yield_stress_pa: 369.0e6,
                spacing_m: 60.0e-3,
            },
            projectile: hvi_ble::Projectile {
                density_kg_m3: 2780.0,
                velocity_m_s: 7100.0,
                impact_angle_rad: 0.0,
            },
            diameter_m: 5e-3,
        };
        Projectile {
            name: "projectile".into(),
            center: [0.0, 0.0, -2.5e-3],
            radius: 2.5e-3,
            direction: [0.0, 0.0, 1.0],
            ble,
            min_mm: 1.6,
        }
    }

    /// A 2 mm sphere at 3 km/s: radius 1 mm, its front point still at z = 0 (touching
    /// the bumper), the speed along the case's direction.
    #[test]
    fn a_try_scales_the_sphere_about_its_front_point() {
        let set = projectile().overrides(3.0, 2.0);
        assert_eq!(
            set,
            [
                "parts.projectile.shape.sphere.radius=0.001",
                "parts.projectile.shape.sphere.center=[0.0, 0.0, -0.001]",
                "parts.projectile.velocity=[0.0, 0.0, 3000.0]",
            ]
        );
    }

    #[test]
    fn the_ble_of_a_try_is_at_its_own_speed() {
        let p = projectile();
        let (slow, fast) = (p.ble_mm(3.0).unwrap(), p.ble_mm(7.0).unwrap());
        assert!(slow > 0.0 && fast > 0.0 && slow != fast);
        assert_eq!(
            try_dir(Path::new("out"), 7.0, round_mm(1.23456789)),
            Path::new("out/v7_d1.2346")
        );
    }
}
