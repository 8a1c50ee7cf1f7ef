//! `metrics.json` (docs/reference.md, "metrics.json (schema)"), `report.md`, and the
//! plain-text metrics table that a run prints ([`metrics_table`]).
//!
//! The schema's keys come first, in its order: `case`, `resolution`, `t_end_s`,
//! `steps`, `wall_s`, `particles`, `elements`, `threads`, `transport`, `energy`,
//! `metrics`, `reference`, `error_pct`. Extra keys follow and are left out when empty:
//! `measure_time_s`, `contact_time_s`, `symmetry_fraction`, `unavailable` (metric
//! names the case expected but could not compute), `diagnostics` (numbers an engineer
//! needs to judge a metric: records used, fit residuals, debris particle counts…),
//! `sensitivity` and `mass_velocity_histogram`. Maps are `BTreeMap`s (sorted keys).
//!
//! JSON has no NaN or infinity: [`MetricsReport::set_metrics`] keeps only finite
//! metric values and lists the others in `unavailable`.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::metrics::fragments::{FragmentSummary, fragments_md};
use crate::metrics::verdict::{Verdict, verdict_md};
use crate::metrics::{
    DebrisCloudMetrics, MassVelocityHistogram, SensitivityTable, ShockMetrics, WaveMetrics,
};

/// A report file that could not be written or read; always names the path.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The file could not be written, renamed or read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// What failed.
        #[source]
        source: io::Error,
    },
    /// The report could not be written or read as JSON.
    #[error("{}: cannot serialise JSON: {source}", path.display())]
    Json {
        /// The file concerned.
        path: PathBuf,
        /// What failed.
        #[source]
        source: serde_json::Error,
    },
}

impl ReportError {
    fn io(path: &Path, source: io::Error) -> Self {
        Self::Io {
            path: path.to_owned(),
            source,
        }
    }

    /// The file concerned.
    pub fn path(&self) -> &Path {
        match self {
            Self::Io { path, .. } | Self::Json { path, .. } => path,
        }
    }
}

/// Writes `bytes` to `path` through a temporary sibling (`.NAME.tmp`) and a rename, so
/// a reader never sees a half-written report.
fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp"));
    std::fs::write(&tmp, bytes).map_err(|e| ReportError::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| ReportError::io(path, e))
}

/// Energy balance over the run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EnergyBalance {
    /// Total energy at the start (J).
    pub initial_j: f64,
    /// Total energy at the end, kinetic + internal + removed (+ the FE side's) (J).
    pub final_total_j: f64,
    /// (final − initial) / |initial|, signed; 0 when both are 0.
    pub relative_error: f64,
}

impl EnergyBalance {
    /// The balance from the total energies at the start and the end (J), with the relative
    /// error (final − initial)/|initial|; ±∞ (serialised as null) for a change from 0.
    pub fn new(initial_j: f64, final_total_j: f64) -> Self {
        let diff = final_total_j - initial_j;
        let relative_error = if initial_j != 0.0 {
            diff / initial_j.abs()
        } else if diff == 0.0 {
            0.0
        } else {
            // No finite relative error; serialised as null.
            f64::INFINITY.copysign(diff)
        };
        Self {
            initial_j,
            final_total_j,
            relative_error,
        }
    }
}

/// Signed percent error `(value − ref)/ref · 100` for each name present in both maps
/// with a finite value and a non-zero reference.
pub fn error_pct(
    metrics: &BTreeMap<String, f64>,
    reference: &BTreeMap<String, f64>,
) -> BTreeMap<String, f64> {
    metrics
        .iter()
        .filter_map(|(k, &v)| {
            let r = *reference.get(k)?;
            (r != 0.0 && r.is_finite() && v.is_finite()).then(|| (k.clone(), (v - r) / r * 100.0))
        })
        .collect()
}

