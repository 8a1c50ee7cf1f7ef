//! `coupler bench`: run time against error. Runs one case at several resolution
//! presets, each as its own `coupler run` process into `OUT/<resolution>/`, and writes
//! `OUT/bench.md` and `OUT/bench.json`: per resolution the particles, elements, steps,
//! wall time and every metric with its signed error against the case's reference, and
//! the machine it ran on (wall times only compare on the same machine and load).
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use serde::{Deserialize, Serialize};
use serde_json::Value;

/// One resolution's run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BenchRow {
    /// Resolution preset of the run (a `[resolutions]` name).
    pub resolution: String,
    /// SPH particles of the run (`metrics.json` `particles`).
    pub particles: u64,
    /// FE elements of the run (`metrics.json` `elements`).
    pub elements: u64,
    /// Steps taken.
    pub steps: u64,
    /// Wall time of the run (s); NaN when `metrics.json` has none.
    pub wall_s: f64,
    /// Worker threads of each solver.
    pub threads: u64,
    /// Largest relative energy error of the run.
    pub energy_error: f64,
    /// Every numeric metric by name, in the units its name gives (`_mm`, `_km_s`, …).
    pub metrics: BTreeMap<String, f64>,
    /// Signed error against the reference (%), for metrics that have one.
    pub error_pct: BTreeMap<String, f64>,
}

/// What a bench is asked to run.
#[derive(Clone, Debug)]
pub struct BenchSpec {
    /// The `coupler` executable that runs each resolution.
    pub exe: PathBuf,
    /// The case file.
    pub case: PathBuf,
    /// Resolution presets to run, in order.
    pub resolutions: Vec<String>,
    /// Output folder: one subfolder per resolution, `bench.md` and `bench.json`.
    pub out: PathBuf,
    /// Worker threads of each run.
    pub threads: usize,
    /// `--set KEY=VALUE` overrides passed to every run.
    pub set: Vec<String>,
}

/// Why a resolution did not give a row.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// Creating, reading or writing a file or folder, or starting the run's process,
    /// failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder concerned (the executable, for a process that did not start).
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// The `coupler run` of a resolution did not succeed.
    #[error("resolution `{resolution}`: the run failed ({status}); see {}", log.display())]
    Run {
        /// The resolution preset.
        resolution: String,
        /// How the process ended (its exit status).
        status: String,
        /// The run's log (`OUT/<resolution>.log.txt`, beside the run's folder, which the run owns).
        log: PathBuf,
    },
    /// A run's `metrics.json` is not JSON.
    #[error("{}: {message}", path.display())]
    Metrics {
        /// The `metrics.json` file.
        path: PathBuf,
        /// The JSON parser's error.
        message: String,
    },
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> BenchError + '_ {
    move |source| BenchError::Io {
        path: path.to_owned(),
        source,
    }
}

fn numbers(v: &Value) -> BTreeMap<String, f64> {
    v.as_object()
        .map(|m| {
            m.iter()
                .filter_map(|(k, x)| Some((k.clone(), x.as_f64()?)))
                .collect()
        })
        .unwrap_or_default()
}

/// The row of a finished run's `metrics.json`.
pub fn row(resolution: &str, metrics_json: &Path) -> Result<BenchRow, BenchError> {
    let text = std::fs::read_to_string(metrics_json).map_err(io(metrics_json))?;
    let v: Value = serde_json::from_str(&text).map_err(|e| BenchError::Metrics {
        path: metrics_json.to_owned(),
        message: format!("not JSON: {e}"),
    })?;
    let count = |k: &str| v[k].as_u64().unwrap_or(0);
    Ok(BenchRow {
        resolution: resolution.to_owned(),
        particles: count("particles"),
        elements: count("elements"),
        steps: count("steps"),
        wall_s: v["wall_s"].as_f64().unwrap_or(f64::NAN),
        threads: count("threads"),
        energy_error: v["energy"]["relative_error"].as_f64().unwrap_or(f64::NAN),
        metrics: numbers(&v["metrics"]),
        error_pct: numbers(&v["error_pct"]),
    })
}

