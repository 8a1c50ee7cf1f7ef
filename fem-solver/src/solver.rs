//! The explicit FE solver: lumped mass, central differences, one-point hex8 elements with
//! Flanagan–Belytschko hourglass control, artificial bulk viscosity, nodal constraints, a
//! rigid wall and element erosion.
//!
//! # Time integration (Belytschko, Liu & Moran 2000, "Nonlinear Finite Elements for
//! Continua and Structures", box 6.1)
//!
//! With the internal forces f^n (from x^n and σ^n) and the external forces f_ext^n:
//!
//! ```text
//! a^n       = (f_ext^n + f^n) / (m + m_added)
//! v^{n+½}   = v^{n−½} + ½ (Δt^{n−½} + Δt^{n+½}) a^n        (constraints, rigid wall)
//! x^{n+1}   = x^n + Δt^{n+½} v^{n+½}
//! L^{n+½}   = (1/V) Σ_I v_I^{n+½} ⊗ B_I(x^{n+½}),   x^{n+½} = x^{n+1} − ½Δt v^{n+½}
//! σ^{n+1}   : Jaumann deviatoric update and EOS (`materials`), bulk viscosity q
//! f^{n+1}_I = −σ^{n+1} · B_I(x^{n+1}) + hourglass
//! ```
//!
//! Energy per element (m e, e specific internal energy in J/kg), trapezoidal in the
//! stresses that act on either side of the interval, so that the element's energy
//! matches the work of its nodal forces:
//! `Δ(m e) = Δt V^{n+½} ½(S^n + S^{n+1}):D − (½(P^n + P^{n+1}) + ½(q^{n−½} + q^{n+½})) ΔV`,
//! with P^{n+1} from the EOS at a predictor e* that uses P^n and q^{n+½}.
//!
//! # Energy accounting
//!
//! At t^n: kinetic ½ Σ m v^{n−½}·v^{n+½} (the quantity central differences conserve for a
//! linear system), internal Σ m e, hourglass (work of the hourglass forces), eroded (the
//! internal and hourglass energy of elements at the moment they erode), external work
//! (trapezoidal work of f_ext plus the rigid wall's work). `total = kinetic + internal +
//! hourglass + eroded` and `total − external_work` stays at its initial value.
//!
//! An eroding element of a hybrid part becomes an SPH particle instead ([`crate::hybrid`]):
//! its mass leaves its nodes (a node left without mass, all its elements converted, is
//! inactive: it coasts at its last velocity and takes no force), its internal energy
//! leaves with the particle, and its hourglass energy and the kinetic energy lost by
//! averaging its nodes' velocities go to the *converted* account, which `total` includes.
//!
//! # Threads
//!
//! Element results go into a per-element force buffer and are gathered at each node
//! through a fixed node→element incidence list; sums run over fixed chunks combined in
//! order, so results are bitwise identical for any thread count.
use hvi_case::fem::{ConstraintKind, FemModel, HourglassForm, QuietSettings};
use hvi_case::{LoadedCase, Side};
use hvi_materials::StressPoint;
use rayon::prelude::*;

use crate::element_update::{
    Clock, ElementState, Laps, NoClock, Phase, at_rest, quiet, update_element,
};
use crate::error::FemError;
use crate::guards::{self, DtFloor};
use crate::hex8::{self, Gradient};
use crate::hybrid::{self, ElementAtErosion, ElementParticle};
use crate::mesh::{DofMask, Mesh};
use crate::model;
pub use crate::state::{EnergyState, GaugePoint, SolverPart, StageTimes, StepTimes};

/// Elements per work item of the parallel element loop (fixed: results do not depend on
/// the thread count).
const ELEMENT_CHUNK: usize = 512;
/// Nodes per work item of the parallel node loop.
const NODE_CHUNK: usize = 1024;

pub mod access;

