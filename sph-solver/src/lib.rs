//! SPH solid-dynamics solver for hypervelocity impact.
//!
//! * The solver: [`particles`], [`kernel`], [`neighbours`], [`forces`], [`solver`]
//!   ([`Solver`]), [`guards`], [`gauges`], [`scene`], and [`state`] (balances, stage
//!   times, the [`Snapshot`] whose view the metrics read).
//! * Driving it: [`run`] (a case to its end, with checkpoints), [`participant`] (the
//!   SPH side of a coupled run), [`commands`] (both from the command line).
//! * [`output`]: the run's own files, `history.csv`, the ParaView frames and
//!   `gauges.csv`.
//!
//! What a run measures and reports (`metrics.json`, `report.md`) is `hvi_analysis`'s;
//! the command-line options and exit codes are `hvi_cli`'s.

pub mod commands;
pub mod forces;
pub mod gauges;
pub mod guards;
pub mod kernel;
pub mod neighbours;
pub mod output;
pub mod participant;
pub mod particles;
pub mod run;
pub mod scene;
pub mod solver;
pub mod state;

pub use participant::SphParticipant;
pub use solver::{Adopted, Solver, SolverState};
pub use state::{Energies, Removed, Snapshot, StageTimes, StepInfo};

/// Errors of the SPH solver.
#[derive(Debug, thiserror::Error)]
pub enum SphError {
    /// The case or state cannot be set up: the message names the key, part or particle.
    #[error("{0}")]
    Setup(String),
    /// A stability guard tripped (see [`guards`]).
    #[error(transparent)]
    Guard(Box<hvi_case::guards::GuardViolation>),
}

impl From<hvi_analysis::SetupError> for SphError {
    fn from(e: hvi_analysis::SetupError) -> Self {
        Self::Setup(e.0)
    }
}
