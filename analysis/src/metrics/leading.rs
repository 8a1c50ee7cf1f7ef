//! The leading mass of a Whipple primary cloud: which material is at its front, on the
//! axis (docs/reference.md, Case 2: the projectile's material leads the cloud).
//!
//! - `projectile_leading_mass_fraction`: of the cloud's material on the axis
//!   (r ≤ d/4 from the impact axis, d the projectile's diameter) at or ahead of
//!   `F − 1 mm`, the projectile's share of the mass; F is the front of the whole primary
//!   cloud, its `1 − tail_fraction` axial mass quantile (0.1 % by default), all radii.
//!   Absent when no on-axis material lies in that slice: at the coarse 0.4 mm spacing
//!   of whipple-7.1 the front at 8 µs is bumper material off the axis, 7 mm ahead of
//!   the on-axis material (docs/bench/whipple-projectile-lead.md).
//! - `bumper_film_thickness_mm`: how far the bumper's material on the axis runs ahead of
//!   the projectile's there, `max(0, F_b − F_p)` with F_b and F_p the same mass quantile
//!   of each part's on-axis material; 0 when the projectile leads on the axis.
//!
//! The 0.1 % front reads a film of bumper particles a spacing thick ahead of the
//! projectile (docs/bench/whipple-projectile-lead.md), which makes `projectile_lead_mm`
//! negative at every spacing; the mass within 1 mm of the front says whose material the
//! cloud's tip is made of.
use serde::{Deserialize, Serialize};

use super::weighted_quantile;

/// Depth of the leading slice behind the cloud front (m).
pub const LEADING_DEPTH: f64 = 1.0e-3;

/// The on-axis radius as a fraction of the projectile's diameter.
pub const AXIS_RADIUS_FRACTION: f64 = 0.25;

/// A particle of the primary cloud within the on-axis radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisSample {
    /// Axial position (m).
    pub axial: f64,
    /// Mass (kg).
    pub mass: f64,
    /// Projectile material (else bumper material).
    pub projectile: bool,
}

/// The leading-mass metrics of one frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LeadingMass {
    /// The projectile's share of the on-axis mass at or ahead of `front − 1 mm` (–).
    pub projectile_fraction: Option<f64>,
    /// The bumper's on-axis front ahead of the projectile's, ≥ 0 (m).
    pub film_thickness_m: Option<f64>,
}

impl LeadingMass {
    /// The leading mass of the on-axis samples `on_axis` behind the cloud front `front`
    /// (m); `tail` is the tail fraction of the parts' on-axis fronts.
    pub fn measure(front: f64, on_axis: &[AxisSample], tail: f64) -> Self {
        let (mut projectile, mut total) = (0.0, 0.0);
        for s in on_axis.iter().filter(|s| s.axial >= front - LEADING_DEPTH) {
            total += s.mass;
            if s.projectile {
                projectile += s.mass;
            }
        }
        let part_front = |of_projectile: bool| {
            let mut samples: Vec<(f64, f64)> = on_axis
                .iter()
                .filter(|s| s.projectile == of_projectile)
                .map(|s| (s.axial, s.mass))
                .collect();
            weighted_quantile(&mut samples, 1.0 - tail)
        };
        let film_thickness_m = match (part_front(false), part_front(true)) {
            (Some(bumper), Some(projectile)) => Some((bumper - projectile).max(0.0)),
            (None, Some(_)) => Some(0.0),
            _ => None,
        };
        Self {
            projectile_fraction: (total > 0.0).then(|| projectile / total),
            film_thickness_m,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn column(from: f64, to: f64, n: usize, mass: f64, projectile: bool) -> Vec<AxisSample> {
        (0..n)
            .map(|k| AxisSample {
                axial: from + (to - from) * (k as f64 + 0.5) / n as f64,
                mass,
                projectile,
            })
            .collect()
    }

    /// A bumper film 0.2 mm thick ahead of a projectile column: the film is measured,
    /// and within 1 mm of the front the projectile holds 0.8 mm of the 1 mm of equal
    /// line density.
    #[test]
    fn a_thin_bumper_film_ahead_leaves_the_projectile_the_leading_mass() {
        let mut samples = column(40.0e-3, 50.0e-3, 10_000, 1e-9, true);
        samples.extend(column(50.0e-3, 50.2e-3, 200, 1e-9, false));
        let front = 50.2e-3;
        let lead = LeadingMass::measure(front, &samples, 1e-3);
        let fraction = lead.projectile_fraction.expect("a fraction");
        assert!((fraction - 0.8).abs() < 2e-3, "{fraction}");
        let film = lead.film_thickness_m.expect("a film");
        assert!((film - 0.2e-3).abs() < 0.02e-3, "{film}");
    }

    /// The projectile ahead on the axis: no film, and all the leading mass is its own.
    #[test]
    fn a_leading_projectile_has_no_film() {
        let mut samples = column(45.0e-3, 50.0e-3, 1000, 1e-9, true);
        samples.extend(column(40.0e-3, 48.0e-3, 1000, 1e-9, false));
        let lead = LeadingMass::measure(50.0e-3, &samples, 1e-3);
        assert_eq!(lead.film_thickness_m, Some(0.0));
        assert_eq!(lead.projectile_fraction, Some(1.0));
    }

    #[test]
    fn nothing_on_the_axis_measures_nothing() {
        assert_eq!(
            LeadingMass::measure(50.0e-3, &[], 1e-3),
            LeadingMass::default()
        );
    }
}
