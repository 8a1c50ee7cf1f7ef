//! Whipple-shield metrics (docs/reference.md, Case 2): a sphere perforates a thin bumper,
//! its debris cloud crosses the gap and strikes a rear wall.
//!
//! - Holes: [`crater_of_part`] in each plate's original slab, `bumper_hole_*` and
//!   `rear_wall_hole_*` (diameter where the areal density reaches the threshold of the
//!   undisturbed plate's, equivalent diameter of the open area, largest extent), from
//!   the plate's own material only, and of it the most massive connected piece: slow
//!   debris is still crossing the rear wall's slab when the run ends, and broken-off
//!   fragments of the wall cross its axis, and either would close the hole it passes
//!   through.
//! - The clear openings, `bumper_hole_projected_*` and `rear_wall_hole_projected_*`:
//!   the same hole metrics on the plate's connected piece at any axial position,
//!   projected onto the plane, which is the hole one sees through the recovered plate.
//!   The plates bend downrange round their holes, and where the bend exceeds the slab's
//!   half-width (the plate's thickness) the slab metric reads intact plate as open: in
//!   the whipple-7.1 medium run at 72 µs the wall at r = 28–30 mm lies 2.1 mm downrange,
//!   and in whipple-2.9 fine the bumper's lip at r = 3.5–5 mm lies 1–2 mm downrange at
//!   4 µs and goes on bending after the opening has settled. While the plug and the
//!   debris behind the bumper still touch its lip they belong to its piece and close
//!   the projected hole (it reads 0).
//! - Primary cloud: the material between the bumper's rear face and the rear wall's
//!   front face, at the last frame before its front (the `1 − tail_fraction` axial
//!   mass quantile) reaches the rear wall: `primary_mass_fraction_above_90pct_velocity`
//!   (share of its mass faster than 0.9 of the impact speed along the axis),
//!   `projectile_lead_mm`, the front of the projectile's material minus the front of
//!   the bumper's (both the same mass quantile; positive: the projectile leads), and of
//!   the projectile's material alone `primary_projectile_mass_fraction_above_90pct_velocity`
//!   and its mass-weighted mean axial velocity `primary_projectile_velocity_m_s` (the
//!   residual velocity). docs/reference.md does not say whether the paper's "> 80 % above
//!   90 %" at 2.9 km/s counts all the cloud or the projectile's material only, so both
//!   are reported. Momentum bounds the second: a plug of bumper of the sphere's
//!   cross-section, carried along, holds the pair at v / (1 + 3t/2d), 0.81 v for a 5 mm
//!   sphere on 0.8 mm.
//! - The leading mass of the primary cloud, at the same frame (see [`super::leading`]):
//!   `projectile_leading_mass_fraction` and `bumper_film_thickness_mm`.
//! - Secondary cloud: the material behind the rear wall's rear face at the last
//!   frame: `secondary_mass_fraction_above_90pct_velocity`.
//! - Hole growth: `rear_wall_hole_final_time_us`, the first frame time from which the
//!   rear-wall hole diameter stays within `hole_growth_tolerance` of its final value;
//!   `rear_wall_hole_projected_final_time_us`, the same for its clear opening.
//!
//! - Verdict ([`super::perforation`], [`super::verdict`]): `rear_wall_perforated` at the
//!   last frame, with `rear_wall_min_remaining_thickness_mm` and
//!   `rear_wall_detached_spall_mass_g`, beside the BLE's `ble_critical_diameter_mm` and
//!   verdict for the run's shield and impact.
//! - Fragments of the primary cloud ([`super::fragments`]) at its frame: the projectile's
//!   and the bumper's material whose fragments' centres of mass lie beyond the bumper's
//!   rear face (the bumper's plate itself does not), `fragment_count`,
//!   `largest_fragment_mass_fraction`, `largest_fragment_speed_m_s`…
//!
//! All of these are pure functions of particle views; [`WhippleTracker`] gathers them
//! frame by frame.
use std::collections::BTreeMap;

use hvi_case::{DebrisCloudSettings, WhippleSettings};
use serde::{Deserialize, Serialize};

use super::debris::{
    CraterMetrics, FAST_VELOCITY_FRACTION, PlateGeometry, crater_of_part, projected_hole_of_part,
};
use super::fragments::{FragmentSummary, MirrorPlane, fragments};
use super::leading::{AXIS_RADIUS_FRACTION, AxisSample, LeadingMass};
use super::perforation::{Perforation, perforation};
use super::sensitivity::{
    ParameterSensitivity, SensitivityTable, SensitivityValues, add_hole_sensitivity,
};
use super::verdict::{BleInputs, Verdict};
use super::weighted_quantile;
use crate::ParticleView;