/// Contents of `metrics.json`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MetricsReport {
    /// Case name (`sibeaud-2003`).
    pub case: String,
    /// Resolution preset (`medium`), empty when none.
    pub resolution: String,
    /// Simulated end time (s).
    pub t_end_s: f64,
    /// Time steps taken.
    pub steps: u64,
    /// Wall-clock seconds of the run.
    pub wall_s: f64,
    /// SPH particles (0 for FE-only runs).
    pub particles: usize,
    /// FE elements (0 for SPH-only runs).
    pub elements: usize,
    /// Worker threads of the run.
    pub threads: usize,
    /// `threads`, `shm`, or `none` for single-solver runs.
    pub transport: String,
    /// Energy balance over the run.
    pub energy: EnergyBalance,
    /// Measured metric values, in the unit their name ends with (`_mm`, `_km_s`, `_gpa`…).
    pub metrics: BTreeMap<String, f64>,
    /// Reference (paper or exact) values of the same metrics, where there is one.
    pub reference: BTreeMap<String, f64>,
    /// Signed percent errors; derived by [`set_metrics`](Self::set_metrics).
    pub error_pct: BTreeMap<String, f64>,
    /// Measurement time after first contact (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub measure_time_s: Option<f64>,
    /// Time of first contact (s, simulation time).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_time_s: Option<f64>,
    /// The model's share of the full plane (0.25 quarter, 1 full).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub symmetry_fraction: Option<f64>,
    /// Metrics that could not be computed (absent debris, too few records…).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub unavailable: Vec<String>,
    /// Supporting numbers by name (finite only).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub diagnostics: BTreeMap<String, f64>,
    /// Each setting's effect on the debris and hole metrics when halved and doubled.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sensitivity: Option<SensitivityTable>,
    /// Debris mass over axial velocity (debris-cloud cases).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_velocity_histogram: Option<MassVelocityHistogram>,
    /// A Whipple run's verdict: the rear wall perforated or not, beside the BLE's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub verdict: Option<Verdict>,
    /// The debris cloud's fragments; [`write`](Self::write) puts them in
    /// `fragments.csv` beside `metrics.json`, not in it.
    #[serde(skip)]
    pub fragments: Option<FragmentSummary>,
}

impl MetricsReport {
    /// A report for `case` at `resolution` with zero counts, `transport = "none"` and no
    /// metrics; fill the public fields, then call [`set_metrics`](Self::set_metrics).
    pub fn new(case: impl Into<String>, resolution: impl Into<String>) -> Self {
        Self {
            case: case.into(),
            resolution: resolution.into(),
            transport: "none".to_owned(),
            ..Self::default()
        }
    }

    /// Sets the metrics and references and derives `error_pct`. Non-finite metric
    /// values are dropped and their names added to `unavailable`, as are reference
    /// names with no metric value.
    pub fn set_metrics(
        &mut self,
        metrics: BTreeMap<String, f64>,
        reference: BTreeMap<String, f64>,
    ) {
        let (finite, bad): (BTreeMap<_, _>, BTreeMap<_, _>) =
            metrics.into_iter().partition(|(_, v)| v.is_finite());
        self.unavailable.extend(bad.into_keys());
        self.unavailable.extend(
            reference
                .keys()
                .filter(|k| !finite.contains_key(*k))
                .cloned(),
        );
        self.unavailable.sort();
        self.unavailable.dedup();
        self.reference = reference
            .into_iter()
            .filter(|(_, v)| v.is_finite())
            .collect();
        self.metrics = finite;
        self.error_pct = error_pct(&self.metrics, &self.reference);
    }

    /// Adds a supporting number (ignored when not finite).
    pub fn add_diagnostic(&mut self, name: impl Into<String>, value: f64) {
        if value.is_finite() {
            self.diagnostics.insert(name.into(), value);
        }
    }

    /// Takes the histogram, the symmetry fraction and the supporting numbers of a
    /// debris-cloud measurement (the metric values go through
    /// [`set_metrics`](Self::set_metrics)).
    pub fn add_debris_details(&mut self, m: &DebrisCloudMetrics) {
        self.mass_velocity_histogram = Some(m.histogram.clone());
        self.symmetry_fraction = Some(m.symmetry_fraction);
        self.add_diagnostic("debris_particles", m.debris_particles as f64);
        self.add_diagnostic("debris_front_samples", m.front_samples as f64);
        if let Some(z) = m.z_front_m {
            self.add_diagnostic("debris_z_front_m", z);
        }
        self.add_diagnostic("crater_slab_particles", m.crater.slab_particles as f64);
        if let Some(a) = m.crater.open_area_mm2 {
            self.add_diagnostic("crater_open_area_mm2", a);
        }
    }

    /// Takes the fit statistics of a shock measurement.
    pub fn add_shock_details(&mut self, m: &ShockMetrics) {
        self.add_diagnostic("shock_records_used", m.records_used as f64);
        self.add_diagnostic("shock_records_total", m.records_total as f64);
        self.add_diagnostic("shock_fit_rms_m", m.fit_rms_m);
    }

