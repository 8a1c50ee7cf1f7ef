//! Debris-cloud and crater metrics of docs/reference.md ("Metric definitions").
//!
//! Definitions, with the choices made where docs/reference.md is silent:
//!
//! - **Debris**: every particle (all parts) whose axial coordinate is strictly greater
//!   than the plate's original rear face.
//! - **Mass quantiles** use the midpoint convention: with particles sorted by the
//!   coordinate and cumulative mass `C_i = Σ_{j<i} m_j + m_i/2`, the quantile at `q` is
//!   interpolated linearly in `C` at `q·M` (clamped to the extreme particles), so a
//!   uniform distribution's quantile is exact and one stray particle cannot define the
//!   front.
//! - **Cloud front** `z_front`: the axial mass quantile at `1 − tail_fraction`.
//!   `debris_cloud_length_mm = z_front − rear_face`.
//! - **Front velocity**: mass-weighted mean axial velocity of the debris particles with
//!   `|z − z_front| ≤ h_i`, each particle's *own* smoothing length (a particle counts when
//!   the front lies within its smoothing length). If no particle qualifies (a gap at the
//!   front wider than h), the particle nearest to `z_front` along the axis is used and
//!   [`DebrisCloudMetrics::front_samples`] is 1.
//! - **Maximum diameter**: twice the radial mass quantile at `1 − tail_fraction`, radius
//!   measured from the impact axis (the line through [`PlateGeometry::center`] along
//!   the axis). A quarter model has the same radial distribution as the full one, so no
//!   symmetry scaling is needed.
//! - **Crater diameter**: material of all parts with `|z − z_mid| ≤ slab_half_width ·
//!   thickness`, binned into annuli `[k w, (k+1) w)` about the impact axis with `w` the
//!   particle spacing; areal density `σ_k = M_k / (symmetry_fraction · π w² (2k+1))`.
//!   The first annulus with `σ_k ≥ hole_density_threshold · areal_density` closes the
//!   hole; its radius is interpolated linearly between the centres of that annulus and
//!   the one inside it. If the innermost annulus already closes it the diameter is 0
//!   (no hole; note that a plug of material left on the axis also reads as 0). If no
//!   annulus closes it (plate gone) the metric is absent.
//! - **Plate of one part** ([`crater_of_part`], the Whipple holes): the slab material of
//!   that part only, and of it only the most massive connected piece, two particles
//!   being linked when closer than `h_i + h_j`. Fragments of the plate that have broken
//!   off and still cross its slab (near the axis an annulus is so small that two of
//!   them close it) are debris, not plate.
//! - **Equivalent diameter**: a square grid of bins of side `w` in the plane, with the
//!   impact point on a bin corner (so the bins of a quarter model never straddle a
//!   symmetry plane). A bin is open when its areal density `M/w²` is below the
//!   threshold. Open bins 4-connected to the (up to four) bins touching the impact point
//!   form the hole, within the bounding box of the slab material (clipped to
//!   ±[`MAX_GRID_HALF_BINS`] bins around the impact point); bins beyond the plate edge
//!   or open regions not connected to the impact point do not count.
//!   `A_open = n_open · w² / symmetry_fraction`, `D_eq = 2 √(A_open/π)`. The largest
//!   extent is `2 · (max distance of an open bin's centre from the impact point + w/2)`.
//! - **Mass–velocity distribution**: 50 bins of axial velocity over `[0, 1.1 · v_impact]`
//!   (under- and overflow kept apart), masses as full-model equivalents (model mass /
//!   symmetry_fraction); the fraction of debris mass with axial velocity above
//!   `0.9 · v_impact` (strictly greater).
//!
//! Empty debris (nothing past the rear face) or no slab material never panics: the
//! affected metrics are `None` in [`DebrisCloudMetrics`] and absent from its map; no map
//! value is ever NaN or infinite.

use std::collections::{BTreeMap, HashMap, HashSet, VecDeque};

use hvi_case::{Axis, DebrisCloudSettings};
use serde::{Deserialize, Serialize};

use super::pieces::largest_connected_piece;
use super::{MetricsError, is_positive, plane_axes, weighted_quantile};
use crate::ParticleView;

