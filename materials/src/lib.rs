//! Material models shared by both solvers: Mie–Grüneisen equation of state (LS-DYNA
//! form), Johnson–Cook strength with J2 radial return on the Jaumann-rotated deviatoric
//! trial stress, adiabatic heating, pressure cut-off spall (LS-DYNA spall type 2) and
//! ductile failure (a failure strain or Johnson–Cook damage).
//!
//! Pure functions and small structs; nothing here knows about particles or elements.
//! SI units throughout (Pa, kg/m³, J/kg, K, s).

pub mod eos;
pub mod material;
pub mod strength;
pub mod tensor;

pub use eos::{Eos, EosState, MieGruneisen};
pub use material::{Failure, Heating, Material, MaterialError, Spall, StressPoint};
pub use strength::{JohnsonCook, RateMeasure, Strength};
pub use tensor::{Sym3, VelocityGradient};
