//! The integration tests of `hvi-coupler`, one test binary: each module is one area.

mod ballistic;
mod cli;
mod coupled;