/// Metric names (docs/reference.md, metrics.json (schema)).
pub const DEBRIS_CLOUD_LENGTH_MM: &str = "debris_cloud_length_mm";
/// Metric name: mass-weighted mean axial velocity of the debris at the cloud front (km/s).
pub const DEBRIS_CLOUD_FRONT_VELOCITY_KM_S: &str = "debris_cloud_front_velocity_km_s";
/// The front's mean speed since first contact, see [`mean_front_speed_km_s`] (km/s).
pub const DEBRIS_CLOUD_MEAN_FRONT_VELOCITY_KM_S: &str = "debris_cloud_mean_front_velocity_km_s";
/// Metric name: twice the radial mass quantile of the debris at `1 − tail_fraction` (mm).
pub const DEBRIS_CLOUD_MAX_DIAMETER_MM: &str = "debris_cloud_max_diameter_mm";
/// Metric name: share of the debris mass with axial velocity above 0.9 · v_impact (–).
pub const MASS_FRACTION_ABOVE_90PCT_VELOCITY: &str = "mass_fraction_above_90pct_velocity";
/// Full-model equivalent debris mass (g); a sanity figure, not in docs/reference.md.
pub const DEBRIS_MASS_G: &str = "debris_mass_g";
/// Default prefix of the crater names: `crater_diameter_mm`, …
pub const CRATER_PREFIX: &str = "crater";

/// Number of bins of the mass–velocity histogram.
pub const HISTOGRAM_BINS: usize = 50;
/// Upper end of the histogram as a multiple of the impact speed.
pub const HISTOGRAM_MAX_FACTOR: f64 = 1.1;
/// Velocity fraction of the impact speed for `mass_fraction_above_90pct_velocity`.
pub const FAST_VELOCITY_FRACTION: f64 = 0.9;
/// Half-size, in bins, of the largest grid the open-area search uses.
pub const MAX_GRID_HALF_BINS: i64 = 2048;
/// Relative margin under the hole threshold within which an annulus or an open-area bin
/// counts as reaching it (closed): far above round-off and the frames' printed digits,
/// far below one particle's share of a bin.
const THRESHOLD_TIE: f64 = 1e-6;
/// Annuli beyond this index are ignored (a stray particle must not allocate gigabytes).
const MAX_ANNULI: usize = 1 << 22;

/// The plate whose rear face defines the debris and whose slab defines the crater.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlateGeometry {
    /// Impact axis; debris moves towards +axis.
    pub axis: Axis,
    /// Axial coordinate of the original front (impacted) face (m).
    pub front_face: f64,
    /// Axial coordinate of the original rear face (m); `rear_face > front_face`.
    pub rear_face: f64,
    /// Areal density of the undisturbed plate, ρ · thickness (kg/m²).
    pub areal_density: f64,
    /// Impact speed (m/s).
    pub impact_speed: f64,
    /// Impact point in the two other axes, ascending order (`z` axis → `[x, y]`,
    /// `x` → `[y, z]`, `y` → `[x, z]`) (m).
    pub center: [f64; 2],
    /// Particle spacing (m): width of the annuli and of the open-area bins.
    pub spacing: f64,
}

impl PlateGeometry {
    /// Plate thickness (m).
    pub fn thickness(&self) -> f64 {
        self.rear_face - self.front_face
    }

    /// Axial coordinate of the mid-plane (m).
    pub fn mid_plane(&self) -> f64 {
        0.5 * (self.front_face + self.rear_face)
    }