/// Per-element state (structure of arrays).
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
struct Elements {
    conn: Vec<[u32; 8]>,
    part: Vec<u32>,
    /// Mass (kg), fixed.
    mass: Vec<f64>,
    /// Volume at the reference density ρ0: the initial volume V0 (m³). The element's
    /// density is ρ0 (V0 / V), which is ρ0 to the bit while the element keeps its first
    /// shape; the mass over the volume, with the mass ρ0 V0 rounded, misses ρ0 by an ulp
    /// in some elements, and the pressure of that ulp would set a plate at rest moving.
    reference_volume: Vec<f64>,
    /// Volume at the last update (m³).
    volume: Vec<f64>,
    point: Vec<StressPoint>,
    /// EOS pressure (Pa).
    pressure: Vec<f64>,
    /// Bulk viscosity (Pa).
    viscosity: Vec<f64>,
    /// Specific internal energy (J/kg).
    energy: Vec<f64>,
    /// Hourglass generalised stresses Q_iα of the stiffness form (N).
    hourglass: Vec<[[f64; 4]; 3]>,
    /// Work of the hourglass forces (J).
    hourglass_energy: Vec<f64>,
    /// Longitudinal wave speed (m/s).
    sound_speed: Vec<f64>,
    /// Stable time step (s).
    dt: Vec<f64>,
    eroded: Vec<bool>,
    /// The last update was a fixed point with all nodes at rest (see
    /// [`at_rest`]): the element skips its updates while its nodes stay at rest.
    rest: Vec<bool>,
    /// Force on each of the element's nodes (N).
    force: Vec<[[f64; 3]; 8]>,
}

/// Settings the element kernel reads.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Kernel {
    pub(crate) hourglass_form: HourglassForm,
    pub(crate) hourglass_coefficient: f64,
    pub(crate) q_quadratic: f64,
    pub(crate) q_linear: f64,
    pub(crate) erode_strain: Option<f64>,
    pub(crate) erode_on_spall: bool,
    /// `fem.quiet`: the thresholds below which an element is skipped as not yet reached.
    pub(crate) quiet: Option<QuietSettings>,
}

/// What one chunk of the element loop reports.
#[derive(Clone, Debug, Default)]
struct ElementSums {
    internal: f64,
    hourglass: f64,
    eroded_energy: f64,
    eroded_count: usize,
    /// Elements of hybrid parts that eroded in this step (ascending).
    converting: Vec<usize>,
    dt_min: f64,
    /// First element that inverted: (index, volume).
    inverted: Option<(usize, f64)>,
    /// Standing elements, and those of them skipped at rest.
    standing: u64,
    resting: u64,
}

#[derive(Clone, Copy, Debug)]
struct Wall {
    axis: usize,
    position: f64,
    above: bool,
}

/// The explicit FE solver. Create with [`FemSolver::new`], advance with
/// [`FemSolver::step`]; the coupler reads node kinematics and sets external nodal forces
/// and added masses between steps.
#[derive(Debug)]
pub struct FemSolver {
    pool: rayon::ThreadPool,
    threads: usize,
    mesh: Mesh,
    parts: Vec<SolverPart>,
    kernel: Kernel,
    cfl: f64,
    wall: Option<Wall>,
    warnings: Vec<String>,
    gauges: Vec<GaugePoint>,
    // Nodes.
    x: Vec<[f64; 3]>,
    v: Vec<[f64; 3]>,
    mass: Vec<f64>,
    added_mass: Vec<f64>,
    f_ext: Vec<[f64; 3]>,
    f_ext_prev: Vec<[f64; 3]>,
    fixed: Vec<DofMask>,
    incidence_start: Vec<u32>,
    incidence: Vec<u32>,
    // Elements.
    el: Elements,
    // Scalars.
    time: f64,
    steps: u64,
    dt_prev: f64,
    stable_dt: f64,
    internal: f64,
    hourglass: f64,
    eroded_energy: f64,
    eroded_count: usize,
    /// Per part: the SPH part (case `parts` index) its elements turn into when they
    /// erode, for a hybrid part.
    hybrid: Vec<Option<usize>>,
    /// SPH h/dx of the particles that hybrid elements become.
    h_factor: f64,
    /// Converted account (J): hourglass energy of the converted elements and the kinetic
    /// energy their conversion averaged away.
    converted_energy: f64,
    converted_count: usize,
    /// Particles of the elements converted in the last step, until taken.
    emitted: Vec<ElementParticle>,
    external_work: f64,
    last_state: Option<EnergyState>,
    /// Time-step guard: the floor relative to the first stable step.
    dt_floor: DtFloor,
    /// Speed guard: `guards.speed_factor` × (largest initial speed of any node or part of
    /// the case, [`hvi_case::guards::largest_initial_speed`], + largest initial
    /// longitudinal sound speed) (m/s).
    speed_limit: f64,
    /// Largest node speed after the last nodal update (m/s).
    max_speed: f64,
    times: StageTimes,
}

/// The mutable state of a [`FemSolver`], kept in memory by
/// [`checkpoint`](FemSolver::checkpoint) and put back by [`restore`](FemSolver::restore).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct FemCheckpoint {
    x: Vec<[f64; 3]>,
    v: Vec<[f64; 3]>,
    added_mass: Vec<f64>,
    f_ext: Vec<[f64; 3]>,
    f_ext_prev: Vec<[f64; 3]>,
    el: Elements,
    scalars: [f64; 8],
    counts: [u64; 3],
    last_state: Option<EnergyState>,
}

