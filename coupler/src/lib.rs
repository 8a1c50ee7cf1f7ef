//! hvi-cosim's coupler: the master algorithm that ties an SPH participant and an FE
//! participant every explicit step (tied and penalty interfaces), the launchers for
//! threads and iceoryx2 processes, mock partners, and the coupled run's outputs.
pub mod arrival;
pub mod ballistic;
pub mod bench;
pub mod checkpoint;
pub mod coupled;
pub mod faults;
pub mod geometry;
pub mod interface;
pub mod launch;
pub mod master;
pub mod mock;
pub mod output;
pub mod partner;
pub mod peer;
pub mod plate_holes;
pub mod pulse;
pub mod report;
mod sides;
pub mod stress;
