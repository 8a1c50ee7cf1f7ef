//! SPH solid-dynamics solver for hypervelocity impact.

pub mod cli;
pub mod forces;
pub mod gauges;
pub mod guards;
pub mod kernel;
mod measurement;
pub mod metrics;
pub mod neighbours;
pub mod output;
pub mod participant;
pub mod particles;
pub mod run;
pub mod scene;
pub mod solver;
pub mod state;
pub mod view;

pub use measurement::whipple_tracker;
pub use participant::SphParticipant;
pub use solver::{Adopted, Solver, SolverState};
pub use state::{Energies, Removed, Snapshot, StageTimes, StepInfo};
pub use view::ParticleView;

/// Errors of the SPH solver.
#[derive(Debug, thiserror::Error)]
pub enum SphError {
    #[error("{0}")]
    Setup(String),
    /// A stability guard tripped (see [`guards`]).
    #[error(transparent)]
    Guard(Box<hvi_case::guards::GuardViolation>),
}
