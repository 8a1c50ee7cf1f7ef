//! The integration tests of `hvi-e2e`, one test binary: each module is one area.

mod bad_input;
mod bench;
mod coupled;
mod deck;
mod exit_codes;
mod faults;
mod folder;
mod guards;
mod honest_energy;
mod hybrid;
mod interrupt;
mod limits;
mod plots;
mod progress;
mod restart;
mod shipped_cases;
mod sibeaud_coupled;
mod sibeaud_smoke;
mod stress;
mod verification;
