//! What an SPH run measures for its case's `[metrics]`: the debris cloud and crater at
//! the measurement time (docs/reference.md, "Metric definitions"), the shock of a flyer
//! plate, or the speed of an elastic wave. Shared by `sph-solver run` and the SPH
//! participant of a coupled run, so both measure alike.
//!
//! A [`Measurement`] is built from the case and the particles at t = 0, fed views of
//! the particles during the run ([`Measurement::at_frame`],
//! [`Measurement::at_measure_time`], the trackers' `record`), and
//! [`finished`](Measurement::finish) into a [`MetricsReport`]. It serialises, so a
//! checkpoint carries the measurement so far.
use std::collections::BTreeMap;

use hvi_case::{Axis, DebrisCloudSettings, LoadedCase, MetricsSettings, Shape};

use crate::ParticleView;
use crate::metrics::debris::{
    DEBRIS_CLOUD_MEAN_FRONT_VELOCITY_KM_S, DebrisCloudMetrics, PlateGeometry, debris_cloud,
    front_speed_km_s, mean_front_speed_km_s,
};
use crate::metrics::fragments::{FragmentSummary, MirrorPlane, fragments};
use crate::metrics::sensitivity::{SensitivityTable, sensitivity};
use crate::metrics::shock::ShockTracker;
use crate::metrics::verdict::BleInputs;
use crate::metrics::wave::WaveTracker;
use crate::metrics::whipple::{VerdictSetup, WhippleTracker};
use crate::report::MetricsReport;

/// A case whose `[metrics]` cannot be measured as written (a part it names is missing,
/// a wave part has no pulse, a metric kind that particles do not measure).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct SetupError(pub String);

/// Extent of a shape along an axis (min, max).
fn axial_extent(shape: &Shape, axis: Axis) -> [f64; 2] {
    let k = axis.index();
    match shape {
        Shape::Box { min, max } => [min[k], max[k]],
        Shape::Sphere { center, radius } => [center[k] - radius, center[k] + radius],
        Shape::Cylinder {
            base,
            axis: a,
            radius,
            length,
        } => {
            if a.index() == k {
                [base[k], base[k] + length]
            } else {
                [base[k] - radius, base[k] + radius]
            }
        }
    }
}

fn shape_centre(shape: &Shape) -> [f64; 3] {
    match shape {
        Shape::Box { min, max } => [
            0.5 * (min[0] + max[0]),
            0.5 * (min[1] + max[1]),
            0.5 * (min[2] + max[2]),
        ],
        Shape::Sphere { center, .. } => *center,
        Shape::Cylinder {
            base, axis, length, ..
        } => {
            let mut c = *base;
            c[axis.index()] += 0.5 * length;
            c
        }
    }
}

/// Time at which the lattice surfaces of two parts meet, moving at their initial axial
/// velocities: the gap between the outermost particle layers (half a spacing beyond the
/// particle centres) over the closing speed. Zero when they touch at t = 0.
fn contact_time(
    p: &ParticleView,
    case: &LoadedCase,
    striker: usize,
    target: usize,
    axis: Axis,
) -> f64 {
    let k = axis.index();
    let (mut front, mut face) = (f64::NEG_INFINITY, f64::INFINITY);
    for i in 0..p.len() {
        if p.part[i] as usize == striker {
            front = front.max(p.position[i][k]);
        } else if p.part[i] as usize == target {
            face = face.min(p.position[i][k]);
        }
    }
    let gap = (face - 0.5 * case.part_spacing(target)) - (front + 0.5 * case.part_spacing(striker));
    let closing = case.case.parts[striker].velocity[k] - case.case.parts[target].velocity[k];
    if gap <= 0.0 || closing <= 0.0 {
        0.0
    } else {
        gap / closing
    }
}

/// Share of the full plane covered by the model: ½ per symmetry plane through the
/// impact axis.
fn symmetry_fraction(case: &LoadedCase, axis: Axis, centre: [f64; 3]) -> f64 {
    case.case
        .symmetry
        .iter()
        .filter(|s| s.axis != axis && (s.position - centre[s.axis.index()]).abs() < 1e-12)
        .map(|_| 0.5)
        .product()
}

