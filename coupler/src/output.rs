//! The coupled run's own outputs: `history.csv` (both partners' energies and the
//! interface work), `interface.csv` (per step: work and impulse through the interface)
//! and `metrics.json`. The partners write theirs into `sph/` and `fem/`.
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::geometry::Vec3;
use crate::master::Totals;
use crate::partner::CouplerError;

/// One `history.csv` row.
#[derive(Debug)]
pub struct HistoryRow<'a> {
    pub totals: &'a Totals,
    pub dt: f64,
    pub energy_error: f64,
    pub interface_work: f64,
}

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

    pub fn dir(&self) -> &Path {
        &self.dir
    }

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
