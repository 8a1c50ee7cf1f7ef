//! The integration tests of `hvi-sph-solver`, one test binary: each module is one area.

mod common;
mod conservation;
mod continuity;
mod kernel_lattice;
mod participant;
mod quiet;
mod restart;
