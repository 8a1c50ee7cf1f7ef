//! The plots of a finished run and of a bench, linked from their Markdown reports.
//!
//! `coupler run` calls [`add_plots`] after every run that completed: it draws
//! `plots/*.png` from the run folder ([`hvi_plot::plots_for_run`]: energy history,
//! gauge histories, side views of the debris by part and by axial velocity,
//! mass–velocity histogram, FE von Mises fringes) and appends a "Plots" section to
//! `report.md`. The debris plane and the impact speed come from the case's metrics
//! (the target's or the bumper's rear face, the projectile's speed) rather than being
//! guessed from the first frame.
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use hvi_case::{Axis, LoadedCase, MetricsSettings, Shape};
use hvi_plot::{LineChart, RunPlotOptions, Series};

use crate::bench::BenchRow;

/// Why the plots or the report could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] hvi_plot::PlotError),
    /// Reading, decoding or writing a report file failed (an undecodable `bench.json`
    /// comes as [`std::io::ErrorKind::InvalidData`]).
    #[error("{}: {source}", path.display())]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
}

fn plot_axis(a: Axis) -> hvi_plot::Axis {
    match a {
        Axis::X => hvi_plot::Axis::X,
        Axis::Y => hvi_plot::Axis::Y,
        Axis::Z => hvi_plot::Axis::Z,
    }
}

fn upper_face(shape: &Shape, k: usize) -> Option<f64> {
    match shape {
        Shape::Box { max, .. } => Some(max[k]),
        _ => None,
    }
}

/// Plot options from the case: part names, axis, debris plane, impact speed.
pub fn options(case: &LoadedCase) -> RunPlotOptions {
    let c = &case.case;
    // The case, not the folder: a restarted run then draws the same plots.
    let label = match &case.resolution {
        Some(r) => format!("{} ({r})", c.name),
        None => c.name.clone(),
    };
    let mut o = RunPlotOptions {
        part_names: c.parts.iter().map(|p| p.name.clone()).collect(),
        fe_part_names: c
            .fem
            .iter()
            .flat_map(|f| f.parts.iter().map(|p| p.name.clone()))
            .collect(),
        label: Some(label),
        ..RunPlotOptions::default()
    };
    let (axis, projectile, plate) = match &c.metrics {
        MetricsSettings::DebrisCloud(m) => (m.axis, &m.projectile, &m.target),
        MetricsSettings::Whipple(m) => (m.axis, &m.projectile, &m.bumper),
        _ => return o,
    };
    let k = axis.index();
    o.axis = plot_axis(axis);
    if let Some(i) = case.part_index(projectile) {
        o.impact_speed = Some(c.parts[i].velocity[k].abs());
    }
    o.z_rear = case
        .part_index(plate)
        .and_then(|i| upper_face(&c.parts[i].shape, k));
    o
}

fn append(path: &Path, text: &str) -> Result<(), ReportError> {
    let mut s = std::fs::read_to_string(path).unwrap_or_default();
    s.push_str(text);
    std::fs::write(path, s).map_err(|source| ReportError::Io {
        path: path.to_owned(),
        source,
    })
}

fn links(dir: &Path, plots: &[PathBuf]) -> String {
    let mut s = String::from("\n## Plots\n\n");
    for p in plots {
        let rel = p.strip_prefix(dir).unwrap_or(p);
        let name = p.file_stem().and_then(|n| n.to_str()).unwrap_or("plot");
        let _ = writeln!(s, "![{name}]({})\n", rel.display());
    }
    s
}

/// Draws the run's plots into `dir/plots/` and links them from `dir/report.md`.
pub fn add_plots(dir: &Path, case: &LoadedCase) -> Result<Vec<PathBuf>, ReportError> {
    let plots = hvi_plot::plots_for_run(dir, &options(case))?;
    if !plots.is_empty() {
        append(&dir.join("report.md"), &links(dir, &plots))?;
    }
    Ok(plots)
}

/// Redraws `error_vs_wall_time.png` of the bench folder `dir` from its `bench.json`.
pub fn redraw_bench(dir: &Path) -> Result<PathBuf, ReportError> {
    let path = dir.join("bench.json");
    let io = |source| ReportError::Io {
        path: path.clone(),
        source,
    };
    let text = std::fs::read_to_string(&path).map_err(io)?;
    let v: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| io(std::io::Error::new(std::io::ErrorKind::InvalidData, e)))?;
    let rows: Vec<BenchRow> = serde_json::from_value(v["rows"].clone())
        .map_err(|e| io(std::io::Error::new(std::io::ErrorKind::InvalidData, e)))?;
    let case = v["case"].as_str().unwrap_or("bench");
    let md = dir.join("bench.md");
    let table = std::fs::read_to_string(&md).unwrap_or_default();
    if table.contains("(error_vs_wall_time.png)") {
        draw_bench(dir, case, &rows)
    } else {
        bench_plot(dir, case, &rows)
    }
}

/// `error_vs_wall_time.png` of a bench: |error| of every metric with a reference
/// against the wall time of each resolution, and its link in `bench.md`.
pub fn bench_plot(dir: &Path, case: &str, rows: &[BenchRow]) -> Result<PathBuf, ReportError> {
    let path = draw_bench(dir, case, rows)?;
    append(
        &dir.join("bench.md"),
        "\n![error against wall time](error_vs_wall_time.png)\n",
    )?;
    Ok(path)
}

fn draw_bench(dir: &Path, case: &str, rows: &[BenchRow]) -> Result<PathBuf, ReportError> {
    let mut names: Vec<&String> = rows.iter().flat_map(|r| r.error_pct.keys()).collect();
    names.sort();
    names.dedup();
    let series = names
        .iter()
        .map(|name| Series {
            name: (*name).clone(),
            points: rows
                .iter()
                .filter_map(|r| Some((r.wall_s, r.error_pct.get(*name)?.abs())))
                .collect(),
        })
        .collect();
    let path = dir.join("error_vs_wall_time.png");
    hvi_plot::line_chart(
        &path,
        &LineChart {
            title: format!("{case}: error against wall time"),
            x_label: "wall time (s)".into(),
            y_label: "|error| against the reference (%)".into(),
            series,
            log_x: true,
            markers: true,
            ..LineChart::default()
        },
    )?;
    Ok(path)
}
