//! `history.csv`: one row per call with energies, momentum, mass and counts.
//!
//! Columns (header row first): `t, dt, step, kinetic_j, internal_j, removed_j, total_j,
//! momentum_x, momentum_y, momentum_z, mass_kg, active_particles`, then any extra
//! columns named at creation (gauges, interface work…). Floats are written in
//! scientific notation with full round-trip precision; NaN as `NaN`.
//!
//! All quantities are those of the model as simulated (a quarter model's energies are a
//! quarter of the full problem's).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use hvi_analysis::ParticleView;
use hvi_protocol::checkpoint;

use super::{FileMark, OutputError};

/// The standard columns.
pub const HISTORY_COLUMNS: [&str; 12] = [
    "t",
    "dt",
    "step",
    "kinetic_j",
    "internal_j",
    "removed_j",
    "total_j",
    "momentum_x",
    "momentum_y",
    "momentum_z",
    "mass_kg",
    "active_particles",
];

/// One row of `history.csv`.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HistoryRow {
    /// Simulation time (s).
    pub t: f64,
    /// Time step that led to `t` (s).
    pub dt: f64,
    /// Step number.
    pub step: u64,
    /// Kinetic energy of the active particles, Σ ½ m |v|² (J).
    pub kinetic_j: f64,
    /// Internal energy of the active particles, Σ m e (J).
    pub internal_j: f64,
    /// Kinetic + internal energy of deactivated material at removal (J).
    pub removed_j: f64,
    /// kinetic + internal + removed (J).
    pub total_j: f64,
    /// Momentum of the active particles plus removed momentum (kg m/s).
    pub momentum_x: f64,
    /// y component of the momentum, as `momentum_x` (kg m/s).
    pub momentum_y: f64,
    /// z component of the momentum, as `momentum_x` (kg m/s).
    pub momentum_z: f64,
    /// Active plus removed mass (kg).
    pub mass_kg: f64,
    /// Number of active particles.
    pub active_particles: usize,
}

/// Running totals of what the deactivation box removed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RemovedTotals {
    /// Kinetic + internal energy (J).
    pub energy_j: f64,
    /// Momentum (kg m/s).
    pub momentum: [f64; 3],
    /// Mass (kg).
    pub mass_kg: f64,
}

impl HistoryRow {
    /// The row for the solver's balances ([`crate::Energies`]) at `step`.
    pub fn from_energies(e: &crate::Energies, step: u64, dt: f64) -> Self {
        Self {
            t: e.time,
            dt,
            step,
            kinetic_j: e.kinetic,
            internal_j: e.internal,
            removed_j: e.removed,
            total_j: e.total(),
            momentum_x: e.momentum[0],
            momentum_y: e.momentum[1],
            momentum_z: e.momentum[2],
            mass_kg: e.mass,
            active_particles: e.active,
        }
    }

    /// Sums energies, momentum and mass over the active particles of `view` and adds the
    /// removed totals; `t` is `view.time`.
    pub fn from_view(view: &ParticleView, step: u64, dt: f64, removed: &RemovedTotals) -> Self {
        let (mut ke, mut ie, mut mass) = (0.0, 0.0, 0.0);
        let mut p = [0.0; 3];
        for i in 0..view.len() {
            let (m, v) = (view.mass[i], view.velocity[i]);
            ke += 0.5 * m * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            ie += m * view.internal_energy[i];
            mass += m;
            for k in 0..3 {
                p[k] += m * v[k];
            }
        }
        Self {
            t: view.time,
            dt,
            step,
            kinetic_j: ke,
            internal_j: ie,
            removed_j: removed.energy_j,
            total_j: ke + ie + removed.energy_j,
            momentum_x: p[0] + removed.momentum[0],
            momentum_y: p[1] + removed.momentum[1],
            momentum_z: p[2] + removed.momentum[2],
            mass_kg: mass + removed.mass_kg,
            active_particles: view.len(),
        }
    }
}