    /// Takes the fit statistics and amplitudes of a wave measurement.
    pub fn add_wave_details(&mut self, m: &WaveMetrics) {
        self.add_diagnostic("wave_records_used", m.records_used as f64);
        self.add_diagnostic("wave_records_total", m.records_total as f64);
        self.add_diagnostic("wave_fit_rms_m", m.fit_rms_m);
        self.add_diagnostic("wave_first_amplitude_m_s", m.first_amplitude_m_s);
        self.add_diagnostic("wave_last_amplitude_m_s", m.last_amplitude_m_s);
    }

    /// The report as pretty JSON.
    pub fn to_json(&self) -> Result<String, serde_json::Error> {
        serde_json::to_string_pretty(self)
    }

    /// Writes `metrics.json` (through a temporary file and a rename).
    pub fn write(&self, path: &Path) -> Result<(), ReportError> {
        let mut json = self.to_json().map_err(|source| ReportError::Json {
            path: path.to_owned(),
            source,
        })?;
        json.push('\n');
        write_atomic(path, json.as_bytes())?;
        if let Some(f) = &self.fragments {
            write_atomic(&path.with_file_name("fragments.csv"), f.to_csv().as_bytes())?;
        }
        Ok(())
    }

    /// Reads a `metrics.json` back.
    pub fn read(path: &Path) -> Result<Self, ReportError> {
        let text = std::fs::read_to_string(path).map_err(|e| ReportError::io(path, e))?;
        serde_json::from_str(&text).map_err(|source| ReportError::Json {
            path: path.to_owned(),
            source,
        })
    }
}

/// A number with 4 significant digits, plain or scientific as fits.
pub(crate) fn num(x: f64) -> String {
    if !x.is_finite() {
        return "—".to_owned();
    }
    if x == 0.0 {
        return "0".to_owned();
    }
    let mag = x.abs().log10().floor();
    if (-3.0..6.0).contains(&mag) {
        let decimals = (3.0 - mag).max(0.0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.3e}")
    }
}

fn opt(x: Option<f64>) -> String {
    x.map(num).unwrap_or_else(|| "—".to_owned())
}

fn signed_pct(x: f64) -> String {
    format!("{x:+.2} %")
}