/// A measurement in progress.
// One measurement per run, moved only at set-up and checkpoints: its size does not
// matter, and boxing the debris variant would only add indirection.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub enum Measurement {
    /// The debris cloud and crater behind a plate (`debris_cloud`).
    Debris {
        /// The case's metric settings.
        settings: DebrisCloudSettings,
        /// The target plate.
        geometry: PlateGeometry,
        /// The model's share of the full plane.
        fraction: f64,
        /// The measurement at the last ParaView frame before the measurement time.
        previous: Option<Box<DebrisCloudMetrics>>,
        /// The cloud, crater and their sensitivity at the measurement time.
        at_measure: Option<Box<(DebrisCloudMetrics, SensitivityTable)>>,
        /// Time of first contact (s), from which the mean front speed counts.
        #[serde(default)]
        contact_s: f64,
        /// The model's symmetry planes.
        #[serde(default)]
        planes: Vec<MirrorPlane>,
        /// The case's part names, by part index.
        #[serde(default)]
        part_names: Vec<String>,
        /// The debris cloud's fragments at the measurement time.
        #[serde(default)]
        fragments: Option<Box<FragmentSummary>>,
    },
    /// The shock of a flyer plate (`shock`).
    Shock(ShockTracker),
    /// The speed of an elastic pulse (`wave_speed`).
    Wave(WaveTracker),
    /// The holes and clouds of a Whipple shield (`whipple`).
    Whipple(Box<WhippleTracker>),
}

fn setup_error(case: &LoadedCase, message: impl Into<String>) -> SetupError {
    SetupError(format!("case `{}`: {}", case.case.name, message.into()))
}

fn part(case: &LoadedCase, name: &str) -> Result<usize, SetupError> {
    case.part_index(name)
        .ok_or_else(|| setup_error(case, format!("no part `{name}`")))
}

/// The tracker of a case whose `[metrics]` are a `whipple` (`None` for other kinds): the
/// plates' geometry from their SPH parts' shapes (faces, ρ·thickness, spacing), the
/// impact speed and point from the projectile's, and the model's share of the plane.
/// The coupler uses it too, to measure the holes with the FE material counted.
pub fn whipple_tracker(case: &LoadedCase) -> Result<Option<WhippleTracker>, SetupError> {
    let c = &case.case;
    let MetricsSettings::Whipple(m) = &c.metrics else {
        return Ok(None);
    };
    let pi = part(case, &m.projectile)?;
    let (bi, wi) = (part(case, &m.bumper)?, part(case, &m.rear_wall)?);
    let speed = c.parts[pi].velocity[m.axis.index()].abs();
    let centre = shape_centre(&c.parts[pi].shape);
    let others: Vec<usize> = (0..3).filter(|&k| k != m.axis.index()).collect();
    let plate = |i: usize| {
        let [front_face, rear_face] = axial_extent(&c.parts[i].shape, m.axis);
        PlateGeometry {
            axis: m.axis,
            front_face,
            rear_face,
            areal_density: case.material_of(i).density * (rear_face - front_face),
            impact_speed: speed,
            center: [centre[others[0]], centre[others[1]]],
            spacing: case.part_spacing(i),
        }
    };
    let [lo, hi] = axial_extent(&c.parts[pi].shape, m.axis);
    let (bumper, wall) = (plate(bi), plate(wi));
    let setup = VerdictSetup {
        footprint: kept_footprint(case, in_plane_extent(&c.parts[wi].shape, m.axis), m.axis),
        planes: mirror_planes(case),
        part_names: c.parts.iter().map(|p| p.name.clone()).collect(),
        ble: ble_inputs(case, [pi, bi, wi], m.axis, &bumper, &wall),
    };
    Ok(Some(
        WhippleTracker::new(
            m.clone(),
            bumper,
            wall,
            [pi as u16, bi as u16, wi as u16],
            symmetry_fraction(case, m.axis, centre),
        )
        .with_verdict(setup)
        .with_projectile_diameter(hi - lo),
    ))
}

