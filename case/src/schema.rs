//! The case file schema (TOML). Every table rejects unknown keys. SI units throughout.
use std::collections::BTreeMap;

use hvi_materials::Material;
use serde::{Deserialize, Serialize};

/// A whole case file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// Case name written into `metrics.json` (e.g. `sibeaud-2003`).
    pub name: String,
    /// Free-text description of the case, printed by `coupler run` when it starts.
    #[serde(default)]
    pub description: String,
    /// Material library file, relative to the case file (default `materials.toml`).
    #[serde(default = "default_library")]
    pub material_library: String,
    /// Materials defined in the case itself; they shadow library entries of the same name.
    #[serde(default)]
    pub materials: BTreeMap<String, Material>,
    /// Time control: end, output and history intervals, measurement time (`[time]`).
    pub time: TimeSettings,
    /// SPH settings (`[sph]`); defaults as [`SphSettings::default`].
    #[serde(default)]
    pub sph: SphSettings,
    /// SPH parts (`[[parts]]`), each a body filled with particles.
    #[serde(default)]
    pub parts: Vec<Part>,
    /// FE model (meshes, parts, constraints, gauges); absent for SPH-only cases. An FE
    /// part with `hybrid = true` (and `[fem.erosion]`) turns its eroding elements into
    /// SPH particles of `hybrid_part` (see [`crate::fem::FemPart::hybrid`]).
    #[serde(default)]
    pub fem: Option<crate::fem::FemModel>,
    /// Symmetry planes (mirrored ghost particles).
    #[serde(default)]
    pub symmetry: Vec<SymmetryPlane>,
    /// Material leaving this box is deactivated and its energy counted as removed.
    #[serde(default)]
    pub deactivation_box: Option<Aabb>,
    /// SPH–FE interfaces of a coupled case.
    #[serde(default)]
    pub interfaces: Vec<crate::coupling::Interface>,
    /// A scripted partner standing in for the solver the case does not model.
    #[serde(default)]
    pub mock: Option<crate::coupling::MockPartner>,
    /// What to measure at the measurement time.
    pub metrics: MetricsSettings,
    /// Named presets: each maps dotted key paths to values, applied like `--set`.
    #[serde(default)]
    pub resolutions: BTreeMap<String, BTreeMap<String, toml::Value>>,
    /// Preset used when the command line names none.
    #[serde(default)]
    pub default_resolution: Option<String>,
    /// Experimental reference values by metric name (same names as `metrics.json`).
    #[serde(default)]
    pub reference: BTreeMap<String, f64>,
    /// The reference paper's own simulation results by metric name (docs/reference.md,
    /// Cases 1 and 2), for the report's second comparison column; empty for most cases.
    #[serde(default)]
    pub paper: BTreeMap<String, f64>,
    /// Limits of the stability guards checked every step.
    #[serde(default)]
    pub guards: crate::guards::GuardSettings,
}

fn default_library() -> String {
    "materials.toml".to_owned()
}

/// Time control.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSettings {
    /// End time of the run (s), counted from the start of the simulation.
    pub end: f64,
    /// Interval between ParaView frames (s).
    pub output_interval: f64,
    /// Interval between `history.csv` rows (s); 0 writes every step.
    #[serde(default)]
    pub history_interval: f64,
    /// Measurement time (s) after first contact (see the `contact_time` of the
    /// [`MetricsSettings`], e.g. [`ShockSettings::contact_time`]).
    pub measure: f64,
}

impl TimeSettings {
    /// When a run first in contact at `contact` (s) measures: `measure` after it, at
    /// most at the end (s).
    pub fn measurement_time(&self, contact: f64) -> f64 {
        (contact + self.measure).min(self.end)
    }
}

/// The step (s) that approaches a `remaining` interval (s) in equal steps no longer than
/// `stable_dt` (s): `remaining / ⌈remaining / stable_dt⌉`. The solvers end each interval
/// (an output time, the end time) with it instead of one truncated step: the kinetic
/// energy that central differences conserve, ½ m v^{n−½}·v^{n+½}, is exact only for
/// steps of even length, and a last step of a small fraction of the others showed up
/// as a 0.67 % jump in the energy balance of an elastic bar after 20 000 steps. The
/// step never exceeds `stable_dt`; a non-positive or non-finite input gives it back.
pub fn step_towards(stable_dt: f64, remaining: f64) -> f64 {
    if !(stable_dt > 0.0 && stable_dt.is_finite() && remaining > 0.0 && remaining.is_finite()) {
        return stable_dt.min(remaining);
    }
    let steps = (remaining / stable_dt).ceil().max(1.0);
    (remaining / steps).min(stable_dt)
}

