//! SPH solid-dynamics solver for hypervelocity impact.

pub mod cli;
pub mod forces;
pub mod gauges;
pub mod kernel;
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

pub use participant::SphParticipant;
pub use solver::{Solver, SolverState};
pub use state::{Energies, Removed, Snapshot, StageTimes, StepInfo};
pub use view::ParticleView;

/// Errors of the SPH solver.
#[derive(Debug, thiserror::Error)]
pub enum SphError {
    #[error("{0}")]
    Setup(String),
    #[error(
        "unstable at step {step}, t = {time:.6e} s: particle {id} of part `{part}` at ({:.6e}, {:.6e}, {:.6e}) m: {what}",
        position[0], position[1], position[2]
    )]
    Unstable {
        step: u64,
        time: f64,
        id: u32,
        part: String,
        position: [f64; 3],
        what: String,
    },
}