impl FemSolver {
    /// A copy of everything the next steps depend on.
    pub fn checkpoint(&self) -> FemCheckpoint {
        FemCheckpoint {
            x: self.x.clone(),
            v: self.v.clone(),
            added_mass: self.added_mass.clone(),
            f_ext: self.f_ext.clone(),
            f_ext_prev: self.f_ext_prev.clone(),
            el: self.el.clone(),
            scalars: [
                self.time,
                self.dt_prev,
                self.stable_dt,
                self.internal,
                self.hourglass,
                self.eroded_energy,
                self.external_work,
                self.converted_energy,
            ],
            counts: [
                self.steps,
                self.eroded_count as u64,
                self.converted_count as u64,
            ],
            last_state: self.last_state,
        }
    }

    /// Returns to `c`, a checkpoint of this model. The nodal masses follow from its
    /// converted elements (`node_mass`).
    pub fn restore(&mut self, c: &FemCheckpoint) {
        self.x.clone_from(&c.x);
        self.v.clone_from(&c.v);
        self.added_mass.clone_from(&c.added_mass);
        self.f_ext.clone_from(&c.f_ext);
        self.f_ext_prev.clone_from(&c.f_ext_prev);
        self.el.clone_from(&c.el);
        [
            self.time,
            self.dt_prev,
            self.stable_dt,
            self.internal,
            self.hourglass,
            self.eroded_energy,
            self.external_work,
            self.converted_energy,
        ] = c.scalars;
        self.steps = c.counts[0];
        self.eroded_count = c.counts[1] as usize;
        self.converted_count = c.counts[2] as usize;
        self.last_state = c.last_state;
        self.emitted.clear();
        for n in 0..self.mass.len() {
            self.mass[n] = self.node_mass(n);
        }
    }

    /// Whether element `e` turned into a particle (eroded in a hybrid part).
    fn converted(&self, e: usize) -> bool {
        self.el.eroded[e] && self.hybrid[self.el.part[e] as usize].is_some()
    }

    /// Lumped mass of node `n`: m_e/8 of each incident element that did not turn into a
    /// particle, summed in element order (the order of the initial lumping, so an
    /// unconverted model gets bitwise its initial masses); exactly 0 when every incident
    /// element converted.
    fn node_mass(&self, n: usize) -> f64 {
        let start = self.incidence_start[n] as usize;
        let end = self.incidence_start[n + 1] as usize;
        let mut m = 0.0;
        for &k in &self.incidence[start..end] {
            let e = k as usize / 8;
            if !self.converted(e) {
                m += self.el.mass[e] / 8.0;
            }
        }
        m
    }

    /// Turns the eroded hybrid element `e` (already marked eroded) into its particle at
    /// the current state (x^{n+1}, v^{n+½}): removes its mass from its nodes and books
    /// its hourglass energy and the averaged-away kinetic energy as converted
    /// ([`crate::hybrid`]).
    fn convert_element(&mut self, e: usize) {
        let Some(sph_part) = self.hybrid[self.el.part[e] as usize] else {
            return;
        };
        let conn = self.el.conn[e];
        let state = ElementAtErosion {
            element: e,
            sph_part,
            mass: self.el.mass[e],
            volume: self.el.volume[e],
            energy: self.el.energy[e],
            point: &self.el.point[e],
            pressure: self.el.pressure[e],
            sound_speed: self.el.sound_speed[e],
            positions: conn.map(|n| self.x[n as usize]),
            velocities: conn.map(|n| self.v[n as usize]),
        };
        let (particle, lost_kinetic) = hybrid::convert(&state, self.h_factor);
        self.converted_energy += lost_kinetic + self.el.hourglass_energy[e];
        self.converted_count += 1;
        self.emitted.push(particle);
        for n in conn {
            let n = n as usize;
            self.mass[n] = self.node_mass(n);
        }
    }