/// The BLE's inputs of a Whipple case (see [`whipple_tracker`]'s verdict); `Ok(None)`
/// for other metric kinds, `Err` naming what the case lacks.
pub fn whipple_ble_inputs(case: &LoadedCase) -> Result<Option<BleInputs>, SetupError> {
    let c = &case.case;
    let MetricsSettings::Whipple(m) = &c.metrics else {
        return Ok(None);
    };
    let Some(tracker) = whipple_tracker(case)? else {
        return Ok(None);
    };
    let [(bumper, _), (wall, _)] = tracker.plates();
    let parts = [
        part(case, &m.projectile)?,
        part(case, &m.bumper)?,
        part(case, &m.rear_wall)?,
    ];
    ble_inputs(case, parts, m.axis, bumper, wall)
        .map(Some)
        .map_err(|e| setup_error(case, e))
}

/// The in-plane extent `[min, max]` of a shape (axes as [`crate::metrics::plane_axes`]).
fn in_plane_extent(shape: &Shape, axis: Axis) -> [[f64; 2]; 2] {
    let others = crate::metrics::plane_axes(axis);
    let extents = others.map(|k| {
        let a = match k {
            0 => Axis::X,
            1 => Axis::Y,
            _ => Axis::Z,
        };
        axial_extent(shape, a)
    });
    [
        [extents[0][0], extents[1][0]],
        [extents[0][1], extents[1][1]],
    ]
}

/// `footprint` (axes as [`crate::metrics::plane_axes`]) clipped to the side of each
/// symmetry plane that holds material: a quarter model's wall may be written as the
/// full plate.
fn kept_footprint(case: &LoadedCase, mut footprint: [[f64; 2]; 2], axis: Axis) -> [[f64; 2]; 2] {
    let axes = crate::metrics::plane_axes(axis);
    for s in &case.case.symmetry {
        let Some(k) = axes.iter().position(|&a| a == s.axis.index()) else {
            continue;
        };
        match s.keep {
            hvi_case::Side::Above => footprint[0][k] = footprint[0][k].max(s.position),
            hvi_case::Side::Below => footprint[1][k] = footprint[1][k].min(s.position),
        }
    }
    footprint
}

/// The case's symmetry planes.
fn mirror_planes(case: &LoadedCase) -> Vec<MirrorPlane> {
    case.case
        .symmetry
        .iter()
        .map(|s| MirrorPlane {
            axis: s.axis.index(),
            position: s.position,
        })
        .collect()
}

/// The BLE's inputs of a Whipple case: bumper and rear-wall thickness (their parts'
/// extents along the axis) and materials, the rear wall's yield stress (Johnson–Cook A,
/// or the constant yield stress), the gap from the bumper's rear face to the rear
/// wall's front face, the projectile's density, speed, obliquity (the angle of its
/// velocity to the axis) and diameter (a sphere's; other shapes: the sphere of the same
/// volume, which the BLE, written for spheres, then only approximates).
fn ble_inputs(
    case: &LoadedCase,
    [pi, bi, wi]: [usize; 3],
    axis: Axis,
    bumper: &PlateGeometry,
    wall: &PlateGeometry,
) -> Result<BleInputs, String> {
    let c = &case.case;
    let yield_stress = match &case.material_of(wi).strength {
        hvi_materials::Strength::JohnsonCook(jc) => jc.a,
        hvi_materials::Strength::ElasticPerfectlyPlastic { yield_stress } => *yield_stress,
        _ => {
            return Err(format!(
                "the rear wall's material `{}` has no yield stress",
                c.parts[wi].material
            ));
        }
    };
    let velocity = c.parts[pi].velocity;
    let speed = velocity.iter().map(|v| v * v).sum::<f64>().sqrt();
    let along = velocity[axis.index()].abs();
    let angle = if speed > 0.0 {
        (along / speed).clamp(0.0, 1.0).acos()
    } else {
        0.0
    };
    let diameter_m = match &c.parts[pi].shape {
        Shape::Sphere { radius, .. } => 2.0 * radius,
        Shape::Box { min, max } => {
            let volume: f64 = (0..3).map(|k| max[k] - min[k]).product();
            (6.0 * volume / std::f64::consts::PI).cbrt()
        }
        Shape::Cylinder { radius, length, .. } => {
            let volume = std::f64::consts::PI * radius * radius * length;
            (6.0 * volume / std::f64::consts::PI).cbrt()
        }
    };
    Ok(BleInputs {
        shield: hvi_ble::WhippleShield {
            bumper_thickness_m: bumper.thickness(),
            bumper_density_kg_m3: case.material_of(bi).density,
            rear_wall_thickness_m: wall.thickness(),
            rear_wall_density_kg_m3: case.material_of(wi).density,
            rear_wall_yield_stress_pa: yield_stress,
            spacing_m: wall.front_face - bumper.rear_face,
        },
        projectile: hvi_ble::Projectile {
            density_kg_m3: case.material_of(pi).density,
            velocity_m_s: speed,
            impact_angle_rad: angle,
        },
        diameter_m,
    })
}

