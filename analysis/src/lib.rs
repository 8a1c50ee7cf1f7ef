//! Run-time analysis of an hvi-cosim run: what a run measures and how it reports it.
//!
//! - [`view`]: [`ParticleView`], the read-only particle fields that every metric
//!   reads. The SPH solver hands one out of its snapshots; the coupler builds one from
//!   the particles and the FE material of a coupled run, so both measure alike.
//! - [`metrics`]: the case metrics as pure functions and trackers over a view (debris
//!   cloud and crater, Whipple holes and clouds, the rear wall's verdict beside the
//!   BLE's, the fragments of a cloud, flyer-plate shock, elastic wave, their
//!   sensitivity to the metric settings).
//! - [`measurement`]: the measurement a case's `[metrics]` asks for, taken at the
//!   frames and the measurement time of a run ([`Measurement`]), and the
//!   [`whipple_tracker`] of a Whipple shield.
//! - [`report`]: `metrics.json` ([`MetricsReport`]) and `report.md`.
//!
//! The crate knows no solver: it depends on the case schema, the materials and the
//! ballistic-limit equations (`hvi-ble`, for the BLE beside a Whipple run's verdict)
//! only, and the solvers and the coupler depend on it.
//!
//! What is not here, and why:
//!
//! - The SPH run's own files (`history.csv`, the ParaView frames, `gauges.csv`) stay in
//!   `hvi_sph_solver::output`, next to the run driver that writes them. They record the
//!   solver's state step by step (its balances, its gauges), and a checkpoint marks
//!   where each file stands so that a restart continues it; they are the run's I/O,
//!   not analysis of it.
//! - The FE metrics stay in `hvi_fem_solver::metrics`. They read the mesh as the FE
//!   solver holds it (element connectivity, reference centroids, stress tensors,
//!   erosion flags, gauge nodes, the hourglass energy) after every step; moving them
//!   would need a second view, as wide as the FE solver's accessors, for one
//!   module, and nothing else reads it.

pub mod measurement;
pub mod metrics;
pub mod report;
pub mod view;

pub use measurement::{Measurement, SetupError, whipple_ble_inputs, whipple_tracker};
pub use report::MetricsReport;
pub use view::ParticleView;
