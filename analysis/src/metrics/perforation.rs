//! The rear wall's verdict (docs/reference.md, "Rear-wall perforation"): NASA's failure
//! criterion for a Whipple shield is a through-hole or a through-crack in the rear wall,
//! or spall detached from its back face.
//!
//! The rule, resolution-aware (w the wall's particle spacing, σ₀ = ρ₀ t₀ its
//! undisturbed areal density):
//!
//! 1. **Intact material**: the wall's particles that have not failed (no spall, no
//!    damage failure), and of them the most massive connected piece (particles closer
//!    than `h_i + h_j` linked, as for the holes). A failed particle is a crack; a broken
//!    off fragment is not wall.
//! 2. **Areal density**: the SPH sum of the intact material projected onto the plane,
//!    `σ(x) = Σ_j m_j W₂(|x − x_j|, h_j)` with `W₂` the 2D cubic spline (support 2h,
//!    normalisation 10/(7π h²); Monaghan 1992, "Smoothed particle hydrodynamics",
//!    ARA&A 30, 543), the images beyond the symmetry planes included. On an undisturbed
//!    lattice it is σ₀ to within a percent, and a stretched wall reads its thinning
//!    (σ₀/(1 + ε)²) rather than the aliasing of particle columns in bins.
//! 3. **Judged points**: the column centres of a square grid of side w, the impact point
//!    on a grid corner, inside the wall's footprint (the in-plane extent of its SPH part
//!    at t = 0) and at least 2 h_max from its edges other than symmetry planes (where
//!    the kernel sum would be short of neighbours; in a coupled run the FE beyond holds
//!    the plate).
//! 4. **Open point**: `σ < ` [`OPEN_FRACTION`] `· σ₀`. A through-hole opens a point once
//!    its radius is about h; a through-crack of failed particles once it is three
//!    spacings wide (one or two spacings of failed material leave kernel neighbours on
//!    both sides of every point: below the resolution). The remaining thickness of a
//!    point is `t₀ · σ/σ₀`; `rear_wall_min_remaining_thickness_mm` is its smallest value.
//! 5. **Detached spall**: a wall particle that is not intact material, lies beyond the
//!    back face of its column (a bin of side 2w) by more than its kernel support 2h (so
//!    it no longer interacts with the wall) and moves away from it (axial velocity
//!    above the column's mass-mean). The back face of a column is half a spacing beyond
//!    its outermost intact particle, or the original rear face where the column holds
//!    none. `rear_wall_detached_spall_mass_g` is their mass in the full body.
//! 6. **Verdict**: `rear_wall_perforated` when any judged point is open or any spall is
//!    detached.
//!
//! The rule was set before any run was judged with it; nothing in it is tuned on the
//! Airbus tests.
use std::collections::HashMap;

use serde::{Deserialize, Serialize};

use super::debris::PlateGeometry;
use super::fragments::MirrorPlane;
use super::pieces::largest_connected_piece;
use super::plane_axes;
use crate::ParticleView;

/// Side of the columns that give the back face for the spall rule, in particle spacings.
pub const COLUMN_SPACINGS: f64 = 2.0;
/// Intact areal density, as a fraction of the undisturbed wall's, below which a point
/// is open.
pub const OPEN_FRACTION: f64 = 0.25;

/// The rear wall's state at one frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Perforation {
    /// Frame time (s).
    pub time_s: f64,
    /// Points judged (inside the footprint).
    pub columns: usize,
    /// Open points among them.
    pub open_columns: usize,
    /// Open area in the full body, w² per open point (mm²).
    pub open_area_mm2: f64,
    /// Smallest remaining thickness of a judged point (mm); `None` without one.
    pub min_remaining_thickness_mm: Option<f64>,
    /// Mass of the detached spall in the full body (g).
    pub detached_spall_mass_g: f64,
    /// Detached spall particles (model).
    pub detached_spall_particles: usize,
}

impl Perforation {
    /// NASA's failure: a through-hole or crack (an open column), or detached spall.
    pub fn perforated(&self) -> bool {
        self.open_columns > 0 || self.detached_spall_particles > 0
    }
}

/// What the column grid holds of the intact wall.
#[derive(Clone, Copy, Default)]
struct Column {
    mass: f64,
    axial_momentum: f64,
    /// Outermost intact particle along the axis (m).
    back: f64,
}