    /// Builds the model of `loaded.case.fem` (meshes, masses, initial velocities,
    /// constraints, gauges) on a pool of `threads` worker threads (≥ 1).
    pub fn new(loaded: &LoadedCase, threads: usize) -> Result<Self, FemError> {
        let file = &loaded.path;
        let fem: &FemModel = loaded
            .case
            .fem
            .as_ref()
            .ok_or_else(|| FemError::case(file, "fem", "the case has no [fem] table"))?;
        check_settings(file, fem)?;
        let built = model::build_mesh(file, fem)?;
        let mesh = built.mesh;
        let mut parts = Vec::with_capacity(fem.parts.len());
        for (k, p) in fem.parts.iter().enumerate() {
            let material = loaded.materials.get(&p.material).ok_or_else(|| {
                FemError::case(
                    file,
                    format!("fem.parts[{k}].material"),
                    format!("unknown material `{}`", p.material),
                )
            })?;
            material.validate().map_err(|e| {
                FemError::case(
                    file,
                    format!("materials.{}.{}", p.material, e.key),
                    e.message,
                )
            })?;
            parts.push(SolverPart {
                name: p.name.clone(),
                material_name: p.material.clone(),
                material: material.clone(),
            });
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .build()
            .map_err(|e| {
                FemError::case(
                    file,
                    "threads",
                    format!("cannot start {threads} threads: {e}"),
                )
            })?;

        let nn = mesh.positions.len();
        let ne = mesh.elements.len();
        // Lumped mass and mass-weighted initial velocity (a node shared by parts moving at
        // different speeds starts with their momentum average).
        let mut el = Elements {
            conn: mesh.elements.clone(),
            part: mesh.element_part.clone(),
            mass: vec![0.0; ne],
            reference_volume: vec![0.0; ne],
            volume: vec![0.0; ne],
            point: Vec::with_capacity(ne),
            pressure: vec![0.0; ne],
            viscosity: vec![0.0; ne],
            energy: vec![0.0; ne],
            hourglass: vec![[[0.0; 4]; 3]; ne],
            hourglass_energy: vec![0.0; ne],
            sound_speed: vec![0.0; ne],
            dt: vec![0.0; ne],
            eroded: vec![false; ne],
            rest: vec![false; ne],
            force: vec![[[0.0; 3]; 8]; ne],
        };
        let mut mass = vec![0.0; nn];
        let mut momentum = vec![[0.0; 3]; nn];
        let mut stable_dt = f64::INFINITY;
        for e in 0..ne {
            let part = el.part[e] as usize;
            let mat = &parts[part].material;
            let xyz = hex8::by_component(&el.conn[e].map(|n| mesh.positions[n as usize]));
            let g = Gradient::new(&xyz);
            let m = mat.density * g.volume;
            el.mass[e] = m;
            el.reference_volume[e] = g.volume;
            el.volume[e] = g.volume;
            let mut point = mat.initial_point();
            let eos = mat.pressure(mat.density, 0.0, &mut point);
            el.point.push(point);
            el.pressure[e] = eos.pressure;
            let c = mat.longitudinal_wave_speed(eos.sound_speed, mat.density);
            el.sound_speed[e] = c;
            el.dt[e] = hex8::characteristic_length(&xyz, g.volume) / c;
            stable_dt = stable_dt.min(el.dt[e]);
            let fp = &fem.parts[part];
            for &n in &el.conn[e] {
                let n = n as usize;
                let mut vel = fp.velocity;
                if let Some(pulse) = &fp.velocity_pulse {
                    let s = mesh.positions[n][pulse.axis.index()] - pulse.center;
                    if s.abs() < 0.5 * pulse.width {
                        vel[pulse.axis.index()] += pulse.amplitude
                            * (std::f64::consts::PI * s / pulse.width).cos().powi(2);
                    }
                }
                mass[n] += m / 8.0;
                for i in 0..3 {
                    momentum[n][i] += m / 8.0 * vel[i];
                }
            }
        }
        let mut v: Vec<[f64; 3]> = momentum
            .iter()
            .zip(&mass)
            .map(|(p, &m)| p.map(|pi| pi / m))
            .collect();

        // Constraints.
        let (lo, hi) = mesh.bounds();
        let size = (0..3).map(|i| hi[i] - lo[i]).fold(0.0, f64::max);
        let mut fixed = vec![0 as DofMask; nn];
        for &(n, mask) in &mesh.spc {
            fixed[n as usize] |= mask;
        }
        for (k, c) in fem.constraints.iter().enumerate() {
            let key = format!("fem.constraints[{k}]");
            let mask: DofMask = match (c.kind, c.axis) {
                (ConstraintKind::Clamp, _) => 7,
                (ConstraintKind::Symmetry, Some(a)) => 1 << a.index(),
                (ConstraintKind::Symmetry, None) => {
                    return Err(FemError::case(
                        file,
                        format!("{key}.axis"),
                        "a symmetry constraint needs the plane normal `axis`",
                    ));
                }
            };
            let nodes: Vec<usize> = match (&c.node_set, c.position) {
                (Some(name), None) => mesh
                    .node_sets
                    .get(name)
                    .ok_or_else(|| {
                        let known: Vec<&str> = mesh.node_sets.keys().map(String::as_str).collect();
                        FemError::case(
                            file,
                            format!("{key}.node_set"),
                            format!("no node set `{name}` (known: {})", known.join(", ")),
                        )
                    })?
                    .iter()
                    .map(|&n| n as usize)
                    .collect(),
                (None, Some(pos)) => {
                    let a = c
                        .axis
                        .ok_or_else(|| {
                            FemError::case(file, format!("{key}.axis"), "`position` needs `axis`")
                        })?
                        .index();
                    (0..nn)
                        .filter(|&n| (mesh.positions[n][a] - pos).abs() <= 1e-6 * size)
                        .collect()
                }
                _ => {
                    return Err(FemError::case(
                        file,
                        key,
                        "give exactly one of `node_set` and `position` (with `axis`)",
                    ));
                }
            };
            if nodes.is_empty() {
                return Err(FemError::case(file, key, "selects no node"));
            }
            for n in nodes {
                fixed[n] |= mask;
            }
        }
        for (vn, &f) in v.iter_mut().zip(&fixed) {
            for (i, vi) in vn.iter_mut().enumerate() {
                if f & (1 << i) != 0 {
                    *vi = 0.0;
                }
            }
        }

        // Node → (element, local node) incidence, in element order.
        let mut count = vec![0u32; nn + 1];
        for conn in &el.conn {
            for &n in conn {
                count[n as usize + 1] += 1;
            }
        }
        for i in 0..nn {
            count[i + 1] += count[i];
        }
        let mut fill = count.clone();
        let mut incidence = vec![0u32; count[nn] as usize];
        for (e, conn) in el.conn.iter().enumerate() {
            for (k, &n) in conn.iter().enumerate() {
                incidence[fill[n as usize] as usize] = (e * 8 + k) as u32;
                fill[n as usize] += 1;
            }
        }

        let wall = fem.rigid_wall.as_ref().map(|w| Wall {
            axis: w.axis.index(),
            position: w.position,
            above: w.keep == Side::Above,
        });

        let gauges = fem
            .gauges
            .iter()
            .map(|g| {
                let d2 = |p: [f64; 3]| (0..3).map(|i| (p[i] - g.point[i]).powi(2)).sum::<f64>();
                let node = (0..nn)
                    .min_by(|&a, &b| d2(mesh.positions[a]).total_cmp(&d2(mesh.positions[b])))
                    .unwrap_or(0);
                let centroid = |e: usize| {
                    let mut c = [0.0; 3];
                    for &n in &el.conn[e] {
                        for i in 0..3 {
                            c[i] += mesh.positions[n as usize][i] / 8.0;
                        }
                    }
                    c
                };
                let element = (0..ne)
                    .min_by(|&a, &b| d2(centroid(a)).total_cmp(&d2(centroid(b))))
                    .unwrap_or(0);
                GaugePoint {
                    name: g.name.clone(),
                    point: g.point,
                    element,
                    node,
                }
            })
            .collect();

        let hybrid = (0..fem.parts.len())
            .map(|k| fem.hybrid_target(&loaded.case.parts, k))
            .collect();
        let kernel = Kernel {
            hourglass_form: fem.hourglass.form,
            hourglass_coefficient: fem.hourglass.coefficient,
            q_quadratic: fem.bulk_viscosity.quadratic,
            q_linear: fem.bulk_viscosity.linear,
            erode_strain: fem.erosion.as_ref().and_then(|e| e.plastic_strain),
            erode_on_spall: fem.erosion.as_ref().is_some_and(|e| e.on_spall),
            quiet: fem.quiet,
        };
        let x = mesh.positions.clone();
        let speed_limit = loaded.case.guards.speed_factor
            * (v.iter()
                .map(|u| (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt())
                .fold(
                    hvi_case::guards::largest_initial_speed(&loaded.case),
                    f64::max,
                )
                + el.sound_speed.iter().copied().fold(0.0, f64::max));
        Ok(Self {
            pool,
            threads: threads.max(1),
            parts,
            kernel,
            cfl: fem.cfl,
            wall,
            warnings: built.warnings,
            gauges,
            v,
            mass,
            added_mass: vec![0.0; nn],
            f_ext: vec![[0.0; 3]; nn],
            f_ext_prev: vec![[0.0; 3]; nn],
            fixed,
            incidence_start: count,
            incidence,
            el,
            time: 0.0,
            steps: 0,
            dt_prev: 0.0,
            stable_dt: fem.cfl * stable_dt,
            dt_floor: DtFloor::new(loaded.case.guards.dt_floor, fem.cfl * stable_dt),
            speed_limit,
            max_speed: 0.0,
            times: StageTimes::default(),
            internal: 0.0,
            hourglass: 0.0,
            eroded_energy: 0.0,
            eroded_count: 0,
            hybrid,
            h_factor: loaded.case.sph.h_factor,
            converted_energy: 0.0,
            converted_count: 0,
            emitted: Vec::new(),
            external_work: 0.0,
            last_state: None,
            x,
            mesh,
        })
    }

    /// Advances the model by `dt` (s), from t^n to t^{n+1}: nodal update with the forces
    /// at t^n and the current external forces and added masses, then the element update
    /// that gives the forces at t^{n+1}. A tripped stability guard ([`crate::guards`]:
    /// a non-finite node, an inverted element, a stable step below the floor) stops the
    /// run with [`FemError::Guard`], the state left at t^{n+1} for a last frame.
    pub fn step(&mut self, dt: f64) -> Result<(), FemError> {
        self.advance::<NoClock>(dt).map(|_| ())
    }

    /// [`step`](Self::step), same results, that also reports where its wall time went
    /// (for the benchmark). The element phases are timed per element, which makes this
    /// step slower than [`step`](Self::step); their wall time is split between
    /// [`StepTimes::forces`], [`StepTimes::hourglass`] and [`StepTimes::stress`] in
    /// proportion to the thread time each took.
    pub fn step_timed(&mut self, dt: f64) -> Result<StepTimes, FemError> {
        let (nodes, elements, laps) = self.advance::<Laps>(dt)?;
        let spent = laps.iter().map(|l| l.spent).fold([0.0; 3], |mut a, s| {
            for (ai, si) in a.iter_mut().zip(s) {
                *ai += si.as_secs_f64();
            }
            a
        });
        let total: f64 = spent.iter().sum();
        let share = |k: usize| {
            if total > 0.0 {
                elements.mul_f64(spent[k] / total)
            } else {
                std::time::Duration::ZERO
            }
        };
        Ok(StepTimes {
            nodes,
            forces: share(Phase::Forces as usize),
            hourglass: share(Phase::Hourglass as usize),
            stress: share(Phase::Stress as usize),
        })
    }

    /// One step with the element phases timed by `C`: the wall times of the node and
    /// element phases and the clocks of the element chunks.
    fn advance<C: Clock>(
        &mut self,
        dt: f64,
    ) -> Result<(std::time::Duration, std::time::Duration, Vec<C>), FemError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(FemError::BadStep { dt });
        }
        let t0 = std::time::Instant::now();
        let state = self.node_update(dt);
        let t1 = std::time::Instant::now();
        self.last_state = Some(state);
        self.time += dt;
        self.steps += 1;
        self.dt_prev = dt;
        if !(state.kinetic.is_finite() && state.momentum.iter().all(|p| p.is_finite())) {
            guards::check_nodes(self)?;
        }
        let clocks = self.element_update::<C>(dt)?;
        if self.max_speed > self.speed_limit {
            return Err(guards::too_fast(self, self.speed_limit));
        }
        guards::check_dt(self, self.dt_floor, self.stable_dt, &self.el.dt)?;
        let elements = t1.elapsed();
        self.times.node_update += (t1 - t0).as_secs_f64();
        self.times.element_update += elements.as_secs_f64();
        Ok((t1 - t0, elements, clocks))
    }

