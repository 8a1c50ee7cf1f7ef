//! The Whipple holes with the FE material counted: a hole that reaches past a plate's
//! SPH zone into its hybrid ring (or its plain FE) is measured on all the plate's
//! material left standing, not on its particles alone.
//!
//! The SPH participant measures the holes (docs/reference.md, "Crater / hole diameter") on
//! the plate's own particles, frame by frame; there an element that did not fail counts
//! as empty. After the run this measures them again over the frames both partners
//! wrote at the same times (`sph/particles.pvd`, `fem/fem.pvd`), with each standing
//! element of the plate (its centre inside the plate's original slab at t = 0, any FE
//! part) added as material points of the plate's SPH part:
//!
//! - each element is cut into n₁ × n₂ × n₃ cells in its parametric cube, nᵢ the ceiling
//!   of its edge length along ξᵢ at t = 0 over the plate's particle spacing, so the
//!   points lie no farther apart than the particles and the metric's annuli (one spacing
//!   wide) see a smooth areal density;
//! - a point sits at its cell's centre ξ, at x(ξ) = Σₐ Nₐ(ξ) xₐ of the element's nodes
//!   in the frame, with the mass ρ₀ |J(ξ)| Δξ₁Δξ₂Δξ₃ of its cell at t = 0 (the midpoint
//!   rule: exact for a parallelepiped, and the element's mass ρ₀V₀ for any hex to the
//!   rule's order);
//! - its smoothing length, which links it to its neighbours in the metric's connected
//!   pieces, is 1.2 times the largest cell edge, the SPH parts' `h_factor` on their
//!   spacing.
//!
//! Eroded and converted elements (`eroded` = 1 in the frame) are not counted: their
//! particles are in the SPH frame. Where no element is reached, the holes are those of
//! the particles alone (the SPH zone holds the hole), to the frames' printed digits.
use std::collections::BTreeMap;
use std::path::Path;

use hvi_analysis::ParticleView;
use hvi_analysis::metrics::SensitivityTable;
use hvi_analysis::metrics::debris::PlateGeometry;
use hvi_case::{Axis, LoadedCase, MetricsSettings, Shape};
use hvi_plot::vtk::{Frame, PvdEntry, read_frame, read_pvd};

use crate::partner::CouplerError;

/// The SPH parts' smoothing length over their spacing (`sph.h_factor` of the cases).
const POINT_H_FACTOR: f64 = 1.2;

/// An element's material points in its parametric cube, fixed at t = 0.
struct ElementPoints {
    element: usize,
    part: u16,
    /// (ξ, mass in kg) per point.
    points: Vec<([f64; 3], f64)>,
    smoothing_length: f64,
}

fn plot_error(e: hvi_plot::PlotError) -> CouplerError {
    CouplerError::Setup(e.to_string())
}

/// The eight corners of a frame's cell `cell` (its point indices): node positions (m).
fn corners(frame: &Frame, cell: &[usize]) -> Option<[[f64; 3]; 8]> {
    let mut x = [[0.0; 3]; 8];
    if cell.len() != 8 {
        return None;
    }
    for (a, &n) in cell.iter().enumerate() {
        x[a] = *frame.points.get(n)?;
    }
    Some(x)
}

fn interpolate(x: &[[f64; 3]; 8], xi: [f64; 3]) -> [f64; 3] {
    let n = hvi_fem_solver::hex8::shape_functions(xi);
    std::array::from_fn(|k| (0..8).map(|a| n[a] * x[a][k]).sum())
}

/// The material points of every element of `initial` (the FE frame at t = 0) whose
/// centre lies in one of `plates`' original slabs, with `density` (kg/m³) per cell.
fn element_points(
    initial: &Frame,
    density: &[f64],
    plates: &[(&PlateGeometry, u16); 2],
) -> Vec<ElementPoints> {
    let mut out = Vec::new();
    for (e, cell) in initial.cells().enumerate() {
        let Some(x) = corners(initial, cell) else {
            continue;
        };
        let centre = interpolate(&x, [0.0; 3]);
        let Some(&(plate, part)) = plates.iter().find(|(g, _)| {
            let z = centre[g.axis.index()];
            z > g.front_face && z < g.rear_face
        }) else {
            continue;
        };
        let spacing = plate.spacing;
        let edge = |k: usize| {
            let (mut lo, mut hi) = ([0.0; 3], [0.0; 3]);
            lo[k] = -1.0;
            hi[k] = 1.0;
            let (a, b) = (interpolate(&x, lo), interpolate(&x, hi));
            (0..3).map(|d| (b[d] - a[d]).powi(2)).sum::<f64>().sqrt()
        };
        let lengths = [edge(0), edge(1), edge(2)];
        let cuts = lengths.map(|l| ((l / spacing).ceil() as usize).clamp(1, 64));
        let step = [0, 1, 2].map(|k| 2.0 / cuts[k] as f64);
        let rho = density.get(e).copied().unwrap_or(0.0);
        let mut points = Vec::with_capacity(cuts.iter().product());
        for i in 0..cuts[0] {
            for j in 0..cuts[1] {
                for k in 0..cuts[2] {
                    let xi = [
                        -1.0 + (i as f64 + 0.5) * step[0],
                        -1.0 + (j as f64 + 0.5) * step[1],
                        -1.0 + (k as f64 + 0.5) * step[2],
                    ];
                    let volume = hvi_fem_solver::hex8::jacobian_determinant(&x, xi).abs()
                        * step[0]
                        * step[1]
                        * step[2];
                    points.push((xi, rho * volume));
                }
            }
        }
        let largest = (0..3)
            .map(|k| lengths[k] / cuts[k] as f64)
            .fold(0.0, f64::max);
        out.push(ElementPoints {
            element: e,
            part,
            points,
            smoothing_length: POINT_H_FACTOR * largest,
        });
    }
    out
}

