//! The coupled-case tables: SPH–FE interfaces, mock partners and SPH gauges.
use serde::{Deserialize, Serialize};

use crate::{Aabb, Axis, Side};

/// An SPH–FE interface (`[[interfaces]]`), tagged by `type`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Interface {
    /// Bonded: slave particles projected once onto master faces, then carried by them
    /// (LS-DYNA `*CONTACT_TIED_NODES_TO_SURFACE`).
    Tied(TiedInterface),
    /// Node-to-surface penalty contact between particles and faces, or a bonded
    /// penalty tie when `bonded` is set.
    Penalty(PenaltyInterface),
}

/// Whether particles of the SPH part `part` (a `[[parts]]` name) meet structure faces in
/// penalty contact: some non-bonded penalty interface lists it in `sph_parts` or lists
/// none (every part). The particles that the hybrid zone adds to such a part become
/// contact candidates of the coupled run.
pub fn in_contact(interfaces: &[Interface], part: &str) -> bool {
    interfaces.iter().any(|i| match i {
        Interface::Penalty(p) if !p.bonded => {
            p.sph_parts.is_empty() || p.sph_parts.iter().any(|n| n == part)
        }
        _ => false,
    })
}

/// Tied interface between the particles of `sph_part` inside `slaves` and the faces of
/// the FE segment set `fe_segments`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TiedInterface {
    /// SPH part of the slave particles (a `[[parts]]` name).
    pub sph_part: String,
    /// Master face-segment set of the structure (`<fe part>.<face>` for generated
    /// meshes, e.g. `bar.zmin`, or a `*SET_SEGMENT` name).
    pub fe_segments: String,
    /// Box that selects the slave particles of `sph_part`. Every particle in it must
    /// find a master face within `tolerance`, or the run is refused.
    pub slaves: Aabb,
    /// Largest distance from a slave to its master face (m); default 0.75 × the part's
    /// particle spacing (the first lattice layer lies half a spacing off the face).
    #[serde(default)]
    pub tolerance: Option<f64>,
}

/// Penalty interface between the particles of `sph_parts` and the faces of
/// `fe_segments`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PenaltyInterface {
    /// SPH parts whose particles meet the faces; empty: every SPH part.
    #[serde(default)]
    pub sph_parts: Vec<String>,
    /// Master face-segment set of the structure, as [`TiedInterface::fe_segments`].
    pub fe_segments: String,
    /// Bonded: the particles inside `slaves` are held to their projection points on the
    /// faces by the penalty spring in every direction (an alternative to tied, and the
    /// one a hybrid part takes: a slave whose face leaves the surface is released).
    #[serde(default)]
    pub bonded: bool,
    /// Bonded only: the box of bonded particles.
    #[serde(default)]
    pub slaves: Option<Aabb>,
    /// Bonded: largest distance to the master face (m), default as for tied. Contact:
    /// how far outside the face a particle starts to be checked (m), default one
    /// particle spacing.
    #[serde(default)]
    pub tolerance: Option<f64>,
    /// Penalty stiffness as a fraction of the step's stability limit:
    /// k = scale · m / dt² with m the particle mass (so ω dt = √scale).
    #[serde(default = "default_penalty_scale")]
    pub stiffness_scale: f64,
    /// Damping as a fraction of critical damping of the particle–face spring.
    #[serde(default = "default_penalty_damping")]
    pub damping: f64,
}

fn default_penalty_scale() -> f64 {
    0.1
}
fn default_penalty_damping() -> f64 {
    0.1
}

/// A scripted partner standing in for one solver (`[mock]`), tagged by `type`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum MockPartner {
    /// A rigid plane wall played as a structure: a rectangle normal to `axis` at
    /// `position`, `divisions` faces along each of its two in-plane axes (increasing
    /// axis order), material on side `keep`, moving with the prescribed `velocity`. Its
    /// face set is called `wall`.
    RigidWall(RigidWallMock),
    /// A scripted particle load history played as particles: a uniform pressure p(t)
    /// pushed onto the FE segment set `fe_segments` by one load point per face.
    LoadHistory(LoadHistoryMock),
}

/// A rigid plane wall played as the structure (see [`MockPartner::RigidWall`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigidWallMock {
    /// Normal of the wall plane.
    pub axis: Axis,
    /// Coordinate of the wall plane along `axis` at t = 0 (m).
    pub position: f64,
    /// Side of the plane that the wall's material is on (default [`Side::Above`]); the
    /// faces' normals point towards it.
    #[serde(default)]
    pub keep: Side,
    /// In-plane bounds (m) in increasing axis order (x, y for a z wall).
    pub min: [f64; 2],
    /// In-plane upper bounds (m), in the order of `min`.
    pub max: [f64; 2],
    /// Number of faces along each in-plane axis, in the order of `min` (each ≥ 1).
    pub divisions: [usize; 2],
    /// Prescribed wall velocity (m/s).
    #[serde(default)]
    pub velocity: [f64; 3],
}

/// A scripted pressure history played as the particles (see
/// [`MockPartner::LoadHistory`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadHistoryMock {
    /// Face-segment set of the structure that the pressure loads (`<fe part>.<face>` or a
    /// `*SET_SEGMENT` name).
    pub fe_segments: String,
    /// (time s, pressure Pa) pairs, linear in between, zero after the last.
    pub pressure: Vec<[f64; 2]>,
}

/// A named SPH gauge (`[[sph.gauges]]`): kernel-weighted stress and velocity of the
/// particles around `point`, every step, in `gauges.csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphGauge {
    /// Gauge name, the column prefix in `gauges.csv`.
    pub name: String,
    /// Point the gauge samples (m).
    pub point: [f64; 3],
}
