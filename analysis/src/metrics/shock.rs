//! Shock pressure and shock speed of the symmetric flyer-plate problem (docs/reference.md,
//! "Verification problems").
//!
//! The flyer lies at lower axial coordinates and strikes the target's face at
//! `target_extent[0]`; the shock runs through the target towards +axis. At each
//! [`ShockTracker::record`]:
//!
//! 1. The target's particles are binned into layers of one spacing along the axis
//!    (Eulerian, counted from the target's original start); each layer gets the
//!    arithmetic mean pressure of its particles, the mass-weighted mean axial velocity,
//!    and the mean axial coordinate of its particles as its position → 1D profiles.
//! 2. Plateau = median of the layer pressures above half the profile's maximum; the
//!    plateau particle velocity is the median layer velocity over the same layers.
//! 3. Front = the furthest position towards +axis where the profile crosses half the
//!    plateau, linearly interpolated between the two layers that bracket the crossing.
//!    If the last layer is still above half the plateau (the shock reached the rear
//!    free face) the record has no front.
//!
//! [`ShockTracker::finish`] keeps the records whose front lies between 20 % and 80 % of
//! the target thickness from its start (lab frame; the target is initially at rest, so
//! the lab-frame front speed is the shock speed Us), fits the front position against
//! time by least squares (Us = slope) and averages the plateau pressure and particle
//! velocity over the same records. The pressure is the mean pressure field (the EOS
//! pressure), not the axial stress; with strength on, σ_zz exceeds it by (2/3)·Y.

use std::collections::{BTreeMap, HashMap};

use hvi_case::Axis;
use serde::{Deserialize, Serialize};

use super::{MetricsError, is_positive, layer_profile, linear_fit, median};
use crate::ParticleView;

/// Metric name: mean plateau pressure over the fitted records (GPa).
pub const SHOCK_PRESSURE_GPA: &str = "shock_pressure_gpa";
/// Metric name: shock speed Us, the slope of the front position against time (km/s).
pub const SHOCK_SPEED_KM_S: &str = "shock_speed_km_s";
/// Plateau particle velocity (km/s); up = v/2 for the symmetric impact.
pub const SHOCK_PARTICLE_VELOCITY_KM_S: &str = "shock_particle_velocity_km_s";

/// Fraction of the target thickness between which fronts enter the fit.
pub const FIT_WINDOW: [f64; 2] = [0.2, 0.8];

/// One recorded instant.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShockRecord {
    /// Simulation time of the record (s).
    pub time_s: f64,
    /// Half-plateau crossing (m, absolute axial coordinate).
    pub front_m: Option<f64>,
    /// Plateau pressure (Pa).
    pub plateau_pa: Option<f64>,
    /// Plateau particle velocity along the axis (m/s).
    pub particle_velocity_m_s: Option<f64>,
}

/// Result of [`ShockTracker::finish`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShockMetrics {
    /// Mean plateau pressure over the records in the fit window (GPa).
    pub shock_pressure_gpa: f64,
    /// Shock speed Us, the least-squares slope of the front position against time (km/s).
    pub shock_speed_km_s: f64,
    /// Mean plateau particle velocity (km/s), `None` if no plateau layer had one.
    pub particle_velocity_km_s: Option<f64>,
    /// Records in the fit window / all records.
    pub records_used: usize,
    /// All records taken.
    pub records_total: usize,
    /// RMS residual of the front-position fit (m).
    pub fit_rms_m: f64,
}

impl ShockMetrics {
    /// `shock_pressure_gpa`, `shock_speed_km_s` and `shock_particle_velocity_km_s`.
    pub fn to_map(&self) -> BTreeMap<String, f64> {
        let mut m = BTreeMap::new();
        m.insert(SHOCK_PRESSURE_GPA.to_owned(), self.shock_pressure_gpa);
        m.insert(SHOCK_SPEED_KM_S.to_owned(), self.shock_speed_km_s);
        if let Some(up) = self.particle_velocity_km_s {
            m.insert(SHOCK_PARTICLE_VELOCITY_KM_S.to_owned(), up);
        }
        m.retain(|_, v| v.is_finite());
        m
    }
}

/// Follows the shock front through the target (see the module documentation).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ShockTracker {
    axis: Axis,
    target_part: u16,
    extent: [f64; 2],
    spacing: f64,
    records: Vec<ShockRecord>,
}

