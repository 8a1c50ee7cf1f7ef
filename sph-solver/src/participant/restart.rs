//! The participant's checkpoint: what `checkpoint.bin` holds, and how the outputs go on
//! from its marks after a restore.

use std::path::Path;

use hvi_protocol::ParticipantError;
use hvi_protocol::checkpoint::{self, FILE_NAME, Header};
use serde::{Deserialize, Serialize};

use super::{CaseMeasurement, NAME, Outputs, Schedule, SphParticipant};
use crate::SolverState;
use crate::gauges::GaugeRecorder;
use crate::output::{FileMark, HistoryWriter, OutputError, ParaviewSeries};

/// Where the outputs stood at a checkpoint.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct OutputMarks {
    history: FileMark,
    gauges: Option<FileMark>,
    frames: Vec<(f64, String)>,
}

/// Everything in the participant's `checkpoint.bin` after its header.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Checkpoint {
    state: SolverState,
    schedule: Schedule,
    /// The candidates: those of the case, then the adopted ones in contact.
    candidates: Vec<u32>,
    slave: Vec<bool>,
    last_position: Vec<[f64; 3]>,
    coupled: bool,
    /// `None` for a participant without outputs.
    outputs: Option<OutputMarks>,
    measurement: Option<CaseMeasurement>,
}

/// Whether `a` and `b` are the same existing folder.
fn same_folder(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

impl SphParticipant {
    /// Continues the outputs in `out` from `marks`, taken of the files in `from`; the
    /// writers open so far are closed first (flushed, then cut back).
    fn resume_outputs(&mut self, from: &Path, marks: Option<&OutputMarks>) -> Result<(), String> {
        let Some(dir) = self.out.clone() else {
            return Ok(());
        };
        drop(self.outputs.take());
        let marks = marks.ok_or_else(|| {
            format!(
                "{}: the checkpoint has no output marks (written without outputs)",
                from.join(FILE_NAME).display()
            )
        })?;
        let text = |e: OutputError| e.to_string();
        std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        let gauges = match (&marks.gauges, self.gauges.is_empty()) {
            (Some(mark), false) => Some(
                GaugeRecorder::resume(
                    dir.join("gauges.csv"),
                    &from.join("gauges.csv"),
                    &self.gauges,
                    mark,
                )
                .map_err(text)?,
            ),
            _ => None,
        };
        let history = HistoryWriter::resume(
            dir.join("history.csv"),
            &from.join("history.csv"),
            &marks.history,
            0,
            64,
        )
        .map_err(text)?;
        let series =
            ParaviewSeries::resume(&dir, "particles", from, marks.frames.clone()).map_err(text)?;
        self.outputs = Some(Outputs {
            series,
            history,
            gauges,
        });
        Ok(())
    }

    /// [`Participant::checkpoint`](hvi_protocol::Participant::checkpoint).
    pub(super) fn write_checkpoint(&mut self, dir: &Path) -> Result<(), ParticipantError> {
        let step = self.solver.step_count();
        if self.prepared {
            return Err(ParticipantError::new(format!(
                "{NAME}, step {step}: checkpoint between prepare and advance; take it between steps"
            )));
        }
        let fail = |e: String| ParticipantError::new(format!("{NAME}, step {step}: {e}"));
        self.open_outputs().map_err(|e| fail(e.to_string()))?;
        std::fs::create_dir_all(dir).map_err(|e| fail(format!("{}: {e}", dir.display())))?;
        let outputs = match (self.outputs.as_mut(), &self.out) {
            (Some(o), Some(out)) => {
                if !same_folder(out, dir) {
                    return Err(fail(format!(
                        "checkpoint folder {} is not the output folder {}",
                        dir.display(),
                        out.display()
                    )));
                }
                Some(OutputMarks {
                    history: o.history.mark().map_err(|e| fail(e.to_string()))?,
                    gauges: o
                        .gauges
                        .as_mut()
                        .map(GaugeRecorder::mark)
                        .transpose()
                        .map_err(|e| fail(e.to_string()))?,
                    frames: o.series.frame_list().to_vec(),
                })
            }
            _ => None,
        };
        let body = Checkpoint {
            state: self.solver.save_state(),
            schedule: self.schedule,
            candidates: self.candidates.clone(),
            slave: self.slave.clone(),
            last_position: self.last_position.clone(),
            coupled: self.coupled,
            outputs,
            measurement: self.measurement.clone(),
        };
        let header = Header {
            step,
            time: self.solver.time(),
            ..self.identity.clone()
        };
        checkpoint::write(&dir.join(FILE_NAME), &header, &body).map_err(|e| fail(e.to_string()))
    }

    /// [`Participant::restore`](hvi_protocol::Participant::restore).
    pub(super) fn read_checkpoint(&mut self, dir: &Path) -> Result<(), ParticipantError> {
        let path = dir.join(FILE_NAME);
        let fail = |e: String| ParticipantError::new(format!("{NAME}: {e}"));
        let (_, c): (Header, Checkpoint) =
            checkpoint::read_checked(&path, &self.identity).map_err(|e| fail(e.to_string()))?;
        let n = c.candidates.len();
        let fits = c.slave.len() == n
            && c.last_position.len() == n
            && c.candidates.get(..self.candidates.len()) == Some(&self.candidates[..]);
        if !fits {
            return Err(fail(format!(
                "{}: the checkpoint's {n} interface candidates do not start with this \
                 model's {}",
                path.display(),
                self.candidates.len()
            )));
        }
        self.resume_outputs(dir, c.outputs.as_ref()).map_err(fail)?;
        self.solver.restore_state(&c.state);
        self.schedule = c.schedule;
        self.candidates = c.candidates;
        self.slave = c.slave;
        self.last_position = c.last_position;
        // The master of a restarted run knows the candidates only as the interface
        // described them: the first report lists them all.
        self.reported = vec![None; n];
        self.coupled = c.coupled;
        self.measurement = c.measurement;
        if let Some(d) = self.measurement.as_mut() {
            let at = self.time.measurement_time(d.contact);
            let taken_at = d.taken.map(|_| d.at);
            let eps = 1e-9 * self.time.end;
            if !d
                .measurement
                .resume(taken_at, at, self.solver.time(), eps)
                .map_err(|e| fail(format!("{}: {e}", path.display())))?
            {
                d.taken = None;
            }
            d.at = at;
        }
        self.prepared = false;
        self.refresh_index();
        Ok(())
    }
}
