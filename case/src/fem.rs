//! FE sections of the case schema: the `[fem]` table.
//!
//! ```toml
//! [fem]
//! cfl = 0.9
//! hourglass = { form = "stiffness", coefficient = 0.05 }
//!
//! [[fem.parts]]
//! name = "bar"
//! material = "OFHC-Cu"
//! velocity = [0.0, 0.0, -146.0]
//! mesh = { type = "cylinder", base = [0.0, 0.0, 0.0], axis = "z", radius = 3.81e-3,
//!          length = 25.4e-3, elements_square = 4, elements_radial = 4,
//!          elements_axial = 40, sector = "quarter" }
//!
//! [[fem.constraints]]
//! type = "symmetry"
//! axis = "x"
//! position = 0.0
//!
//! [fem.rigid_wall]
//! axis = "z"
//! position = 0.0
//!
//! [[fem.gauges]]
//! name = "mid"
//! point = [0.0, 0.0, 12.7e-3]
//! ```
//!
//! A hybrid part (the hybrid zone of docs/design.md, Coupling) replaces each element that
//! erodes by an SPH particle of the part `hybrid_part`; it needs erosion and SPH parts:
//!
//! ```toml
//! [fem.erosion]
//! plastic_strain = 0.5
//!
//! [[fem.parts]]
//! name = "plate"
//! material = "Al6061-T6"
//! hybrid = true
//! hybrid_part = "plate-debris"   # default: the first SPH part of the same material
//! mesh = { type = "box", min = [0.0, 0.0, 0.0], max = [1e-2, 1e-2, 1e-3], elements = [10, 10, 1] }
//! ```
//!
//! SI units throughout. Node-set names: a generated part `P` names its outer faces
//! `P.xmin`, `P.xmax`, `P.ymin`, `P.ymax`, `P.zmin`, `P.zmax` (box), `P.base`, `P.top`,
//! `P.mantle` (cylinder) and the rim of a rectangular opening `P.opening`; the same names
//! serve as face-segment sets. A file mesh keeps its own set names, prefixed `P.`.
use serde::{Deserialize, Serialize};

use crate::schema::{Axis, Side, VelocityPulse};

/// The FE model of a case.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FemModel {
    /// Courant factor of the time step: dt = cfl · min_e L_e / (Q + √(Q² + c²))
    /// (LS-DYNA theory manual, solid time step; default 0.9 as LS-DYNA's TSSFAC).
    #[serde(default = "default_cfl")]
    pub cfl: f64,
    /// Hourglass control of the one-point hexahedra (viscous, κ = 0.1 by default).
    #[serde(default)]
    pub hourglass: HourglassSettings,
    /// Artificial bulk viscosity (LS-DYNA defaults).
    #[serde(default)]
    pub bulk_viscosity: BulkViscositySettings,
    /// Element erosion; absent: elements never erode.
    #[serde(default)]
    pub erosion: Option<ErosionSettings>,
    /// Quiet elements; absent: an element skips its update only exactly at rest.
    #[serde(default)]
    pub quiet: Option<QuietSettings>,
    /// Merge coincident nodes of different parts (conformal meshes become one body).
    #[serde(default = "default_true")]
    pub merge_nodes: bool,
    /// FE parts (`[[fem.parts]]`).
    pub parts: Vec<FemPart>,
    /// Nodal constraints (`[[fem.constraints]]`).
    #[serde(default)]
    pub constraints: Vec<Constraint>,
    /// Frictionless rigid plane the model may hit (`[fem.rigid_wall]`); none by default.
    #[serde(default)]
    pub rigid_wall: Option<RigidWall>,
    /// Gauges whose stress and velocity go to `gauges.csv` (`[[fem.gauges]]`).
    #[serde(default)]
    pub gauges: Vec<Gauge>,
}

fn default_cfl() -> f64 {
    0.9
}
fn default_true() -> bool {
    true
}