impl Measurement {
    /// The measurement the case asks for, and the time of first contact (s) that the
    /// measurement time counts from. `particles` are the particles at t = 0 (their parts
    /// and positions give the contact time of parts that start apart).
    pub fn new(case: &LoadedCase, particles: &ParticleView) -> Result<(Self, f64), SetupError> {
        let c = &case.case;
        Ok(match &c.metrics {
            MetricsSettings::DebrisCloud(m) => {
                let (pi, ti) = (part(case, &m.projectile)?, part(case, &m.target)?);
                let target = &c.parts[ti];
                let [front_face, rear_face] = axial_extent(&target.shape, m.axis);
                let speed = c.parts[pi].velocity[m.axis.index()].abs();
                let centre = shape_centre(&c.parts[pi].shape);
                let others: Vec<usize> = (0..3).filter(|&k| k != m.axis.index()).collect();
                let geometry = PlateGeometry {
                    axis: m.axis,
                    front_face,
                    rear_face,
                    areal_density: case.material_of(ti).density * (rear_face - front_face),
                    impact_speed: speed,
                    center: [centre[others[0]], centre[others[1]]],
                    spacing: case.part_spacing(ti),
                };
                let fraction = symmetry_fraction(case, m.axis, centre);
                let contact = m
                    .contact_time
                    .unwrap_or_else(|| contact_time(particles, case, pi, ti, m.axis));
                let measurement = Measurement::Debris {
                    settings: m.clone(),
                    geometry,
                    fraction,
                    previous: None,
                    at_measure: None,
                    contact_s: contact,
                    planes: mirror_planes(case),
                    part_names: c.parts.iter().map(|p| p.name.clone()).collect(),
                    fragments: None,
                };
                (measurement, contact)
            }
            MetricsSettings::Whipple(m) => {
                let tracker = whipple_tracker(case)?
                    .ok_or_else(|| setup_error(case, "the Whipple metrics found no tracker"))?;
                let (pi, bi) = (part(case, &m.projectile)?, part(case, &m.bumper)?);
                let contact = contact_time(particles, case, pi, bi, m.axis);
                (Measurement::Whipple(Box::new(tracker)), contact)
            }
            MetricsSettings::Shock(m) => {
                let (fi, ti) = (part(case, &m.flyer)?, part(case, &m.target)?);
                let extent = axial_extent(&c.parts[ti].shape, m.axis);
                let contact = m
                    .contact_time
                    .unwrap_or_else(|| contact_time(particles, case, fi, ti, m.axis));
                (
                    Measurement::Shock(ShockTracker::new(
                        m.axis,
                        ti as u16,
                        extent,
                        case.part_spacing(ti),
                    )),
                    contact,
                )
            }
            MetricsSettings::WaveSpeed(m) => {
                let bi = part(case, &m.part)?;
                let pulse = c.parts[bi].velocity_pulse.as_ref().ok_or_else(|| {
                    setup_error(
                        case,
                        format!("part `{}` has no velocity_pulse to track", m.part),
                    )
                })?;
                let extent = axial_extent(&c.parts[bi].shape, m.axis);
                let tracker = WaveTracker::new(
                    m.axis,
                    Some(bi as u16),
                    extent,
                    pulse.center,
                    pulse.width,
                    case.part_spacing(bi),
                );
                (Measurement::Wave(tracker), 0.0)
            }
            other => {
                return Err(setup_error(
                    case,
                    format!("metrics kind {other:?} is not an SPH measurement"),
                ));
            }
        })
    }

