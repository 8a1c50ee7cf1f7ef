//! Each metric's sensitivity to its settings (docs/reference.md, "Metric definitions": the
//! report prints the metric's change when `tail_fraction`, the hole threshold and the
//! slab width are halved and doubled).
use std::collections::BTreeMap;

use hvi_case::DebrisCloudSettings;
use serde::{Deserialize, Serialize};

use super::debris::{
    CRATER_PREFIX, CraterMetrics, DEBRIS_CLOUD_FRONT_VELOCITY_KM_S, DEBRIS_CLOUD_LENGTH_MM,
    DEBRIS_CLOUD_MAX_DIAMETER_MM, PlateGeometry, cloud_shape, collect_debris, crater_with,
};
use crate::ParticleView;

/// One metric under a halved, the baseline and a doubled setting.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SensitivityValues {
    /// The metric with the setting halved (in the metric's unit); `None` when absent.
    pub halved: Option<f64>,
    /// The metric with the setting as run; `None` when absent.
    pub baseline: Option<f64>,
    /// The metric with the setting doubled; `None` when absent.
    pub doubled: Option<f64>,
}

impl SensitivityValues {
    /// Largest |change| from the baseline in percent of the baseline; `None` when the
    /// baseline is absent or zero or a variant is absent.
    pub fn max_change_pct(&self) -> Option<f64> {
        let b = self.baseline.filter(|b| *b != 0.0)?;
        let dh = (self.halved? - b).abs();
        let dd = (self.doubled? - b).abs();
        Some(dh.max(dd) / b.abs() * 100.0)
    }
}

/// The metrics that depend on one setting, under that setting halved and doubled.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ParameterSensitivity {
    /// The setting's value in the run.
    pub baseline_setting: f64,
    /// By metric name.
    pub metrics: BTreeMap<String, SensitivityValues>,
}

/// By setting name (`tail_fraction`, `hole_density_threshold`, `slab_half_width`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct SensitivityTable {
    /// Each setting's sensitivities, by setting name.
    pub parameters: BTreeMap<String, ParameterSensitivity>,
}

impl SensitivityTable {
    /// Renames a metric in every parameter's table (e.g. `crater_diameter_mm` →
    /// `rear_wall_hole_diameter_mm`).
    pub fn rename_metric(&mut self, from: &str, to: &str) {
        for p in self.parameters.values_mut() {
            if let Some(v) = p.metrics.remove(from) {
                p.metrics.insert(to.to_owned(), v);
            }
        }
    }

    /// Takes every metric of `other` in place of this table's under the same setting
    /// (a setting this table lacks is taken whole).
    pub fn replace_metrics(&mut self, other: SensitivityTable) {
        for (setting, p) in other.parameters {
            match self.parameters.get_mut(&setting) {
                Some(mine) => mine.metrics.extend(p.metrics),
                None => {
                    self.parameters.insert(setting, p);
                }
            }
        }
    }
}

/// Recomputes the metrics with each of `tail_fraction`, `hole_density_threshold` and
/// `slab_half_width` halved and doubled (the others at their settings). Each parameter
/// lists only the metrics it can affect: `tail_fraction` → cloud length, front velocity,
/// maximum diameter; the other two → the crater metrics (`crater_` prefix).
pub fn sensitivity(
    view: &ParticleView,
    geometry: &PlateGeometry,
    settings: &DebrisCloudSettings,
    symmetry_fraction: f64,
) -> SensitivityTable {
    let debris = collect_debris(view, geometry);
    let mut table = SensitivityTable::default();

    let shape_map = |tail: f64| {
        let s = cloud_shape(&debris, geometry, tail);
        [
            (DEBRIS_CLOUD_LENGTH_MM, s.length_mm),
            (DEBRIS_CLOUD_FRONT_VELOCITY_KM_S, s.front_velocity_km_s),
            (DEBRIS_CLOUD_MAX_DIAMETER_MM, s.max_diameter_mm),
        ]
    };
    let tail = settings.tail_fraction;
    table.parameters.insert(
        "tail_fraction".to_owned(),
        combine(
            tail,
            shape_map(0.5 * tail),
            shape_map(tail),
            shape_map(2.0 * tail),
        ),
    );

    add_hole_sensitivity(
        &mut table,
        view,
        geometry,
        settings,
        symmetry_fraction,
        None,
        CRATER_PREFIX,
    );
    table
}

