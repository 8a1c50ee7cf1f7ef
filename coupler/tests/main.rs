//! The integration tests of `hvi-coupler`, one test binary: each module is one area.

mod cli;
mod coupled;
