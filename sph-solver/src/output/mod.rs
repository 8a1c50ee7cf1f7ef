//! The SPH run's own files (docs/design.md, "Outputs"): ParaView series of particle
//! frames ([`vtk`]), the `history.csv` time series ([`history`]) and the `gauges.csv`
//! rows of the SPH gauges ([`gauges`]). They record the solver's state as the run goes
//! on, and a checkpoint marks where each stands ([`FileMark`]) so a restart continues
//! them; `metrics.json` and `report.md`, the run's analysis, are `hvi_analysis::report`'s.
//!
//! Files that a reader may pick up while the run goes on (frames, the `.pvd`
//! collection) are written to a temporary sibling and renamed into place, so an
//! interrupted run never leaves a half-written one.

pub mod gauges;
pub mod history;
pub mod vtk;

use std::io;
use std::path::{Path, PathBuf};

pub use gauges::GaugeWriter;
pub use history::{HistoryRow, HistoryWriter, RemovedTotals};
pub use vtk::{FrameSummary, ParaviewSeries, write_vtp};

/// An output file that could not be written; always names the path.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// Reading or writing the file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: io::Error,
    },
    /// The file cannot be written as asked (a bad column name, a row of the wrong width,
    /// a finished writer): `message` says what.
    #[error("{}: {message}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A checkpoint, or an output file to continue from one, is unusable.
    #[error(transparent)]
    Checkpoint(#[from] hvi_protocol::checkpoint::CheckpointError),
    /// `metrics.json` or `report.md` could not be written.
    #[error(transparent)]
    Report(#[from] hvi_analysis::report::ReportError),
}

impl OutputError {
    pub(crate) fn io(path: &Path, source: io::Error) -> Self {
        Self::Io {
            path: path.to_owned(),
            source,
        }
    }

    /// The file or folder concerned.
    pub fn path(&self) -> &Path {
        match self {
            Self::Io { path, .. } | Self::Invalid { path, .. } => path,
            Self::Checkpoint(e) => e.path(),
            Self::Report(e) => e.path(),
        }
    }
}

/// How far an appended output file (`history.csv`, `gauges.csv`) had got when a
/// checkpoint was written: its length after a flush and its data rows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct FileMark {
    /// Length of the file (bytes).
    pub bytes: u64,
    /// Data rows written (the header not counted).
    pub rows: usize,
}

/// Flushes `out` and marks where it stands after `rows` rows.
pub(crate) fn mark(
    path: &Path,
    out: Option<&mut io::BufWriter<std::fs::File>>,
    rows: usize,
) -> Result<FileMark, OutputError> {
    let out = out.ok_or_else(|| OutputError::Invalid {
        path: path.to_owned(),
        message: "writer already finished".into(),
    })?;
    use std::io::Write as _;
    out.flush().map_err(|e| OutputError::io(path, e))?;
    let bytes = hvi_protocol::checkpoint::written_len(path, out.get_mut())?;
    Ok(FileMark { bytes, rows })
}

/// Writes `bytes` to `path` through a temporary sibling (`.NAME.tmp`) and a rename.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp"));
    std::fs::write(&tmp, bytes).map_err(|e| OutputError::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| OutputError::io(path, e))
}

/// A fresh, empty, unique folder under the system temporary folder for tests.
#[cfg(test)]
pub(crate) fn test_dir(name: &str) -> PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static N: AtomicUsize = AtomicUsize::new(0);
    let d = std::env::temp_dir().join(format!(
        "sph-output-test-{}-{}-{name}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Synthetic particle sets for the output tests, built on the solver's [`crate::Snapshot`].
#[cfg(test)]
pub(crate) mod test_support {
    pub use crate::Snapshot as Particles;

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
    }
}
