//! The integration tests of `hvi-protocol`, one test binary: each module is one area.

mod shm;
