//! Explicit Lagrangian FE solver for the structure around the impact zone: 8-node
//! hexahedra with one-point integration and Flanagan–Belytschko hourglass control,
//! lumped mass, central differences, constraints, a rigid wall and element erosion,
//! with the material models of the `materials` crate (Johnson–Cook, Mie–Grüneisen,
//! spall; Jaumann stress rate).
//!
//! * [`hex8`]: shape functions, the mean-strain B operator, hourglass vectors, element
//!   length (Flanagan & Belytschko 1981).
//! * [`mesh`]: the mesh, structured generators (box with grading and opening, O-grid
//!   cylinder), LS-DYNA keyword and Gmsh 4 readers, keyword writer.
//! * [`model`]: the mesh of a case's `[fem]` table (schema in `hvi_case::fem`).
//! * [`solver`]: [`FemSolver`], the time integration and the element kernel.
//! * [`metrics`], [`output`], [`run`]: case metrics, output files, the run loop.
//! * [`surface`]: the faces the interfaces see, and the crater wall the hybrid zone
//!   uncovers.
//!
//! The coupler drives [`FemSolver`]: [`FemSolver::new`] from a loaded case,
//! [`FemSolver::stable_dt`], [`FemSolver::step`], node kinematics through
//! [`FemSolver::positions`] / [`FemSolver::velocities`], loads through
//! [`FemSolver::external_forces_mut`] and [`FemSolver::added_mass_mut`], interface
//! faces through [`FemSolver::segment_set`].
//!
//! Command line: `fem-solver run CASE --out DIR [--resolution NAME] [--set k=v]...
//! [--threads N] [--quiet]` writes `history.csv`, `gauges.csv`, `fem.pvd` with
//! `fem_NNNN.vtu` frames and `metrics.json`; `fem-solver mesh CASE --out FILE.k` writes
//! the case's FE mesh as an LS-DYNA keyword file.
// Index loops over tensor components and element nodes mirror the equations they
// implement (σ_ij B_jI, q_iα = Σ_I v_iI γ_αI) more plainly than iterator chains.
#![allow(clippy::needless_range_loop)]

mod element_update;
pub mod error;
pub mod guards;
pub mod hex8;
pub mod hybrid;
pub mod mesh;
pub mod metrics;
pub mod model;
pub mod output;
pub mod participant;
pub mod run;
pub mod solver;
pub mod state;
pub mod surface;
#[cfg(test)]
mod testing;

pub use error::{FemError, MeshError};
pub use mesh::Mesh;
pub use solver::access::PartExtent;
pub use solver::{EnergyState, FemSolver, GaugePoint, SolverPart, StageTimes, StepTimes};