/// Each FE element's density ρ₀ (kg/m³) from its part's material.
fn element_densities(loaded: &LoadedCase, initial: &Frame) -> Result<Vec<f64>, CouplerError> {
    let fem = loaded.case.fem.as_ref();
    let densities: Vec<f64> = fem
        .map(|f| {
            f.parts
                .iter()
                .map(|p| loaded.materials.get(&p.material).map_or(0.0, |m| m.density))
                .collect()
        })
        .unwrap_or_default();
    let parts = initial.cell_array("part").ok_or_else(|| {
        CouplerError::Setup(format!("{}: no `part` cell array", initial.path.display()))
    })?;
    Ok((0..parts.len())
        .map(|e| {
            densities
                .get(parts.get(e, 0) as usize)
                .copied()
                .unwrap_or(0.0)
        })
        .collect())
}

/// The frames both partners wrote at the same times: (SPH, FE) pairs, in time order.
fn common_frames(sph: &[PvdEntry], fe: &[PvdEntry], t_end: f64) -> Vec<(PvdEntry, PvdEntry)> {
    let tolerance = 1e-8 * t_end.abs().max(f64::MIN_POSITIVE);
    sph.iter()
        .filter_map(|s| {
            fe.iter()
                .find(|f| (f.time - s.time).abs() <= tolerance)
                .map(|f| (s.clone(), f.clone()))
        })
        .collect()
}

/// A frame's particles plus the standing elements' material points, as the fields the
/// hole metrics read (position, part, mass, smoothing length, velocity).
#[derive(Default)]
struct Material {
    part: Vec<u16>,
    position: Vec<[f64; 3]>,
    velocity: Vec<[f64; 3]>,
    mass: Vec<f64>,
    smoothing_length: Vec<f64>,
}

impl Material {
    fn particles(frame: &Frame) -> Result<Self, CouplerError> {
        let array = |name: &str| {
            frame.point_array(name).ok_or_else(|| {
                CouplerError::Setup(format!("{}: no `{name}` point array", frame.path.display()))
            })
        };
        let (part, mass, h, v) = (
            array("part_id")?,
            array("mass")?,
            array("smoothing_length")?,
            array("velocity")?,
        );
        let n = frame.points.len();
        Ok(Self {
            part: (0..n).map(|i| part.get(i, 0) as u16).collect(),
            position: frame.points.clone(),
            velocity: (0..n)
                .map(|i| [v.get(i, 0), v.get(i, 1), v.get(i, 2)])
                .collect(),
            mass: (0..n).map(|i| mass.get(i, 0)).collect(),
            smoothing_length: (0..n).map(|i| h.get(i, 0)).collect(),
        })
    }

    /// Adds the points of the elements of `elements` that stand in `frame`.
    fn add_elements(&mut self, frame: &Frame, elements: &[ElementPoints]) {
        let eroded = frame.cell_array("eroded");
        let cells: Vec<&[usize]> = frame.cells().collect();
        for e in elements {
            if eroded.is_some_and(|a| e.element < a.len() && a.get(e.element, 0) != 0.0) {
                continue;
            }
            let Some(x) = cells.get(e.element).and_then(|c| corners(frame, c)) else {
                continue;
            };
            for &(xi, m) in &e.points {
                self.part.push(e.part);
                self.position.push(interpolate(&x, xi));
                self.velocity.push([0.0; 3]);
                self.mass.push(m);
                self.smoothing_length.push(e.smoothing_length);
            }
        }
    }
}

/// Calls `take` with the frame at `time` (s): the particles of `particles` with the
/// points of `elements` that stand in `fe`.
fn with_frame(
    time: f64,
    particles: &Frame,
    fe: &Frame,
    elements: &[ElementPoints],
    take: impl FnOnce(&ParticleView),
) -> Result<(), CouplerError> {
    let mut material = Material::particles(particles)?;
    material.add_elements(fe, elements);
    let n = material.mass.len();
    let (zeros, ids, failed) = (vec![0.0; n], vec![0u32; n], vec![false; n]);
    take(&ParticleView {
        time,
        id: &ids,
        part: &material.part,
        position: &material.position,
        velocity: &material.velocity,
        mass: &material.mass,
        density: &zeros,
        smoothing_length: &material.smoothing_length,
        pressure: &zeros,
        von_mises: &zeros,
        plastic_strain: &zeros,
        internal_energy: &zeros,
        temperature: &zeros,
        damage: &zeros,
        failed: &failed,
    });
    Ok(())
}