/// SPH settings (defaults follow docs/design.md, Physics).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SphSettings {
    /// Kernel; only the cubic B-spline is implemented.
    pub kernel: KernelKind,
    /// Particle spacing (m) for parts that give none.
    pub spacing: Option<f64>,
    /// h0 = h_factor · spacing.
    pub h_factor: f64,
    /// Lower bound of h as a multiple of h0.
    pub h_min_factor: f64,
    /// Upper bound of h as a multiple of h0.
    pub h_max_factor: f64,
    /// Courant number of the time step, dt = cfl · h / (c + 1.2 (α c + β μmax)).
    pub cfl: f64,
    /// Monaghan artificial viscosity, linear term α.
    pub viscosity_alpha: f64,
    /// Monaghan artificial viscosity, quadratic term β.
    pub viscosity_beta: f64,
    /// Artificial-stress factor ε (Monaghan 2000; Gray et al. 2001); 0 disables it.
    pub artificial_stress_epsilon: f64,
    /// Artificial-stress exponent n.
    pub artificial_stress_exponent: f64,
    /// Steps between reorderings of the particle arrays by cell.
    pub reorder_interval: usize,
    /// Skip the neighbour search and pair sums of quiet particles: those with no
    /// disturbed particle within two kernel supports, disturbed meaning faster than
    /// `quiet_velocity` or stressed beyond `quiet_stress` in any component. Explicit SPH
    /// spreads round-off-sized values two supports a step, far ahead of the physical
    /// wave, so "exactly at rest" would wake the whole model within a few steps; the
    /// thresholds say what counts as nothing having arrived yet. Default off.
    pub skip_quiet: bool,
    /// Speed below which a particle counts as at rest for `skip_quiet` (m/s; default
    /// 1e-3). With both thresholds 0 the skip is exact: the results are bitwise the same.
    pub quiet_velocity: f64,
    /// Stress magnitude (any Cauchy component) below which a particle counts as
    /// unstressed for `skip_quiet` (Pa; default 1e3).
    pub quiet_stress: f64,
    /// Normalisation of the kernel gradient (see [`GradientNormalisation`]).
    pub gradient_normalisation: GradientNormalisation,
    /// Discretisation of the continuity equation (see [`Continuity`]).
    pub continuity: Continuity,
    /// How the internal energy books the work of the pair forces (see [`EnergyEquation`]).
    pub energy_equation: EnergyEquation,
    /// Named points whose kernel-weighted stress and velocity go to `gauges.csv`.
    pub gauges: Vec<crate::coupling::SphGauge>,
}

/// How the kernel gradient is normalised.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GradientNormalisation {
    /// ∇W is divided by κ = −Σⱼ Vⱼ (xⱼ − xᵢ)ₓ ∂W/∂xᵢ of the initial cubic lattice at
    /// h0/Δx = h_factor (κ = 0.982 for the cubic spline at 1.2), so that the SPH gradient
    /// of a linear field is exact on that lattice. h follows the density, which keeps
    /// h/Δx and hence κ while the lattice deforms uniformly. The same constant multiplies
    /// every pair, so momentum and energy stay conserved.
    #[default]
    Lattice,
    /// The plain kernel gradient.
    None,
}