    /// Checks that the geometry and the symmetry fraction can define the metrics. The
    /// metric functions do not call it; with invalid input they return absent metrics.
    pub fn validate(&self, symmetry_fraction: f64) -> Result<(), MetricsError> {
        let bad = |name, message: String| Err(MetricsError::InvalidArgument { name, message });
        if !is_positive(self.thickness()) {
            return bad(
                "plate faces",
                format!(
                    "rear face {} must lie beyond front face {}",
                    self.rear_face, self.front_face
                ),
            );
        }
        if !is_positive(self.spacing) {
            return bad("spacing", format!("{} must be positive", self.spacing));
        }
        if !is_positive(self.areal_density) {
            return bad(
                "areal density",
                format!("{} must be positive", self.areal_density),
            );
        }
        if !is_positive(self.impact_speed) {
            return bad(
                "impact speed",
                format!("{} must be positive", self.impact_speed),
            );
        }
        if !(symmetry_fraction > 0.0 && symmetry_fraction <= 1.0) {
            return bad(
                "symmetry fraction",
                format!("{symmetry_fraction} must be in (0, 1]"),
            );
        }
        Ok(())
    }
}

/// Mass over axial velocity of the debris (full-model equivalent masses).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MassVelocityHistogram {
    /// Bin edges (m/s), `mass_kg.len() + 1` of them.
    pub bin_edges_m_s: Vec<f64>,
    /// Mass per bin (kg); bins are `[edge_i, edge_{i+1})`, the last one closed.
    pub mass_kg: Vec<f64>,
    /// Mass below the first edge (kg), e.g. debris moving backwards.
    pub below_kg: f64,
    /// Mass above the last edge (kg).
    pub above_kg: f64,
    /// All debris mass (kg), including under- and overflow.
    pub total_kg: f64,
}

/// Crater / hole metrics of one plate (diameters in mm, area in mm², full model).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CraterMetrics {
    /// Annulus diameter (docs/reference.md's crater / hole diameter).
    pub diameter_mm: Option<f64>,
    /// 2 √(A_open/π).
    pub equivalent_diameter_mm: Option<f64>,
    /// Twice the largest distance of the connected open area from the impact point.
    pub max_extent_mm: Option<f64>,
    /// Connected open area A_open (full-model equivalent).
    pub open_area_mm2: Option<f64>,
    /// Particles counted as plate (within the slab), in the model.
    pub slab_particles: usize,
}

impl CraterMetrics {
    /// Inserts `{prefix}_diameter_mm`, `{prefix}_equivalent_diameter_mm` and
    /// `{prefix}_max_extent_mm` (those that are defined). With `prefix = "rear_wall_hole"`
    /// this gives docs/reference.md's `rear_wall_hole_diameter_mm` and
    /// `rear_wall_hole_equivalent_diameter_mm`.
    pub fn insert_into(&self, map: &mut BTreeMap<String, f64>, prefix: &str) {
        let mut put = |suffix: &str, v: Option<f64>| {
            if let Some(v) = v.filter(|v| v.is_finite()) {
                map.insert(format!("{prefix}_{suffix}"), v);
            }
        };
        put("diameter_mm", self.diameter_mm);
        put("equivalent_diameter_mm", self.equivalent_diameter_mm);
        put("max_extent_mm", self.max_extent_mm);
    }
}

/// All debris-cloud metrics at one instant.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DebrisCloudMetrics {
    /// `view.time` (s).
    pub time_s: f64,
    /// Particles past the rear face (model).
    pub debris_particles: usize,
    /// Their mass (kg, model, not scaled by the symmetry fraction).
    pub debris_mass_kg: f64,
    /// Cloud front z_front (m, absolute axial coordinate).
    pub z_front_m: Option<f64>,
    /// Cloud length z_front − rear face (mm); `None` without debris.
    pub cloud_length_mm: Option<f64>,
    /// Mass-weighted mean axial velocity of the debris within their own smoothing length
    /// of z_front (km/s); `None` without debris.
    pub front_velocity_km_s: Option<f64>,
    /// Particles averaged for the front velocity.
    pub front_samples: usize,
    /// Cloud diameter, twice the radial mass quantile at `1 − tail_fraction` about the
    /// impact axis (mm); `None` without debris.
    pub max_diameter_mm: Option<f64>,
    /// Crater / hole of the plate (all parts in its slab).
    pub crater: CraterMetrics,
    /// Share of the debris mass with axial velocity above 0.9 · v_impact (–); `None`
    /// without debris.
    pub mass_fraction_above_90pct_velocity: Option<f64>,
    /// Full-model debris mass over axial velocity.
    pub histogram: MassVelocityHistogram,
    /// The model's share of the full plane (1 full, 0.25 quarter).
    pub symmetry_fraction: f64,
}