/// One FE part: a material and a mesh.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FemPart {
    /// Part name, unique over SPH and FE parts; it prefixes the part's node and segment sets
    /// (`P.zmin`).
    pub name: String,
    /// Name of a material in the library or in `[materials]`.
    pub material: String,
    /// Where the part's mesh comes from: a generated box or cylinder, or a mesh file.
    pub mesh: MeshSource,
    /// Initial velocity (m/s).
    #[serde(default)]
    pub velocity: [f64; 3],
    /// Optional smooth initial velocity pulse added on top of `velocity`, evaluated at
    /// the nodes.
    #[serde(default)]
    pub velocity_pulse: Option<VelocityPulse>,
    /// Hybrid zone (`hybrid = true`): an element of this part that erodes is not lost
    /// but replaced by one SPH particle at its centroid that carries its mass, momentum,
    /// internal energy, stress state and plastic strain. Needs `[fem.erosion]` and SPH
    /// parts in the case; the particles join `hybrid_part`.
    #[serde(default)]
    pub hybrid: bool,
    /// Hybrid parts only: the SPH part (`[[parts]]` name) the particles join; default
    /// the first SPH part of the same material.
    #[serde(default)]
    pub hybrid_part: Option<String>,
}

impl FemModel {
    /// The SPH part (index into the case's `parts`) that the particles of the hybrid FE
    /// part `fem_part` join: its `hybrid_part`, or the first SPH part of its material;
    /// `None` for a part that is not hybrid or has no such SPH part.
    pub fn hybrid_target(&self, sph_parts: &[crate::Part], fem_part: usize) -> Option<usize> {
        let p = self.parts.get(fem_part).filter(|p| p.hybrid)?;
        match &p.hybrid_part {
            Some(name) => sph_parts.iter().position(|s| &s.name == name),
            None => sph_parts.iter().position(|s| s.material == p.material),
        }
    }
}

/// Where a part's mesh comes from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum MeshSource {
    /// Structured box (also plates and bars): `elements` per axis, optional geometric
    /// grading and a rectangular opening through one axis.
    Box {
        /// Lowest corner (m).
        min: [f64; 3],
        /// Highest corner (m).
        max: [f64; 3],
        /// Number of elements along x, y and z (each ≥ 1).
        elements: [usize; 3],
        /// Ratio of the last to the first element size along each axis (1 = uniform).
        #[serde(default = "unit_grading")]
        grading: [f64; 3],
        /// Rectangular opening through the box; none by default.
        #[serde(default)]
        opening: Option<Opening>,
    },
    /// Circular cylinder meshed as an O-grid (inner square block and a radial ring).
    Cylinder {
        /// Centre of the base face (m).
        base: [f64; 3],
        /// Direction of the cylinder axis, from `base` towards +axis.
        axis: Axis,
        /// Radius (m).
        radius: f64,
        /// Length along `axis` (m).
        length: f64,
        /// Elements along each side of the inner square, per quarter.
        elements_square: usize,
        /// Elements from the inner square to the mantle.
        elements_radial: usize,
        /// Elements along the axis.
        elements_axial: usize,
        /// Full cylinder or one quarter (default full).
        #[serde(default)]
        sector: Sector,
    },
    /// A mesh file, relative to the case file: LS-DYNA keyword (`.k`, `.key`, `.dyn`)
    /// or Gmsh 4 ASCII (`.msh`).
    File {
        /// Path of the mesh file, relative to the case file.
        path: String,
    },
}

fn unit_grading() -> [f64; 3] {
    [1.0; 3]
}

/// Which part of a cylinder is meshed; a quarter lies in the first quadrant of the two
/// axes normal to the cylinder axis (x ≥ 0, y ≥ 0 for a z cylinder).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sector {
    /// The full circle: four quarters.
    #[default]
    Full,
    /// One quarter, in the first quadrant of the two axes normal to the cylinder axis.
    Quarter,
}

/// Rectangular opening through a box along `axis`; bounds in the other two axes in
/// increasing axis order (x, y for a z opening). The bounds must lie on grid lines.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Opening {
    /// Axis the opening goes through (default z).
    #[serde(default = "z_axis")]
    pub axis: Axis,
    /// Lower bounds in the other two axes (m), in increasing axis order.
    pub min: [f64; 2],
    /// Upper bounds in the other two axes (m), in increasing axis order.
    pub max: [f64; 2],
}

fn z_axis() -> Axis {
    Axis::Z
}

/// Hourglass control (Flanagan & Belytschko 1981).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HourglassSettings {
    /// Resistance form (viscous by default).
    #[serde(default)]
    pub form: HourglassForm,
    /// Coefficient κ (LS-DYNA QM; 0.1 is the usual viscous value, 0.03–0.1 stiffness).
    #[serde(default = "default_hg")]
    pub coefficient: f64,
}