/// How the SPH continuity equation is discretised. The two agree where neighbouring
/// particles have the same density; they differ where light material (spray, a
/// particle expanded to a fraction of ρ0) meets dense material.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Continuity {
    /// dρᵢ/dt = Σⱼ mⱼ vᵢⱼ·∇ᵢW (Monaghan 1992), integrated ρ ← ρ + Δt dρ/dt. Each
    /// neighbour changes ρᵢ by mⱼ ΔWᵢⱼ whatever ρᵢ is, so a particle of a small fraction of
    /// ρ0 that passes dense particles while h changes can lose more than it has: the
    /// gains on approach and the losses on the way out, taken at different h, do not
    /// cancel. The default, for the verification cases of uniform density.
    #[default]
    Mass,
    /// dρᵢ/dt = −ρᵢ tr Lᵢ = ρᵢ Σⱼ (mⱼ/ρⱼ) vᵢⱼ·∇ᵢW (Colagrossi & Landrini 2003, the form for
    /// large density ratios), integrated exactly over the step at constant L:
    /// ρ ← ρ exp(−Δt tr L), h ← h exp(Δt tr L / 3). A neighbour changes ln ρᵢ by its
    /// volume fraction, so the density stays positive and a light particle's changes
    /// scale with its own density; a dense particle's, though, scale with its light
    /// neighbours' large volumes (see `DenserVolume`).
    Volume,
    /// The volume form with each pair's volume taken at the denser of the two
    /// densities, mⱼ/max(ρᵢ, ρⱼ), in the velocity gradient Lᵢ (so in the strain rate
    /// too): dρᵢ/dt = ρᵢ Σⱼ mⱼ/max(ρᵢ, ρⱼ) vᵢⱼ·∇ᵢW, integrated as `Volume` is. For a
    /// light particle among dense ones it is the volume form, for a dense particle among
    /// light ones the mass form, in uniform material both. The volume form fails the
    /// dense particle: a neighbour at a tenth of ρ0 counts ten times its share of the
    /// volume, and in whipple-7.1 fine a rear-wall particle passed by spray at 0.08 ρ0
    /// was compressed to 10 ρ0. The Sibeaud and Whipple cases use it.
    DenserVolume,
}

/// How the SPH internal energy books the work of the pair forces.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EnergyEquation {
    /// deᵢ/dt = (σᵢ/ρᵢ²) : Gᵢ plus the artificial heating, with G on the mid-step
    /// configuration and the mid-step stress, integrated e ← e + Δt ė. Second order in
    /// smooth flow; across a shock, where σ, ρ and v jump within a step, the energy it
    /// books differs from the kinetic energy the forces take out by a first-order amount
    /// (whipple-7.1 coarse: −3.3 % of the total at CFL 0.5, −1.6 % at 0.25).
    #[default]
    MidStep,
    /// Each kick's work booked exactly (compatible differencing, Caramana et al. 1998;
    /// for SPH Owen 2014): after the kick of step n, particle i gains
    /// κⁿ [−Σⱼ mⱼ v̄ᵢⱼ·(σᵢ/ρᵢ²)·∇ᵢW − ½ Σⱼ mⱼ v̄ᵢⱼ·Eᵢⱼ·∇ᵢW] with the forces' own pairs,
    /// stresses and artificial terms Eᵢⱼ at xⁿ, v̄ = ½(v^{n−½} + v^{n+½}) and κⁿ the kick's
    /// step. Summed over particles it is minus the kinetic energy ½ m |v^{n+½}|² the kick
    /// changes, so kinetic plus internal energy is constant to round-off whatever the
    /// step (external forces aside). The internal energy then lives at the half step;
    /// the equation of state takes e^{n+1} = e^{n+½} + ½Δt ė with the mid-step rate. One
    /// more pair pass a step.
    Compatible,
}

impl Default for SphSettings {
    fn default() -> Self {
        Self {
            kernel: KernelKind::CubicSpline,
            spacing: None,
            h_factor: 1.2,
            h_min_factor: 0.2,
            h_max_factor: 1.5,
            cfl: 0.3,
            viscosity_alpha: 1.0,
            viscosity_beta: 2.0,
            artificial_stress_epsilon: 0.3,
            artificial_stress_exponent: 4.0,
            reorder_interval: 10,
            skip_quiet: false,
            quiet_velocity: 1e-3,
            quiet_stress: 1e3,
            gradient_normalisation: GradientNormalisation::Lattice,
            continuity: Continuity::Mass,
            energy_equation: EnergyEquation::MidStep,
            gauges: Vec::new(),
        }
    }
}

/// SPH kernel choice.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KernelKind {
    /// Cubic B-spline (M4) kernel of Monaghan & Lattanzio (1985), support 2h.
    CubicSpline,
}