impl DebrisCloudMetrics {
    /// The metrics by docs/reference.md name, crater names with the `crater` prefix; only
    /// defined (finite) values.
    pub fn to_map(&self) -> BTreeMap<String, f64> {
        self.to_map_with_crater_prefix(CRATER_PREFIX)
    }

    /// As [`to_map`](Self::to_map) with another crater prefix (`bumper_hole`,
    /// `rear_wall_hole`).
    pub fn to_map_with_crater_prefix(&self, prefix: &str) -> BTreeMap<String, f64> {
        let mut map = BTreeMap::new();
        let mut put = |name: &str, v: Option<f64>| {
            if let Some(v) = v.filter(|v| v.is_finite()) {
                map.insert(name.to_owned(), v);
            }
        };
        put(DEBRIS_CLOUD_LENGTH_MM, self.cloud_length_mm);
        put(DEBRIS_CLOUD_FRONT_VELOCITY_KM_S, self.front_velocity_km_s);
        put(DEBRIS_CLOUD_MAX_DIAMETER_MM, self.max_diameter_mm);
        put(
            MASS_FRACTION_ABOVE_90PCT_VELOCITY,
            self.mass_fraction_above_90pct_velocity,
        );
        if self.debris_particles > 0 {
            put(
                DEBRIS_MASS_G,
                Some(self.debris_mass_kg / self.symmetry_fraction * 1e3),
            );
        }
        self.crater.insert_into(&mut map, prefix);
        map
    }
}

/// Front speed dz_front/dt between two measurements (km/s): docs/reference.md's cross-check
/// of the front velocity. `None` if either front is undefined or the times coincide.
pub fn front_speed_km_s(earlier: &DebrisCloudMetrics, later: &DebrisCloudMetrics) -> Option<f64> {
    let dt = later.time_s - earlier.time_s;
    let dz = later.z_front_m? - earlier.z_front_m?;
    (dt != 0.0)
        .then(|| dz / dt * 1e-3)
        .filter(|v| v.is_finite())
}

/// The cloud front's mean speed since first contact (km/s): its travel from the plate's
/// front face, where the projectile's nose touched it, over the time since contact,
/// `(z_front − z_front_face) / (t − t_contact)`. It sits beside the front velocity
/// (the speed of the material at the front at the measurement time), which an
/// experiment's front speed may be either of; a front that decelerates leaves the mean
/// above it. `None` without a front or at or before contact.
pub fn mean_front_speed_km_s(
    m: &DebrisCloudMetrics,
    geometry: &PlateGeometry,
    contact_s: f64,
) -> Option<f64> {
    let elapsed = m.time_s - contact_s;
    let travel = m.z_front_m? - geometry.front_face;
    (elapsed > 0.0)
        .then(|| travel / elapsed * 1e-3)
        .filter(|v| v.is_finite())
}

/// One debris particle, reduced to what the cloud metrics need.
#[derive(Clone, Copy, Debug)]
pub(super) struct DebrisSample {
    axial: f64,
    radius: f64,
    velocity: f64,
    mass: f64,
    h: f64,
}

pub(super) fn collect_debris(view: &ParticleView, g: &PlateGeometry) -> Vec<DebrisSample> {
    let a = g.axis.index();
    let [p0, p1] = plane_axes(g.axis);
    (0..view.len())
        .filter_map(|i| {
            let x = view.position[i];
            let s = DebrisSample {
                axial: x[a],
                radius: (x[p0] - g.center[0]).hypot(x[p1] - g.center[1]),
                velocity: view.velocity[i][a],
                mass: view.mass[i],
                h: view.smoothing_length[i],
            };
            (s.axial > g.rear_face
                && s.axial.is_finite()
                && s.radius.is_finite()
                && s.velocity.is_finite()
                && s.mass.is_finite())
            .then_some(s)
        })
        .collect()
}

