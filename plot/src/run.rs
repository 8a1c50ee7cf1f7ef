//! The plots of a finished run folder, from its own output files.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::chart::{Histogram, LineChart, Marker, Series, bin_samples};
use crate::csv::{Table, read_csv};
use crate::field::{Colouring, Fringe, Shapes, SideView};
use crate::vtk::{Frame, PvdEntry, read_frame, read_pvd};
use crate::{PlotError, Size};

#[path = "run_fe.rs"]
mod fe;
use fe::fe_plots;

/// A coordinate axis.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Axis {
    /// The x axis.
    X,
    /// The y axis.
    Y,
    /// The z axis (the default).
    #[default]
    Z,
}

impl Axis {
    fn index(self) -> usize {
        self as usize
    }

    fn name(index: usize) -> &'static str {
        ["x", "y", "z"][index % 3]
    }
}

/// What [`plots_for_run`] draws and how.
#[derive(Clone, Debug, PartialEq)]
pub struct RunPlotOptions {
    /// Times (s) of the frames to draw side views and fringes of, each taken as the
    /// nearest frame. Default `None`: every frame, or `max_frames` of them evenly spread
    /// from the first to the last when there are more.
    pub times: Option<Vec<f64>>,
    /// Most frames drawn when `times` is `None`. Default 6.
    pub max_frames: usize,
    /// Impact axis: the side view's horizontal axis and the direction of the axial
    /// velocity; the side view's vertical axis is the next one (z → x, x → y, y → z).
    /// The projectile is taken to fly towards +axis. Default z.
    pub axis: Axis,
    /// Debris plane (m): particles with an axial coordinate beyond it are debris. Default
    /// `None`: the rear face (largest axial coordinate) in the first frame of the first
    /// part at rest ahead of the projectile; no `mass_velocity.png` when there is none.
    pub z_rear: Option<f64>,
    /// Impact speed (m/s), for the marker at 90 % of it. Default `None`: the fastest
    /// part's mass-averaged axial speed in the first frame.
    pub impact_speed: Option<f64>,
    /// Part names by `part_id`; a missing one shows as "part N". Default none.
    pub part_names: Vec<String>,
    /// FE part names by the frames' `part` cell value; a missing one shows as
    /// "part N". Default none.
    pub fe_part_names: Vec<String>,
    /// Direction the FE fringe is seen along. Default `None`: the axis of the mesh's
    /// smallest extent (a plate normal to z is seen along z, over the x–y plane).
    pub fe_view: Option<Axis>,
    /// Image size. Default 1200 × 800 px.
    pub size: Size,
    /// What the titles call the run (e.g. `whipple-7.1 (coarse)`). Default `None`: the
    /// run folder's name.
    pub label: Option<String>,
}

impl Default for RunPlotOptions {
    fn default() -> Self {
        Self {
            times: None,
            max_frames: 6,
            axis: Axis::Z,
            z_rear: None,
            impact_speed: None,
            part_names: Vec::new(),
            fe_part_names: Vec::new(),
            fe_view: None,
            size: Size::default(),
            label: None,
        }
    }
}

