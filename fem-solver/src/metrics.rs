//! Case metrics measured on the FE solution, with their exact or experimental
//! references.
//!
//! * `gauge_wave`: `wave_speed_m_s` = gauge distance / difference of the times at which
//!   the axial-velocity peak passes the two gauges (peak times by a parabola through the
//!   three samples around each maximum); `pulse_amplitude_m_s` = that peak at the near
//!   gauge. Exact references: c_L = √((K + 4G/3)/ρ0) (K the linear EOS bulk modulus, or
//!   ρ0C² for Mie–Grüneisen) and half the initial pulse amplitude (d'Alembert: an initial
//!   velocity pulse with no strain splits into two equal halves).
//! * `shock`: in the target, along the axis, from the contact face: the front d_f is
//!   where the pressure falls through half the plateau; the plateau is the mean EOS
//!   pressure over 25–75 % of the shocked length. `shock_pressure_gpa` is the plateau
//!   at the measurement time, `shock_speed_km_s` = Δd_f/Δt between half that time and
//!   that time (Lagrangian coordinates, i.e. relative to the material at rest ahead).
//!   `shock_axial_stress_gpa` is the mean −σ_axis over the same range (it exceeds the
//!   pressure by 2/3 Y where the material still has strength).
//! * `taylor_bar`: `final_length_mm` = axial extent of the part; `footprint_diameter_mm`
//!   = twice the largest radial distance, from the bar axis, of the nodes that started
//!   on the impact face; `hourglass_to_internal_pct` = 100 · hourglass / internal energy;
//!   `max_plastic_strain` = the largest effective plastic strain ε̄p of the part's
//!   elements (one-point elements: the element value, no extrapolation to the nodes);
//!   `max_temperature_c` = their largest temperature (°C, T − 273.15 K).
use std::collections::BTreeMap;

use hvi_case::fem::MeshSource;
use hvi_case::{LoadedCase, MetricsSettings};
use hvi_materials::Eos;

use crate::error::FemError;
use crate::solver::FemSolver;

/// Metric values and their references, by metric name.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MetricValues {
    /// Measured values, in the unit their name ends with (`_m_s`, `_gpa`, `_mm`, `_pct`).
    pub metrics: BTreeMap<String, f64>,
    /// Exact or experimental reference values of the same metrics, where there is one.
    pub reference: BTreeMap<String, f64>,
}

impl MetricValues {
    /// Signed percent error of each metric that has a reference.
    pub fn error_pct(&self) -> BTreeMap<String, f64> {
        self.metrics
            .iter()
            .filter_map(|(k, &v)| {
                self.reference
                    .get(k)
                    .map(|&r| (k.clone(), 100.0 * (v - r) / r))
            })
            .collect()
    }
}

/// Collects what a metric needs while the run goes on.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub enum Recorder {
    /// The `gauge_wave` metric: axial-velocity peaks at two gauges.
    Wave(WaveRecorder),
    /// The `shock` and `interface_shock` metrics: shock front and pressure plateau along
    /// the axis.
    Shock(ShockRecorder),
    /// The `taylor_bar` metric: final length and footprint, measured at the end.
    Taylor(TaylorRecorder),
}

/// Peak tracking at two gauges.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct WaveRecorder {
    axis: usize,
    near: usize,
    far: usize,
    distance: f64,
    near_samples: Vec<(f64, f64)>,
    far_samples: Vec<(f64, f64)>,
    reference_speed: f64,
    reference_amplitude: Option<f64>,
}

/// Shock front and plateau snapshots.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct ShockRecorder {
    axis: usize,
    target: usize,
    /// +1 when the shock runs towards +axis into the target.
    direction: f64,
    interface: f64,
    times: [f64; 2],
    snapshots: Vec<Snapshot>,
}

#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
struct Snapshot {
    time: f64,
    front: f64,
    pressure: f64,
    axial_stress: f64,
}