impl Default for HourglassSettings {
    fn default() -> Self {
        Self {
            form: HourglassForm::default(),
            coefficient: default_hg(),
        }
    }
}

fn default_hg() -> f64 {
    0.1
}

/// Hourglass resistance form.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HourglassForm {
    /// Force proportional to the hourglass velocity (LS-DYNA IHQ = 2).
    #[default]
    Viscous,
    /// Force proportional to the accumulated hourglass displacement (LS-DYNA IHQ = 4).
    Stiffness,
}

/// Artificial bulk viscosity q = ρ l (C0 l ε̇v² − C1 c ε̇v) in compression (ε̇v < 0),
/// LS-DYNA `*CONTROL_BULK_VISCOSITY` (defaults 1.5 and 0.06).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BulkViscositySettings {
    /// Quadratic coefficient C0.
    pub quadratic: f64,
    /// Linear coefficient C1.
    pub linear: f64,
}

impl Default for BulkViscositySettings {
    fn default() -> Self {
        Self {
            quadratic: 1.5,
            linear: 0.06,
        }
    }
}

/// When an element is deleted. Its mass stays on its nodes; its internal and hourglass
/// energy move to the eroded-energy account. An element of a `hybrid` part becomes an
/// SPH particle instead (see [`FemPart::hybrid`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ErosionSettings {
    /// Effective plastic strain at which an element erodes (–).
    #[serde(default)]
    pub plastic_strain: Option<f64>,
    /// Erode elements whose material point has failed: spalled, or its ductile damage
    /// reached 1 (`hvi_materials::Failure`).
    #[serde(default)]
    pub on_spall: bool,
}

/// What counts as not yet reached (`fem.quiet = { velocity = 1e-3, stress = 1e3 }`): an
/// element none of whose nodes moves faster than `velocity` and whose stress (every
/// deviatoric component, the pressure and the bulk viscosity) stays within `stress`
/// keeps its state and its nodal forces that step instead of updating them, as an
/// element exactly at rest does. Explicit FE hands round-off-sized motion on one
/// element a step, and a tie hands on the SPH zone's, so without thresholds a mesh
/// that something touches somewhere wakes everywhere within a few steps.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuietSettings {
    /// Node speed at or below which a node counts as at rest (m/s; default 1e-3).
    #[serde(default = "default_quiet_velocity")]
    pub velocity: f64,
    /// Stress magnitude at or below which an element counts as unstressed (Pa; default
    /// 1e3).
    #[serde(default = "default_quiet_stress")]
    pub stress: f64,
}

fn default_quiet_velocity() -> f64 {
    1e-3
}
fn default_quiet_stress() -> f64 {
    1e3
}

/// Nodal constraint. Nodes are chosen by `node_set` or, when `position` is given, as
/// the nodes on the plane `axis = position` (within 1e-6 of the model size).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Constraint {
    /// What the constraint fixes (TOML key `type`).
    #[serde(rename = "type")]
    pub kind: ConstraintKind,
    /// Plane normal (symmetry: the fixed direction; selection plane for `position`).
    #[serde(default)]
    pub axis: Option<Axis>,
    /// Coordinate of the selection plane along `axis` (m); exclusive with `node_set`.
    #[serde(default)]
    pub position: Option<f64>,
    /// Node set whose nodes are constrained (e.g. `bar.zmin`); exclusive with `position`.
    #[serde(default)]
    pub node_set: Option<String>,
}

/// What a constraint fixes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ConstraintKind {
    /// All three translations fixed.
    Clamp,
    /// Translation along `axis` fixed (symmetry plane normal to `axis`).
    Symmetry,
}

/// Frictionless rigid plane normal to `axis` at `position`; the model lies on side
/// `keep` (LS-DYNA `*RIGIDWALL_PLANAR` without friction).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigidWall {
    /// Normal of the wall plane.
    pub axis: Axis,
    /// Coordinate of the wall plane along `axis` (m); default 0.
    #[serde(default)]
    pub position: f64,
    /// Side of the plane that holds the model (default [`Side::Above`]).
    #[serde(default)]
    pub keep: Side,
}

/// A named point; `gauges.csv` gets the stress of the element whose centroid is nearest
/// and the velocity of the nearest node, every step.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gauge {
    /// Gauge name, the column prefix in `gauges.csv`.
    pub name: String,
    /// Point the gauge samples (m).
    pub point: [f64; 3],
}