/// How far a plate's SPH part reaches from the impact axis in every direction of the
/// model (m): to the nearest edge of its box, leaving out the sides through the axis
/// (the symmetry planes of a quarter model); a cylinder's or sphere's radius.
fn zone_reach(shape: &Shape, plate: &PlateGeometry) -> f64 {
    let axes: [usize; 2] = match plate.axis {
        Axis::X => [1, 2],
        Axis::Y => [0, 2],
        Axis::Z => [0, 1],
    };
    let tiny = 1e-9 * plate.spacing;
    match shape {
        Shape::Box { min, max } => axes
            .iter()
            .zip(plate.center)
            .flat_map(|(&k, c)| [max[k] - c, c - min[k]])
            .filter(|&d| d > tiny)
            .fold(f64::INFINITY, f64::min),
        Shape::Cylinder { radius, .. } | Shape::Sphere { radius, .. } => *radius,
    }
}

/// Whether a hole that the particles measured (`metrics`, the particle side's) comes
/// within two spacings of the edge of its plate's SPH part, where FE material may stand
/// in the hole's way; a plate without a hole metric counts as reaching. Inside that
/// margin the elements, which lie beyond the edge, change neither the annuli up to the
/// hole's edge nor the open bins round the axis, so the particles' holes stand.
pub fn reaches_past_sph_zones(loaded: &LoadedCase, metrics: &BTreeMap<String, f64>) -> bool {
    let Ok(Some(tracker)) = hvi_analysis::whipple_tracker(loaded) else {
        return false;
    };
    let MetricsSettings::Whipple(m) = &loaded.case.metrics else {
        return false;
    };
    [("bumper_hole", &m.bumper), ("rear_wall_hole", &m.rear_wall)]
        .into_iter()
        .zip(tracker.plates())
        .any(|((prefix, part), (plate, _))| {
            let Some(shape) = loaded.part_index(part).map(|i| &loaded.case.parts[i].shape) else {
                return true;
            };
            if !metrics.contains_key(&format!("{prefix}_diameter_mm")) {
                return true;
            }
            let radius = metrics
                .iter()
                .filter(|(k, _)| {
                    k.starts_with(prefix)
                        && (k.ends_with("diameter_mm") || k.ends_with("max_extent_mm"))
                })
                .map(|(_, v)| 0.5e-3 * v)
                .fold(0.0, f64::max);
            radius >= zone_reach(shape, plate) - 2.0 * plate.spacing
        })
}

/// The hole metrics by name, and their sensitivity to the hole settings.
pub type StandingHoles = (BTreeMap<String, f64>, SensitivityTable);

/// The Whipple hole metrics (`bumper_hole_*`, `rear_wall_hole_*`) of the run in `out`
/// with the plates' standing FE material counted, and their sensitivity to the hole
/// settings at the last frame; `None` when the case has no Whipple metrics or no FE
/// model, or the run wrote no frames at common times.
pub fn measure(loaded: &LoadedCase, out: &Path) -> Result<Option<StandingHoles>, CouplerError> {
    let Some(mut tracker) =
        hvi_analysis::whipple_tracker(loaded).map_err(|e| CouplerError::Setup(e.to_string()))?
    else {
        return Ok(None);
    };
    let (sph_pvd, fe_pvd) = (
        out.join("sph").join("particles.pvd"),
        out.join("fem").join("fem.pvd"),
    );
    if loaded.case.fem.is_none() || !sph_pvd.is_file() || !fe_pvd.is_file() {
        return Ok(None);
    }
    let fe_entries = read_pvd(&fe_pvd).map_err(plot_error)?;
    let pairs = common_frames(
        &read_pvd(&sph_pvd).map_err(plot_error)?,
        &fe_entries,
        loaded.case.time.end,
    );
    // The elements' reference geometry and masses come from the structure's first
    // frame, t = 0.
    let (Some(first_fe), false) = (fe_entries.first(), pairs.is_empty()) else {
        return Ok(None);
    };
    let initial = read_frame(&first_fe.file, Some(&["part", "eroded"])).map_err(plot_error)?;
    let density = element_densities(loaded, &initial)?;
    let elements = element_points(&initial, &density, &tracker.plates());
    for (k, (sph, fe)) in pairs.iter().enumerate() {
        let particles = read_frame(
            &sph.file,
            Some(&["part_id", "mass", "smoothing_length", "velocity"]),
        )
        .map_err(plot_error)?;
        let fe_frame = read_frame(&fe.file, Some(&["eroded"])).map_err(plot_error)?;
        with_frame(sph.time, &particles, &fe_frame, &elements, |view| {
            tracker.record(view);
            if k + 1 == pairs.len() {
                tracker.measure_sensitivity(view);
            }
        })?;
    }
    let holes = tracker
        .to_map()
        .into_iter()
        .filter(|(k, _)| k.starts_with("bumper_hole") || k.starts_with("rear_wall_hole"))
        .collect();
    Ok(Some((holes, tracker.hole_sensitivity().clone())))
}

#[cfg(test)]
mod tests;