/// Taylor bar: everything is measured at the end.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct TaylorRecorder {
    part: usize,
    axis: usize,
    centre: [f64; 3],
    face_nodes: Vec<usize>,
}

fn part_index(
    loaded: &LoadedCase,
    solver: &FemSolver,
    key: &str,
    name: &str,
) -> Result<usize, FemError> {
    solver.part_index(name).ok_or_else(|| {
        FemError::case(
            &loaded.path,
            format!("metrics.{key}"),
            format!("no FE part named `{name}`"),
        )
    })
}

impl Recorder {
    /// The recorder for the case's metrics; an SPH-only metric kind is an error.
    pub fn new(loaded: &LoadedCase, solver: &FemSolver) -> Result<Self, FemError> {
        let file = &loaded.path;
        match &loaded.case.metrics {
            MetricsSettings::GaugeWave(m) => {
                let part = part_index(loaded, solver, "part", &m.part)?;
                let gauge = |key: &str, name: &str| {
                    solver
                        .gauges()
                        .iter()
                        .find(|g| g.name == name)
                        .map(|g| g.node)
                        .ok_or_else(|| {
                            FemError::case(
                                file,
                                format!("metrics.{key}"),
                                format!("no gauge named `{name}`"),
                            )
                        })
                };
                let (near, far) = (gauge("near", &m.near)?, gauge("far", &m.far)?);
                let axis = m.axis.index();
                let x = &solver.mesh().positions;
                let mat = &solver.parts()[part].material;
                let k = match &mat.eos {
                    Eos::Linear { bulk_modulus } => *bulk_modulus,
                    Eos::MieGruneisen(mg) => mat.density * mg.c * mg.c,
                };
                let fem = loaded
                    .case
                    .fem
                    .as_ref()
                    .ok_or_else(|| FemError::case(file, "fem", "missing"))?;
                Ok(Recorder::Wave(WaveRecorder {
                    axis,
                    near,
                    far,
                    distance: (x[far][axis] - x[near][axis]).abs(),
                    near_samples: Vec::new(),
                    far_samples: Vec::new(),
                    reference_speed: ((k + 4.0 * mat.shear_modulus / 3.0) / mat.density).sqrt(),
                    reference_amplitude: fem.parts[part]
                        .velocity_pulse
                        .as_ref()
                        .map(|p| 0.5 * p.amplitude),
                }))
            }
            MetricsSettings::Shock(m) => {
                let target = part_index(loaded, solver, "target", &m.target)?;
                let flyer = part_index(loaded, solver, "flyer", &m.flyer)?;
                let axis = m.axis.index();
                let (mut lo, mut hi, mut flyer_mean, mut nf, mut target_mean, mut nt) =
                    (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0usize, 0.0, 0usize);
                for e in 0..solver.element_count() {
                    let c = solver.element_reference_centroid(e)[axis];
                    let p = solver.element_parts()[e] as usize;
                    if p == target {
                        target_mean += c;
                        nt += 1;
                        for &n in &solver.element_nodes()[e] {
                            let x = solver.mesh().positions[n as usize][axis];
                            lo = lo.min(x);
                            hi = hi.max(x);
                        }
                    } else if p == flyer {
                        flyer_mean += c;
                        nf += 1;
                    }
                }
                let direction = if flyer_mean / nf.max(1) as f64 <= target_mean / nt.max(1) as f64 {
                    1.0
                } else {
                    -1.0
                };
                let contact = m.contact_time.unwrap_or(0.0);
                let measure = loaded.case.time.measure;
                Ok(Recorder::Shock(ShockRecorder {
                    axis,
                    target,
                    direction,
                    interface: if direction > 0.0 { lo } else { hi },
                    times: [contact + 0.5 * measure, contact + measure],
                    snapshots: Vec::new(),
                }))
            }
            MetricsSettings::TaylorBar(m) => {
                let part = part_index(loaded, solver, "part", &m.part)?;
                let axis = m.axis.index();
                let x = &solver.mesh().positions;
                let mut nodes: Vec<usize> = Vec::new();
                for (e, conn) in solver.element_nodes().iter().enumerate() {
                    if solver.element_parts()[e] as usize == part {
                        nodes.extend(conn.iter().map(|&n| n as usize));
                    }
                }
                nodes.sort_unstable();
                nodes.dedup();
                let lo = nodes
                    .iter()
                    .map(|&n| x[n][axis])
                    .fold(f64::INFINITY, f64::min);
                let hi = nodes
                    .iter()
                    .map(|&n| x[n][axis])
                    .fold(f64::NEG_INFINITY, f64::max);
                let tol = 1e-9 * (hi - lo);
                // The impact face is the end nearer the rigid wall (the low end without one).
                let at_low = loaded
                    .case
                    .fem
                    .as_ref()
                    .and_then(|f| f.rigid_wall.as_ref())
                    .is_none_or(|w| (w.position - lo).abs() <= (w.position - hi).abs());
                let face = if at_low { lo } else { hi };
                let face_nodes: Vec<usize> = nodes
                    .into_iter()
                    .filter(|&n| (x[n][axis] - face).abs() <= tol)
                    .collect();
                let centre = match loaded.case.fem.as_ref().map(|f| &f.parts[part].mesh) {
                    Some(MeshSource::Cylinder { base, .. }) => *base,
                    _ => {
                        let mut c = [0.0; 3];
                        for &n in &face_nodes {
                            for i in 0..3 {
                                c[i] += x[n][i] / face_nodes.len() as f64;
                            }
                        }
                        c
                    }
                };
                Ok(Recorder::Taylor(TaylorRecorder {
                    part,
                    axis,
                    centre,
                    face_nodes,
                }))
            }
            MetricsSettings::InterfaceShock(m) => {
                let target = part_index(loaded, solver, "target", &m.target)?;
                let axis = m.axis.index();
                let x = &solver.mesh().positions;
                let lo = solver
                    .element_nodes()
                    .iter()
                    .zip(solver.element_parts())
                    .filter(|(_, p)| **p as usize == target)
                    .flat_map(|(conn, _)| conn.iter().map(|&n| x[n as usize][axis]))
                    .fold(f64::INFINITY, f64::min);
                let contact = m.contact_time.unwrap_or(0.0);
                let measure = loaded.case.time.measure;
                Ok(Recorder::Shock(ShockRecorder {
                    axis,
                    target,
                    direction: 1.0,
                    interface: lo,
                    times: [contact + 0.5 * measure, contact + measure],
                    snapshots: Vec::new(),
                }))
            }
            other => Err(FemError::case(
                file,
                "metrics.kind",
                format!(
                    "metric kind {other:?} is not measured by the FE solver (use gauge_wave, shock, interface_shock or taylor_bar)"
                ),
            )),
        }
    }