/// The rear wall's perforation state at `view`: `wall` its geometry, `part` its SPH part,
/// `footprint` the in-plane extent `[min, max]` of that part at t = 0 (axes as
/// [`plane_axes`]), `planes` the model's symmetry planes, `symmetry_fraction` its share
/// of the plane.
pub fn perforation(
    view: &ParticleView,
    wall: &PlateGeometry,
    part: u16,
    footprint: [[f64; 2]; 2],
    planes: &[MirrorPlane],
    symmetry_fraction: f64,
) -> Perforation {
    let a = wall.axis.index();
    let [p0, p1] = plane_axes(wall.axis);
    let side = COLUMN_SPACINGS * wall.spacing;
    let bin = |x: &[f64; 3]| {
        [
            ((x[p0] - wall.center[0]) / side).floor() as i64,
            ((x[p1] - wall.center[1]) / side).floor() as i64,
        ]
    };
    let finite = |i: usize| view.position[i].iter().all(|c| c.is_finite()) && view.mass[i] > 0.0;
    let own: Vec<usize> = (0..view.len())
        .filter(|&i| view.part[i] == part && finite(i))
        .collect();
    let sound: Vec<usize> = own.iter().copied().filter(|&i| !view.failed[i]).collect();
    let intact = largest_connected_piece(view, &sound);
    let mut columns: HashMap<[i64; 2], Column> = HashMap::new();
    for &i in &intact {
        let c = columns.entry(bin(&view.position[i])).or_insert(Column {
            back: f64::NEG_INFINITY,
            ..Column::default()
        });
        c.mass += view.mass[i];
        c.axial_momentum += view.mass[i] * view.velocity[i][a];
        c.back = c.back.max(view.position[i][a]);
    }
    let mirrors: Vec<(usize, f64)> = planes
        .iter()
        .filter_map(|p| {
            let k = [p0, p1].iter().position(|&a| a == p.axis)?;
            Some((k, p.position))
        })
        .collect();
    let projected = Projection::new(view, &intact, [p0, p1], &mirrors);
    let mut state = judge_points(wall, footprint, &mirrors, symmetry_fraction, &projected);
    state.time_s = view.time;
    let mut is_intact = vec![false; view.len()];
    for &i in &intact {
        is_intact[i] = true;
    }
    let mut spall_mass = 0.0;
    for &i in own.iter().filter(|&&i| !is_intact[i]) {
        let column = columns.get(&bin(&view.position[i]));
        let (face, speed) = match column {
            Some(c) => (c.back + 0.5 * wall.spacing, c.axial_momentum / c.mass),
            None => (wall.rear_face, 0.0),
        };
        let support = 2.0 * view.smoothing_length[i].max(0.0);
        if view.position[i][a] > face + support && view.velocity[i][a] > speed {
            spall_mass += view.mass[i];
            state.detached_spall_particles += 1;
        }
    }
    state.detached_spall_mass_g = spall_mass / symmetry_fraction * 1e3;
    state
}

/// The intact material's in-plane positions (with their images beyond the symmetry
/// planes), masses and smoothing lengths, in a cell grid of side 2 h_max.
struct Projection {
    points: Vec<([f64; 2], f64, f64)>,
    cells: HashMap<[i64; 2], Vec<usize>>,
    cell: f64,
    h_max: f64,
}

impl Projection {
    fn new(
        view: &ParticleView,
        intact: &[usize],
        axes: [usize; 2],
        mirrors: &[(usize, f64)],
    ) -> Self {
        let h_max = intact
            .iter()
            .map(|&i| view.smoothing_length[i])
            .filter(|h| h.is_finite())
            .fold(0.0, f64::max);
        let mut points = Vec::new();
        for &i in intact {
            let (m, h) = (view.mass[i], view.smoothing_length[i]);
            if !(h.is_finite() && h > 0.0) {
                continue;
            }
            let x = [view.position[i][axes[0]], view.position[i][axes[1]]];
            // Every image within reach: the subsets of the planes it is near.
            let near: Vec<&(usize, f64)> = mirrors
                .iter()
                .filter(|(k, at)| (x[*k] - at).abs() < 2.0 * h)
                .collect();
            for subset in 0..(1usize << near.len()) {
                let mut y = x;
                for (b, (k, at)) in near.iter().enumerate() {
                    if subset & (1 << b) != 0 {
                        y[*k] = 2.0 * at - y[*k];
                    }
                }
                points.push((y, m, h));
            }
        }
        let cell = (2.0 * h_max).max(f64::MIN_POSITIVE);
        let mut cells: HashMap<[i64; 2], Vec<usize>> = HashMap::new();
        for (n, (y, _, _)) in points.iter().enumerate() {
            cells.entry(Self::key(*y, cell)).or_default().push(n);
        }
        Self {
            points,
            cells,
            cell,
            h_max,
        }
    }