/// Adds to `table` the hole metrics of one plate under `hole_density_threshold` and
/// `slab_half_width` halved and doubled (the other at its setting): `{prefix}_diameter_mm`,
/// `{prefix}_equivalent_diameter_mm` and `{prefix}_max_extent_mm` from the slab, as
/// [`crater`](super::debris::crater) (all material, `part = None`) or
/// [`crater_of_part`](super::debris::crater_of_part) measures them, and
/// with `part`, `{prefix}_projected_*` from the clear opening
/// ([`projected_hole_of_part`](super::debris::projected_hole_of_part)), which has no slab
/// and so only a threshold row.
pub fn add_hole_sensitivity(
    table: &mut SensitivityTable,
    view: &ParticleView,
    geometry: &PlateGeometry,
    settings: &DebrisCloudSettings,
    symmetry_fraction: f64,
    part: Option<u16>,
    prefix: &str,
) {
    let (thr, slab) = (settings.hole_density_threshold, settings.slab_half_width);
    let hole = |threshold: f64, slab: f64| {
        crater_with(view, geometry, threshold, slab, symmetry_fraction, part)
    };
    let base = hole(thr, slab);
    let mut add = |setting: &str, value: f64, prefix: &str, variants: [&CraterMetrics; 3]| {
        let entry = table
            .parameters
            .entry(setting.to_owned())
            .or_insert_with(|| ParameterSensitivity {
                baseline_setting: value,
                metrics: BTreeMap::new(),
            });
        let finite = |v: Option<f64>| v.filter(|v| v.is_finite());
        let [halved, baseline, doubled] = variants;
        for (suffix, pick) in HOLE_METRICS {
            entry.metrics.insert(
                format!("{prefix}_{suffix}"),
                SensitivityValues {
                    halved: finite(pick(halved)),
                    baseline: finite(pick(baseline)),
                    doubled: finite(pick(doubled)),
                },
            );
        }
    };
    let (thinner, thicker) = (hole(0.5 * thr, slab), hole(2.0 * thr, slab));
    add(
        "hole_density_threshold",
        thr,
        prefix,
        [&thinner, &base, &thicker],
    );
    let (narrow, wide) = (hole(thr, 0.5 * slab), hole(thr, 2.0 * slab));
    add("slab_half_width", slab, prefix, [&narrow, &base, &wide]);
    if part.is_some() {
        let clear = |threshold: f64| hole(threshold, f64::INFINITY);
        add(
            "hole_density_threshold",
            thr,
            &format!("{prefix}_projected"),
            [&clear(0.5 * thr), &clear(thr), &clear(2.0 * thr)],
        );
    }
}

/// The hole metrics a sensitivity table lists, by name suffix.
type HoleMetric = (&'static str, fn(&CraterMetrics) -> Option<f64>);
const HOLE_METRICS: [HoleMetric; 3] = [
    ("diameter_mm", |c| c.diameter_mm),
    ("equivalent_diameter_mm", |c| c.equivalent_diameter_mm),
    ("max_extent_mm", |c| c.max_extent_mm),
];

fn combine<const N: usize>(
    setting: f64,
    halved: [(&str, Option<f64>); N],
    baseline: [(&str, Option<f64>); N],
    doubled: [(&str, Option<f64>); N],
) -> ParameterSensitivity {
    let finite = |v: Option<f64>| v.filter(|v| v.is_finite());
    let metrics = (0..N)
        .map(|i| {
            (
                baseline[i].0.to_owned(),
                SensitivityValues {
                    halved: finite(halved[i].1),
                    baseline: finite(baseline[i].1),
                    doubled: finite(doubled[i].1),
                },
            )
        })
        .collect();
    ParameterSensitivity {
        baseline_setting: setting,
        metrics,
    }
}
