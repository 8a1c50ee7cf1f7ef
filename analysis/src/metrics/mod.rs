//! Case metrics as pure functions over a [`ParticleView`], exactly as docs/reference.md
//! ("Metric definitions", "Verification problems") defines them.
//!
//! - [`debris`]: debris-cloud length, front velocity, maximum diameter, crater/hole
//!   diameters, mass–velocity distribution.
//! - [`leading`]: who holds the mass at a Whipple primary cloud's front on the axis.
//! - [`sensitivity`](mod@sensitivity): those metrics and the Whipple holes under their
//!   settings halved and doubled.
//! - [`shock`]: plateau pressure and shock speed of the symmetric flyer-plate problem.
//! - [`wave`]: speed and amplitude of a low-amplitude pulse along a bar.
//! - [`whipple`]: bumper and rear-wall holes, primary and secondary clouds of a Whipple
//!   shield.
//! - [`perforation`]: the rear wall's verdict (through-hole, crack, detached spall).
//! - [`verdict`]: that verdict beside the ballistic-limit equation's.
//! - [`fragments`]: the connected fragments of a debris cloud, counted in the full body.
//!
//! Every function reads positions along a case [`Axis`] and the two remaining axes in
//! ascending order (`z` → `(x, y)`, `x` → `(y, z)`, `y` → `(x, z)`); see [`plane_axes`].

pub mod debris;
pub mod fragments;
pub mod leading;
pub mod perforation;
mod pieces;
pub mod sensitivity;
pub mod shock;
pub mod verdict;
pub mod wave;
pub mod whipple;

use std::collections::HashMap;

use hvi_case::Axis;

use crate::ParticleView;

pub use debris::{
    CraterMetrics, DebrisCloudMetrics, MassVelocityHistogram, PlateGeometry, crater, debris_cloud,
};
pub use sensitivity::{ParameterSensitivity, SensitivityTable, SensitivityValues, sensitivity};
pub use shock::{ShockMetrics, ShockTracker};
pub use wave::{WaveMetrics, WaveTracker};
pub use whipple::WhippleTracker;

/// Why a metric could not be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MetricsError {
    /// Too few recorded instants qualified for a fit.
    #[error("{what}: {got} usable record(s) of {total}, at least {needed} needed ({hint})")]
    TooFewRecords {
        /// The metric or fit that needs the records.
        what: &'static str,
        /// Records the fit needs at least.
        needed: usize,
        /// Records that qualified.
        got: usize,
        /// Records taken in all.
        total: usize,
        /// How to record so that more records qualify.
        hint: &'static str,
    },
    /// An argument that cannot describe the problem (non-positive spacing, empty extent…).
    #[error("invalid {name}: {message}")]
    InvalidArgument {
        /// The argument.
        name: &'static str,
        /// Why it cannot be used.
        message: String,
    },
}

/// `x > 0` and finite (false for NaN).
pub(crate) fn is_positive(x: f64) -> bool {
    x > 0.0 && x.is_finite()
}

/// The two in-plane axis indices for an axial `axis`, in ascending order.
pub fn plane_axes(axis: Axis) -> [usize; 2] {
    match axis {
        Axis::X => [1, 2],
        Axis::Y => [0, 2],
        Axis::Z => [0, 1],
    }
}

/// Weighted quantile with the midpoint convention: with the samples `(value, weight)`
/// sorted by value and cumulative weights `C_i = Σ_{j<i} w_j + w_i/2`, the quantile at
/// fraction `q` is the value interpolated linearly in `C` at `q·W`, clamped to the
/// smallest and largest value. For `N` equal weights at the centres of `N` equal cells
/// of `[a, b]` it returns exactly `a + q (b − a)` (for `q` within half a cell of the
/// ends), so a uniform distribution's quantile is recovered without a half-cell bias.
///
/// Samples with non-finite value or non-positive weight are ignored. `None` when no
/// sample remains. `samples` is sorted in place.
pub(crate) fn weighted_quantile(samples: &mut Vec<(f64, f64)>, q: f64) -> Option<f64> {
    samples.retain(|(x, w)| x.is_finite() && w.is_finite() && *w > 0.0);
    if samples.is_empty() {
        return None;
    }
    samples.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = samples.iter().map(|s| s.1).sum();
    let target = q.clamp(0.0, 1.0) * total;
    let mut below = 0.0; // Σ of weights before sample i
    let mut prev: Option<(f64, f64)> = None; // (value, C) of the previous sample
    for &(x, w) in samples.iter() {
        let c = below + 0.5 * w;
        if c >= target {
            return Some(match prev {
                None => x,
                Some((xp, cp)) if c > cp => xp + (x - xp) * (target - cp) / (c - cp),
                Some(_) => x,
            });
        }
        prev = Some((x, c));
        below += w;
    }
    samples.last().map(|s| s.0)
}

