//! The integration tests of `hvi-materials`, one test binary: each module is one area.

mod common;
mod eos;
mod failure;
mod library;
mod spall;
mod stress_update;