/// Writes the plots the run folder `dir` allows into `dir/plots/` and returns their
/// paths, in this order:
///
/// - `energy.png`: every energy column (`*_j`) of `history.csv` against time;
/// - `gauges.png`, `gauges_sph.png`, `gauges_fem.png`: from `gauges.csv`,
///   `sph/gauges.csv`, `fem/gauges.csv`, stresses (MPa) above velocities (m/s);
/// - `side_view_part_TT.png`, `side_view_velocity_TT.png` (TT: time in µs) for the
///   chosen frames of `particles.pvd` or `sph/particles.pvd`: all particles projected
///   onto the (axis, next axis) plane, coloured by part and by axial velocity, on axes
///   shared by all frames;
/// - `fragments.png` from `fragments.csv`: the debris cloud's cumulative fragment-mass
///   distribution, log–log;
/// - `mass_velocity.png`: the debris of the last particle frame (beyond the debris
///   plane), mass per axial-velocity bin, scaled to the whole body when `metrics.json`
///   gives a symmetry fraction, with a marker at 90 % of the impact speed;
/// - `von_mises_TT.png` for the chosen frames of `fem.pvd` or `fem/fem.pvd`: element
///   von Mises stress (or the mean of the nodes' when only nodes carry it) on the
///   projected elements, nearest the viewer on top; the viewer stands where the plot's
///   axes put it in a right-handed frame (x right and y up: on the +z side; z right and
///   x up: +y; z right and y up: −x). A mesh of several bodies gives one fringe per
///   body, `von_mises_NAME_TT.png`, each on its own colour scale: bodies seen along the
///   same axis (a Whipple bumper and rear wall) would otherwise cover each other. A body
///   is the parts (the frames' `part` cell array) that share nodes, named by its parts
///   joined with `+` (a Whipple plate's hybrid ring and the FE beyond it:
///   `von_mises_wall-ring+wall-fe_TT.png`).
///
/// A file the folder lacks gives no plot; a file that is there but unreadable is an
/// error naming it.
pub fn plots_for_run(dir: &Path, options: &RunPlotOptions) -> Result<Vec<PathBuf>, PlotError> {
    let meta = std::fs::metadata(dir).map_err(|e| PlotError::io(dir, e))?;
    if !meta.is_dir() {
        return Err(PlotError::invalid(dir, "not a folder"));
    }
    let out = dir.join("plots");
    std::fs::create_dir_all(&out).map_err(|e| PlotError::io(&out, e))?;
    let run = match &options.label {
        Some(label) => format!(" — {label}"),
        None => dir
            .canonicalize()
            .ok()
            .and_then(|d| d.file_name().map(|n| format!(" — {}", n.to_string_lossy())))
            .unwrap_or_default(),
    };
    let mut written = Vec::new();
    let history = dir.join("history.csv");
    if history.is_file() {
        let path = out.join("energy.png");
        energy(&read_csv(&history)?, &path, &run, options.size)?;
        written.push(path);
    }
    for (csv, png) in [
        ("gauges.csv", "gauges.png"),
        ("sph/gauges.csv", "gauges_sph.png"),
        ("fem/gauges.csv", "gauges_fem.png"),
    ] {
        let file = dir.join(csv);
        if file.is_file() {
            let path = out.join(png);
            gauges(&read_csv(&file)?, csv, &path, &run, options.size)?;
            written.push(path);
        }
    }
    let fragments_csv = dir.join("fragments.csv");
    if fragments_csv.is_file() {
        let path = out.join("fragments.png");
        let table = read_csv(&fragments_csv)?;
        fragments(&table, &fragments_csv, &path, &run, options.size)?;
        written.push(path);
    }
    if let Some(pvd) = first_file(dir, &["particles.pvd", "sph/particles.pvd"]) {
        particle_plots(dir, &pvd, &out, options, &mut written)?;
    }
    if let Some(pvd) = first_file(dir, &["fem.pvd", "fem/fem.pvd"]) {
        fe_plots(&pvd, &out, options, &mut written)?;
    }
    Ok(written)
}

/// The cumulative fragment-mass distribution of `fragments.csv` (columns `mass_g` and
/// `n_heavier_or_equal`), log–log: the number of fragments at least as heavy as m.
fn fragments(
    table: &Table,
    csv: &Path,
    path: &Path,
    run: &str,
    size: Size,
) -> Result<(), PlotError> {
    let (Some(mass), Some(count)) = (table.column("mass_g"), table.column("n_heavier_or_equal"))
    else {
        return Err(PlotError::invalid(
            csv,
            "fragments.csv lacks the columns mass_g and n_heavier_or_equal",
        ));
    };
    crate::line_chart(
        path,
        &LineChart {
            title: format!("Fragments: cumulative mass distribution{run}"),
            x_label: "fragment mass m (g)".into(),
            y_label: "fragments at least as heavy as m".into(),
            series: vec![series("N(≥ m)".into(), mass, count, 1.0)],
            log_x: true,
            log_y: true,
            markers: true,
            size,
        },
    )
}

fn first_file(dir: &Path, names: &[&str]) -> Option<PathBuf> {
    names.iter().map(|n| dir.join(n)).find(|p| p.is_file())
}

/// The time column (`t` or `t_s`, else the first) in µs.
fn time_us(table: &Table) -> Vec<f64> {
    let t = table
        .column("t")
        .or_else(|| table.column("t_s"))
        .or_else(|| table.data.first().map(Vec::as_slice))
        .unwrap_or(&[]);
    t.iter().map(|t| t * 1e6).collect()
}

