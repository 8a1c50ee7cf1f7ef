//! Checkpoint and restart of an SPH run (`--checkpoint-every`, `--restart`).
//!
//! `checkpoint.bin` in the output folder holds, in the format of
//! [`hvi_protocol::checkpoint`], the solver's state between two steps
//! ([`SolverState`]), the run loop's own state (next frame and history times, the
//! measurement so far, the initial energy, the last history row), and where each output
//! stood: the frames written so far and the length of `history.csv` and `gauges.csv`.
//! A restart builds the case afresh, puts that state back, cuts the CSV files back to
//! those lengths (or copies that much of them from the checkpoint's folder when it runs
//! in another one) and goes on; the frames after the checkpoint are written anew. The
//! continuation is bitwise the uninterrupted run.
use std::path::Path;

use hvi_analysis::Measurement;
use hvi_analysis::metrics::debris::DebrisCloudMetrics;
use hvi_analysis::metrics::sensitivity::SensitivityTable;
use hvi_analysis::metrics::shock::ShockTracker;
use hvi_analysis::metrics::wave::WaveTracker;
use hvi_analysis::metrics::whipple::WhippleTracker;
use hvi_case::LoadedCase;
use hvi_protocol::checkpoint::{self, FILE_NAME, Header};
use serde::{Deserialize, Serialize};

use super::RunError;
use crate::Solver;
use crate::gauges::GaugeRecorder;
use crate::output::{FileMark, HistoryRow, HistoryWriter, OutputError, ParaviewSeries};
use crate::solver::SolverState;

const SOLVER: &str = "sph";

/// The run loop's own variables between two steps.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub(super) struct LoopVars {
    /// Time of the next ParaView frame (s).
    pub(super) next_output: f64,
    /// Time of the last frame written (s).
    pub(super) last_frame: f64,
    /// Time of the next history row (s).
    pub(super) next_history: f64,
    /// The measurement time (s), once the measurement is taken.
    pub(super) measured_at: Option<f64>,
    /// Total energy after the first step (J).
    pub(super) initial_energy: Option<f64>,
    pub(super) last_row: HistoryRow,
}

impl LoopVars {
    /// At t = 0.
    pub(super) fn start() -> Self {
        Self {
            next_output: 0.0,
            last_frame: f64::NEG_INFINITY,
            next_history: 0.0,
            measured_at: None,
            initial_energy: None,
            last_row: HistoryRow::default(),
        }
    }
}

/// What the measurement has gathered so far.
#[derive(Clone, Debug, Serialize, Deserialize)]
enum MeasurementState {
    Debris {
        previous: Option<Box<DebrisCloudMetrics>>,
        at_measure: Option<Box<(DebrisCloudMetrics, SensitivityTable)>>,
    },
    Shock(ShockTracker),
    Wave(WaveTracker),
    Whipple(Box<WhippleTracker>),
}

/// Everything in `checkpoint.bin` after its header.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(super) struct RunCheckpoint {
    solver: SolverState,
    pub(super) vars: LoopVars,
    measurement: MeasurementState,
    history: FileMark,
    gauges: Option<FileMark>,
    frames: Vec<(f64, String)>,
}

/// Checks, before anything changes in the output folder, that `path` is a sound
/// checkpoint of this run with steps left ([`checkpoint::check_restart`]).
pub(super) fn check_restart(
    case: &LoadedCase,
    path: &Path,
) -> Result<(), checkpoint::CheckpointError> {
    checkpoint::check_restart(path, &header(case, 0, 0.0), case.case.time.end).map(|_| ())
}

fn header(case: &LoadedCase, step: u64, time: f64) -> Header {
    Header {
        case: case.case.name.clone(),
        resolution: case.resolution.clone(),
        fingerprint: checkpoint::fingerprint(&case.resolved_text()),
        solver: SOLVER.into(),
        step,
        time,
    }
}