/// The state of one plate's hole at a frame.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct HoleSample {
    /// Frame time (s).
    pub time_s: f64,
    /// The bumper's hole in its original slab.
    pub bumper: CraterMetrics,
    /// The bumper's clear opening (no slab): its lip bends downrange out of the slab.
    #[serde(default)]
    pub bumper_projected: CraterMetrics,
    /// The rear wall's hole in its original slab.
    pub rear_wall: CraterMetrics,
    /// The rear wall's clear opening (no slab).
    #[serde(default)]
    pub rear_wall_projected: CraterMetrics,
}

/// The primary cloud at the frame that measured it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PrimaryCloud {
    /// Frame time (s).
    pub time_s: f64,
    /// Mass of the cloud between the bumper's rear face and the rear wall's front face (kg,
    /// model, not scaled by the symmetry fraction).
    pub mass_kg: f64,
    /// Share of that mass with axial velocity above 0.9 of the impact speed (–).
    pub fast_fraction: Option<f64>,
    /// Front of the projectile's material minus the bumper's (m).
    pub projectile_lead_m: Option<f64>,
    /// The same with the tail fraction halved and doubled (m).
    #[serde(default)]
    pub projectile_lead_by_tail_m: [Option<f64>; 2],
    /// Share of the projectile's material in the cloud faster than 0.9 of the impact speed.
    #[serde(default)]
    pub projectile_fast_fraction: Option<f64>,
    /// Mass-weighted mean axial velocity of the projectile's material in the cloud (m/s).
    #[serde(default)]
    pub projectile_velocity_m_s: Option<f64>,
    /// Who holds the mass at the cloud's front on the axis (none without a projectile
    /// diameter, see [`WhippleTracker::with_projectile_diameter`]).
    #[serde(default)]
    pub leading: LeadingMass,
}

/// Gathers the Whipple metrics over the frames of a run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct WhippleTracker {
    settings: WhippleSettings,
    bumper: PlateGeometry,
    rear_wall: PlateGeometry,
    projectile_part: u16,
    bumper_part: u16,
    rear_wall_part: u16,
    symmetry_fraction: f64,
    holes: Vec<HoleSample>,
    primary: Option<PrimaryCloud>,
    /// The primary cloud's front has reached the rear wall.
    arrived: bool,
    secondary_fast_fraction: Option<f64>,
    /// The holes' sensitivity to the settings at the frame
    /// [`WhippleTracker::measure_sensitivity`] last took.
    #[serde(default)]
    hole_sensitivity: SensitivityTable,
    /// The projectile's diameter (m), which sets the on-axis radius of the leading mass.
    #[serde(default)]
    projectile_diameter: Option<f64>,
    /// What the verdict and the fragments need of the case; `None`: not judged.
    #[serde(default)]
    setup: Option<VerdictSetup>,
    /// The rear wall at the last frame.
    #[serde(default)]
    perforation: Option<Perforation>,
    /// First frame time at which the rear wall was perforated (s).
    #[serde(default)]
    first_perforated_s: Option<f64>,
    /// The primary cloud's fragments, at its frame.
    #[serde(default)]
    fragments: Option<FragmentSummary>,
}

/// What [`WhippleTracker`] needs of the case to judge the rear wall and count fragments.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VerdictSetup {
    /// In-plane extent `[min, max]` of the rear wall's SPH part at t = 0 (m, axes as
    /// [`super::plane_axes`]).
    pub footprint: [[f64; 2]; 2],
    /// The model's symmetry planes.
    pub planes: Vec<MirrorPlane>,
    /// The case's part names, by part index.
    pub part_names: Vec<String>,
    /// The BLE's inputs, or why the case gives none.
    pub ble: Result<BleInputs, String>,
}

/// Share of the mass of `(axial velocity, mass)` samples above `limit`.
fn fast_share(samples: &[(f64, f64)], limit: f64) -> Option<f64> {
    let total: f64 = samples.iter().map(|s| s.1).sum();
    (total > 0.0 && limit > 0.0).then(|| {
        // A fold from +0: `Sum` of no samples is −0, which reports read as "-0.00000".
        samples
            .iter()
            .filter(|s| s.0 > limit)
            .fold(0.0, |fast, s| fast + s.1)
            / total
    })
}