/// One layer of a 1D profile along an axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Layer {
    /// Layer index: `floor((s − origin)/spacing)`.
    pub index: i64,
    /// Arithmetic mean of the member particles' axial coordinates (m).
    pub position: f64,
    /// Mean of the field over the member particles (see [`layer_profile`]).
    pub value: f64,
    pub count: usize,
}

/// Bins the particles of `part` (all parts when `None`) into layers of width `spacing`
/// along `axis`, counted from `origin`, and returns the non-empty layers in increasing
/// position. `value` is the arithmetic mean of `field` over the layer's particles, or
/// the mass-weighted mean when `mass_weighted`. Particles with a non-finite coordinate
/// or field value are skipped.
pub(crate) fn layer_profile(
    view: &ParticleView,
    axis: usize,
    part: Option<u16>,
    origin: f64,
    spacing: f64,
    mass_weighted: bool,
    field: impl Fn(usize) -> f64,
) -> Vec<Layer> {
    #[derive(Default)]
    struct Acc {
        pos: f64,
        num: f64,
        den: f64,
        count: usize,
    }
    let mut acc: HashMap<i64, Acc> = HashMap::new();
    for i in 0..view.len() {
        if part.is_some_and(|p| view.part[i] != p) {
            continue;
        }
        let s = view.position[i][axis];
        let f = field(i);
        if !s.is_finite() || !f.is_finite() {
            continue;
        }
        let w = if mass_weighted { view.mass[i] } else { 1.0 };
        let k = ((s - origin) / spacing).floor() as i64;
        let a = acc.entry(k).or_default();
        a.pos += s;
        a.num += w * f;
        a.den += w;
        a.count += 1;
    }
    let mut layers: Vec<Layer> = acc
        .into_iter()
        .filter(|(_, a)| a.den > 0.0)
        .map(|(index, a)| Layer {
            index,
            position: a.pos / a.count as f64,
            value: a.num / a.den,
            count: a.count,
        })
        .collect();
    layers.sort_by_key(|l| l.index);
    layers
}

/// Least-squares straight line `y = a + b t`: returns `(b, a, rms residual)`; `None`
/// with fewer than two points or all `t` equal.
pub(crate) fn linear_fit(points: &[(f64, f64)]) -> Option<(f64, f64, f64)> {
    let n = points.len();
    if n < 2 {
        return None;
    }
    let nf = n as f64;
    let tm = points.iter().map(|p| p.0).sum::<f64>() / nf;
    let ym = points.iter().map(|p| p.1).sum::<f64>() / nf;
    let stt: f64 = points.iter().map(|p| (p.0 - tm).powi(2)).sum();
    if stt <= 0.0 {
        return None;
    }
    let sty: f64 = points.iter().map(|p| (p.0 - tm) * (p.1 - ym)).sum();
    let b = sty / stt;
    let a = ym - b * tm;
    let rms = (points
        .iter()
        .map(|p| (p.1 - a - b * p.0).powi(2))
        .sum::<f64>()
        / nf)
        .sqrt();
    Some((b, a, rms))
}

/// Median of a non-empty slice (sorted in place); `None` when empty.
pub(crate) fn median(values: &mut [f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    Some(if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    })
}

/// Synthetic particle sets for the tests: owned fields and their [`ParticleView`].
#[cfg(test)]
pub(crate) mod test_support {
    use crate::ParticleView;

    /// An owned set of particles (the fields of a [`ParticleView`]).
    #[derive(Clone, Debug, Default)]
    pub struct Particles {
        pub time: f64,
        pub id: Vec<u32>,
        pub part: Vec<u16>,
        pub position: Vec<[f64; 3]>,
        pub velocity: Vec<[f64; 3]>,
        pub mass: Vec<f64>,
        pub density: Vec<f64>,
        pub smoothing_length: Vec<f64>,
        pub pressure: Vec<f64>,
        pub von_mises: Vec<f64>,
        pub plastic_strain: Vec<f64>,
        pub internal_energy: Vec<f64>,
        pub temperature: Vec<f64>,
        pub damage: Vec<f64>,
        pub failed: Vec<bool>,
    }

