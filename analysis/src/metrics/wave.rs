//! Speed of a low-amplitude pulse along a bar (docs/reference.md, "Elastic wave in a bar").
//!
//! The case starts a smooth velocity pulse (cos², centre `c`, width `W`) in a bar at
//! rest; it splits into two halves running towards ±axis. [`WaveTracker`] follows the
//! one running towards +axis. At each [`WaveTracker::record`]:
//!
//! 1. The bar's particles are binned into layers of one spacing along the axis (counted
//!    from the bar's start); each layer gets the mass-weighted mean axial velocity and
//!    the mean axial coordinate of its particles.
//! 2. Among the layers ahead of the pulse's initial centre (position > `c`), the layer
//!    with the largest |velocity| is the peak; a parabola through it and its two
//!    neighbours gives the peak position and amplitude (signed as the pulse).
//!
//! [`WaveTracker::finish`] keeps the records whose peak lies more than one pulse width
//! from both ends of the bar *and* more than one width ahead of the initial centre (so
//! the two halves no longer overlap and shift the apparent peak), fits the peak position
//! against time by least squares (speed = slope) and reports the amplitude at the first
//! and last kept record, and their ratio, for dispersion and damping.

use std::collections::BTreeMap;

use hvi_case::Axis;
use serde::{Deserialize, Serialize};

use super::{Layer, MetricsError, is_positive, layer_profile, linear_fit};
use crate::ParticleView;

/// Metric name: speed of the +axis pulse, the slope of its peak position (m/s).
pub const WAVE_SPEED_M_S: &str = "wave_speed_m_s";
/// Metric name: peak velocity at the last record used over that at the first (–).
pub const PULSE_AMPLITUDE_RATIO: &str = "pulse_amplitude_ratio";

/// One recorded instant.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WaveRecord {
    /// Simulation time of the record (s).
    pub time_s: f64,
    /// Interpolated peak position (m, absolute axial coordinate).
    pub peak_m: Option<f64>,
    /// Interpolated peak velocity (m/s).
    pub amplitude_m_s: Option<f64>,
}

/// Result of [`WaveTracker::finish`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WaveMetrics {
    /// Pulse speed, the least-squares slope of the peak position against time (m/s).
    pub wave_speed_m_s: f64,
    /// Peak velocity at the first and the last record used (m/s).
    pub first_amplitude_m_s: f64,
    /// Peak velocity at the last record used (m/s).
    pub last_amplitude_m_s: f64,
    /// last / first.
    pub pulse_amplitude_ratio: f64,
    /// Records kept for the fit (peak clear of the ends and of the initial centre).
    pub records_used: usize,
    /// All records taken.
    pub records_total: usize,
    /// RMS residual of the peak-position fit (m).
    pub fit_rms_m: f64,
}

impl WaveMetrics {
    /// `wave_speed_m_s` and `pulse_amplitude_ratio`.
    pub fn to_map(&self) -> BTreeMap<String, f64> {
        let mut m = BTreeMap::new();
        m.insert(WAVE_SPEED_M_S.to_owned(), self.wave_speed_m_s);
        m.insert(PULSE_AMPLITUDE_RATIO.to_owned(), self.pulse_amplitude_ratio);
        m.retain(|_, v| v.is_finite());
        m
    }
}

/// Follows the +axis half of a velocity pulse (see the module documentation).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct WaveTracker {
    axis: Axis,
    part: Option<u16>,
    bar: [f64; 2],
    center: f64,
    width: f64,
    spacing: f64,
    records: Vec<WaveRecord>,
}

impl WaveTracker {
    /// `part`: the bar's part index (`None`: all particles); `bar_extent`: its `[start,
    /// end]` along `axis` (m); `pulse_center`, `pulse_width`: the initial pulse's centre
    /// and full width (m); `spacing`: particle spacing (m), the layer width.
    pub fn new(
        axis: Axis,
        part: Option<u16>,
        bar_extent: [f64; 2],
        pulse_center: f64,
        pulse_width: f64,
        spacing: f64,
    ) -> Self {
        Self {
            axis,
            part,
            bar: bar_extent,
            center: pulse_center,
            width: pulse_width,
            spacing,
            records: Vec::new(),
        }
    }