impl ShockTracker {
    /// `target_part`: the target's part index; `target_extent`: its original
    /// `[start, end]` along `axis` (m), the flyer striking `start`; `spacing`: particle
    /// spacing (m), the layer width.
    pub fn new(axis: Axis, target_part: u16, target_extent: [f64; 2], spacing: f64) -> Self {
        Self {
            axis,
            target_part,
            extent: target_extent,
            spacing,
            records: Vec::new(),
        }
    }

    /// Profiles the target at `view.time` and stores the front and plateau.
    pub fn record(&mut self, view: &ParticleView) {
        let rec = self.measure(view);
        self.records.push(rec);
    }

    /// Every record so far (for plots of front position against time).
    pub fn records(&self) -> &[ShockRecord] {
        &self.records
    }

    fn measure(&self, view: &ParticleView) -> ShockRecord {
        let mut rec = ShockRecord {
            time_s: view.time,
            front_m: None,
            plateau_pa: None,
            particle_velocity_m_s: None,
        };
        if !is_positive(self.spacing) {
            return rec;
        }
        let a = self.axis.index();
        let part = Some(self.target_part);
        let p = layer_profile(view, a, part, self.extent[0], self.spacing, false, |i| {
            view.pressure[i]
        });
        let v: HashMap<i64, f64> =
            layer_profile(view, a, part, self.extent[0], self.spacing, true, |i| {
                view.velocity[i][a]
            })
            .into_iter()
            .map(|l| (l.index, l.value))
            .collect();
        let Some(pmax) = p.iter().map(|l| l.value).max_by(f64::total_cmp) else {
            return rec;
        };
        if !is_positive(pmax) {
            return rec;
        }
        let high: Vec<_> = p.iter().filter(|l| l.value > 0.5 * pmax).collect();
        let plateau = median(&mut high.iter().map(|l| l.value).collect::<Vec<_>>());
        let mut up: Vec<f64> = high
            .iter()
            .filter_map(|l| v.get(&l.index).copied())
            .collect();
        rec.particle_velocity_m_s = median(&mut up);
        rec.plateau_pa = plateau;
        let Some(plateau) = plateau else { return rec };
        let half = 0.5 * plateau;
        // Furthest layer at or above half the plateau, and the one after it.
        if let Some(i) = p.iter().rposition(|l| l.value >= half)
            && let Some(next) = p.get(i + 1)
        {
            let cur = p[i];
            let f = (cur.value - half) / (cur.value - next.value);
            rec.front_m = Some(cur.position + f * (next.position - cur.position));
        }
        rec
    }