/// The tail-fraction-dependent metrics: (z_front, length mm, front velocity km/s,
/// front samples, max diameter mm).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct CloudShape {
    z_front: Option<f64>,
    pub(super) length_mm: Option<f64>,
    pub(super) front_velocity_km_s: Option<f64>,
    front_samples: usize,
    pub(super) max_diameter_mm: Option<f64>,
}

pub(super) fn cloud_shape(debris: &[DebrisSample], g: &PlateGeometry, tail: f64) -> CloudShape {
    if debris.is_empty() || !(0.0..1.0).contains(&tail) {
        return CloudShape::default();
    }
    let q = 1.0 - tail;
    let mut axial: Vec<(f64, f64)> = debris.iter().map(|d| (d.axial, d.mass)).collect();
    let z_front = weighted_quantile(&mut axial, q);
    let mut radial: Vec<(f64, f64)> = debris.iter().map(|d| (d.radius, d.mass)).collect();
    let r_max = weighted_quantile(&mut radial, q);

    let (mut front_velocity, mut front_samples) = (None, 0);
    if let Some(zf) = z_front {
        let (mut mv, mut m) = (0.0, 0.0);
        for d in debris
            .iter()
            .filter(|d| (d.axial - zf).abs() <= d.h && d.mass > 0.0)
        {
            mv += d.mass * d.velocity;
            m += d.mass;
            front_samples += 1;
        }
        if m > 0.0 {
            front_velocity = Some(mv / m);
        } else if let Some(d) = debris
            .iter()
            .min_by(|a, b| (a.axial - zf).abs().total_cmp(&(b.axial - zf).abs()))
        {
            front_velocity = Some(d.velocity);
            front_samples = 1;
        }
    }
    CloudShape {
        z_front,
        length_mm: z_front.map(|z| (z - g.rear_face) * 1e3),
        front_velocity_km_s: front_velocity.map(|v| v * 1e-3),
        front_samples,
        max_diameter_mm: r_max.map(|r| 2.0 * r * 1e3),
    }
}

fn histogram(debris: &[DebrisSample], g: &PlateGeometry, fraction: f64) -> MassVelocityHistogram {
    let scale = if fraction > 0.0 { 1.0 / fraction } else { 1.0 };
    let mut h = MassVelocityHistogram::default();
    let top = HISTOGRAM_MAX_FACTOR * g.impact_speed;
    let have_bins = top > 0.0 && top.is_finite();
    if have_bins {
        let width = top / HISTOGRAM_BINS as f64;
        h.bin_edges_m_s = (0..=HISTOGRAM_BINS).map(|i| i as f64 * width).collect();
        h.mass_kg = vec![0.0; HISTOGRAM_BINS];
    }
    for d in debris {
        let m = d.mass * scale;
        h.total_kg += m;
        if !have_bins {
            continue;
        }
        if d.velocity < 0.0 {
            h.below_kg += m;
        } else if d.velocity > top {
            h.above_kg += m;
        } else {
            let k = ((d.velocity / top) * HISTOGRAM_BINS as f64) as usize;
            h.mass_kg[k.min(HISTOGRAM_BINS - 1)] += m;
        }
    }
    h
}

fn fast_fraction(debris: &[DebrisSample], g: &PlateGeometry) -> Option<f64> {
    let total: f64 = debris.iter().map(|d| d.mass).sum();
    if !is_positive(total) || !is_positive(g.impact_speed) {
        return None;
    }
    let limit = FAST_VELOCITY_FRACTION * g.impact_speed;
    let fast: f64 = debris
        .iter()
        .filter(|d| d.velocity > limit)
        .map(|d| d.mass)
        .sum();
    Some(fast / total)
}