    fn node_update(&mut self, dt: f64) -> EnergyState {
        let dt_avg = 0.5 * (self.dt_prev + dt);
        let dt_prev = self.dt_prev;
        let force = &self.el.force;
        let start = &self.incidence_start;
        let inc = &self.incidence;
        let mass = &self.mass;
        let added = &self.added_mass;
        let f_ext = &self.f_ext;
        let f_prev = &self.f_ext_prev;
        let fixed = &self.fixed;
        let wall = self.wall;
        let sums: Vec<[f64; 7]> = self.pool.install(|| {
            (
                self.x.par_chunks_mut(NODE_CHUNK),
                self.v.par_chunks_mut(NODE_CHUNK),
            )
                .into_par_iter()
                .enumerate()
                .map(|(c, (xs, vs))| {
                    // kinetic, external work, wall work, momentum, largest speed².
                    let mut s = [0.0; 7];
                    for (j, (x, v)) in xs.iter_mut().zip(vs.iter_mut()).enumerate() {
                        let n = c * NODE_CHUNK + j;
                        let mut f = f_ext[n];
                        for &k in &inc[start[n] as usize..start[n + 1] as usize] {
                            let fe = &force[k as usize / 8][k as usize % 8];
                            for i in 0..3 {
                                f[i] += fe[i];
                            }
                        }
                        let m = mass[n] + added[n];
                        if m == 0.0 {
                            // Inactive (every element converted): coasts, no force.
                            for i in 0..3 {
                                x[i] += dt * v[i];
                            }
                            continue;
                        }
                        let v_old = *v;
                        let mut v_new = [0.0; 3];
                        for i in 0..3 {
                            v_new[i] = if fixed[n] & (1 << i) != 0 {
                                0.0
                            } else {
                                v_old[i] + dt_avg * f[i] / m
                            };
                        }
                        if let Some(w) = wall {
                            let a = w.axis;
                            let next = x[a] + dt * v_new[a];
                            let inside = if w.above {
                                next < w.position
                            } else {
                                next > w.position
                            };
                            if inside {
                                let before = v_new[a];
                                v_new[a] = (w.position - x[a]) / dt;
                                s[2] += 0.5 * m * v_old[a] * (v_new[a] - before);
                            }
                        }
                        let mut ke = 0.0;
                        for i in 0..3 {
                            ke += v_old[i] * v_new[i];
                            s[1] += 0.5 * (f_prev[n][i] + f_ext[n][i]) * dt_prev * v_old[i];
                            s[3 + i] += mass[n] * 0.5 * (v_old[i] + v_new[i]);
                            x[i] += dt * v_new[i];
                        }
                        s[0] += 0.5 * m * ke;
                        s[6] = s[6]
                            .max(v_new[0] * v_new[0] + v_new[1] * v_new[1] + v_new[2] * v_new[2]);
                        *v = v_new;
                    }
                    s
                })
                .collect()
        });
        let mut total = [0.0; 6];
        let mut fastest: f64 = 0.0;
        for s in &sums {
            for i in 0..6 {
                total[i] += s[i];
            }
            fastest = fastest.max(s[6]);
        }
        self.max_speed = fastest.sqrt();
        self.external_work += total[1] + total[2];
        self.f_ext_prev.copy_from_slice(&self.f_ext);
        EnergyState {
            time: self.time,
            kinetic: total[0],
            internal: self.internal,
            hourglass: self.hourglass,
            eroded: self.eroded_energy,
            converted: self.converted_energy,
            external_work: self.external_work,
            momentum: [total[3], total[4], total[5]],
        }
    }