/// `report.md`: metrics against the reference, energy balance, run facts, the
/// sensitivity table and links to `plots` (title, path relative to the report).
pub fn render_report_md(report: &MetricsReport, plots: &[(String, String)]) -> String {
    let mut s = String::new();
    let res = if report.resolution.is_empty() {
        ""
    } else {
        " — "
    };
    let _ = writeln!(s, "# {}{res}{}\n", report.case, report.resolution);

    if let Some(v) = &report.verdict {
        s.push_str(&verdict_md(v));
    }
    let _ = writeln!(s, "## Metrics\n");
    let mut names: Vec<&String> = report
        .metrics
        .keys()
        .chain(report.reference.keys())
        .collect();
    names.sort();
    names.dedup();
    if names.is_empty() {
        let _ = writeln!(s, "No metrics.\n");
    } else {
        let _ = writeln!(s, "| metric | value | reference | error |");
        let _ = writeln!(s, "|---|---:|---:|---:|");
        for name in names {
            let value = report.metrics.get(name).copied();
            let reference = report.reference.get(name).copied();
            let err = report
                .error_pct
                .get(name)
                .map(|e| signed_pct(*e))
                .unwrap_or_else(|| "—".into());
            let value = match value {
                Some(v) => num(v),
                None => "not computed".to_owned(),
            };
            let _ = writeln!(s, "| `{name}` | {value} | {} | {err} |", opt(reference));
        }
        let _ = writeln!(s);
    }
    if !report.unavailable.is_empty() {
        let list: Vec<String> = report
            .unavailable
            .iter()
            .map(|n| format!("`{n}`"))
            .collect();
        let _ = writeln!(s, "Not computed: {}.\n", list.join(", "));
    }

    let e = &report.energy;
    let _ = writeln!(s, "## Energy balance\n");
    let _ = writeln!(s, "| initial (J) | final total (J) | relative error |");
    let _ = writeln!(s, "|---:|---:|---:|");
    let rel = if e.relative_error.is_finite() {
        signed_pct(e.relative_error * 100.0)
    } else {
        "—".into()
    };
    let _ = writeln!(
        s,
        "| {} | {} | {rel} |\n",
        num(e.initial_j),
        num(e.final_total_j)
    );

    let _ = writeln!(s, "## Run\n");
    let _ = writeln!(s, "| | |");
    let _ = writeln!(s, "|---|---|");
    let mut fact = |k: &str, v: String| {
        let _ = writeln!(s, "| {k} | {v} |");
    };
    fact("end time", format!("{} µs", num(report.t_end_s * 1e6)));
    if let Some(t) = report.measure_time_s {
        fact("measured at", format!("{} µs after contact", num(t * 1e6)));
    }
    if let Some(t) = report.contact_time_s {
        fact("first contact", format!("{} µs", num(t * 1e6)));
    }
    fact("steps", report.steps.to_string());
    fact("wall time", format!("{} s", num(report.wall_s)));
    fact("particles", report.particles.to_string());
    fact("elements", report.elements.to_string());
    fact("threads", report.threads.to_string());
    fact("transport", report.transport.clone());
    if let Some(f) = report.symmetry_fraction {
        fact("symmetry fraction", num(f));
    }
    let _ = writeln!(s);

    if !report.diagnostics.is_empty() {
        let _ = writeln!(s, "## Diagnostics\n");
        let _ = writeln!(s, "| quantity | value |");
        let _ = writeln!(s, "|---|---:|");
        for (k, v) in &report.diagnostics {
            let _ = writeln!(s, "| `{k}` | {} |", num(*v));
        }
        let _ = writeln!(s);
    }

    if let Some(table) = report
        .sensitivity
        .as_ref()
        .filter(|t| !t.parameters.is_empty())
    {
        let _ = writeln!(s, "{}", sensitivity_md(table));
    }

    if let Some(h) = &report.mass_velocity_histogram
        && h.total_kg > 0.0
    {
        let _ = writeln!(s, "## Debris mass over axial velocity\n");
        let _ = writeln!(
            s,
            "Debris mass {} g (full model); below 0: {} g; above {} km/s: {} g.\n",
            num(h.total_kg * 1e3),
            num(h.below_kg * 1e3),
            num(h.bin_edges_m_s.last().copied().unwrap_or(0.0) * 1e-3),
            num(h.above_kg * 1e3)
        );
    }

    if let Some(f) = &report.fragments {
        s.push_str(&fragments_md(f));
    }

    if !plots.is_empty() {
        let _ = writeln!(s, "## Plots\n");
        for (title, path) in plots {
            let _ = writeln!(s, "![{title}]({path})\n");
        }
    }
    s
}

/// The `## Sensitivity to the metric settings` section of a report: each setting halved
/// and doubled, every metric it moves, and the largest change in % of the baseline.
pub fn sensitivity_md(table: &SensitivityTable) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "## Sensitivity to the metric settings\n");
    let _ = writeln!(
        s,
        "Each setting halved and doubled, the others as run; largest change in % of the baseline.\n"
    );
    let _ = writeln!(
        s,
        "| setting (as run) | metric | ×0.5 | baseline | ×2 | max change |"
    );
    let _ = writeln!(s, "|---|---|---:|---:|---:|---:|");
    for (param, p) in &table.parameters {
        for (metric, v) in &p.metrics {
            let change = v
                .max_change_pct()
                .map(|c| format!("{c:.2} %"))
                .unwrap_or_else(|| "—".into());
            let _ = writeln!(
                s,
                "| `{param}` ({}) | `{metric}` | {} | {} | {} | {change} |",
                num(p.baseline_setting),
                opt(v.halved),
                opt(v.baseline),
                opt(v.doubled)
            );
        }
    }
    s
}

/// Writes [`render_report_md`]'s text to `path` (through a temporary file).
pub fn write_report_md(
    path: &Path,
    report: &MetricsReport,
    plots: &[(String, String)],
) -> Result<(), ReportError> {
    write_atomic(path, render_report_md(report, plots).as_bytes())
}

