//! Stress-wave arrival at the FE gauges of a plate impact (`metrics.fe_gauges` of a
//! `debris_cloud` case): does the FE ring around the SPH impact zone carry the wave
//! the impact sends out?
//!
//! A gauge's arrival time is the first time its von Mises stress exceeds
//! `arrival_threshold` (default 10 %) of the peak it reaches in the run, counted from
//! first contact. Its reference is the elastic-wave time r / c_L, with r the in-plane
//! distance from the impact point (the projectile's centre projected on the plate) and
//! c_L = √((K + 4G/3)/ρ) of the target's material. Near the impact the wave is a shock
//! that outruns c_L, so the arrival at a few plate thicknesses comes earlier than
//! r / c_L; the speed between the nearest and the farthest gauge,
//! `fe_ring_wave_speed_m_s` (reference c_L), is what the ring itself carries.
//!
//! A gauge whose peak stays below 1e-3 of the largest gauge's has not seen the wave
//! (round-off ahead of the front) and reports no arrival.
use std::collections::BTreeMap;
use std::path::Path;

use hvi_case::{DebrisCloudSettings, LoadedCase, Shape};

use crate::partner::CouplerError;
use crate::pulse::read_gauge;

/// Peak below which a gauge counts as silent, relative to the loudest gauge.
const NOISE: f64 = 1e-3;

fn peak(series: &[(f64, f64)]) -> f64 {
    series.iter().map(|(_, v)| v.abs()).fold(0.0, f64::max)
}

/// First time (s) at which `series` exceeds `threshold` of its peak |value|.
fn arrival(series: &[(f64, f64)], threshold: f64) -> Option<f64> {
    let peak = peak(series);
    (peak > 0.0)
        .then(|| {
            series
                .iter()
                .find(|(_, v)| v.abs() > threshold * peak)
                .map(|(t, _)| *t)
        })
        .flatten()
}

fn centre(shape: &Shape) -> [f64; 3] {
    match shape {
        Shape::Box { min, max } => std::array::from_fn(|k| 0.5 * (min[k] + max[k])),
        Shape::Sphere { center, .. } => *center,
        Shape::Cylinder { base, .. } => *base,
    }
}

/// Adds `fe_gauge_<name>_arrival_us` for each gauge and `fe_ring_wave_speed_m_s`, with
/// their references, from `fem/gauges.csv` of the run in `out`; `contact` is the time
/// of first contact (s).
pub fn measure(
    loaded: &LoadedCase,
    m: &DebrisCloudSettings,
    out: &Path,
    contact: f64,
    metrics: &mut BTreeMap<String, f64>,
    reference: &mut BTreeMap<String, f64>,
) -> Result<(), CouplerError> {
    if m.fe_gauges.is_empty() {
        return Ok(());
    }
    let setup = |msg: String| CouplerError::Setup(format!("{}: {msg}", loaded.path.display()));
    let c = &loaded.case;
    let projectile = loaded
        .part_index(&m.projectile)
        .ok_or_else(|| setup(format!("no part `{}`", m.projectile)))?;
    let target = loaded
        .part_index(&m.target)
        .ok_or_else(|| setup(format!("no part `{}`", m.target)))?;
    let mat = loaded.material_of(target);
    let rest = mat.eos.evaluate(mat.density, mat.density, 0.0);
    let c_l = mat.longitudinal_wave_speed(rest.sound_speed, mat.density);
    let impact = centre(&c.parts[projectile].shape);
    let k = m.axis.index();
    let path = out.join("fem").join("gauges.csv");
    let mut seen = Vec::new();
    for name in &m.fe_gauges {
        let point = c
            .fem
            .iter()
            .flat_map(|f| &f.gauges)
            .find(|g| &g.name == name)
            .map(|g| g.point)
            .ok_or_else(|| setup(format!("metrics.fe_gauges: no FE gauge `{name}`")))?;
        let r = (0..3)
            .filter(|&j| j != k)
            .map(|j| (point[j] - impact[j]).powi(2))
            .sum::<f64>()
            .sqrt();
        let series = read_gauge(&path, &format!("{name}.von_mises_pa"))?;
        seen.push((name, r, series));
    }
    let loudest = seen.iter().map(|(_, _, s)| peak(s)).fold(0.0, f64::max);
    let mut arrivals = Vec::new();
    for (name, r, series) in &seen {
        if peak(series) < NOISE * loudest {
            continue;
        }
        let Some(t) = arrival(series, m.arrival_threshold) else {
            continue;
        };
        let key = format!("fe_gauge_{name}_arrival_us");
        metrics.insert(key.clone(), (t - contact) * 1e6);
        reference.insert(key, r / c_l * 1e6);
        arrivals.push((*r, t));
    }
    arrivals.sort_by(|a, b| a.0.total_cmp(&b.0));
    if let (Some(&(r0, t0)), Some(&(r1, t1))) = (arrivals.first(), arrivals.last())
        && r1 > r0
        && t1 > t0
    {
        metrics.insert("fe_ring_wave_speed_m_s".into(), (r1 - r0) / (t1 - t0));
        reference.insert("fe_ring_wave_speed_m_s".into(), c_l);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrival_is_the_first_crossing_of_the_threshold() {
        let s: Vec<(f64, f64)> = (0..100)
            .map(|i| {
                let t = i as f64 * 1e-8;
                (t, if i < 40 { 0.0 } else { (i - 40) as f64 })
            })
            .collect();
        // Peak 59 at i = 99; 10 % of it is 5.9, first exceeded at i = 46.
        assert_eq!(arrival(&s, 0.1), Some(46e-8));
    }

    #[test]
    fn a_silent_gauge_has_no_arrival() {
        assert_eq!(arrival(&[(0.0, 0.0), (1e-6, 0.0)], 0.1), None);
        assert_eq!(arrival(&[], 0.1), None);
    }
}