    /// Brings a measurement restored from a checkpoint at `now` (s) in line with this
    /// run's measurement time `at` (s), which a restart may move (`time.measure`, or the
    /// `time.end` that caps it). `taken_at` is the measurement time (s) of the restored
    /// measurement if the checkpoint had taken it. Returns whether the measurement
    /// stands as restored: taken at `at` already. Otherwise it is to be taken at `at`,
    /// and one taken at another time is dropped. A measurement time that the checkpoint
    /// has passed without measuring there is an error.
    pub fn resume(
        &mut self,
        taken_at: Option<f64>,
        at: f64,
        now: f64,
        eps: f64,
    ) -> Result<bool, String> {
        match taken_at {
            Some(t) if (t - at).abs() <= eps => Ok(true),
            _ if at >= now - eps => {
                if let Measurement::Debris {
                    at_measure,
                    fragments,
                    ..
                } = self
                {
                    *at_measure = None;
                    *fragments = None;
                }
                Ok(false)
            }
            _ => Err(format!(
                "the measurement time t = {at:e} s (first contact + time.measure, at most \
                 time.end) lies before the checkpoint's t = {now:e} s, which did not \
                 measure there: restart from an earlier checkpoint or measure later"
            )),
        }
    }

    /// Debris: the cloud at a ParaView frame before the measurement time, kept for the
    /// dz/dt cross-check of the front speed. Whipple: the holes and clouds of the frame.
    pub fn at_frame(&mut self, view: &ParticleView) {
        if let Measurement::Whipple(t) = self {
            t.record(view);
        } else if let Measurement::Debris {
            settings,
            geometry,
            fraction,
            previous,
            at_measure: None,
            ..
        } = self
        {
            *previous = Some(Box::new(debris_cloud(view, geometry, settings, *fraction)));
        }
    }

    /// Debris: the cloud, crater and their sensitivity at the measurement time.
    /// Whipple: its last frame.
    pub fn at_measure_time(&mut self, view: &ParticleView) {
        if let Measurement::Whipple(t) = self {
            t.record(view);
            t.measure_sensitivity(view);
        } else if let Measurement::Debris {
            settings,
            geometry,
            fraction,
            at_measure,
            planes,
            part_names,
            fragments: cloud_fragments,
            ..
        } = self
        {
            *at_measure = Some(Box::new((
                debris_cloud(view, geometry, settings, *fraction),
                sensitivity(view, geometry, settings, *fraction),
            )));
            let all: Vec<usize> = (0..view.len())
                .filter(|&i| view.position[i].iter().all(|c| c.is_finite()))
                .collect();
            let mut summary = fragments(view, &all, planes, part_names);
            let (a, rear) = (geometry.axis.index(), geometry.rear_face);
            summary.fragments.retain(|f| f.centre_m[a] > rear);
            *cloud_fragments = Some(Box::new(summary));
        }
    }