    /// Called after every step.
    pub fn observe(&mut self, solver: &FemSolver, dt: f64) {
        match self {
            Recorder::Wave(w) => {
                let t = solver.time() - 0.5 * dt;
                w.near_samples
                    .push((t, solver.velocities()[w.near][w.axis]));
                w.far_samples.push((t, solver.velocities()[w.far][w.axis]));
            }
            Recorder::Shock(s) => {
                let k = s.snapshots.len();
                if k < 2
                    && solver.time() >= s.times[k]
                    && let Some(snap) = s.snapshot(solver)
                {
                    s.snapshots.push(snap);
                }
            }
            Recorder::Taylor(_) => {}
        }
    }

    /// The metric values at the end of the run and their references (the case's
    /// `[reference]` entries win over the computed exact answers).
    pub fn finish(&self, loaded: &LoadedCase, solver: &FemSolver) -> MetricValues {
        let mut out = MetricValues::default();
        match self {
            Recorder::Wave(w) => {
                if let (Some((tn, an)), Some((tf, _))) =
                    (peak(&w.near_samples), peak(&w.far_samples))
                {
                    out.metrics
                        .insert("wave_speed_m_s".into(), w.distance / (tf - tn));
                    out.metrics.insert("pulse_amplitude_m_s".into(), an);
                }
                out.reference
                    .insert("wave_speed_m_s".into(), w.reference_speed);
                if let Some(a) = w.reference_amplitude {
                    out.reference.insert("pulse_amplitude_m_s".into(), a);
                }
            }
            Recorder::Shock(s) => {
                if let [a, b] = s.snapshots[..] {
                    out.metrics
                        .insert("shock_pressure_gpa".into(), b.pressure * 1e-9);
                    out.metrics
                        .insert("shock_axial_stress_gpa".into(), b.axial_stress * 1e-9);
                    out.metrics.insert(
                        "shock_speed_km_s".into(),
                        (b.front - a.front) / (b.time - a.time) * 1e-3,
                    );
                }
            }
            Recorder::Taylor(t) => {
                let x = solver.positions();
                let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
                for (e, conn) in solver.element_nodes().iter().enumerate() {
                    if solver.element_parts()[e] as usize == t.part {
                        for &n in conn {
                            lo = lo.min(x[n as usize][t.axis]);
                            hi = hi.max(x[n as usize][t.axis]);
                        }
                    }
                }
                let r = t
                    .face_nodes
                    .iter()
                    .map(|&n| {
                        (0..3)
                            .filter(|&i| i != t.axis)
                            .map(|i| (x[n][i] - t.centre[i]).powi(2))
                            .sum::<f64>()
                            .sqrt()
                    })
                    .fold(0.0, f64::max);
                out.metrics
                    .insert("final_length_mm".into(), (hi - lo) * 1e3);
                out.metrics
                    .insert("footprint_diameter_mm".into(), 2.0 * r * 1e3);
                let (strain, temperature) = part_extremes(solver, t.part);
                out.metrics.insert("max_plastic_strain".into(), strain);
                out.metrics
                    .insert("max_temperature_c".into(), temperature - 273.15);
                if let Some(st) = solver.energy_state()
                    && st.internal > 0.0
                {
                    out.metrics.insert(
                        "hourglass_to_internal_pct".into(),
                        100.0 * st.hourglass / st.internal,
                    );
                }
            }
        }
        for (k, &v) in &loaded.case.reference {
            out.reference.insert(k.clone(), v);
        }
        out
    }
}