    /// Profiles the bar at `view.time` and stores the peak.
    pub fn record(&mut self, view: &ParticleView) {
        let (peak_m, amplitude_m_s) = self.peak(view).unzip();
        self.records.push(WaveRecord {
            time_s: view.time,
            peak_m,
            amplitude_m_s,
        });
    }

    /// Every record so far.
    pub fn records(&self) -> &[WaveRecord] {
        &self.records
    }

    fn peak(&self, view: &ParticleView) -> Option<(f64, f64)> {
        if !is_positive(self.spacing) {
            return None;
        }
        let a = self.axis.index();
        let layers = layer_profile(view, a, self.part, self.bar[0], self.spacing, true, |i| {
            view.velocity[i][a]
        });
        let k = (0..layers.len())
            .filter(|&k| layers[k].position > self.center)
            .max_by(|&i, &j| layers[i].value.abs().total_cmp(&layers[j].value.abs()))?;
        let sign = if layers[k].value < 0.0 { -1.0 } else { 1.0 };
        if layers[k].value == 0.0 {
            return None;
        }
        Some(if k > 0 && k + 1 < layers.len() {
            parabolic_peak(&layers[k - 1], &layers[k], &layers[k + 1], sign)
        } else {
            (layers[k].position, layers[k].value)
        })
    }

    /// Pulse speed and amplitudes from the records whose peak is clear of both ends and
    /// of the initial centre by more than one pulse width.
    pub fn finish(&self) -> Result<WaveMetrics, MetricsError> {
        if !is_positive(self.bar[1] - self.bar[0]) {
            return Err(MetricsError::InvalidArgument {
                name: "bar extent",
                message: format!("{:?} must have end > start", self.bar),
            });
        }
        if !is_positive(self.width) || !is_positive(self.spacing) {
            return Err(MetricsError::InvalidArgument {
                name: "pulse width / spacing",
                message: format!("{} and {} must be positive", self.width, self.spacing),
            });
        }
        let used: Vec<(f64, f64, f64)> = self
            .records
            .iter()
            .filter_map(|r| Some((r.time_s, r.peak_m?, r.amplitude_m_s?)))
            .filter(|&(_, x, _)| {
                x - self.bar[0] > self.width
                    && self.bar[1] - x > self.width
                    && x - self.center > self.width
            })
            .collect();
        let points: Vec<(f64, f64)> = used.iter().map(|&(t, x, _)| (t, x)).collect();
        let Some((slope, _, rms)) = linear_fit(&points) else {
            return Err(MetricsError::TooFewRecords {
                what: "wave tracker",
                needed: 2,
                got: used.len(),
                total: self.records.len(),
                hint: "record while the pulse runs clear of the ends by more than its width",
            });
        };
        let first = used[0].2;
        let last = used[used.len() - 1].2;
        Ok(WaveMetrics {
            wave_speed_m_s: slope,
            first_amplitude_m_s: first,
            last_amplitude_m_s: last,
            pulse_amplitude_ratio: last / first,
            records_used: used.len(),
            records_total: self.records.len(),
            fit_rms_m: rms,
        })
    }
}