fn series(name: String, x: &[f64], y: &[f64], scale: f64) -> Series {
    Series {
        name,
        points: x.iter().zip(y).map(|(&x, &y)| (x, y * scale)).collect(),
    }
}

fn energy(table: &Table, path: &Path, run: &str, size: Size) -> Result<(), PlotError> {
    let t = time_us(table);
    let lines = table
        .columns
        .iter()
        .zip(&table.data)
        .filter_map(|(name, y)| {
            let quantity = name.strip_suffix("_j")?;
            Some(series(quantity.replace('_', " "), &t, y, 1.0))
        })
        .collect();
    crate::line_chart(
        path,
        &LineChart {
            title: format!("Energy history{run}"),
            x_label: "time (µs)".into(),
            y_label: "energy (J)".into(),
            series: lines,
            size,
            ..Default::default()
        },
    )
}

/// What a gauge column holds, from its name: stress-like (Pa) or velocity (m/s).
fn gauge_quantity(column: &str) -> Option<(String, bool)> {
    let name = column
        .strip_suffix("_pa")
        .or_else(|| column.strip_suffix("_m_s"))
        .unwrap_or(column);
    let stress = [
        "pressure",
        "von_mises",
        "sxx",
        "syy",
        "szz",
        "sxy",
        "syz",
        "szx",
    ]
    .iter()
    .any(|q| name.ends_with(q));
    let velocity = ["vx", "vy", "vz"].iter().any(|q| name.ends_with(q));
    (stress || velocity).then(|| (name.to_owned(), stress))
}

fn gauges(table: &Table, csv: &str, path: &Path, run: &str, size: Size) -> Result<(), PlotError> {
    let t = time_us(table);
    let (mut stress, mut velocity) = (Vec::new(), Vec::new());
    for (column, y) in table.columns.iter().zip(&table.data) {
        match gauge_quantity(column) {
            Some((name, true)) => stress.push(series(name, &t, y, 1e-6)),
            Some((name, false)) => velocity.push(series(name, &t, y, 1.0)),
            None => {}
        }
    }
    let panel = |what: &str, y_label: &str, series: Vec<Series>| LineChart {
        title: format!("Gauges ({csv}): {what}{run}"),
        x_label: "time (µs)".into(),
        y_label: y_label.into(),
        series,
        size,
        ..Default::default()
    };
    let mut panels = Vec::new();
    if !stress.is_empty() || velocity.is_empty() {
        panels.push(panel(
            "stress",
            "MPa (stresses tension +, pressure compression +)",
            stress,
        ));
    }
    if !velocity.is_empty() {
        panels.push(panel("velocity", "velocity (m/s)", velocity));
    }
    crate::stacked_line_charts(path, &panels)
}

/// A particle frame reduced to what the plots need (SI units).
struct Particles {
    time: f64,
    /// Axial coordinate (m).
    axial: Vec<f64>,
    /// Coordinate along the side view's vertical axis (m).
    side: Vec<f64>,
    /// Axial velocity (m/s).
    velocity: Vec<f64>,
    part: Vec<usize>,
    /// Mass (kg); NaN when the frame has none.
    mass: Vec<f64>,
}

fn load_particles(entry: &PvdEntry, axis: usize) -> Result<Particles, PlotError> {
    let f = read_frame(&entry.file, Some(&["velocity", "part_id", "mass"]))?;
    let n = f.points.len();
    let velocity = match f.point_array("velocity") {
        Some(v) if v.components == 3 => (0..n).map(|i| v.get(i, axis)).collect(),
        _ => {
            return Err(PlotError::parse(
                &f.path,
                "no 3-component velocity point array",
            ));
        }
    };
    let scalar = |name: &str| f.point_array(name).filter(|a| a.components == 1);
    Ok(Particles {
        time: entry.time,
        axial: f.points.iter().map(|p| p[axis]).collect(),
        side: f.points.iter().map(|p| p[(axis + 1) % 3]).collect(),
        velocity,
        part: scalar("part_id").map_or(vec![0; n], |a| {
            a.values.iter().map(|&v| v.max(0.0) as usize).collect()
        }),
        mass: scalar("mass").map_or(vec![f64::NAN; n], |a| a.values.clone()),
    })
}