/// Writes `history.csv` through a buffer, flushed every `flush_every` rows, on
/// [`finish`](Self::finish) and (errors ignored) on drop.
#[derive(Debug)]
pub struct HistoryWriter {
    path: PathBuf,
    out: Option<BufWriter<File>>,
    extra: usize,
    flush_every: usize,
    rows: usize,
}

impl HistoryWriter {
    /// Creates (truncates) `path` and writes the header. `flush_every` 0 is taken as 1.
    pub fn create(path: impl Into<PathBuf>, flush_every: usize) -> Result<Self, OutputError> {
        Self::with_extra_columns(path, &[], flush_every)
    }

    /// As [`create`](Self::create) with extra columns after the standard ones.
    pub fn with_extra_columns(
        path: impl Into<PathBuf>,
        extra: &[&str],
        flush_every: usize,
    ) -> Result<Self, OutputError> {
        let path = path.into();
        if let Some(bad) = extra.iter().find(|c| c.contains([',', '"', '\n'])) {
            return Err(OutputError::Invalid {
                path,
                message: format!("column name {bad:?} contains a comma, quote or newline"),
            });
        }
        let file = File::create(&path).map_err(|e| OutputError::io(&path, e))?;
        let mut out = BufWriter::new(file);
        let header: Vec<&str> = HISTORY_COLUMNS
            .iter()
            .copied()
            .chain(extra.iter().copied())
            .collect();
        writeln!(out, "{}", header.join(","))
            .and_then(|_| out.flush())
            .map_err(|e| OutputError::io(&path, e))?;
        Ok(Self {
            path,
            out: Some(out),
            extra: extra.len(),
            flush_every: flush_every.max(1),
            rows: 0,
        })
    }

    /// Path of the file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Rows written so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Appends one row (no extra columns expected).
    pub fn write(&mut self, row: &HistoryRow) -> Result<(), OutputError> {
        self.write_with_extra(row, &[])
    }

    /// Appends one row with the values of the extra columns.
    pub fn write_with_extra(&mut self, row: &HistoryRow, extra: &[f64]) -> Result<(), OutputError> {
        if extra.len() != self.extra {
            return Err(OutputError::Invalid {
                path: self.path.clone(),
                message: format!(
                    "{} extra values for {} extra columns",
                    extra.len(),
                    self.extra
                ),
            });
        }
        let Some(out) = self.out.as_mut() else {
            return Err(OutputError::Invalid {
                path: self.path.clone(),
                message: "writer already finished".into(),
            });
        };
        let mut line = format!(
            "{:e},{:e},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{}",
            row.t,
            row.dt,
            row.step,
            row.kinetic_j,
            row.internal_j,
            row.removed_j,
            row.total_j,
            row.momentum_x,
            row.momentum_y,
            row.momentum_z,
            row.mass_kg,
            row.active_particles
        );
        for v in extra {
            line.push_str(&format!(",{v:e}"));
        }
        line.push('\n');
        out.write_all(line.as_bytes())
            .map_err(|e| OutputError::io(&self.path, e))?;
        self.rows += 1;
        if self.rows.is_multiple_of(self.flush_every) {
            out.flush().map_err(|e| OutputError::io(&self.path, e))?;
        }
        Ok(())
    }

    /// Flushes and marks where the file stands, for a checkpoint.
    pub fn mark(&mut self) -> Result<FileMark, OutputError> {
        super::mark(&self.path, self.out.as_mut(), self.rows)
    }

    /// Continues `path` from a checkpoint that marked `from` at `mark` (see
    /// [`checkpoint::resume_file`]), with `extra` extra columns.
    pub fn resume(
        path: impl Into<PathBuf>,
        from: &Path,
        mark: &FileMark,
        extra: usize,
        flush_every: usize,
    ) -> Result<Self, OutputError> {
        let path = path.into();
        let file = checkpoint::resume_file(from, &path, mark.bytes)?;
        Ok(Self {
            path,
            out: Some(BufWriter::new(file)),
            extra,
            flush_every: flush_every.max(1),
            rows: mark.rows,
        })
    }