/// The metrics against the reference, as a plain-text table (what `coupler run` and
/// `sph-solver run` print for an SPH case).
pub fn metrics_table(report: &MetricsReport) -> String {
    let mut s = format!(
        "{} ({}): {} particles, {} steps, {:.1} s wall, energy error {:+.3} %\n",
        report.case,
        if report.resolution.is_empty() {
            "as written"
        } else {
            &report.resolution
        },
        report.particles,
        report.steps,
        report.wall_s,
        100.0 * report.energy.relative_error
    );
    s.push_str(&format!(
        "{:<40} {:>12} {:>12} {:>9}\n",
        "metric", "value", "reference", "error %"
    ));
    for (name, value) in &report.metrics {
        let reference = report
            .reference
            .get(name)
            .map(|r| format!("{r:.4}"))
            .unwrap_or_default();
        let error = report
            .error_pct
            .get(name)
            .map(|e| format!("{e:+.2}"))
            .unwrap_or_default();
        s.push_str(&format!(
            "{name:<40} {value:>12.4} {reference:>12} {error:>9}\n"
        ));
    }
    for name in &report.unavailable {
        s.push_str(&format!("{name:<40} {:>12}\n", "unavailable"));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::{ParameterSensitivity, SensitivityValues};
    use approx::assert_relative_eq;

    /// A fresh, empty, unique folder under the system temporary folder.
    fn test_dir(name: &str) -> PathBuf {
        use std::sync::atomic::{AtomicUsize, Ordering};
        static N: AtomicUsize = AtomicUsize::new(0);
        let d = std::env::temp_dir().join(format!(
            "analysis-report-test-{}-{}-{name}",
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        ));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn map(pairs: &[(&str, f64)]) -> BTreeMap<String, f64> {
        pairs.iter().map(|(k, v)| (k.to_string(), *v)).collect()
    }

    fn sample() -> MetricsReport {
        let mut r = MetricsReport::new("sibeaud-2003", "medium");
        r.t_end_s = 2e-5;
        r.steps = 1234;
        r.wall_s = 56.7;
        r.particles = 123_456;
        r.threads = 2;
        r.energy = EnergyBalance::new(1000.0, 990.0);
        r.measure_time_s = Some(16e-6);
        r.set_metrics(
            map(&[
                ("debris_cloud_length_mm", 80.0),
                ("crater_diameter_mm", 19.0),
                ("shock_speed_km_s", f64::NAN),
                ("extra_mm", 1.0),
            ]),
            map(&[
                ("debris_cloud_length_mm", 81.1),
                ("crater_diameter_mm", 18.9),
                ("debris_cloud_front_velocity_km_s", 4.8),
            ]),
        );
        let mut p = ParameterSensitivity {
            baseline_setting: 1e-3,
            ..Default::default()
        };
        p.metrics.insert(
            "debris_cloud_length_mm".into(),
            SensitivityValues {
                halved: Some(80.5),
                baseline: Some(80.0),
                doubled: Some(79.0),
            },
        );
        let mut t = SensitivityTable::default();
        t.parameters.insert("tail_fraction".into(), p);
        r.sensitivity = Some(t);
        r
    }

    #[test]
    fn json_has_schema_keys_in_order_and_signed_errors() {
        let r = sample();
        let json = r.to_json().unwrap();
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        let keys = [
            "case",
            "resolution",
            "t_end_s",
            "steps",
            "wall_s",
            "particles",
            "elements",
            "threads",
            "transport",
            "energy",
            "metrics",
            "reference",
            "error_pct",
        ];
        let mut last = 0;
        for k in keys {
            assert!(v.get(k).is_some(), "missing {k}");
            let at = json.find(&format!("\"{k}\":")).unwrap();
            assert!(at >= last, "{k} out of order");
            last = at;
        }
        for k in ["initial_j", "final_total_j", "relative_error"] {
            assert!(v["energy"].get(k).is_some(), "missing energy.{k}");
        }
        assert_eq!(v["elements"], 0);
        assert_eq!(v["transport"], "none");
        assert_relative_eq!(v["energy"]["relative_error"].as_f64().unwrap(), -0.01);
        let e = v["error_pct"].as_object().unwrap();
        assert_eq!(e.len(), 2, "only names in both: {e:?}");
        assert_relative_eq!(
            e["debris_cloud_length_mm"].as_f64().unwrap(),
            (80.0 - 81.1) / 81.1 * 100.0
        );
        assert!(e["crater_diameter_mm"].as_f64().unwrap() > 0.0);
        assert!(v["metrics"].get("shock_speed_km_s").is_none());
        let unavailable: Vec<&str> = v["unavailable"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_str().unwrap())
            .collect();
        assert_eq!(
            unavailable,
            ["debris_cloud_front_velocity_km_s", "shock_speed_km_s"]
        );
        assert_eq!(v["measure_time_s"], 16e-6);
        assert!(v.get("contact_time_s").is_none());
        assert_eq!(
            v["sensitivity"]["tail_fraction"]["metrics"]["debris_cloud_length_mm"]["doubled"],
            79.0
        );
        assert!(!json.contains("NaN") && !json.contains("null"));
    }

    #[test]
    fn write_and_read_back() {
        let dir = test_dir("metrics-json");
        let path = dir.join("metrics.json");
        let r = sample();
        r.write(&path).unwrap();
        assert_eq!(MetricsReport::read(&path).unwrap(), r);
        let e = r.write(&dir.join("missing/metrics.json")).unwrap_err();
        assert!(e.to_string().contains("missing"), "{e}");
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn details_land_in_diagnostics() {
        let mut r = MetricsReport::new("flyer-plate", "");
        r.add_shock_details(&ShockMetrics {
            shock_pressure_gpa: 18.0,
            shock_speed_km_s: 6.7,
            particle_velocity_km_s: Some(1.0),
            records_used: 12,
            records_total: 40,
            fit_rms_m: 1e-6,
        });
        r.add_diagnostic("bad", f64::NAN);
        assert_eq!(r.diagnostics["shock_records_used"], 12.0);
        assert!(!r.diagnostics.contains_key("bad"));
        let v: serde_json::Value = serde_json::from_str(&r.to_json().unwrap()).unwrap();
        assert_eq!(v["diagnostics"]["shock_records_total"], 40.0);
        assert!(render_report_md(&r, &[]).starts_with("# flyer-plate\n"));
    }

    #[test]
    fn energy_balance_edge_cases() {
        assert_eq!(EnergyBalance::new(0.0, 0.0).relative_error, 0.0);
        assert!(EnergyBalance::new(0.0, 1.0).relative_error.is_infinite());
        assert_relative_eq!(EnergyBalance::new(-2.0, -1.0).relative_error, 0.5);
    }

    #[test]
    fn report_md_has_tables() {
        let dir = test_dir("report-md");
        let path = dir.join("report.md");
        let r = sample();
        write_report_md(
            &path,
            &r,
            &[("Debris cloud".into(), "plots/cloud.png".into())],
        )
        .unwrap();
        let md = std::fs::read_to_string(&path).unwrap();
        assert!(md.starts_with("# sibeaud-2003 — medium"));
        assert!(
            md.contains("| `debris_cloud_length_mm` | 80.00 | 81.10 | -1.36 % |"),
            "{md}"
        );
        assert!(
            md.contains("| `debris_cloud_front_velocity_km_s` | not computed | 4.800 | — |"),
            "{md}"
        );
        assert!(md.contains("| `extra_mm` | 1.000 | — | — |"), "{md}");
        assert!(md.contains("## Energy balance") && md.contains("-1.00 %"));
        assert!(md.contains("| `tail_fraction` (0.001000) | `debris_cloud_length_mm` | 80.50 | 80.00 | 79.00 | 1.25 % |"), "{md}");
        assert!(md.contains("![Debris cloud](plots/cloud.png)"));
        assert_eq!(num(123_456_789.0), "1.235e8");
        assert_eq!(num(0.5), "0.5000");
        let _ = std::fs::remove_dir_all(dir);
    }

    /// A Whipple report leads with its verdict, lists the fragments, and writes them to
    /// `fragments.csv` beside `metrics.json` (not into it).
    #[test]
    fn the_verdict_leads_and_the_fragments_go_to_their_own_file() {
        use crate::metrics::fragments::{Fragment, FragmentSummary};
        let mut r = sample();
        r.verdict = Some(Verdict {
            rear_wall_perforated: Some(true),
            ..Verdict::default()
        });
        let lone = Fragment {
            mass_kg: 1e-6,
            copies: 4,
            particles: 1,
            failed: true,
            ..Fragment::default()
        };
        r.fragments = Some(FragmentSummary {
            time_s: 6e-6,
            part_names: vec!["projectile".into()],
            fragments: vec![lone],
        });
        let md = render_report_md(&r, &[]);
        let (verdict, metrics) = (
            md.find("## Verdict").unwrap(),
            md.find("## Metrics").unwrap(),
        );
        assert!(verdict < metrics, "{md}");
        assert!(
            md.contains("4 fragments (full body)") && md.contains("100.0 %"),
            "{md}"
        );
        let dir = test_dir("fragments");
        let path = dir.join("metrics.json");
        r.write(&path).unwrap();
        let csv = std::fs::read_to_string(dir.join("fragments.csv")).unwrap();
        assert_eq!(csv.lines().count(), 2, "{csv}");
        let json = std::fs::read_to_string(&path).unwrap();
        assert!(json.contains("\"rear_wall_perforated\": true") && !json.contains("part_share"));
    }
}