impl WhippleTracker {
    /// A tracker with no frames yet, for the plates `bumper` and `rear_wall`, the part
    /// indices of projectile, bumper and rear wall, and the model's share of the full plane
    /// (1 full, 0.25 quarter).
    pub fn new(
        settings: WhippleSettings,
        bumper: PlateGeometry,
        rear_wall: PlateGeometry,
        [projectile_part, bumper_part, rear_wall_part]: [u16; 3],
        symmetry_fraction: f64,
    ) -> Self {
        Self {
            settings,
            bumper,
            rear_wall,
            projectile_part,
            bumper_part,
            rear_wall_part,
            symmetry_fraction,
            holes: Vec::new(),
            primary: None,
            arrived: false,
            secondary_fast_fraction: None,
            hole_sensitivity: SensitivityTable::default(),
            projectile_diameter: None,
            setup: None,
            perforation: None,
            first_perforated_s: None,
            fragments: None,
        }
    }

    /// The tracker judging the rear wall and counting the primary cloud's fragments.
    pub fn with_verdict(mut self, setup: VerdictSetup) -> Self {
        self.setup = Some(setup);
        self
    }

    /// Measures the leading mass on the axis within a quarter of `diameter` (m, the
    /// projectile's diameter) of the impact point.
    pub fn with_projectile_diameter(mut self, diameter: f64) -> Self {
        self.projectile_diameter = Some(diameter).filter(|d| d.is_finite() && *d > 0.0);
        self
    }

    /// The rear wall's perforation state at `view`, kept as the last; and when it is the
    /// first perforated frame, its time.
    fn judge_rear_wall(&mut self, view: &ParticleView) {
        let Some(setup) = &self.setup else {
            return;
        };
        let state = perforation(
            view,
            &self.rear_wall,
            self.rear_wall_part,
            setup.footprint,
            &setup.planes,
            self.symmetry_fraction,
        );
        if state.perforated() && self.first_perforated_s.is_none() {
            self.first_perforated_s = Some(view.time);
        }
        self.perforation = Some(state);
    }

    /// The fragments of the projectile's and the bumper's material whose centres of mass
    /// lie beyond the bumper's rear face.
    fn count_fragments(&mut self, view: &ParticleView) {
        let Some(setup) = &self.setup else {
            return;
        };
        let cloud: Vec<usize> = (0..view.len())
            .filter(|&i| view.part[i] == self.projectile_part || view.part[i] == self.bumper_part)
            .filter(|&i| view.position[i].iter().all(|c| c.is_finite()))
            .collect();
        let mut summary = fragments(view, &cloud, &setup.planes, &setup.part_names);
        let (a, rear) = (self.settings.axis.index(), self.bumper.rear_face);
        summary.fragments.retain(|f| f.centre_m[a] > rear);
        self.fragments = Some(summary);
    }

    /// The verdict at the last frame, beside the BLE's; `None` when not judged.
    pub fn verdict(&self) -> Option<Verdict> {
        let setup = self.setup.as_ref()?;
        let mut v = Verdict::new(
            self.perforation.as_ref(),
            self.first_perforated_s,
            setup.ble.as_ref().map_err(String::as_str),
        );
        v.cloud_reached_rear_wall = Some(self.arrived);
        Some(v)
    }

    /// The rear wall at the last frame.
    pub fn perforation(&self) -> Option<&Perforation> {
        self.perforation.as_ref()
    }

    /// The primary cloud's fragments.
    pub fn fragments(&self) -> Option<&FragmentSummary> {
        self.fragments.as_ref()
    }

    fn crater_settings(&self) -> DebrisCloudSettings {
        DebrisCloudSettings {
            projectile: self.settings.projectile.clone(),
            target: self.settings.bumper.clone(),
            axis: self.settings.axis,
            tail_fraction: self.settings.tail_fraction,
            hole_density_threshold: self.settings.hole_density_threshold,
            slab_half_width: self.settings.slab_half_width,
            contact_time: None,
            fe_gauges: Vec::new(),
            arrival_threshold: 0.1,
        }
    }