/// A body of material filled with particles on a cubic lattice.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Part {
    /// Part name, unique over SPH and FE parts (metrics and interfaces refer to it).
    pub name: String,
    /// Name of a material in the library or in `[materials]`.
    pub material: String,
    /// Region the particles fill (full geometry; symmetry planes clip it).
    pub shape: Shape,
    /// Initial velocity (m/s).
    #[serde(default)]
    pub velocity: [f64; 3],
    /// Optional smooth initial velocity pulse added on top of `velocity`.
    #[serde(default)]
    pub velocity_pulse: Option<VelocityPulse>,
    /// Particle spacing (m); falls back to `sph.spacing`.
    #[serde(default)]
    pub spacing: Option<f64>,
}

/// Shapes a part can take. Full geometry: symmetry planes clip it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Shape {
    /// Sphere.
    Sphere {
        /// Centre (m).
        center: [f64; 3],
        /// Radius (m).
        radius: f64,
    },
    /// Axis-aligned box.
    Box {
        /// Lowest corner (m).
        min: [f64; 3],
        /// Highest corner (m).
        max: [f64; 3],
    },
    /// Circular cylinder: `base` centre of one end face, `axis` direction, `length` along it.
    Cylinder {
        /// Centre of the end face the cylinder starts from (m).
        base: [f64; 3],
        /// Direction of the cylinder axis, from `base` towards +axis.
        axis: Axis,
        /// Radius (m).
        radius: f64,
        /// Length along `axis` (m).
        length: f64,
    },
}

/// Coordinate axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    /// The x axis (index 0).
    X,
    /// The y axis (index 1).
    Y,
    /// The z axis (index 2).
    Z,
}

impl Axis {
    /// Component index of the axis in a `[f64; 3]` vector: x 0, y 1, z 2.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }
}

/// v_axis += amplitude · cos²(π (s − center)/width) for |s − center| < width/2,
/// s the coordinate along `axis`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VelocityPulse {
    /// Axis of the pulse: both the velocity component it adds to and the coordinate s it
    /// varies along.
    pub axis: Axis,
    /// Centre of the pulse along `axis` (m).
    pub center: f64,
    /// Full width of the pulse (m); the velocity is unchanged outside |s − center| < width/2.
    pub width: f64,
    /// Peak velocity added (m/s), signed along +axis.
    pub amplitude: f64,
}

/// A symmetry plane normal to `axis` at coordinate `position`; material lies on the
/// side given by `keep` (`"above"`: coordinate ≥ position, the default, or `"below"`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SymmetryPlane {
    /// Normal of the plane.
    pub axis: Axis,
    /// Coordinate of the plane along `axis` (m); default 0.
    #[serde(default)]
    pub position: f64,
    /// Side of the plane that holds the material (default [`Side::Above`]).
    #[serde(default)]
    pub keep: Side,
}

/// Which side of a plane holds material.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Side {
    /// The side of larger coordinates (coordinate ≥ the plane's position).
    #[default]
    Above,
    /// The side of smaller coordinates (coordinate ≤ the plane's position).
    Below,
}

/// Axis-aligned box.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Aabb {
    /// Lowest corner (m).
    pub min: [f64; 3],
    /// Highest corner (m).
    pub max: [f64; 3],
}

/// What the case measures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum MetricsSettings {
    /// Debris-cloud metrics of docs/reference.md, Metric definitions (sphere on plate).
    DebrisCloud(DebrisCloudSettings),
    /// Whipple shield (sphere on a bumper, debris on a rear wall): the bumper and
    /// rear-wall holes, the primary and secondary clouds' fast mass fractions.
    Whipple(WhippleSettings),
    /// Plateau pressure and shock speed in a target part (flyer-plate impact).
    Shock(ShockSettings),
    /// Speed of a low-amplitude pulse along an axis.
    WaveSpeed(WaveSpeedSettings),
    /// Speed and amplitude of a low-amplitude pulse between two FE gauges:
    /// `wave_speed_m_s`, `pulse_amplitude_m_s`.
    GaugeWave(GaugeWaveSettings),
    /// Taylor anvil test: `final_length_mm`, `footprint_diameter_mm`.
    TaylorBar(TaylorBarSettings),
    /// A smooth pulse crossing an SPH–FE interface: `reflection_coefficient`,
    /// `transmission_coefficient`, `arrival_time_error_pct`.
    InterfacePulse(InterfacePulseSettings),
    /// A shock carried through an interface into an FE part: `shock_pressure_gpa`,
    /// `shock_speed_km_s` in `target`.
    InterfaceShock(InterfaceShockSettings),
    /// An SPH projectile against a wall: `momentum_ratio` (final over initial momentum
    /// along the axis), `max_penetration_mm`.
    WallImpact(WallImpactSettings),
}