    impl Particles {
        /// Adds one particle with the given part, position, velocity, mass and h; the
        /// other fields get plausible constants.
        pub fn push(&mut self, part: u16, x: [f64; 3], v: [f64; 3], m: f64, h: f64) {
            self.id.push(self.id.len() as u32);
            self.part.push(part);
            self.position.push(x);
            self.velocity.push(v);
            self.mass.push(m);
            self.density.push(2703.0);
            self.smoothing_length.push(h);
            self.pressure.push(0.0);
            self.von_mises.push(0.0);
            self.plastic_strain.push(0.0);
            self.internal_energy.push(0.0);
            self.temperature.push(293.0);
            self.damage.push(0.0);
            self.failed.push(false);
        }

        pub fn view(&self) -> ParticleView<'_> {
            ParticleView {
                time: self.time,
                id: &self.id,
                part: &self.part,
                position: &self.position,
                velocity: &self.velocity,
                mass: &self.mass,
                density: &self.density,
                smoothing_length: &self.smoothing_length,
                pressure: &self.pressure,
                von_mises: &self.von_mises,
                plastic_strain: &self.plastic_strain,
                internal_energy: &self.internal_energy,
                temperature: &self.temperature,
                damage: &self.damage,
                failed: &self.failed,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn quantile_of_uniform_cells_is_exact() {
        let n = 1000;
        let mut s: Vec<(f64, f64)> = (0..n).map(|i| ((i as f64 + 0.5) / n as f64, 1.0)).collect();
        for q in [0.001, 0.1, 0.5, 0.9, 0.999] {
            let v = weighted_quantile(&mut s, q).unwrap();
            assert_relative_eq!(v, q, epsilon = 1e-12);
        }
        // Clamped to the extreme samples beyond half a cell.
        assert_relative_eq!(weighted_quantile(&mut s, 1.0).unwrap(), 0.9995);
        assert_relative_eq!(weighted_quantile(&mut s, 0.0).unwrap(), 0.0005);
    }

    #[test]
    fn quantile_respects_weights_and_ignores_bad_samples() {
        let mut s = vec![(0.0, 3.0), (1.0, 1.0), (f64::NAN, 5.0), (7.0, 0.0)];
        // C = 1.5 at 0, 3.5 at 1; W = 4; q = 0.75 → target 3 → 0.75 between.
        assert_relative_eq!(weighted_quantile(&mut s, 0.75).unwrap(), 0.75);
        assert_eq!(weighted_quantile(&mut Vec::new(), 0.5), None);
    }

    proptest::proptest! {
        #[test]
        fn quantile_is_monotone_and_bounded(
            samples in proptest::collection::vec((-1e3f64..1e3, 1e-6f64..1.0), 1..60),
            q1 in 0.0f64..1.0,
            q2 in 0.0f64..1.0,
        ) {
            let (lo, hi) = (q1.min(q2), q1.max(q2));
            let mut s = samples.clone();
            let a = weighted_quantile(&mut s, lo).unwrap();
            let b = weighted_quantile(&mut s, hi).unwrap();
            let min = samples.iter().map(|x| x.0).fold(f64::INFINITY, f64::min);
            let max = samples.iter().map(|x| x.0).fold(f64::NEG_INFINITY, f64::max);
            proptest::prop_assert!(a <= b + 1e-9);
            proptest::prop_assert!(a >= min && b <= max);
        }
    }

    #[test]
    fn linear_fit_recovers_slope() {
        let p: Vec<(f64, f64)> = (0..10).map(|i| (i as f64, 2.0 + 3.0 * i as f64)).collect();
        let (b, a, rms) = linear_fit(&p).unwrap();
        assert_relative_eq!(b, 3.0, epsilon = 1e-12);
        assert_relative_eq!(a, 2.0, epsilon = 1e-12);
        assert!(rms < 1e-12);
        assert!(linear_fit(&p[..1]).is_none());
    }

    #[test]
    fn median_odd_even() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&mut [4.0, 1.0, 2.0, 3.0]), Some(2.5));
        assert_eq!(median(&mut []), None);
    }
}
