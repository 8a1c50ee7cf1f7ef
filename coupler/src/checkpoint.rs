//! Checkpoint and restart of coupled runs (`--checkpoint-every`, `--restart`).
//!
//! A coupled checkpoint is three files, one per program, each in the format of
//! [`hvi_protocol::checkpoint`]:
//!
//! - `OUT/sph/checkpoint.bin`, `OUT/fem/checkpoint.bin` (or `OUT/mock/...` for a mock
//!   side): each partner's complete state, written by the partner itself when the
//!   master sends it [`MessageKind::Checkpoint`](hvi_protocol::MessageKind::Checkpoint)
//!   naming its output folder (see [`hvi_protocol::Participant::checkpoint`]);
//! - `OUT/checkpoint.bin` (solver `coupled`): the master's loop state ([`LoopState`]:
//!   time, step, the previous step, the energy the penalty interfaces spent, the next history
//!   time and the run's measurements, [`CoupledRun`] without its wall-clock times) and
//!   the lengths of `history.csv` and `interface.csv` ([`OutputMark`]).
//!
//! The master writes its file last, after both partners have answered `Done`, at the
//! first step boundary at or after each multiple of the interval (counted from t = 0,
//! as [`Cadence`](hvi_protocol::checkpoint::Cadence) does for SPH-only and FE-only runs; never at t = 0 or at the end).
//!
//! `--restart OUT/checkpoint.bin` reads and checks the master's file (case, preset,
//! `--set` values, solver `coupled`) before anything starts, continues the master's CSV
//! files, launches the partners as a fresh run does, and goes through the same handshake
//! and `Couple`, so the interface set-up is built from the t = 0 records exactly as in
//! the original run. Then it sends each partner
//! [`MessageKind::Restore`](hvi_protocol::MessageKind::Restore) naming its folder
//! beside the master's file (`sph/`, `fem/`), after checking that the partner's file is
//! of the same step; each partner puts its state back and continues its own outputs
//! (copied from there when the run's output folder is another one). The loop then goes
//! on from the restored state, and every output is byte for byte that of the
//! uninterrupted run.
//!
//! Each file is written atomically, but the three are not: a run stopped between the
//! partners' files and the master's leaves partners' files one checkpoint ahead, which
//! the restart refuses (step mismatch) rather than continuing from a mixed state.
use std::path::{Path, PathBuf};

use hvi_case::LoadedCase;
use hvi_protocol::checkpoint::{self, CheckpointError, FILE_NAME, Header};
use serde::{Deserialize, Serialize};

use crate::master::CoupledRun;
use crate::output::{Output, OutputMark};
use crate::partner::CouplerError;

/// The `solver` of the master's checkpoint header.
pub const SOLVER: &str = "coupled";

/// The master loop's variables between two steps.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct LoopState {
    /// Simulated time reached (s).
    pub time: f64,
    /// Steps completed.
    pub step: u64,
    /// Energy the interfaces spent so far: damper dissipation, springs released when
    /// their face went away, tied slaves' releases (J).
    pub spent: f64,
    /// The last step (s).
    pub dt_prev: f64,
    /// Time of the next `history.csv` row (s).
    pub next_history: f64,
    /// Each contact interface's engaged particles, ascending, with their springs (see
    /// [`crate::interface::Contact`]).
    pub contact_engaged: Vec<Vec<(usize, crate::interface::Engagement)>>,
    /// Each bonded tie's released slaves (indices into its slaves), ascending.
    pub bonds_released: Vec<Vec<usize>>,
    /// Each tied interface's released slaves (indices into its slaves), ascending.
    #[serde(default)]
    pub slaves_released: Vec<Vec<usize>>,
    /// What the run measured so far (its wall-clock times are not kept).
    pub run: CoupledRun,
}

/// Everything in the master's `checkpoint.bin` after its header.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Body {
    state: LoopState,
    output: OutputMark,
}

/// A coupled checkpoint read for a restart.
#[derive(Clone, Debug)]
pub struct Restart {
    /// The master's file.
    pub file: PathBuf,
    /// The folder that holds it, with the partners' parts below.
    pub dir: PathBuf,
    /// The master's loop state at the checkpoint.
    pub state: LoopState,
    output: OutputMark,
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

impl Restart {
    /// Reads the master's checkpoint `file` and checks that it is of a coupled run of
    /// `loaded` (case, preset and `--set` values).
    pub fn read(loaded: &LoadedCase, file: &Path) -> Result<Self, CouplerError> {
        let (found, body): (Header, Body) =
            checkpoint::read_checked(file, &header(loaded, 0, 0.0))?;
        checkpoint::check_end(file, &found, loaded.case.time.end)?;
        let dir = match file.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_owned(),
            _ => PathBuf::from("."),
        };
        Ok(Self {
            file: file.to_owned(),
            dir,
            state: body.state,
            output: body.output,
        })
    }

    /// Continues the master's CSV files in `out` (see [`Output::resume`]).
    pub fn resume_output(&self, out: &Path) -> Result<Output, CouplerError> {
        Output::resume(out, &self.dir, &self.output)
    }

    /// The folder of the partner part `folder` (`sph`, `fem`, `mock`), after checking
    /// that its checkpoint is of the master's step.
    pub fn partner_dir(&self, folder: &str) -> Result<PathBuf, CouplerError> {
        let dir = self.dir.join(folder);
        let path = dir.join(FILE_NAME);
        let found = checkpoint::read_header(&path)?;
        if found.step != self.state.step {
            return Err(CheckpointError::Mismatch {
                path,
                message: format!(
                    "checkpoint of step {} (t = {:e} s), but {} is of step {} (t = {:e} s): \
                     not written by the same checkpoint",
                    found.step,
                    found.time,
                    self.file.display(),
                    self.state.step,
                    self.state.time
                ),
            }
            .into());
        }
        Ok(dir)
    }
}

/// Checks, before a restart changes anything in the output folder, the coupled
/// checkpoint `file` of `loaded`: the master's file (sound, of this case and settings,
/// with steps left) and each partner's beside it (sound, of the same step).
pub fn check_restart(loaded: &LoadedCase, file: &Path) -> Result<(), CouplerError> {
    let restart = Restart::read(loaded, file)?;
    let (particles, structure) = crate::launch::players(loaded)?;
    for player in [particles, structure] {
        restart.partner_dir(player.folder())?;
    }
    Ok(())
}

/// Writes the master's `checkpoint.bin` into the folder of `output` for `state`.
pub fn write(
    loaded: &LoadedCase,
    output: &mut Output,
    state: &LoopState,
) -> Result<(), CouplerError> {
    let body = Body {
        state: state.clone(),
        output: output.mark()?,
    };
    let path = output.dir().join(FILE_NAME);
    checkpoint::write(&path, &header(loaded, state.step, state.time), &body)?;
    Ok(())
}
