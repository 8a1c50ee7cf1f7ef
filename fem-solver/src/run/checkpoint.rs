//! Checkpoint and restart of an FE run (`--checkpoint-every`, `--restart`).
//!
//! `checkpoint.bin` in the output folder holds, in the format of
//! [`hvi_protocol::checkpoint`], the solver's state ([`FemCheckpoint`]), the metric
//! recorder, the run loop's own variables and where the outputs stood
//! ([`OutputMark`]). A restart builds the model afresh, puts all of that back,
//! continues `history.csv` and `gauges.csv` from their marked lengths and writes the
//! frames after the checkpoint anew: the continuation is bitwise the uninterrupted run.
use std::path::Path;

use hvi_case::LoadedCase;
use hvi_protocol::checkpoint::{self, FILE_NAME, Header};
use serde::{Deserialize, Serialize};

use super::RunOptions;
use crate::error::FemError;
use crate::metrics::Recorder;
use crate::output::{Output, OutputMark};
use crate::solver::{EnergyState, FemCheckpoint, FemSolver};

const SOLVER: &str = "fem";

/// The run loop's own variables between two steps.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub(super) struct LoopVars {
    /// Time of the next frame (s).
    pub(super) next_frame: f64,
    /// Time of the next history row (s).
    pub(super) next_history: f64,
    /// Energy after the first step.
    pub(super) initial: Option<EnergyState>,
    /// Largest energy-balance error so far (J).
    pub(super) max_error: f64,
}

impl LoopVars {
    /// At t = 0, with frames every `output_interval` (s).
    pub(super) fn start(output_interval: f64) -> Self {
        Self {
            next_frame: output_interval,
            next_history: 0.0,
            initial: None,
            max_error: 0.0,
        }
    }
}

/// Everything in `checkpoint.bin` after its header.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct RunCheckpoint {
    solver: FemCheckpoint,
    recorder: Recorder,
    vars: LoopVars,
    output: OutputMark,
}

/// Checks, before anything changes in the output folder, that `path` is a sound
/// checkpoint of this run with steps left ([`checkpoint::check_restart`]).
pub(super) fn check_restart(
    loaded: &LoadedCase,
    path: &Path,
) -> Result<(), checkpoint::CheckpointError> {
    checkpoint::check_restart(path, &header(loaded, 0, 0.0), loaded.case.time.end).map(|_| ())
}

fn header(loaded: &LoadedCase, step: u64, time: f64) -> Header {
    Header {
        case: loaded.case.name.clone(),
        resolution: loaded.resolution.clone(),
        fingerprint: checkpoint::fingerprint(&loaded.resolved_text()),
        solver: SOLVER.into(),
        step,
        time,
    }
}

/// Opens the outputs: afresh, or (with `options.checkpoint.restart`) continued from the
/// checkpoint, whose solver state and recorder are then put back into `solver` and
/// `recorder`; gives the loop variables to go on with in that case.
pub(super) fn open(
    loaded: &LoadedCase,
    options: &RunOptions,
    solver: &mut FemSolver,
    recorder: &mut Recorder,
) -> Result<(Option<Output>, Option<LoopVars>), FemError> {
    let Some(path) = options.checkpoint.restart.as_deref() else {
        let out = match &options.out {
            Some(dir) => Some(Output::new(dir, solver)?),
            None => None,
        };
        return Ok((out, None));
    };
    let (found, state): (Header, RunCheckpoint) =
        checkpoint::read_checked(path, &header(loaded, 0, 0.0))?;
    checkpoint::check_end(path, &found, loaded.case.time.end)?;
    let from = path.parent().unwrap_or(Path::new("."));
    let out = match &options.out {
        Some(dir) => Some(Output::resume(dir, from, &state.output)?),
        None => None,
    };
    solver.restore(&state.solver);
    *recorder = state.recorder;
    Ok((out, Some(state.vars)))
}

/// Writes `checkpoint.bin` into the output folder of `out`.
pub(super) fn save(
    loaded: &LoadedCase,
    out: &mut Output,
    solver: &FemSolver,
    recorder: &Recorder,
    vars: LoopVars,
) -> Result<(), FemError> {
    let state = RunCheckpoint {
        solver: solver.checkpoint(),
        recorder: recorder.clone(),
        vars,
        output: out.mark()?,
    };
    let h = header(loaded, solver.steps(), solver.time());
    checkpoint::write(&out.dir().join(FILE_NAME), &h, &state)?;
    Ok(())
}