    /// The metrics measured, with their details added to `report`.
    pub fn finish(&self, report: &mut MetricsReport) -> BTreeMap<String, f64> {
        let mut metrics = BTreeMap::new();
        match self {
            Measurement::Debris {
                previous,
                at_measure,
                geometry,
                contact_s,
                fragments,
                ..
            } => {
                if let Some(f) = fragments {
                    f.insert_into(&mut metrics);
                    report.fragments = Some(f.as_ref().clone());
                }
                if let Some(measured) = at_measure {
                    let (m, table) = measured.as_ref();
                    metrics.extend(m.to_map());
                    if let Some(v) = mean_front_speed_km_s(m, geometry, *contact_s) {
                        metrics.insert(DEBRIS_CLOUD_MEAN_FRONT_VELOCITY_KM_S.to_owned(), v);
                    }
                    report.add_debris_details(m);
                    report.sensitivity = Some(table.clone());
                    if let Some(v) = previous.as_ref().and_then(|p| front_speed_km_s(p, m)) {
                        report.add_diagnostic("debris_cloud_front_speed_dzdt_km_s", v);
                    }
                }
            }
            Measurement::Shock(tracker) => match tracker.finish() {
                Ok(m) => {
                    metrics.extend(m.to_map());
                    report.add_shock_details(&m);
                }
                Err(e) => report.unavailable.push(format!("shock: {e}")),
            },
            Measurement::Wave(tracker) => match tracker.finish() {
                Ok(m) => {
                    metrics.extend(m.to_map());
                    report.add_wave_details(&m);
                }
                Err(e) => report.unavailable.push(format!("wave: {e}")),
            },
            Measurement::Whipple(tracker) => {
                metrics.extend(tracker.to_map());
                report.verdict = tracker.verdict();
                report.fragments = tracker.fragments().cloned();
                if let Some(p) = tracker.perforation() {
                    report.add_diagnostic("rear_wall_columns_judged", p.columns as f64);
                    report.add_diagnostic("rear_wall_open_columns", p.open_columns as f64);
                    report.add_diagnostic(
                        "rear_wall_detached_spall_particles",
                        p.detached_spall_particles as f64,
                    );
                }
                if let Some(f) = tracker.fragments() {
                    report.add_diagnostic("fragments_time_us", f.time_s * 1e6);
                }
                report.sensitivity = Some(tracker.sensitivity());
                if let Some(p) = tracker.primary() {
                    report.add_diagnostic(
                        "primary_cloud_mass_g",
                        p.mass_kg / tracker.symmetry_fraction() * 1e3,
                    );
                }
                for s in tracker.holes() {
                    let t = s.time_s * 1e6;
                    for (name, hole) in [
                        ("bumper_hole", &s.bumper),
                        ("bumper_hole_projected", &s.bumper_projected),
                        ("rear_wall_hole", &s.rear_wall),
                        ("rear_wall_hole_projected", &s.rear_wall_projected),
                    ] {
                        if let Some(d) = hole.diameter_mm {
                            report.add_diagnostic(format!("{name}_diameter_mm_at_{t:.1}_us"), d);
                        }
                    }
                }
            }
        }
        metrics
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wave() -> Measurement {
        Measurement::Wave(WaveTracker::new(Axis::X, None, [0.0, 1.0], 0.1, 0.05, 0.01))
    }

    #[test]
    fn a_restart_keeps_retakes_or_refuses_a_measurement_by_its_time() {
        let eps = 1e-15;
        // Taken at the time this run measures at: it stands.
        assert!(wave().resume(Some(2e-6), 2e-6, 3e-6, eps).unwrap());
        // Taken at 2 µs, this run measures at 5 µs, after the checkpoint: taken again.
        assert!(!wave().resume(Some(2e-6), 5e-6, 3e-6, eps).unwrap());
        // Not taken, measured later: taken when the run gets there.
        assert!(!wave().resume(None, 5e-6, 3e-6, eps).unwrap());
        // Measured at 1 µs, which the checkpoint at 3 µs passed without measuring (taken
        // or not, at another time): refused.
        for taken in [None, Some(2e-6)] {
            let e = wave().resume(taken, 1e-6, 3e-6, eps).unwrap_err();
            assert!(e.contains("earlier checkpoint"), "{e}");
        }
    }
}