impl ShockRecorder {
    fn snapshot(&self, solver: &FemSolver) -> Option<Snapshot> {
        // Target elements by distance from the contact face, averaged over equal distances.
        let mut rows: Vec<(f64, f64, f64)> = (0..solver.element_count())
            .filter(|&e| {
                solver.element_parts()[e] as usize == self.target && !solver.element_eroded()[e]
            })
            .map(|e| {
                let d = self.direction
                    * (solver.element_reference_centroid(e)[self.axis] - self.interface);
                let s = solver.element_stress(e);
                (d, solver.element_pressure()[e], -s[self.axis])
            })
            .collect();
        rows.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut bins: Vec<(f64, f64, f64, usize)> = Vec::new();
        for (d, p, sx) in rows {
            match bins.last_mut() {
                Some(b) if (d - b.0).abs() <= 1e-9 * d.abs().max(1e-12) => {
                    b.1 += p;
                    b.2 += sx;
                    b.3 += 1;
                }
                _ => bins.push((d, p, sx, 1)),
            }
        }
        let bins: Vec<(f64, f64, f64)> = bins
            .iter()
            .map(|b| (b.0, b.1 / b.3 as f64, b.2 / b.3 as f64))
            .collect();
        let p_max = bins.iter().map(|b| b.1).fold(f64::NEG_INFINITY, f64::max);
        if p_max.is_nan() || p_max <= 0.0 {
            return None;
        }
        let front = |level: f64| -> Option<f64> {
            let k = bins.iter().rposition(|b| b.1 >= level)?;
            let next = bins.get(k + 1)?;
            let (a, b) = (bins[k], *next);
            Some(a.0 + (b.0 - a.0) * (a.1 - level) / (a.1 - b.1))
        };
        let plateau = |d_f: f64| -> Option<(f64, f64)> {
            let sel: Vec<&(f64, f64, f64)> = bins
                .iter()
                .filter(|b| b.0 >= 0.25 * d_f && b.0 <= 0.75 * d_f)
                .collect();
            if sel.is_empty() {
                return None;
            }
            let n = sel.len() as f64;
            Some((
                sel.iter().map(|b| b.1).sum::<f64>() / n,
                sel.iter().map(|b| b.2).sum::<f64>() / n,
            ))
        };
        let d0 = front(0.5 * p_max)?;
        let (p1, _) = plateau(d0)?;
        let d1 = front(0.5 * p1)?;
        let (pressure, axial_stress) = plateau(d1)?;
        Some(Snapshot {
            time: solver.time(),
            front: d1,
            pressure,
            axial_stress,
        })
    }
}