/// All debris-cloud metrics of docs/reference.md at `view.time`.
///
/// `symmetry_fraction` is the model's share of the full plane (0.25 for a quarter model
/// with symmetry planes through the impact axis, 1 for a full model). Uses the
/// settings' `tail_fraction`, `hole_density_threshold` and `slab_half_width`.
pub fn debris_cloud(
    view: &ParticleView,
    geometry: &PlateGeometry,
    settings: &DebrisCloudSettings,
    symmetry_fraction: f64,
) -> DebrisCloudMetrics {
    let debris = collect_debris(view, geometry);
    let shape = cloud_shape(&debris, geometry, settings.tail_fraction);
    DebrisCloudMetrics {
        time_s: view.time,
        debris_particles: debris.len(),
        debris_mass_kg: debris.iter().map(|d| d.mass).sum(),
        z_front_m: shape.z_front,
        cloud_length_mm: shape.length_mm,
        front_velocity_km_s: shape.front_velocity_km_s,
        front_samples: shape.front_samples,
        max_diameter_mm: shape.max_diameter_mm,
        crater: crater(view, geometry, settings, symmetry_fraction),
        mass_fraction_above_90pct_velocity: fast_fraction(&debris, geometry),
        histogram: histogram(&debris, geometry, symmetry_fraction),
        symmetry_fraction,
    }
}

/// Crater / hole metrics of one plate (see the module documentation), using the
/// settings' `hole_density_threshold` and `slab_half_width`.
pub fn crater(
    view: &ParticleView,
    geometry: &PlateGeometry,
    settings: &DebrisCloudSettings,
    symmetry_fraction: f64,
) -> CraterMetrics {
    crater_of(view, geometry, settings, symmetry_fraction, None)
}

/// [`crater`] from the material of `part` alone.
pub fn crater_of_part(
    view: &ParticleView,
    geometry: &PlateGeometry,
    settings: &DebrisCloudSettings,
    symmetry_fraction: f64,
    part: u16,
) -> CraterMetrics {
    crater_of(view, geometry, settings, symmetry_fraction, Some(part))
}

/// [`crater_of_part`] without the slab: the plate's most massive connected piece at any
/// axial position, projected onto the plane. A plate that bulges by more than the slab's
/// half-width leaves the slab without opening; this measures the clear opening instead.
pub fn projected_hole_of_part(
    view: &ParticleView,
    geometry: &PlateGeometry,
    settings: &DebrisCloudSettings,
    symmetry_fraction: f64,
    part: u16,
) -> CraterMetrics {
    crater_with(
        view,
        geometry,
        settings.hole_density_threshold,
        f64::INFINITY,
        symmetry_fraction,
        Some(part),
    )
}

fn crater_of(
    view: &ParticleView,
    geometry: &PlateGeometry,
    settings: &DebrisCloudSettings,
    symmetry_fraction: f64,
    part: Option<u16>,
) -> CraterMetrics {
    crater_with(
        view,
        geometry,
        settings.hole_density_threshold,
        settings.slab_half_width,
        symmetry_fraction,
        part,
    )
}