    /// Takes a frame: both holes, the primary cloud while its front has not reached the
    /// rear wall, the secondary cloud.
    pub fn record(&mut self, view: &ParticleView) {
        let c = self.crater_settings();
        let f = self.symmetry_fraction;
        self.holes.push(HoleSample {
            time_s: view.time,
            bumper: crater_of_part(view, &self.bumper, &c, f, self.bumper_part),
            bumper_projected: projected_hole_of_part(view, &self.bumper, &c, f, self.bumper_part),
            rear_wall: crater_of_part(view, &self.rear_wall, &c, f, self.rear_wall_part),
            rear_wall_projected: projected_hole_of_part(
                view,
                &self.rear_wall,
                &c,
                f,
                self.rear_wall_part,
            ),
        });
        self.judge_rear_wall(view);
        let a = self.settings.axis.index();
        let (gap_start, wall) = (self.bumper.rear_face, self.rear_wall.front_face);
        let limit = FAST_VELOCITY_FRACTION * self.bumper.impact_speed;
        let q = 1.0 - self.settings.tail_fraction;
        let mut primary = Vec::new();
        let mut primary_projectile = Vec::new();
        let mut by_part: [Vec<(f64, f64)>; 2] = [Vec::new(), Vec::new()];
        let mut secondary = Vec::new();
        let mut on_axis = Vec::new();
        let axis_radius = self.projectile_diameter.map(|d| AXIS_RADIUS_FRACTION * d);
        let [u, w] = super::plane_axes(self.settings.axis);
        for i in 0..view.len() {
            let (z, v, m) = (view.position[i][a], view.velocity[i][a], view.mass[i]);
            if !(z.is_finite() && v.is_finite() && m.is_finite() && m > 0.0) {
                continue;
            }
            if z <= gap_start {
                continue;
            }
            let projectile = view.part[i] == self.projectile_part;
            if projectile || view.part[i] == self.bumper_part {
                by_part[usize::from(!projectile)].push((z, m));
                let [x, y] = [view.position[i][u], view.position[i][w]];
                let r = (x - self.bumper.center[0]).hypot(y - self.bumper.center[1]);
                if axis_radius.is_some_and(|limit| r <= limit) {
                    on_axis.push(AxisSample {
                        axial: z,
                        mass: m,
                        projectile,
                    });
                }
            }
            if z < wall {
                primary.push((v, m));
                if view.part[i] == self.projectile_part {
                    primary_projectile.push((v, m));
                }
            } else if z > self.rear_wall.rear_face {
                secondary.push((v, m));
            }
        }
        self.secondary_fast_fraction = fast_share(&secondary, limit);
        if self.arrived || primary.is_empty() {
            return;
        }
        let mut axial: Vec<(f64, f64)> = by_part.iter().flatten().copied().collect();
        let front = weighted_quantile(&mut axial, q);
        if front.is_some_and(|front| front >= wall) {
            self.arrived = true;
            return;
        }
        let leading = front
            .map(|front| LeadingMass::measure(front, &on_axis, self.settings.tail_fraction))
            .unwrap_or_default();
        let [mut projectile, mut bumper] = by_part;
        let mut lead = |tail: f64| match (
            weighted_quantile(&mut projectile, 1.0 - tail),
            weighted_quantile(&mut bumper, 1.0 - tail),
        ) {
            (Some(p), Some(b)) => Some(p - b),
            _ => None,
        };
        let tail = self.settings.tail_fraction;
        let (projectile_lead_m, projectile_lead_by_tail_m) =
            (lead(tail), [lead(0.5 * tail), lead(2.0 * tail)]);
        let projectile_mass: f64 = primary_projectile.iter().map(|s| s.1).sum();
        self.count_fragments(view);
        self.primary = Some(PrimaryCloud {
            time_s: view.time,
            mass_kg: primary.iter().map(|s| s.1).sum(),
            fast_fraction: fast_share(&primary, limit),
            projectile_lead_m,
            projectile_lead_by_tail_m,
            projectile_fast_fraction: fast_share(&primary_projectile, limit),
            projectile_velocity_m_s: (projectile_mass > 0.0).then(|| {
                primary_projectile.iter().map(|s| s.0 * s.1).sum::<f64>() / projectile_mass
            }),
            leading,
        });
    }

    /// Measures both plates' holes at `view` with the hole settings halved and doubled
    /// (docs/reference.md, Metric definitions: the report prints each metric's sensitivity
    /// to its settings); call it on the frame whose holes the metrics report, the last.
    pub fn measure_sensitivity(&mut self, view: &ParticleView) {
        let c = self.crater_settings();
        let mut table = SensitivityTable::default();
        for (plate, part, prefix) in [
            (&self.bumper, self.bumper_part, "bumper_hole"),
            (&self.rear_wall, self.rear_wall_part, "rear_wall_hole"),
        ] {
            let f = self.symmetry_fraction;
            add_hole_sensitivity(&mut table, view, plate, &c, f, Some(part), prefix);
        }
        self.hole_sensitivity = table;
    }