/// Runs one resolution and reads its row.
pub fn run_resolution(spec: &BenchSpec, resolution: &str) -> Result<BenchRow, BenchError> {
    let dir = spec.out.join(resolution);
    std::fs::create_dir_all(&spec.out).map_err(io(&spec.out))?;
    let log = spec.out.join(format!("{resolution}.log.txt"));
    let file = std::fs::File::create(&log).map_err(io(&log))?;
    let err = file.try_clone().map_err(io(&log))?;
    let mut command = Command::new(&spec.exe);
    command
        .arg("run")
        .arg(&spec.case)
        .args(["--resolution", resolution, "--quiet", "--force"])
        .arg("--out")
        .arg(&dir)
        .arg("--threads")
        .arg(spec.threads.to_string())
        .stdin(Stdio::null())
        .stdout(file)
        .stderr(err);
    for s in &spec.set {
        command.arg("--set").arg(s);
    }
    let status = command.status().map_err(io(&spec.exe))?;
    if !status.success() {
        return Err(BenchError::Run {
            resolution: resolution.to_owned(),
            status: status.to_string(),
            log,
        });
    }
    row(resolution, &dir.join("metrics.json"))
}

/// This machine in one line: CPU model and the cores the process may use.
pub fn machine() -> String {
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_owned())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    let memory = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| {
            let kb: f64 = t
                .lines()
                .find(|l| l.starts_with("MemTotal"))?
                .split_whitespace()
                .nth(1)?
                .parse()
                .ok()?;
            Some(format!(", {:.0} GiB", kb / 1024.0 / 1024.0))
        })
        .unwrap_or_default();
    format!("{model}, {cores} cores{memory}")
}

/// The rows as Markdown: counts and wall time, then one column per metric with its
/// signed error where it has a reference.
pub fn table(case: &str, machine: &str, rows: &[BenchRow]) -> String {
    let mut names: Vec<&String> = rows.iter().flat_map(|r| r.metrics.keys()).collect();
    names.sort();
    names.dedup();
    let mut s = format!(
        "# Run time against error: {case}\n\nMachine: {machine}.\n\n\
         | resolution | particles | elements | steps | threads | wall s | energy error % |\n\
         |---|---|---|---|---|---|---|\n"
    );
    for r in rows {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {:.1} | {:.3} |\n",
            r.resolution,
            r.particles,
            r.elements,
            r.steps,
            r.threads,
            r.wall_s,
            100.0 * r.energy_error
        ));
    }
    s.push_str("\n| metric |");
    for r in rows {
        s.push_str(&format!(" {} |", r.resolution));
    }
    s.push_str("\n|---|");
    s.push_str(&"---|".repeat(rows.len()));
    s.push('\n');
    for name in names {
        s.push_str(&format!("| {name} |"));
        for r in rows {
            match (r.metrics.get(name), r.error_pct.get(name)) {
                (Some(v), Some(e)) => s.push_str(&format!(" {v:.4} ({e:+.2} %) |")),
                (Some(v), None) => s.push_str(&format!(" {v:.4} |")),
                _ => s.push_str(" – |"),
            }
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(resolution: &str, wall: f64, error: f64) -> BenchRow {
        BenchRow {
            resolution: resolution.into(),
            particles: 10,
            elements: 20,
            steps: 30,
            wall_s: wall,
            threads: 2,
            energy_error: 0.001,
            metrics: [("crater_diameter_mm".to_string(), 19.0), ("x".into(), 1.0)].into(),
            error_pct: [("crater_diameter_mm".to_string(), error)].into(),
        }
    }

    #[test]
    fn the_table_has_a_row_per_resolution_and_a_column_per_metric() {
        let t = table(
            "case",
            "cpu",
            &[sample("coarse", 1.0, 5.0), sample("medium", 4.0, -2.5)],
        );
        assert!(
            t.contains("| coarse | 10 | 20 | 30 | 2 | 1.0 | 0.100 |"),
            "{t}"
        );
        assert!(
            t.contains("| crater_diameter_mm | 19.0000 (+5.00 %) | 19.0000 (-2.50 %) |"),
            "{t}"
        );
        assert!(t.contains("| x | 1.0000 | 1.0000 |"), "{t}");
    }

    #[test]
    fn a_row_reads_metrics_json() {
        let dir = std::env::temp_dir().join(format!("bench-row-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("metrics.json");
        std::fs::write(
            &path,
            r#"{"particles": 5, "elements": 7, "steps": 9, "wall_s": 1.5, "threads": 1,
                "energy": {"relative_error": 0.004},
                "metrics": {"a": 2.0, "b": 3.0}, "error_pct": {"a": -1.0}}"#,
        )
        .unwrap();
        let r = row("fine", &path).unwrap();
        assert_eq!((r.particles, r.elements, r.steps, r.threads), (5, 7, 9, 1));
        assert_eq!(r.metrics.len(), 2);
        assert_eq!(r.error_pct["a"], -1.0);
        std::fs::write(&path, "not json").unwrap();
        assert!(matches!(
            row("fine", &path),
            Err(BenchError::Metrics { .. })
        ));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