/// (impact speed m/s, debris plane m) read off the first frame: the fastest part's
/// mass-averaged axial speed, and the rear face of the first part at rest ahead of it.
fn detect(first: &Particles) -> (Option<f64>, Option<f64>) {
    #[derive(Default)]
    struct Part {
        momentum: f64,
        moment: f64,
        mass: f64,
        lo: f64,
        hi: f64,
    }
    let mut parts: BTreeMap<usize, Part> = BTreeMap::new();
    for i in 0..first.axial.len() {
        let m = if first.mass[i].is_finite() {
            first.mass[i]
        } else {
            1.0
        };
        let (z, v) = (first.axial[i], first.velocity[i]);
        if !(z.is_finite() && v.is_finite()) {
            continue;
        }
        let p = parts.entry(first.part[i]).or_insert(Part {
            lo: f64::INFINITY,
            hi: f64::NEG_INFINITY,
            ..Default::default()
        });
        p.momentum += m * v;
        p.moment += m * z;
        p.mass += m;
        p.lo = p.lo.min(z);
        p.hi = p.hi.max(z);
    }
    let speed = |p: &Part| {
        if p.mass > 0.0 {
            p.momentum / p.mass
        } else {
            0.0
        }
    };
    let Some(projectile) = parts
        .values()
        .max_by(|a, b| speed(a).abs().total_cmp(&speed(b).abs()))
    else {
        return (None, None);
    };
    let v = speed(projectile);
    if v.abs() <= 0.0 {
        return (None, None);
    }
    let centre = projectile.moment / projectile.mass;
    let target = parts
        .iter()
        .filter(|(_, p)| speed(p).abs() < 1e-3 * v.abs() && p.lo > centre)
        .min_by(|a, b| a.1.lo.total_cmp(&b.1.lo));
    let rear = target.map(|(&id, p)| p.hi + 0.5 * layer_spacing(first, id));
    (Some(v.abs()), if v > 0.0 { rear } else { None })
}

/// The smallest gap between the distinct axial coordinates of part `id`'s particles
/// (the lattice spacing of a part at rest; particle centres lie half of it inside the
/// part's faces); 0 for fewer than two layers.
fn layer_spacing(p: &Particles, id: usize) -> f64 {
    let mut z: Vec<f64> = (0..p.axial.len())
        .filter(|&i| p.part[i] == id && p.axial[i].is_finite())
        .map(|i| p.axial[i])
        .collect();
    z.sort_by(f64::total_cmp);
    let extent = z.last().zip(z.first()).map_or(0.0, |(hi, lo)| hi - lo);
    z.windows(2)
        .map(|w| w[1] - w[0])
        .filter(|&d| d > 1e-6 * extent)
        .fold(f64::INFINITY, f64::min)
        .min(extent)
        .max(0.0)
}