/// Vertex of the parabola through three layers (positions need not be uniform); falls
/// back to the middle sample when the parabola is not a maximum of `sign · value`.
fn parabolic_peak(l0: &Layer, l1: &Layer, l2: &Layer, sign: f64) -> (f64, f64) {
    let (h0, h2) = (l0.position - l1.position, l2.position - l1.position);
    let (y0, y1, y2) = (sign * l0.value, sign * l1.value, sign * l2.value);
    if h0 >= 0.0 || h2 <= 0.0 {
        return (l1.position, l1.value);
    }
    let (d0, d2) = ((y0 - y1) / h0, (y2 - y1) / h2);
    let a = (d2 - d0) / (h2 - h0);
    let b = d0 - a * h0;
    if !is_positive(-a) {
        return (l1.position, l1.value);
    }
    let t = (-b / (2.0 * a)).clamp(h0, h2);
    let y = y1 + b * t + a * t * t;
    (l1.position + t, sign * y)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::test_support::Particles;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    fn cos2(s: f64, c: f64, w: f64) -> f64 {
        if (s - c).abs() < 0.5 * w {
            (PI * (s - c) / w).cos().powi(2)
        } else {
            0.0
        }
    }

    /// A bar on [0, 0.2 m] along x with two cos² halves leaving `c` at ±speed,
    /// amplitude `amp` each (the second shrinking by `decay` per metre travelled).
    fn bar(t: f64, speed: f64, amp: f64, decay: f64, dx: f64) -> Particles {
        let (c, w) = (0.05, 0.02);
        let mut p = Particles {
            time: t,
            ..Default::default()
        };
        let n = (0.2 / dx).round() as usize;
        let d = speed * t;
        for k in 0..n {
            let s = (k as f64 + 0.5) * dx;
            let v = amp * (1.0 - decay * d) * cos2(s, c + d, w) + amp * cos2(s, c - d, w);
            for j in 0..2 {
                p.push(3, [s, j as f64 * dx, 0.0], [v, 0.0, 0.0], 1.0, dx);
            }
        }
        // Another part with large velocities that must be ignored.
        p.push(0, [0.1, 1.0, 0.0], [50.0, 0.0, 0.0], 1.0, dx);
        p
    }

    #[test]
    fn moving_cos2_pulse_gives_set_speed() {
        let (speed, dx) = (6130.0, 5e-4);
        let mut tr = WaveTracker::new(Axis::X, Some(3), [0.0, 0.2], 0.05, 0.02, dx);
        for r in 0..=50 {
            tr.record(&bar(r as f64 * 0.5e-6, speed, 1.0, 0.0, dx).view());
        }
        let m = tr.finish().unwrap();
        assert!(m.records_used > 20, "{m:?}");
        assert_relative_eq!(m.wave_speed_m_s, speed, max_relative = 1e-3);
        assert_relative_eq!(m.pulse_amplitude_ratio, 1.0, max_relative = 1e-2);
        assert_relative_eq!(m.first_amplitude_m_s, 1.0, max_relative = 1e-2);
    }

    #[test]
    fn damped_negative_pulse_reports_amplitude_ratio() {
        let (speed, dx) = (5000.0, 5e-4);
        let mut tr = WaveTracker::new(Axis::X, Some(3), [0.0, 0.2], 0.05, 0.02, dx);
        for r in 0..=40 {
            tr.record(&bar(r as f64 * 0.5e-6, speed, -2.0, 2.0, dx).view());
        }
        let m = tr.finish().unwrap();
        assert_relative_eq!(m.wave_speed_m_s, speed, max_relative = 1e-3);
        assert!(m.first_amplitude_m_s < 0.0);
        // Peak clear of the centre from d > 0.02 m up to the end of the run (d = 0.1 m).
        let expected = (1.0 - 2.0 * 0.1) / (1.0 - 2.0 * 0.0225);
        assert_relative_eq!(m.pulse_amplitude_ratio, expected, max_relative = 2e-2);
    }

    #[test]
    fn no_usable_record_is_an_error() {
        let mut tr = WaveTracker::new(Axis::X, Some(3), [0.0, 0.2], 0.05, 0.02, 5e-4);
        tr.record(&bar(0.0, 5000.0, 1.0, 0.0, 5e-4).view());
        assert!(matches!(
            tr.finish(),
            Err(MetricsError::TooFewRecords { got: 0, .. })
        ));
    }
}
