//! The integration tests of `hvi-case`, one test binary: each module is one area.

mod common;
mod fuzz;
mod load;
mod refusals;
