//! Interface-pulse metrics: a smooth pulse runs along the axis from the SPH part into
//! the FE part. An SPH gauge between the pulse and the interface sees the incident
//! pulse and, a round trip later, whatever the interface reflects; an FE gauge behind
//! the interface sees what it transmits. The windows follow from c_L and the geometry.
use std::path::Path;

use hvi_case::coupling::Interface;
use hvi_case::{InterfacePulseSettings, LoadedCase, Shape};

use crate::partner::CouplerError;

/// A gauge column: (time s, value).
pub type Series = Vec<(f64, f64)>;

/// Reads column `column` of a gauge CSV (first column: time).
pub fn read_gauge(path: &Path, column: &str) -> Result<Series, CouplerError> {
    let text = std::fs::read_to_string(path).map_err(|e| CouplerError::io(path, e))?;
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let k = head.iter().position(|h| *h == column).ok_or_else(|| {
        CouplerError::Setup(format!(
            "{}: no column `{column}` (columns: {})",
            path.display(),
            head.join(", ")
        ))
    })?;
    let mut out = Vec::new();
    for (i, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let parse = |j: usize| -> Result<f64, CouplerError> {
            f.get(j).and_then(|s| s.trim().parse().ok()).ok_or_else(|| {
                CouplerError::Setup(format!("{}:{}: unreadable row", path.display(), i + 2))
            })
        };
        out.push((parse(0)?, parse(k)?));
    }
    Ok(out)
}

/// The exact timing of the pulse.
#[derive(Clone, Debug)]
pub struct InterfacePulse {
    /// c_L of the SPH material (m/s).
    pub wave_speed: f64,
    /// Centre of the initial pulse along the axis (m).
    pub pulse_centre: f64,
    /// Width of the initial pulse along the axis (m).
    pub pulse_width: f64,
    /// Interface position along the axis (the SPH part's upper end) (m).
    pub interface: f64,
    /// Position of the SPH gauge along the axis (m).
    pub sph_gauge: f64,
    /// Position of the FE gauge along the axis (m).
    pub fe_gauge: f64,
}

impl InterfacePulse {
    /// The timing of the case's pulse: the SPH part's material and `velocity_pulse`, its
    /// upper face along `axis` as the interface, and the two gauges' positions.
    pub fn new(loaded: &LoadedCase, m: &InterfacePulseSettings) -> Result<Self, CouplerError> {
        let c = &loaded.case;
        let k = m.axis.index();
        let setup = |msg: String| CouplerError::Setup(format!("{}: {msg}", loaded.path.display()));
        let i = loaded
            .part_index(&m.sph_part)
            .ok_or_else(|| setup(format!("no SPH part `{}`", m.sph_part)))?;
        let part = &c.parts[i];
        let pulse = part
            .velocity_pulse
            .as_ref()
            .ok_or_else(|| setup(format!("part `{}` has no velocity_pulse", part.name)))?;
        let interface = match &part.shape {
            Shape::Box { max, .. } => max[k],
            _ => return Err(setup(format!("part `{}` must be a box", part.name))),
        };
        if !c
            .interfaces
            .iter()
            .any(|f| matches!(f, Interface::Tied(_) | Interface::Penalty(_)))
        {
            return Err(setup("the case has no interface".into()));
        }
        let mat = loaded.material_of(i);
        let rest = mat.eos.evaluate(mat.density, mat.density, 0.0);
        let sph_gauge = c
            .sph
            .gauges
            .iter()
            .find(|g| g.name == m.sph_gauge)
            .map(|g| g.point[k])
            .ok_or_else(|| setup(format!("no SPH gauge `{}`", m.sph_gauge)))?;
        let fe_gauge = c
            .fem
            .iter()
            .flat_map(|f| &f.gauges)
            .find(|g| g.name == m.fe_gauge)
            .map(|g| g.point[k])
            .ok_or_else(|| setup(format!("no FE gauge `{}`", m.fe_gauge)))?;
        Ok(Self {
            wave_speed: mat.longitudinal_wave_speed(rest.sound_speed, mat.density),
            pulse_centre: pulse.center,
            pulse_width: pulse.width,
            interface,
            sph_gauge,
            fe_gauge,
        })
    }

    /// Largest |value| in the window of a pulse whose centre passes at `t` (± one
    /// pulse duration), with its time.
    fn peak(&self, s: &Series, t: f64) -> Option<(f64, f64)> {
        let half = self.pulse_width / self.wave_speed;
        s.iter()
            .filter(|(ts, _)| (ts - t).abs() <= half)
            .map(|&(ts, v)| (ts, v.abs()))
            .max_by(|a, b| a.1.total_cmp(&b.1))
    }

    /// Writes `reflection_coefficient`, `transmission_coefficient` and
    /// `arrival_time_error_pct` (with their exact answers 0, 1, 0 as references).
    pub fn measure(
        &self,
        sph: &Series,
        fe: &Series,
        metrics: &mut std::collections::BTreeMap<String, f64>,
        reference: &mut std::collections::BTreeMap<String, f64>,
    ) {
        let c = self.wave_speed;
        let t_incident = (self.sph_gauge - self.pulse_centre) / c;
        let t_reflected = (2.0 * self.interface - self.sph_gauge - self.pulse_centre) / c;
        let t_transmitted = (self.fe_gauge - self.pulse_centre) / c;
        let (Some((_, incident)), Some((_, reflected)), Some((t_peak, transmitted))) = (
            self.peak(sph, t_incident),
            self.peak(sph, t_reflected),
            self.peak(fe, t_transmitted),
        ) else {
            return;
        };
        if incident <= 0.0 {
            return;
        }
        metrics.insert("incident_stress_mpa".into(), incident * 1e-6);
        metrics.insert("reflection_coefficient".into(), reflected / incident);
        metrics.insert("transmission_coefficient".into(), transmitted / incident);
        metrics.insert(
            "arrival_time_error_pct".into(),
            100.0 * (t_peak - t_transmitted) / t_transmitted,
        );
        reference.insert("transmission_coefficient".into(), 1.0);
    }
}