    fn element_update<C: Clock>(&mut self, dt: f64) -> Result<Vec<C>, FemError> {
        let x = &self.x;
        let v = &self.v;
        let parts = &self.parts;
        let kernel = self.kernel;
        let el = &mut self.el;
        let conn = &el.conn;
        let part = &el.part;
        let emass = &el.mass;
        let reference_volume = &el.reference_volume;
        let hybrid = &self.hybrid;
        let sums: Vec<(ElementSums, C)> = self.pool.install(|| {
            (
                el.volume.par_chunks_mut(ELEMENT_CHUNK),
                el.point.par_chunks_mut(ELEMENT_CHUNK),
                el.pressure.par_chunks_mut(ELEMENT_CHUNK),
                el.viscosity.par_chunks_mut(ELEMENT_CHUNK),
                el.energy.par_chunks_mut(ELEMENT_CHUNK),
                el.hourglass.par_chunks_mut(ELEMENT_CHUNK),
                el.hourglass_energy.par_chunks_mut(ELEMENT_CHUNK),
                el.sound_speed.par_chunks_mut(ELEMENT_CHUNK),
                el.dt.par_chunks_mut(ELEMENT_CHUNK),
                el.eroded.par_chunks_mut(ELEMENT_CHUNK),
                el.rest.par_chunks_mut(ELEMENT_CHUNK),
                el.force.par_chunks_mut(ELEMENT_CHUNK),
            )
                .into_par_iter()
                .enumerate()
                .map(|(c, (vol, pt, pr, qv, en, hg, hge, cs, edt, er, rs, fo))| {
                    let mut sums = ElementSums {
                        dt_min: f64::INFINITY,
                        ..ElementSums::default()
                    };
                    let mut clock = C::start();
                    for j in 0..vol.len() {
                        let e = c * ELEMENT_CHUNK + j;
                        if er[j] {
                            continue;
                        }
                        sums.standing += 1;
                        let skip = at_rest(rs[j], &conn[e], v)
                            || kernel
                                .quiet
                                .is_some_and(|q| quiet(&q, &conn[e], v, &pt[j], pr[j], qv[j]));
                        if skip {
                            sums.resting += 1;
                            // At rest, exactly what the update would write (see
                            // `at_rest`); quiet, what it last wrote.
                            sums.internal += emass[e] * en[j];
                            sums.hourglass += hge[j];
                            sums.dt_min = sums.dt_min.min(edt[j]);
                            continue;
                        }
                        let mat = &parts[part[e] as usize].material;
                        let st = ElementState {
                            volume: &mut vol[j],
                            point: &mut pt[j],
                            pressure: &mut pr[j],
                            viscosity: &mut qv[j],
                            energy: &mut en[j],
                            hourglass: &mut hg[j],
                            hourglass_energy: &mut hge[j],
                            sound_speed: &mut cs[j],
                            dt: &mut edt[j],
                            force: &mut fo[j],
                        };
                        let energy_if_eroded = match update_element(
                            &kernel,
                            mat,
                            &conn[e],
                            (emass[e], reference_volume[e]),
                            x,
                            v,
                            dt,
                            st,
                            &mut rs[j],
                            &mut clock,
                        ) {
                            Ok(e_removed) => e_removed,
                            Err(volume) => {
                                if sums.inverted.is_none() {
                                    sums.inverted = Some((e, volume));
                                }
                                continue;
                            }
                        };
                        let erode = kernel
                            .erode_strain
                            .is_some_and(|lim| pt[j].plastic_strain >= lim)
                            || (kernel.erode_on_spall && pt[j].failed);
                        if erode {
                            // Its nodal forces stop now: keep the energy that the
                            // forces of t^n alone did over the step (see update_element).
                            en[j] = energy_if_eroded;
                            er[j] = true;
                            fo[j] = [[0.0; 3]; 8];
                            edt[j] = f64::INFINITY;
                            sums.eroded_count += 1;
                            if hybrid[part[e] as usize].is_some() {
                                // Internal energy leaves with the particle, the rest
                                // is booked by `convert_element`.
                                sums.converting.push(e);
                            } else {
                                sums.eroded_energy += emass[e] * en[j] + hge[j];
                            }
                        } else {
                            sums.internal += emass[e] * en[j];
                            sums.hourglass += hge[j];
                            sums.dt_min = sums.dt_min.min(edt[j]);
                        }
                    }
                    (sums, clock)
                })
                .collect()
        });
        let (sums, clocks): (Vec<ElementSums>, Vec<C>) = sums.into_iter().unzip();
        let mut internal = 0.0;
        let mut hourglass = 0.0;
        let mut dt_min = f64::INFINITY;
        for s in &sums {
            if let Some((e, volume)) = s.inverted {
                return Err(guards::inverted(self, e, volume));
            }
            internal += s.internal;
            hourglass += s.hourglass;
            self.eroded_energy += s.eroded_energy;
            self.eroded_count += s.eroded_count;
            self.times.element_steps += s.standing;
            self.times.resting_element_steps += s.resting;
            dt_min = dt_min.min(s.dt_min);
        }
        for s in &sums {
            for &e in &s.converting {
                self.convert_element(e);
            }
        }
        self.internal = internal;
        self.hourglass = hourglass;
        self.stable_dt = self.cfl * dt_min;
        Ok(clocks)
    }
}

/// Range checks of the `[fem]` settings (`fem.cfl` is checked when the case loads,
/// where `--unsafe` can lift its upper limit).
fn check_settings(file: &std::path::Path, fem: &FemModel) -> Result<(), FemError> {
    let check = |ok: bool, key: &str, msg: String| {
        if ok {
            Ok(())
        } else {
            Err(FemError::case(file, key, msg))
        }
    };
    check(
        fem.hourglass.coefficient >= 0.0 && fem.hourglass.coefficient.is_finite(),
        "fem.hourglass.coefficient",
        format!("must be ≥ 0, got {}", fem.hourglass.coefficient),
    )?;
    check(
        fem.bulk_viscosity.quadratic >= 0.0 && fem.bulk_viscosity.linear >= 0.0,
        "fem.bulk_viscosity",
        "coefficients must be ≥ 0".into(),
    )?;
    if let Some(s) = fem.erosion.as_ref().and_then(|e| e.plastic_strain) {
        check(
            s > 0.0,
            "fem.erosion.plastic_strain",
            format!("must be > 0, got {s}"),
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests;