/// The run's output writers, all started afresh.
pub(super) struct Outputs {
    pub(super) history: HistoryWriter,
    pub(super) series: ParaviewSeries,
    pub(super) gauges: Option<GaugeRecorder>,
}

/// Reads the checkpoint `path` for `case` and opens the outputs in `out` to continue
/// from it (see the module documentation); without `path`, creates them afresh.
pub(super) fn open(
    case: &LoadedCase,
    out: &Path,
    path: Option<&Path>,
) -> Result<(Outputs, Option<RunCheckpoint>), RunError> {
    let gauges = &case.case.sph.gauges;
    let Some(path) = path else {
        let outputs = Outputs {
            history: HistoryWriter::create(out.join("history.csv"), 64)?,
            series: ParaviewSeries::create(out)?,
            gauges: GaugeRecorder::create(out.join("gauges.csv"), gauges)?,
        };
        return Ok((outputs, None));
    };
    let (found, state): (Header, RunCheckpoint) =
        checkpoint::read_checked(path, &header(case, 0, 0.0)).map_err(OutputError::from)?;
    checkpoint::check_end(path, &found, case.case.time.end).map_err(OutputError::from)?;
    let from = path.parent().unwrap_or(Path::new("."));
    let gauges = match (&state.gauges, gauges.is_empty()) {
        (Some(mark), false) => Some(GaugeRecorder::resume(
            out.join("gauges.csv"),
            &from.join("gauges.csv"),
            gauges,
            mark,
        )?),
        _ => None,
    };
    let outputs = Outputs {
        history: HistoryWriter::resume(
            out.join("history.csv"),
            &from.join("history.csv"),
            &state.history,
            0,
            64,
        )?,
        series: ParaviewSeries::resume(out, "particles", from, state.frames.clone())?,
        gauges,
    };
    Ok((outputs, Some(state)))
}

impl RunCheckpoint {
    /// Puts the solver and the measurement back where the checkpoint left them.
    pub(super) fn restore(&self, solver: &mut Solver, measurement: &mut Measurement) {
        solver.restore_state(&self.solver);
        match (&self.measurement, measurement) {
            (
                MeasurementState::Debris {
                    previous: p,
                    at_measure: a,
                },
                Measurement::Debris {
                    previous,
                    at_measure,
                    ..
                },
            ) => {
                previous.clone_from(p);
                at_measure.clone_from(a);
            }
            (MeasurementState::Shock(s), Measurement::Shock(t)) => t.clone_from(s),
            (MeasurementState::Wave(s), Measurement::Wave(t)) => t.clone_from(s),
            (MeasurementState::Whipple(s), Measurement::Whipple(t)) => t.clone_from(s),
            _ => {}
        }
    }
}

/// Writes `out/checkpoint.bin` for the state between two steps.
pub(super) fn save(
    case: &LoadedCase,
    out: &Path,
    solver: &Solver,
    vars: LoopVars,
    measurement: &Measurement,
    outputs: &mut Outputs,
) -> Result<(), RunError> {
    let measurement = match measurement {
        Measurement::Debris {
            previous,
            at_measure,
            ..
        } => MeasurementState::Debris {
            previous: previous.clone(),
            at_measure: at_measure.clone(),
        },
        Measurement::Shock(t) => MeasurementState::Shock(t.clone()),
        Measurement::Wave(t) => MeasurementState::Wave(t.clone()),
        Measurement::Whipple(t) => MeasurementState::Whipple(t.clone()),
    };
    let state = RunCheckpoint {
        solver: solver.save_state(),
        vars,
        measurement,
        history: outputs.history.mark()?,
        gauges: outputs
            .gauges
            .as_mut()
            .map(GaugeRecorder::mark)
            .transpose()?,
        frames: outputs.series.frame_list().to_vec(),
    };
    checkpoint::write(
        &out.join(FILE_NAME),
        &header(case, solver.step_count(), solver.time()),
        &state,
    )
    .map_err(OutputError::from)?;
    Ok(())
}