pub(super) fn crater_with(
    view: &ParticleView,
    g: &PlateGeometry,
    threshold: f64,
    slab_half_width: f64,
    fraction: f64,
    part: Option<u16>,
) -> CraterMetrics {
    let w = g.spacing;
    let thickness = g.thickness();
    let valid = w > 0.0
        && w.is_finite()
        && thickness > 0.0
        && thickness.is_finite()
        && fraction > 0.0
        && fraction <= 1.0
        && threshold > 0.0
        && threshold.is_finite()
        && slab_half_width > 0.0
        && g.areal_density > 0.0
        && g.areal_density.is_finite();
    if !valid {
        return CraterMetrics::default();
    }
    let a = g.axis.index();
    let [p0, p1] = plane_axes(g.axis);
    let (mid, half) = (g.mid_plane(), slab_half_width * thickness);
    let closing = threshold * g.areal_density;

    // Slab material: in-plane offsets from the impact point and masses.
    let in_slab: Vec<usize> = (0..view.len())
        .filter(|&i| {
            let x = view.position[i];
            part.is_none_or(|p| view.part[i] == p)
                && (x[a] - mid).abs() <= half
                && x.iter().all(|c| c.is_finite())
                && view.mass[i].is_finite()
        })
        .collect();
    let in_slab = if part.is_some() {
        largest_connected_piece(view, &in_slab)
    } else {
        in_slab
    };
    let slab: Vec<(f64, f64, f64)> = in_slab
        .iter()
        .map(|&i| {
            let x = view.position[i];
            (x[p0] - g.center[0], x[p1] - g.center[1], view.mass[i])
        })
        .collect();
    if slab.is_empty() {
        return CraterMetrics::default();
    }

    // Annuli.
    let mut annuli: Vec<f64> = Vec::new();
    for &(u, v, m) in &slab {
        let k = (u.hypot(v) / w).floor() as usize;
        if k >= MAX_ANNULI {
            continue;
        }
        if k >= annuli.len() {
            annuli.resize(k + 1, 0.0);
        }
        annuli[k] += m;
    }
    let sigma =
        |k: usize| annuli[k] / (fraction * std::f64::consts::PI * w * w * (2 * k + 1) as f64);
    let diameter_mm = (0..annuli.len())
        .find(|&k| sigma(k) >= closing * (1.0 - THRESHOLD_TIE))
        .map(|k| {
            let r = if k == 0 {
                0.0
            } else {
                let (s0, s1) = (sigma(k - 1), sigma(k));
                let r0 = (k as f64 - 0.5) * w;
                r0 + w * ((closing - s0) / (s1 - s0)).clamp(0.0, 1.0)
            };
            2.0 * r * 1e3
        });

    // Open area: square bins with the impact point on a corner.
    let mut bins: HashMap<(i64, i64), f64> = HashMap::new();
    let (mut lo, mut hi) = ([i64::MAX; 2], [i64::MIN; 2]);
    for &(u, v, m) in &slab {
        let b = [(u / w).floor(), (v / w).floor()];
        if b.iter().any(|c| c.abs() > MAX_GRID_HALF_BINS as f64) {
            continue;
        }
        let b = [b[0] as i64, b[1] as i64];
        for d in 0..2 {
            lo[d] = lo[d].min(b[d]);
            hi[d] = hi[d].max(b[d]);
        }
        *bins.entry((b[0], b[1])).or_insert(0.0) += m;
    }
    let in_range = |b: (i64, i64)| b.0 >= lo[0] && b.0 <= hi[0] && b.1 >= lo[1] && b.1 <= hi[1];
    // A bin of the undisturbed plate holds t/w particles of mass ρw³, so at 2 or 4
    // particles through the plate one holding half of them is at the 50 % threshold
    // exactly: it is closed ("reaches"), whatever the round-off of the masses (ρ·w³
    // against ρ·t·w²/2, or the six digits of a frame's masses) says.
    let open = |b: (i64, i64)| {
        bins.get(&b).copied().unwrap_or(0.0) / (w * w) < closing * (1.0 - THRESHOLD_TIE)
    };
    let mut seen: HashSet<(i64, i64)> = HashSet::new();
    let mut queue: VecDeque<(i64, i64)> = VecDeque::new();
    for b in [(-1, -1), (0, -1), (-1, 0), (0, 0)] {
        if in_range(b) && open(b) && seen.insert(b) {
            queue.push_back(b);
        }
    }
    let mut max_r: f64 = 0.0;
    let mut n_open = 0usize;
    while let Some(b) = queue.pop_front() {
        n_open += 1;
        let (cu, cv) = ((b.0 as f64 + 0.5) * w, (b.1 as f64 + 0.5) * w);
        max_r = max_r.max(cu.hypot(cv) + 0.5 * w);
        for n in [
            (b.0 + 1, b.1),
            (b.0 - 1, b.1),
            (b.0, b.1 + 1),
            (b.0, b.1 - 1),
        ] {
            if in_range(n) && open(n) && seen.insert(n) {
                queue.push_back(n);
            }
        }
    }
    let area = n_open as f64 * w * w / fraction;
    let has_bins = !bins.is_empty();
    CraterMetrics {
        diameter_mm,
        equivalent_diameter_mm: has_bins.then(|| 2.0 * (area / std::f64::consts::PI).sqrt() * 1e3),
        max_extent_mm: has_bins.then_some(if n_open > 0 { 2.0 * max_r * 1e3 } else { 0.0 }),
        open_area_mm2: has_bins.then_some(area * 1e6),
        slab_particles: slab.len(),
    }
}

#[cfg(test)]
#[path = "debris_tests.rs"]
mod tests;