    fn key(y: [f64; 2], cell: f64) -> [i64; 2] {
        y.map(|c| (c / cell).floor() as i64)
    }

    /// The areal density σ(x) (kg/m²): Σ m W₂(r, h), W₂ the 2D cubic spline.
    fn areal_density(&self, x: [f64; 2]) -> f64 {
        let [cx, cy] = Self::key(x, self.cell);
        let mut sigma = 0.0;
        for dx in -1..=1 {
            for dy in -1..=1 {
                let Some(list) = self.cells.get(&[cx + dx, cy + dy]) else {
                    continue;
                };
                for &n in list {
                    let (y, m, h) = self.points[n];
                    let q = (x[0] - y[0]).hypot(x[1] - y[1]) / h;
                    sigma += m * cubic_spline_2d(q) / (h * h);
                }
            }
        }
        sigma
    }
}

/// The 2D cubic spline W₂(q) h² (support q < 2), normalised: ∫ W₂ dA = 1.
fn cubic_spline_2d(q: f64) -> f64 {
    let norm = 10.0 / (7.0 * std::f64::consts::PI);
    if q < 1.0 {
        norm * (1.0 - 1.5 * q * q + 0.75 * q * q * q)
    } else if q < 2.0 {
        norm * 0.25 * (2.0 - q).powi(3)
    } else {
        0.0
    }
}

/// Judges the points of the grid of side w inside `footprint` (away from its edges
/// that are not symmetry planes): open ones, the open area, the smallest remaining
/// thickness.
fn judge_points(
    wall: &PlateGeometry,
    footprint: [[f64; 2]; 2],
    mirrors: &[(usize, f64)],
    symmetry_fraction: f64,
    projected: &Projection,
) -> Perforation {
    let w = wall.spacing;
    let tie = 1e-9 * w;
    let is_mirror = |k: usize, at: f64| {
        mirrors
            .iter()
            .any(|&(m, p)| m == k && (p - at).abs() <= tie)
    };
    let range = |k: usize| {
        let edge = |at: f64| {
            if is_mirror(k, at) {
                0.0
            } else {
                2.0 * projected.h_max
            }
        };
        let lo = footprint[0][k] + edge(footprint[0][k]) - wall.center[k];
        let hi = footprint[1][k] - edge(footprint[1][k]) - wall.center[k];
        (
            ((lo - tie) / w - 0.5).ceil() as i64,
            ((hi + tie) / w - 0.5).floor() as i64,
        )
    };
    let ((x0, x1), (y0, y1)) = (range(0), range(1));
    let mut state = Perforation::default();
    let (mut thinnest, mut open) = (f64::INFINITY, 0usize);
    if wall.areal_density > 0.0 {
        for ix in x0..=x1 {
            for iy in y0..=y1 {
                let x = [
                    wall.center[0] + (ix as f64 + 0.5) * w,
                    wall.center[1] + (iy as f64 + 0.5) * w,
                ];
                let share = projected.areal_density(x) / wall.areal_density;
                thinnest = thinnest.min(share);
                if share < OPEN_FRACTION {
                    open += 1;
                }
                state.columns += 1;
            }
        }
    }
    state.open_columns = open;
    state.open_area_mm2 = open as f64 * w * w / symmetry_fraction * 1e6;
    state.min_remaining_thickness_mm =
        (state.columns > 0).then(|| thinnest * wall.thickness() * 1e3);
    state
}

#[cfg(test)]
#[path = "perforation_tests.rs"]
mod tests;