    /// Flushes what is buffered.
    pub fn flush(&mut self) -> Result<(), OutputError> {
        match self.out.as_mut() {
            Some(out) => out.flush().map_err(|e| OutputError::io(&self.path, e)),
            None => Ok(()),
        }
    }

    /// Flushes and closes the file.
    pub fn finish(mut self) -> Result<(), OutputError> {
        self.flush()?;
        self.out = None;
        Ok(())
    }
}

impl Drop for HistoryWriter {
    fn drop(&mut self) {
        if let Some(out) = self.out.as_mut() {
            let _ = out.flush();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::test_dir;
    use crate::output::test_support::Particles;
    use approx::assert_relative_eq;

    fn parse(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
        let text = std::fs::read_to_string(path).unwrap();
        let mut lines = text.lines();
        let header = lines
            .next()
            .unwrap()
            .split(',')
            .map(str::to_owned)
            .collect();
        let rows = lines
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        (header, rows)
    }

    #[test]
    fn rows_from_view_add_removed_totals() {
        let mut p = Particles {
            time: 2e-6,
            ..Default::default()
        };
        p.push(0, [0.0; 3], [3.0, 0.0, 4.0], 2.0, 1e-4);
        p.push(0, [0.0; 3], [0.0, -1.0, 0.0], 1.0, 1e-4);
        p.internal_energy[0] = 10.0;
        let removed = RemovedTotals {
            energy_j: 7.0,
            momentum: [0.0, 0.0, 1.0],
            mass_kg: 0.5,
        };
        let r = HistoryRow::from_view(&p.view(), 12, 1e-8, &removed);
        assert_relative_eq!(r.kinetic_j, 25.0 + 0.5);
        assert_relative_eq!(r.internal_j, 20.0);
        assert_relative_eq!(r.total_j, 25.5 + 20.0 + 7.0);
        assert_eq!([r.momentum_x, r.momentum_y, r.momentum_z], [6.0, -1.0, 9.0]);
        assert_relative_eq!(r.mass_kg, 3.5);
        assert_eq!((r.active_particles, r.step, r.t), (2, 12, 2e-6));
    }

    #[test]
    fn csv_has_header_and_rows_and_flushes() {
        let dir = test_dir("history");
        let path = dir.join("history.csv");
        let mut w = HistoryWriter::create(&path, 2).unwrap();
        let row = |k: u64| HistoryRow {
            t: k as f64 * 1e-7,
            step: k,
            total_j: 1.0 / 3.0,
            ..Default::default()
        };
        w.write(&row(0)).unwrap();
        w.write(&row(1)).unwrap();
        // Flushed after two rows, before finish.
        assert_eq!(parse(&path).1.len(), 2);
        w.write(&row(2)).unwrap();
        w.finish().unwrap();
        let (header, rows) = parse(&path);
        assert_eq!(header, HISTORY_COLUMNS);
        assert_eq!(rows.len(), 3);
        assert_eq!(rows[2][2], 2.0);
        assert_eq!(rows[1][6], 1.0 / 3.0); // round-trip precision
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn extra_columns_and_drop_flush() {
        let dir = test_dir("history-extra");
        let path = dir.join("history.csv");
        {
            let mut w = HistoryWriter::with_extra_columns(&path, &["gauge_1_pa"], 100).unwrap();
            w.write_with_extra(&HistoryRow::default(), &[5e8]).unwrap();
            assert!(w.write(&HistoryRow::default()).is_err());
        }
        let (header, rows) = parse(&path);
        assert_eq!(header.last().unwrap(), "gauge_1_pa");
        assert_eq!(
            rows,
            vec![{
                let mut r = vec![0.0; 12];
                r.push(5e8);
                r
            }]
        );
        assert!(HistoryWriter::with_extra_columns(&path, &["a,b"], 1).is_err());
        let e = HistoryWriter::create(dir.join("no/such/dir/h.csv"), 1).unwrap_err();
        assert!(e.to_string().contains("no/such/dir/h.csv"), "{e}");
        let _ = std::fs::remove_dir_all(dir);
    }
}