    /// Shock speed and plateau pressure from the records whose front lies within
    /// [`FIT_WINDOW`] of the target thickness.
    pub fn finish(&self) -> Result<ShockMetrics, MetricsError> {
        let thickness = self.extent[1] - self.extent[0];
        if !is_positive(thickness) {
            return Err(MetricsError::InvalidArgument {
                name: "target extent",
                message: format!("{:?} must have end > start", self.extent),
            });
        }
        if !is_positive(self.spacing) {
            return Err(MetricsError::InvalidArgument {
                name: "spacing",
                message: format!("{} must be positive", self.spacing),
            });
        }
        let used: Vec<&ShockRecord> = self
            .records
            .iter()
            .filter(|r| {
                r.plateau_pa.is_some()
                    && r.front_m.is_some_and(|f| {
                        let x = (f - self.extent[0]) / thickness;
                        (FIT_WINDOW[0]..=FIT_WINDOW[1]).contains(&x)
                    })
            })
            .collect();
        let points: Vec<(f64, f64)> = used
            .iter()
            .map(|r| (r.time_s, r.front_m.unwrap_or_default()))
            .collect();
        let Some((slope, _, rms)) = linear_fit(&points) else {
            return Err(MetricsError::TooFewRecords {
                what: "shock tracker",
                needed: 2,
                got: used.len(),
                total: self.records.len(),
                hint: "record more often while the front crosses 20–80 % of the target",
            });
        };
        let n = used.len() as f64;
        let pressure = used.iter().filter_map(|r| r.plateau_pa).sum::<f64>() / n;
        let ups: Vec<f64> = used
            .iter()
            .filter_map(|r| r.particle_velocity_m_s)
            .collect();
        let up = (!ups.is_empty()).then(|| ups.iter().sum::<f64>() / ups.len() as f64);
        Ok(ShockMetrics {
            shock_pressure_gpa: pressure * 1e-9,
            shock_speed_km_s: slope * 1e-3,
            particle_velocity_km_s: up.map(|u| u * 1e-3),
            records_used: used.len(),
            records_total: self.records.len(),
            fit_rms_m: rms,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::test_support::Particles;
    use approx::assert_relative_eq;

    /// A 1D column of particles (3 × 3 in cross-section) for a target on [0, 10 mm] hit at
    /// 0, with a shock front at Us·t (Lagrangian = lab, target at rest ahead of it)
    /// smoothed over `ramp`, shocked material moving at up. A flyer part behind, with its
    /// own pressures, must be ignored.
    fn shocked(t: f64, us: f64, up: f64, p: f64, ramp: f64, dx: f64) -> Particles {
        let mut ps = Particles {
            time: t,
            ..Default::default()
        };
        let n = (10e-3 / dx).round() as usize;
        let front = us * t;
        for k in 0..n {
            let x0 = (k as f64 + 0.5) * dx;
            // Arrival time at the half-crossing; the material ahead is at rest.
            let shocked = 0.5 * (1.0 + ((front - x0) / ramp).tanh());
            let s = x0 + up * (t - x0 / us).max(0.0);
            for j in 0..3 {
                for i in 0..3 {
                    ps.push(
                        1,
                        [i as f64 * dx, j as f64 * dx, s],
                        [0.0, 0.0, up * shocked],
                        1.0,
                        dx,
                    );
                    *ps.pressure.last_mut().unwrap() = p * shocked;
                }
            }
        }
        // Flyer: behind the impact face, at a different pressure.
        for k in 0..20 {
            ps.push(
                0,
                [0.0, 0.0, -(k as f64 + 0.5) * dx + up * t],
                [0.0, 0.0, up],
                1.0,
                dx,
            );
            *ps.pressure.last_mut().unwrap() = 3.0 * p;
        }
        ps
    }

    #[test]
    fn moving_step_gives_set_speed_and_pressure() {
        let (us, up, p, dx) = (6728.0, 1000.0, 18.19e9, 5e-5);
        let mut tr = ShockTracker::new(Axis::Z, 1, [0.0, 10e-3], dx);
        let t_cross = 10e-3 / us;
        for r in 0..=60 {
            let t = t_cross * r as f64 / 60.0;
            tr.record(&shocked(t, us, up, p, 1.5 * dx, dx).view());
        }
        let m = tr.finish().unwrap();
        assert!(m.records_used >= 30, "{m:?}");
        assert_relative_eq!(m.shock_speed_km_s, 6.728, max_relative = 1e-3);
        assert_relative_eq!(m.shock_pressure_gpa, 18.19, max_relative = 1e-3);
        assert_relative_eq!(m.particle_velocity_km_s.unwrap(), 1.0, max_relative = 1e-3);
        let map = m.to_map();
        assert!(map.contains_key(SHOCK_PRESSURE_GPA) && map.contains_key(SHOCK_SPEED_KM_S));
    }

    #[test]
    fn sharp_step_also_gives_set_speed() {
        let (us, up, p, dx) = (5000.0, 500.0, 5e9, 1e-4);
        let mut tr = ShockTracker::new(Axis::Z, 1, [0.0, 10e-3], dx);
        for r in 0..=80 {
            let t = 2e-6 * r as f64 / 80.0;
            tr.record(&shocked(t, us, up, p, 1e-9, dx).view());
        }
        let m = tr.finish().unwrap();
        assert_relative_eq!(m.shock_speed_km_s, 5.0, max_relative = 1e-2);
        assert_relative_eq!(m.shock_pressure_gpa, 5.0, max_relative = 1e-9);
    }

    #[test]
    fn too_few_records_is_an_error() {
        let mut tr = ShockTracker::new(Axis::Z, 1, [0.0, 10e-3], 1e-4);
        tr.record(&shocked(0.0, 5000.0, 500.0, 5e9, 1e-4, 1e-4).view());
        tr.record(&shocked(1e-6, 5000.0, 500.0, 5e9, 1e-4, 1e-4).view());
        let e = tr.finish().unwrap_err();
        assert!(
            matches!(
                e,
                MetricsError::TooFewRecords {
                    got: 1,
                    total: 2,
                    ..
                }
            ),
            "{e}"
        );
        assert!(
            ShockTracker::new(Axis::Z, 1, [1.0, 0.0], 1e-4)
                .finish()
                .is_err()
        );
    }
}
