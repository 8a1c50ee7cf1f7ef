//! The integration tests of `hvi-fem-solver`, one test binary: each module is one area.

mod common;
mod cases;
mod cli;
mod element;
mod fuzz_mesh;
mod participant;
mod restart;
