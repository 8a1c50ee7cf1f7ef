//! The coupled run's own outputs: `history.csv` (both partners' energies and the
//! interface work), `interface.csv` (per step: work and impulse through the interface)
//! and `metrics.json`. The partners write theirs into `sph/` and `fem/`.
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use hvi_protocol::checkpoint;

use crate::geometry::Vec3;
use crate::master::Totals;
use crate::partner::CouplerError;

/// One `history.csv` row.
#[derive(Debug)]
pub struct HistoryRow<'a> {
    /// Both partners' energy summaries and the interface's energy after the step.
    pub totals: &'a Totals,
    /// Time step just taken (s).
    pub dt: f64,
    /// Energy error: total energy now minus its value after the run's first step (J).
    pub energy_error: f64,
    /// Work of the interface forces on the structure so far, Σ F·v^{n+½} Δt over the
    /// interface nodes and steps (J).
    pub interface_work: f64,
}

/// Lengths (bytes, after a flush) of `history.csv` and `interface.csv` at a
/// checkpoint.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct OutputMark {
    history: u64,
    interface: u64,
}

/// The coupled run's own output files in its folder: `history.csv` and `interface.csv`
/// open for appending, and `metrics.json` at the end.
#[derive(Debug)]
pub struct Output {
    dir: PathBuf,
    history: BufWriter<File>,
    interface: BufWriter<File>,
}

fn create(path: &Path) -> Result<BufWriter<File>, CouplerError> {
    File::create(path)
        .map(BufWriter::new)
        .map_err(|e| CouplerError::io(path, e))
}

impl Output {
    /// Creates `dir` and the two CSV files with their headers.
    pub fn new(dir: &Path) -> Result<Self, CouplerError> {
        std::fs::create_dir_all(dir).map_err(|e| CouplerError::io(dir, e))?;
        let mut history = create(&dir.join("history.csv"))?;
        let mut interface = create(&dir.join("interface.csv"))?;
        writeln!(
            history,
            "t_s,dt_s,sph_kinetic_j,sph_internal_j,sph_removed_j,fe_kinetic_j,fe_internal_j,fe_hourglass_j,fe_eroded_j,interface_work_j,penalty_energy_j,total_j,energy_error_j,momentum_x,momentum_y,momentum_z,mass_kg,active_particles,active_elements"
        )
        .map_err(|e| CouplerError::io(dir, e))?;
        writeln!(
            interface,
            "step,t_s,dt_s,work_j,cumulative_work_j,impulse_x,impulse_y,impulse_z,penalty_pairs"
        )
        .map_err(|e| CouplerError::io(dir, e))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            history,
            interface,
        })
    }

    /// Continues the CSV files in `dir` from a checkpoint that marked those in `from`
    /// (the same folder, or the checkpoint's): cut back to, or copied up to, their
    /// marked lengths.
    pub fn resume(dir: &Path, from: &Path, mark: &OutputMark) -> Result<Self, CouplerError> {
        std::fs::create_dir_all(dir).map_err(|e| CouplerError::io(dir, e))?;
        let csv = |name: &str, len: u64| -> Result<BufWriter<File>, CouplerError> {
            Ok(BufWriter::new(checkpoint::resume_file(
                &from.join(name),
                &dir.join(name),
                len,
            )?))
        };
        Ok(Self {
            dir: dir.to_path_buf(),
            history: csv("history.csv", mark.history)?,
            interface: csv("interface.csv", mark.interface)?,
        })
    }

    /// Flushes the CSV files and marks their lengths, for a checkpoint.
    pub fn mark(&mut self) -> Result<OutputMark, CouplerError> {
        self.flush()?;
        Ok(OutputMark {
            history: checkpoint::written_len(
                &self.dir.join("history.csv"),
                self.history.get_mut(),
            )?,
            interface: checkpoint::written_len(
                &self.dir.join("interface.csv"),
                self.interface.get_mut(),
            )?,
        })
    }

    /// The run's output folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Appends one row to `history.csv`.
    pub fn history_row(&mut self, r: &HistoryRow<'_>) -> Result<(), CouplerError> {
        let (p, s) = (&r.totals.particles, &r.totals.structure);
        let m = r.totals.momentum();
        writeln!(
            self.history,
            "{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{},{}",
            r.totals.time,
            r.dt,
            p.kinetic,
            p.internal,
            p.removed,
            s.kinetic,
            s.internal,
            s.hourglass,
            s.removed,
            r.interface_work,
            r.totals.interface,
            r.totals.energy(),
            r.energy_error,
            m[0],
            m[1],
            m[2],
            p.mass + s.mass,
            p.active,
            s.active
        )
        .map_err(|e| CouplerError::io(&self.dir, e))
    }

    /// Appends one row to `interface.csv`, after step `step` (steps completed) at `time` (s):
    /// the step `dt` (s), the work of the interface forces on the structure in the step and
    /// so far (J), the impulse they gave it, Σ F ½(Δt^{n−½} + Δt^{n+½}) (N s), and the number
    /// of penalty pairs in contact (or bonded).
    #[allow(clippy::too_many_arguments)]
    pub fn interface_row(
        &mut self,
        step: u64,
        time: f64,
        dt: f64,
        work: f64,
        cumulative: f64,
        impulse: Vec3,
        pairs: usize,
    ) -> Result<(), CouplerError> {
        writeln!(
            self.interface,
            "{step},{time:e},{dt:e},{work:e},{cumulative:e},{:e},{:e},{:e},{pairs}",
            impulse[0], impulse[1], impulse[2]
        )
        .map_err(|e| CouplerError::io(&self.dir, e))
    }

    /// Flushes both CSV files.
    pub fn flush(&mut self) -> Result<(), CouplerError> {
        self.history
            .flush()
            .and_then(|()| self.interface.flush())
            .map_err(|e| CouplerError::io(&self.dir, e))
    }

    /// Writes `metrics.json`.
    pub fn metrics(&self, value: &serde_json::Value) -> Result<(), CouplerError> {
        let path = self.dir.join("metrics.json");
        let text = serde_json::to_string_pretty(value).unwrap_or_default();
        std::fs::write(&path, text + "\n").map_err(|e| CouplerError::io(&path, e))
    }
}
