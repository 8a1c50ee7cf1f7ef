//! The integration tests of `hvi-fem-solver`, one test binary: each module is one area.

mod cases;
mod cli;
mod common;
mod element;
mod fuzz_mesh;
mod participant;
mod restart;