    /// The holes' part of [`Self::sensitivity`].
    pub fn hole_sensitivity(&self) -> &SensitivityTable {
        &self.hole_sensitivity
    }

    /// The metrics' sensitivity to the settings: the holes' at the frame
    /// [`Self::measure_sensitivity`] took, `projectile_lead_mm`'s to `tail_fraction` at
    /// the primary cloud's frame (which the full setting chose).
    pub fn sensitivity(&self) -> SensitivityTable {
        let mut table = self.hole_sensitivity.clone();
        if let Some(p) = &self.primary {
            let mm = |v: Option<f64>| v.filter(|v| v.is_finite()).map(|v| v * 1e3);
            let lead = SensitivityValues {
                halved: mm(p.projectile_lead_by_tail_m[0]),
                baseline: mm(p.projectile_lead_m),
                doubled: mm(p.projectile_lead_by_tail_m[1]),
            };
            table.parameters.insert(
                "tail_fraction".to_owned(),
                ParameterSensitivity {
                    baseline_setting: self.settings.tail_fraction,
                    metrics: [("projectile_lead_mm".to_owned(), lead)].into(),
                },
            );
        }
        table
    }

    /// The bumper's and the rear wall's geometry, each with its SPH part index.
    pub fn plates(&self) -> [(&PlateGeometry, u16); 2] {
        [
            (&self.bumper, self.bumper_part),
            (&self.rear_wall, self.rear_wall_part),
        ]
    }

    /// The frames' hole samples.
    pub fn holes(&self) -> &[HoleSample] {
        &self.holes
    }

    /// The primary cloud at the last frame before its front reached the rear wall;
    /// `None` before any frame had one.
    pub fn primary(&self) -> Option<&PrimaryCloud> {
        self.primary.as_ref()
    }

    /// The model's share of the full plane.
    pub fn symmetry_fraction(&self) -> f64 {
        self.symmetry_fraction
    }

    /// First frame time from which the rear-wall hole diameter stays within the
    /// tolerance of its last value (s); `None` without a hole at the last frame.
    pub fn hole_final_time(&self) -> Option<f64> {
        self.final_time(|s| s.rear_wall.diameter_mm)
    }

    /// As [`Self::hole_final_time`], for the rear wall's clear opening.
    pub fn projected_hole_final_time(&self) -> Option<f64> {
        self.final_time(|s| s.rear_wall_projected.diameter_mm)
    }

    fn final_time(&self, diameter: impl Fn(&HoleSample) -> Option<f64>) -> Option<f64> {
        let last = diameter(self.holes.last()?)?;
        let tol = self.settings.hole_growth_tolerance * last;
        let mut since = self.holes.last()?.time_s;
        for s in self.holes.iter().rev() {
            match diameter(s) {
                Some(d) if (d - last).abs() <= tol => since = s.time_s,
                _ => break,
            }
        }
        Some(since)
    }