/// Interface-pulse metrics. The pulse runs along `axis` from the SPH part into the FE
/// part. `sph_gauge` (a `[[sph.gauges]]` name) sees the incident pulse and, later, any
/// reflection; `fe_gauge` (a `[[fem.gauges]]` name) the transmitted pulse.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InterfacePulseSettings {
    /// SPH part whose material and initial pulse give the exact answers.
    pub sph_part: String,
    /// `[[sph.gauges]]` name of the SPH gauge that sees the incident and reflected pulse.
    pub sph_gauge: String,
    /// `[[fem.gauges]]` name of the FE gauge that sees the transmitted pulse.
    pub fe_gauge: String,
    /// Axis the pulse runs along (default z).
    #[serde(default = "default_axis")]
    pub axis: Axis,
}

/// Shock metrics of an FE part loaded through an interface; distances are measured
/// from the part's face on the interface side (its lowest face along `axis`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InterfaceShockSettings {
    /// FE part the shock enters (a `[[fem.parts]]` name).
    pub target: String,
    /// Axis the shock runs along (default z).
    #[serde(default = "default_axis")]
    pub axis: Axis,
    /// Time (s) at which the shock enters `target`; measured at contact + measure/2 and
    /// contact + measure.
    #[serde(default)]
    pub contact_time: Option<f64>,
}

/// Wall-impact metrics of an SPH projectile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallImpactSettings {
    /// SPH part of the projectile (a `[[parts]]` name).
    pub projectile: String,
    /// Impact axis: the momentum ratio is of the momentum component along it (default z).
    #[serde(default = "default_axis")]
    pub axis: Axis,
}

/// Gauge-based wave metrics: the pulse peak passes gauge `near`, then gauge `far`
/// (names of `[[fem.gauges]]`); speed = gauge distance / peak-time difference.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaugeWaveSettings {
    /// Part whose material and initial pulse give the exact answers.
    pub part: String,
    /// Gauge the pulse passes first (a `[[fem.gauges]]` name).
    pub near: String,
    /// Gauge the pulse passes second (a `[[fem.gauges]]` name).
    pub far: String,
    /// Axis the pulse runs along (default z).
    #[serde(default = "default_axis")]
    pub axis: Axis,
}

/// Taylor-bar metrics of an FE part hitting the rigid wall.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaylorBarSettings {
    /// The bar (an FE part name).
    pub part: String,
    /// Bar axis (the impact direction is along it, onto the rigid wall).
    #[serde(default = "default_axis")]
    pub axis: Axis,
}

/// Debris-cloud metric settings; the named thresholds of docs/reference.md, Metric definitions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DebrisCloudSettings {
    /// Projectile part name.
    pub projectile: String,
    /// Target plate part name.
    pub target: String,
    /// Impact axis (the debris moves towards +axis).
    #[serde(default = "default_axis")]
    pub axis: Axis,
    /// Mass fraction in the tail that the front and radial quantiles leave out.
    #[serde(default = "default_tail")]
    pub tail_fraction: f64,
    /// Areal-density fraction of the undisturbed plate that closes the hole.
    #[serde(default = "default_hole_threshold")]
    pub hole_density_threshold: f64,
    /// Half-width of the slab (multiples of the plate thickness) counted as plate.
    #[serde(default = "default_slab")]
    pub slab_half_width: f64,
    /// Time of first contact (s); computed from the geometry when absent.
    #[serde(default)]
    pub contact_time: Option<f64>,
    /// `[[fem.gauges]]` in the target's FE ring whose stress-wave arrival a coupled run
    /// reports: the first time the gauge's von Mises stress exceeds
    /// `arrival_threshold` of its peak, against r / c_L from the impact point.
    #[serde(default)]
    pub fe_gauges: Vec<String>,
    /// Fraction of a gauge's peak that marks the wave's arrival.
    #[serde(default = "default_arrival_threshold")]
    pub arrival_threshold: f64,
}

