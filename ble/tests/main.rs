//! The integration tests of `hvi-ble`, one test binary: each module is one area.

mod common;
mod equations;
mod properties;
mod pyblossum;