/// Time and value of the maximum of a sampled signal, refined by the parabola through
/// the sample at the maximum and its two neighbours.
fn peak(samples: &[(f64, f64)]) -> Option<(f64, f64)> {
    // The first passage: the first run of samples above half the overall maximum (a
    // later reflection may pass the gauge with the same amplitude).
    let max = samples
        .iter()
        .map(|s| s.1)
        .fold(f64::NEG_INFINITY, f64::max);
    let first = samples.iter().position(|s| s.1 >= 0.5 * max)?;
    let len = samples[first..]
        .iter()
        .take_while(|s| s.1 >= 0.5 * max)
        .count();
    let k = (first..first + len).max_by(|&a, &b| samples[a].1.total_cmp(&samples[b].1))?;
    if k == 0 || k + 1 >= samples.len() {
        return Some(samples[k]);
    }
    let (t0, y0) = samples[k - 1];
    let (t1, y1) = samples[k];
    let (t2, y2) = samples[k + 1];
    // Divided differences: y = y1 + b (t − t1) + a (t − t1)²·… in Newton form.
    let d01 = (y1 - y0) / (t1 - t0);
    let d12 = (y2 - y1) / (t2 - t1);
    let a = (d12 - d01) / (t2 - t0);
    let b = d01 + a * (t1 - t0); // slope at t1
    if a.is_nan() || a >= 0.0 {
        return Some((t1, y1));
    }
    let dt = -b / (2.0 * a);
    Some((t1 + dt, y1 + b * dt + a * dt * dt))
}

/// The largest effective plastic strain (–) and temperature (K) of the elements of
/// `part` that are not eroded.
fn part_extremes(solver: &FemSolver, part: usize) -> (f64, f64) {
    let parts = solver.element_parts();
    let eroded = solver.element_eroded();
    solver
        .element_points()
        .iter()
        .enumerate()
        .filter(|&(e, _)| parts[e] as usize == part && !eroded[e])
        .fold((0.0, f64::NEG_INFINITY), |(strain, temperature), (_, p)| {
            (strain.max(p.plastic_strain), temperature.max(p.temperature))
        })
}

#[cfg(test)]
mod tests {
    use super::peak;

    #[test]
    fn peak_of_a_sampled_parabola_is_exact() {
        let f = |t: f64| 3.0 - 2.0 * (t - 0.37).powi(2);
        let samples: Vec<(f64, f64)> = [0.0, 0.1, 0.25, 0.4, 0.52, 0.7]
            .iter()
            .map(|&t| (t, f(t)))
            .collect();
        let (t, v) = peak(&samples).unwrap();
        assert!(
            (t - 0.37).abs() < 1e-12 && (v - 3.0).abs() < 1e-12,
            "{t} {v}"
        );
        // A second, equal pulse later does not move the first peak.
        let mut two = samples.clone();
        two.extend([(2.0, 0.0), (3.0, 1.0), (3.1, 3.0), (3.2, 1.0)]);
        assert!((peak(&two).unwrap().0 - 0.37).abs() < 1e-12);
    }
}