    /// The metrics by name (defined values only), holes from the last frame.
    pub fn to_map(&self) -> BTreeMap<String, f64> {
        let mut map = BTreeMap::new();
        if let Some(last) = self.holes.last() {
            last.bumper.insert_into(&mut map, "bumper_hole");
            last.bumper_projected
                .insert_into(&mut map, "bumper_hole_projected");
            last.rear_wall.insert_into(&mut map, "rear_wall_hole");
            last.rear_wall_projected
                .insert_into(&mut map, "rear_wall_hole_projected");
        }
        let mut put = |k: &str, v: Option<f64>| {
            if let Some(v) = v.filter(|v| v.is_finite()) {
                map.insert(k.to_owned(), v);
            }
        };
        put(
            "rear_wall_hole_final_time_us",
            self.hole_final_time().map(|t| t * 1e6),
        );
        put(
            "rear_wall_hole_projected_final_time_us",
            self.projected_hole_final_time().map(|t| t * 1e6),
        );
        if let Some(p) = &self.primary {
            put(
                "primary_mass_fraction_above_90pct_velocity",
                p.fast_fraction,
            );
            put("projectile_lead_mm", p.projectile_lead_m.map(|l| l * 1e3));
            put(
                "primary_projectile_mass_fraction_above_90pct_velocity",
                p.projectile_fast_fraction,
            );
            put("primary_projectile_velocity_m_s", p.projectile_velocity_m_s);
            put(
                "projectile_leading_mass_fraction",
                p.leading.projectile_fraction,
            );
            put(
                "bumper_film_thickness_mm",
                p.leading.film_thickness_m.map(|t| t * 1e3),
            );
            put("primary_cloud_time_us", Some(p.time_s * 1e6));
        }
        put(
            "secondary_mass_fraction_above_90pct_velocity",
            self.secondary_fast_fraction,
        );
        if let Some(p) = &self.perforation {
            put(
                "rear_wall_min_remaining_thickness_mm",
                p.min_remaining_thickness_mm,
            );
            put(
                "rear_wall_detached_spall_mass_g",
                Some(p.detached_spall_mass_g),
            );
            put("rear_wall_open_area_mm2", Some(p.open_area_mm2));
        }
        if let Some(v) = self.verdict() {
            v.insert_into(&mut map);
        }
        if let Some(f) = &self.fragments {
            f.insert_into(&mut map);
        }
        map
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::test_support::Particles;
    use hvi_case::Axis;

    fn plate(front: f64, rear: f64) -> PlateGeometry {
        PlateGeometry {
            axis: Axis::Z,
            front_face: front,
            rear_face: rear,
            areal_density: 2700.0 * (rear - front),
            impact_speed: 7000.0,
            center: [0.0, 0.0],
            spacing: 2e-4,
        }
    }

    fn tracker() -> WhippleTracker {
        let settings = WhippleSettings {
            projectile: "projectile".into(),
            bumper: "bumper".into(),
            rear_wall: "wall".into(),
            axis: Axis::Z,
            tail_fraction: 1e-3,
            hole_density_threshold: 0.5,
            slab_half_width: 1.0,
            hole_growth_tolerance: 0.02,
        };
        WhippleTracker::new(
            settings,
            plate(0.0, 8e-4),
            plate(60e-3, 60.8e-3),
            [0, 1, 2],
            1.0,
        )
    }

    #[test]
    fn the_primary_cloud_is_taken_before_it_reaches_the_wall() {
        let mut t = tracker();
        let mut p = Particles::default();
        // Projectile material ahead at 6.8 km/s, bumper material behind at 3 km/s.
        p.push(0, [0.0, 0.0, 30e-3], [0.0, 0.0, 6800.0], 1e-6, 2e-4);
        p.push(1, [0.0, 0.0, 20e-3], [0.0, 0.0, 3000.0], 3e-6, 2e-4);
        p.time = 4e-6;
        t.record(&p.view());
        let primary = *t.primary().expect("a primary cloud");
        assert_eq!(primary.fast_fraction, Some(0.25));
        assert!(primary.projectile_lead_m.is_some_and(|l| l > 0.0));
        assert_eq!(primary.projectile_fast_fraction, Some(1.0));
        assert_eq!(primary.projectile_velocity_m_s, Some(6800.0));
        // Later the front is past the wall: the primary cloud stays the earlier one.
        let mut q = Particles::default();
        q.push(0, [0.0, 0.0, 61e-3], [0.0, 0.0, 6800.0], 1e-6, 2e-4);
        q.push(1, [0.0, 0.0, 59e-3], [0.0, 0.0, 3000.0], 3e-6, 2e-4);
        q.time = 8e-6;
        t.record(&q.view());
        assert_eq!(t.primary(), Some(&primary));
        let m = t.to_map();
        assert_eq!(m["primary_mass_fraction_above_90pct_velocity"], 0.25);
        assert_eq!(m["secondary_mass_fraction_above_90pct_velocity"], 1.0);
    }

    /// Within 1 mm of the front and a quarter diameter of the axis only the projectile's
    /// particle: the bumper's ahead lies off the axis, its on-axis one far behind.
    #[test]
    fn the_leading_mass_counts_the_axis_within_a_millimetre_of_the_front() {
        let mut t = tracker().with_projectile_diameter(5e-3);
        let mut p = Particles::default();
        p.push(0, [0.0, 0.0, 30e-3], [0.0, 0.0, 6800.0], 1e-6, 2e-4);
        p.push(1, [2e-3, 0.0, 30.2e-3], [0.0, 0.0, 6800.0], 1e-6, 2e-4);
        p.push(1, [0.0, 0.0, 25e-3], [0.0, 0.0, 3000.0], 3e-6, 2e-4);
        p.time = 4e-6;
        t.record(&p.view());
        let m = t.to_map();
        assert_eq!(m["projectile_leading_mass_fraction"], 1.0);
        assert_eq!(m["bumper_film_thickness_mm"], 0.0);
        let mut without = tracker();
        without.record(&p.view());
        assert!(
            !without
                .to_map()
                .contains_key("projectile_leading_mass_fraction")
        );
    }

    #[test]
    fn no_fast_material_is_a_positive_zero_share() {
        let share = fast_share(&[(100.0, 1.0), (200.0, 2.0)], 6300.0).expect("a share");
        assert!(share == 0.0 && share.is_sign_positive(), "{share}");
    }

    #[test]
    fn debris_crossing_the_rear_wall_does_not_close_its_hole() {
        let mut t = tracker();
        let mut p = Particles::default();
        let (dx, hole) = (2e-4, 5e-3);
        let cell_mass = 2700.0 * 8e-4 * dx * dx;
        for ix in -75..75 {
            for iy in -75..75 {
                let (x, y) = ((ix as f64 + 0.5) * dx, (iy as f64 + 0.5) * dx);
                let z = 60.4e-3;
                if x.hypot(y) >= hole {
                    p.push(2, [x, y, z], [0.0; 3], cell_mass, dx);
                } else {
                    // Slow bumper debris passing through the hole, as dense as the wall.
                    p.push(1, [x, y, z], [0.0, 0.0, 2000.0], cell_mass, dx);
                }
            }
        }
        p.time = 30e-6;
        t.record(&p.view());
        let d = t.to_map()["rear_wall_hole_diameter_mm"];
        assert!((d - 10.0).abs() <= 2.0 * dx * 1e3, "{d} mm");
    }

    /// A plate of [`tracker`] (part 1 the bumper, 2 the rear wall; 0.8 mm, one layer at
    /// spacing 0.2 mm) over ±15 mm with a hole of radius `hole`, its particles at height
    /// `z(r)`; and the spacing.
    fn plate_with_hole(part: u16, hole: f64, z: impl Fn(f64) -> f64) -> (Particles, f64) {
        let mut p = Particles::default();
        let dx = 2e-4;
        let cell_mass = 2700.0 * 8e-4 * dx * dx;
        for ix in -75..75 {
            for iy in -75..75 {
                let (x, y) = ((ix as f64 + 0.5) * dx, (iy as f64 + 0.5) * dx);
                let r = x.hypot(y);
                if r >= hole {
                    p.push(part, [x, y, z(r)], [0.0; 3], cell_mass, dx);
                }
            }
        }
        (p, dx)
    }

    #[test]
    fn the_clear_opening_has_stopped_growing_from_the_frame_it_reached_its_last_size() {
        let mut t = tracker();
        for (time, hole) in [(30e-6, 3e-3), (40e-6, 5e-3), (50e-6, 5e-3)] {
            let (mut p, _) = plate_with_hole(2, hole, |_| 60.4e-3);
            p.time = time;
            t.record(&p.view());
        }
        let m = t.to_map();
        assert_eq!(m["rear_wall_hole_projected_final_time_us"], 40.0);
        assert_eq!(m["rear_wall_hole_final_time_us"], 40.0);
    }

    /// Bending downrange inside r = 10 mm to 2 mm at the hole's edge: out of the ±0.8 mm
    /// slab inside r = 8 mm. The rear wall bulges so round its hole, the bumper's lip
    /// bends so behind the projectile.
    #[test]
    fn a_plate_bending_out_of_its_slab_is_open_in_the_slab_and_closed_in_projection() {
        let (hole, bend) = (5e-3, 10e-3);
        let rise = |r: f64| 2e-3 * ((bend - r) / (bend - hole)).max(0.0);
        for (part, mid, name) in [(1, 0.4e-3, "bumper_hole"), (2, 60.4e-3, "rear_wall_hole")] {
            let mut t = tracker();
            let (mut p, dx) = plate_with_hole(part, hole, |r| mid + rise(r));
            p.time = 40e-6;
            t.record(&p.view());
            let m = t.to_map();
            let (slab, projected) = (
                m[&format!("{name}_diameter_mm")],
                m[&format!("{name}_projected_diameter_mm")],
            );
            assert!(
                (slab - 16.0).abs() <= 2.0 * dx * 1e3,
                "{name}: slab {slab} mm"
            );
            assert!(
                (projected - 10.0).abs() <= 2.0 * dx * 1e3,
                "{name}: projected {projected} mm"
            );
        }
    }

    /// A 10 mm hole whose rim out to r = 6 mm is thinned to 40 % of the plate: the
    /// halved threshold (25 %) closes at the hole's edge, the baseline (50 %) and the
    /// doubled one (100 %) past the thinned rim. The clear opening reads the same, and a
    /// slab narrower or wider than the flat plate's sees the same plate.
    #[test]
    fn the_hole_sensitivity_reads_a_thinned_rim_at_the_halved_threshold_only() {
        let mut t = tracker();
        let (mut p, dx) = plate_with_hole(1, 5e-3, |_| 0.4e-3);
        for i in 0..p.mass.len() {
            if p.position[i][0].hypot(p.position[i][1]) < 6e-3 {
                p.mass[i] *= 0.4;
            }
        }
        p.time = 20e-6;
        t.record(&p.view());
        t.measure_sensitivity(&p.view());
        let table = t.sensitivity();
        let near = |v: Option<f64>, d: f64| v.is_some_and(|v| (v - d).abs() <= 2.0 * dx * 1e3);
        for name in [
            "bumper_hole_diameter_mm",
            "bumper_hole_projected_diameter_mm",
        ] {
            let v = &table.parameters["hole_density_threshold"].metrics[name];
            assert!(near(v.halved, 10.0), "{name}: {v:?}");
            assert!(
                near(v.baseline, 12.0) && near(v.doubled, 12.0),
                "{name}: {v:?}"
            );
            assert_eq!(v.baseline, Some(t.to_map()[name]), "{name}");
        }
        let slab = &table.parameters["slab_half_width"].metrics["bumper_hole_diameter_mm"];
        assert!(
            slab.halved == slab.baseline && slab.doubled == slab.baseline,
            "{slab:?}"
        );
        assert!(
            !table.parameters["slab_half_width"]
                .metrics
                .contains_key("bumper_hole_projected_diameter_mm"),
            "the clear opening has no slab"
        );
        // No cloud yet: no lead, so no tail-fraction row.
        assert!(!table.parameters.contains_key("tail_fraction"));
    }

    /// The projectile's material spread evenly over z = 30–40 mm, the bumper's over
    /// 34–39 mm: the fronts at tail fraction f are 40 − 10f and 39 − 5f mm, so the lead
    /// is 1 − 5f mm: 0.9975, 0.995 and 0.99 mm at f = 0.05, 0.1 and 0.2 %.
    #[test]
    fn the_lead_is_reported_at_the_halved_and_doubled_tail_fraction() {
        let mut t = tracker();
        let mut p = Particles::default();
        for k in 0..1000 {
            let cell = k as f64 + 0.5;
            p.push(
                0,
                [0.0, 0.0, 30e-3 + cell * 1e-5],
                [0.0, 0.0, 6800.0],
                1e-9,
                2e-4,
            );
            p.push(
                1,
                [1e-3, 0.0, 34e-3 + cell * 5e-6],
                [0.0, 0.0, 6000.0],
                1e-9,
                2e-4,
            );
        }
        p.time = 6e-6;
        t.record(&p.view());
        let table = t.sensitivity();
        let lead = &table.parameters["tail_fraction"];
        assert_eq!(lead.baseline_setting, 1e-3);
        let v = lead.metrics["projectile_lead_mm"];
        for (l, expected) in [(v.halved, 0.9975), (v.baseline, 0.995), (v.doubled, 0.99)] {
            assert!(l.is_some_and(|l| (l - expected).abs() < 1e-9), "{v:?}");
        }
        assert_eq!(v.baseline, Some(t.to_map()["projectile_lead_mm"]));
    }

    #[test]
    fn a_broken_off_fragment_of_the_wall_on_its_axis_does_not_close_the_hole() {
        let mut t = tracker();
        let (mut p, dx) = plate_with_hole(2, 5e-3, |_| 60.4e-3);
        let cell_mass = 2700.0 * 8e-4 * dx * dx;
        // Four wall particles crossing the slab on the axis, more than closing the
        // innermost annulus.
        for (x, y) in [(5e-5, 5e-5), (-5e-5, 5e-5), (5e-5, -5e-5), (-5e-5, -5e-5)] {
            p.push(2, [x, y, 60.2e-3], [0.0, 0.0, 80.0], cell_mass, dx);
        }
        p.time = 32e-6;
        t.record(&p.view());
        let hole_sample = t.holes()[0].rear_wall;
        assert_eq!(hole_sample.slab_particles, p.view().len() - 4);
        let d = t.to_map()["rear_wall_hole_diameter_mm"];
        assert!((d - 10.0).abs() <= 2.0 * dx * 1e3, "{d} mm");
    }
}