/// Whipple-shield metrics (docs/reference.md, Case 2). The holes are measured as the
/// crater of [`DebrisCloudSettings`] in each plate's original slab; the primary cloud
/// is the SPH material between the bumper's rear face and the rear wall's front face,
/// taken at the last frame before its front (the `tail_fraction` mass quantile)
/// reaches the rear wall; the secondary cloud is the material behind the rear wall's
/// rear face at the end.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WhippleSettings {
    /// Projectile part name.
    pub projectile: String,
    /// Bumper (first plate) part name.
    pub bumper: String,
    /// Rear-wall (second plate) part name.
    pub rear_wall: String,
    /// Impact axis (the debris moves towards +axis).
    #[serde(default = "default_axis")]
    pub axis: Axis,
    /// Mass fraction in the tail that the cloud-front quantile leaves out (as
    /// [`DebrisCloudSettings::tail_fraction`]).
    #[serde(default = "default_tail")]
    pub tail_fraction: f64,
    /// Areal-density fraction of the undisturbed plate that closes a hole (as
    /// [`DebrisCloudSettings::hole_density_threshold`]).
    #[serde(default = "default_hole_threshold")]
    pub hole_density_threshold: f64,
    /// Half-width of each plate's slab, in multiples of its thickness, counted as plate (as
    /// [`DebrisCloudSettings::slab_half_width`]).
    #[serde(default = "default_slab")]
    pub slab_half_width: f64,
    /// The rear-wall hole has stopped growing once its diameter stays within this
    /// fraction of its final value at every later frame.
    #[serde(default = "default_hole_growth")]
    pub hole_growth_tolerance: f64,
}

fn default_hole_growth() -> f64 {
    0.02
}

fn default_arrival_threshold() -> f64 {
    0.1
}

fn default_axis() -> Axis {
    Axis::Z
}
fn default_tail() -> f64 {
    1e-3
}
fn default_hole_threshold() -> f64 {
    0.5
}
fn default_slab() -> f64 {
    1.0
}

/// Shock metrics: `shock_pressure_gpa`, `shock_speed_km_s`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShockSettings {
    /// Flyer part name.
    pub flyer: String,
    /// Target part name, distinct from the flyer; the shock is measured in it.
    pub target: String,
    /// Impact axis, along which the shock runs (default z).
    #[serde(default = "default_axis")]
    pub axis: Axis,
    /// Time of first contact (s). Absent: an SPH run computes it from the geometry, an FE
    /// run takes 0.
    #[serde(default)]
    pub contact_time: Option<f64>,
}

/// Wave-speed metric: `wave_speed_m_s`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaveSpeedSettings {
    /// Part whose `velocity_pulse` is tracked.
    pub part: String,
    /// Axis the pulse runs along (default z).
    #[serde(default = "default_axis")]
    pub axis: Axis,
}

#[cfg(test)]
mod step_tests {
    use super::step_towards;

    #[test]
    fn steps_towards_an_end_are_even_and_never_above_the_stable_step() {
        assert_eq!(step_towards(1.0, 3.0), 1.0);
        assert_eq!(step_towards(1.0, 2.5), 2.5 / 3.0);
        assert_eq!(step_towards(1.0, 0.25), 0.25);
        let dt = step_towards(2.0e-8, 1.0e-3);
        assert!(dt <= 2.0e-8 && dt > 2.0e-8 * (1.0 - 1e-4));
        for (stable, remaining) in [(1.3e-8, 7.77e-7), (0.3, 10.0), (1.0, 1.0 + 1e-12)] {
            let dt = step_towards(stable, remaining);
            assert!(dt <= stable && dt > 0.5 * stable.min(remaining));
        }
        assert_eq!(step_towards(1.0, 0.0), 0.0);
        assert_eq!(step_towards(f64::INFINITY, 2.0), 2.0);
        assert_eq!(step_towards(3.0, f64::INFINITY), 3.0);
    }
}