/// The `q`-quantile (0 to 1) of the finite `values`; `None` if there are none.
fn quantile(values: impl Iterator<Item = f64>, q: f64) -> Option<f64> {
    let mut v: Vec<f64> = values.filter(|v| v.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    let k = ((v.len() - 1) as f64 * q.clamp(0.0, 1.0)).round() as usize;
    Some(*v.select_nth_unstable_by(k, f64::total_cmp).1)
}

/// Indices of the entries to draw: the nearest to each of `times`, or all, or `max`
/// evenly spread from the first to the last.
fn choose(entries: &[PvdEntry], times: Option<&[f64]>, max: usize) -> Vec<usize> {
    let n = entries.len();
    let mut picked: Vec<usize> = match times {
        Some(times) => times
            .iter()
            .filter(|t| t.is_finite())
            .filter_map(|&t| {
                (0..n).min_by(|&a, &b| {
                    (entries[a].time - t)
                        .abs()
                        .total_cmp(&(entries[b].time - t).abs())
                })
            })
            .collect(),
        None if n <= max => (0..n).collect(),
        None if max == 1 => vec![n - 1],
        None => (0..max)
            .map(|i| ((i * (n - 1)) as f64 / (max - 1) as f64).round() as usize)
            .collect(),
    };
    picked.sort_unstable();
    picked.dedup();
    picked
}

/// File-name tags of the times `t` (s): µs with one decimal, ".0" dropped, made unique.
fn time_tags(times: &[f64]) -> Vec<String> {
    let mut tags: Vec<String> = Vec::new();
    for (k, t) in times.iter().enumerate() {
        let us = format!("{:.1}", t * 1e6);
        let mut tag = us.strip_suffix(".0").unwrap_or(&us).replace('-', "m");
        if tags.contains(&tag) {
            tag = format!("{tag}_{k}");
        }
        tags.push(tag);
    }
    tags
}

/// The unit velocities up to `max` (m/s) are shown in, and its size (m/s): km/s from
/// 100 m/s up, else m/s.
fn velocity_unit(max: f64) -> (&'static str, f64) {
    if max >= 100.0 {
        ("km/s", 1e3)
    } else {
        ("m/s", 1.0)
    }
}

/// `symmetry_fraction` of the run's `metrics.json` (in `dirs`, first found), if in (0, 1].
fn symmetry_fraction(dirs: &[&Path]) -> Option<f64> {
    dirs.iter().find_map(|d| {
        let text = std::fs::read_to_string(d.join("metrics.json")).ok()?;
        let json: serde_json::Value = serde_json::from_str(&text).ok()?;
        json["symmetry_fraction"]
            .as_f64()
            .filter(|f| *f > 0.0 && *f <= 1.0)
    })
}

fn particle_plots(
    dir: &Path,
    pvd: &Path,
    out: &Path,
    options: &RunPlotOptions,
    written: &mut Vec<PathBuf>,
) -> Result<(), PlotError> {
    let entries = read_pvd(pvd)?;
    let (Some(first), Some(last)) = (entries.first(), entries.len().checked_sub(1)) else {
        return Ok(());
    };
    let axis = options.axis.index();
    let chosen = choose(&entries, options.times.as_deref(), options.max_frames);
    let mut frames = Vec::with_capacity(chosen.len());
    for &i in &chosen {
        frames.push(load_particles(&entries[i], axis)?);
    }
    let need_detection = options.z_rear.is_none() || options.impact_speed.is_none();
    let detected = match (need_detection, chosen.first()) {
        (false, _) => (None, None),
        (true, Some(0)) => detect(&frames[0]),
        (true, _) => detect(&load_particles(first, axis)?),
    };
    let impact_speed = options.impact_speed.or(detected.0);
    let z_rear = options.z_rear.or(detected.1);
    let mm = |v: &[f64]| -> Vec<f64> { v.iter().map(|x| x * 1e3).collect() };
    let all =
        |f: fn(&Particles) -> &Vec<f64>| frames.iter().flat_map(move |p| f(p).iter().copied());
    let x_range = crate::canvas::pad(
        crate::canvas::span(all(|p| &p.axial).map(|v| v * 1e3), false),
        0.03,
        false,
    );
    let y_range = crate::canvas::pad(
        crate::canvas::span(all(|p| &p.side).map(|v| v * 1e3), false),
        0.03,
        false,
    );
    // Colours span 0 (or the slowest but a few) to the fastest but a few or the impact
    // speed, whichever is higher, so that a stray fast particle does not wash out the
    // cloud.
    let lo = quantile(all(|p| &p.velocity), 0.002).map_or(0.0, |v| v.min(0.0));
    let hi = quantile(all(|p| &p.velocity), 0.998)
        .map_or(1.0, |v| v.max(impact_speed.unwrap_or(0.0)).max(0.0));
    let (unit, per) = velocity_unit(lo.abs().max(hi));
    let v_range = (lo / per, hi / per);
    let (a, s) = (Axis::name(axis), Axis::name(axis + 1));
    let tags = time_tags(&frames.iter().map(|p| p.time).collect::<Vec<_>>());
    for (p, tag) in frames.iter().zip(&tags) {
        let points: Vec<[f64; 2]> = mm(&p.axial)
            .into_iter()
            .zip(mm(&p.side))
            .map(|(h, v)| [h, v])
            .collect();
        let t_us = p.time * 1e6;
        let base = SideView {
            title: String::new(),
            x_label: format!("{a} (mm)"),
            y_label: format!("{s} (mm)"),
            points,
            colouring: Colouring::Category {
                category: p.part.clone(),
                names: options.part_names.clone(),
            },
            x_range: Some(x_range),
            y_range: Some(y_range),
            size: options.size,
        };
        let path = out.join(format!("side_view_part_{tag}.png"));
        crate::scatter_side_view(
            &path,
            &SideView {
                title: format!(
                    "Side view by part at {t_us:.2} µs ({} particles)",
                    p.axial.len()
                ),
                ..base.clone()
            },
        )?;
        written.push(path);
        let path = out.join(format!("side_view_velocity_{tag}.png"));
        crate::scatter_side_view(
            &path,
            &SideView {
                title: format!("Side view by axial velocity at {t_us:.2} µs"),
                colouring: Colouring::Scalar {
                    values: p.velocity.iter().map(|v| v / per).collect(),
                    label: format!("axial velocity v{a} ({unit})"),
                    range: Some(v_range),
                },
                ..base
            },
        )?;
        written.push(path);
    }
    let Some(z_rear) = z_rear else {
        return Ok(());
    };
    let last_frame = match chosen.last() {
        Some(&i) if i == last => None,
        _ => Some(load_particles(&entries[last], axis)?),
    };
    let Some(p) = last_frame.as_ref().or(frames.last()) else {
        return Ok(());
    };
    let fraction = symmetry_fraction(&[dir, pvd.parent().unwrap_or(dir)]);
    let path = out.join("mass_velocity.png");
    let units = Units {
        axis: a,
        velocity: unit,
        per,
    };
    crate::histogram(
        &path,
        &debris_histogram(p, z_rear, impact_speed, &units, fraction, options.size),
    )?;
    written.push(path);
    Ok(())
}

/// How the particle plots name the impact axis and show velocities.
struct Units {
    /// Name of the impact axis.
    axis: &'static str,
    /// Velocity unit and its size (m/s).
    velocity: &'static str,
    per: f64,
}

/// Mass per axial-velocity bin of the particles of `p` beyond `z_rear` (m), in g, scaled
/// to the whole body by the symmetry `fraction`; bins from 0 (or the slowest) to 1.1
/// times the impact speed (or the fastest), a marker at 0.9 times the impact speed.
fn debris_histogram(
    p: &Particles,
    z_rear: f64,
    impact_speed: Option<f64>,
    units: &Units,
    fraction: Option<f64>,
    size: Size,
) -> Histogram {
    let Units {
        axis: a,
        velocity: unit,
        per,
    } = *units;
    let scale = 1e3 / fraction.unwrap_or(1.0);
    let debris: Vec<(f64, f64)> = (0..p.axial.len())
        .filter(|&i| p.axial[i] > z_rear)
        .map(|i| (p.velocity[i] / per, p.mass[i] * scale))
        .collect();
    let total: f64 = debris.iter().map(|d| d.1).filter(|m| m.is_finite()).sum();
    let top = impact_speed.map_or(f64::NEG_INFINITY, |v| 1.1 * v / per);
    let (lo, hi) = crate::canvas::span(debris.iter().map(|d| d.0).chain([0.0, top]), false);
    Histogram {
        title: format!(
            "Debris ({a} > {:.3} mm) at {:.2} µs: {} particles, {total:.3} g",
            z_rear * 1e3,
            p.time * 1e6,
            debris.len()
        ),
        x_label: format!("axial velocity v{a} ({unit})"),
        y_label: match fraction {
            Some(f) if f < 1.0 => format!("mass per bin (g, whole body = model / {f})"),
            _ => "mass per bin (g)".into(),
        },
        bins: bin_samples(debris, 50, lo, hi),
        marker: impact_speed.map(|v| Marker {
            x: 0.9 * v / per,
            label: format!("90 % of impact speed ({:.3} {unit})", 0.9 * v / per),
        }),
        size,
    }
}

/// The (horizontal, vertical) axes of the plane seen along `view`, and the side the
/// viewer stands on (+1: +view side), horizontal × vertical.
fn plane(view: usize) -> (usize, usize, f64) {
    match view {
        0 => (2, 1, -1.0),
        1 => (2, 0, 1.0),
        _ => (0, 1, 1.0),
    }
}

/// Convex hull of `points`, counter-clockwise (Andrew's monotone chain).
fn hull(mut points: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    points.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    points.dedup();
    if points.len() < 3 {
        return points;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut h: Vec<[f64; 2]> = Vec::with_capacity(2 * points.len());
    for pass in [points.clone(), points.into_iter().rev().collect()] {
        let start = h.len();
        for p in pass {
            while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], p) <= 0.0 {
                h.pop();
            }
            h.push(p);
        }
        h.pop();
    }
    h
}

#[cfg(test)]
#[path = "run_tests.rs"]
mod tests;
