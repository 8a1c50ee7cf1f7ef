//! The master algorithm of a coupled run. [`run`] shakes hands with both partners, sets
//! up the interfaces, continues a checkpoint if given one, and then steps the two in
//! lockstep to the end time. Each step (`Master::step`) is
//!
//! 1. prepare both sides: `Prepare` to both, their `Report`s back, and the master's view
//!    of the sides updated (candidates, surface, nodes; tied slaves whose face left the
//!    surface released);
//! 2. agree dt: the smaller of the two proposals, stepped towards the end time;
//! 3. map loads: the tied interfaces' conservative mapping of the slaves' forces onto
//!    the master nodes, Fₐ = Σₛ Nₐ fₛ, and the bonded and contact penalty forces;
//! 4. advance the structure under those loads;
//! 5. map kinematics: the tied interfaces' consistent mapping of the master nodes'
//!    velocities to the slaves, vₛ = Σₐ Nₐ vₐ;
//! 6. advance the particles with the slaves' velocities, the penalty forces and the
//!    particles the structure's hybrid elements turned into during its advance (those
//!    that become candidates join every penalty contact);
//! 7. account: interface work and impulse, energy totals, the `interface.csv` and
//!    `history.csv` rows, progress.
//!
//! With [`MasterOptions::checkpoint`] the loop writes coupled checkpoints between
//! steps, and given a [`Restart`] it continues from one (see [`crate::checkpoint`]).
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use hvi_case::LoadedCase;
use hvi_cli::progress::{Progress, ProgressMode};
use hvi_protocol::Summary;
use hvi_protocol::checkpoint::CheckpointOptions;
use serde::{Deserialize, Serialize};

use crate::checkpoint::Restart;
use crate::geometry::Vec3;
use crate::output::Output;
use crate::partner::{CouplerError, Partner};
use crate::sides::{ParticleSide, StructureSide};

mod coupling;
mod lifecycle;
mod stages;

use coupling::Coupling;

/// How the master runs.
#[derive(Clone, Debug)]
pub struct MasterOptions {
    /// Progress line on a terminal.
    pub progress: bool,
    /// Set from outside (Ctrl-C) to stop the run cleanly between steps.
    pub stop: Arc<AtomicBool>,
    /// `every`: write a coupled checkpoint (the partners' and the master's
    /// `checkpoint.bin`) at the first step boundary at or after each multiple of this
    /// simulated time (s), which needs the output folder. `restart`: the master's
    /// checkpoint to continue from, which [`run_coupled`](crate::coupled::run_coupled)
    /// reads and hands to [`run`] as a [`Restart`].
    pub checkpoint: CheckpointOptions,
}

/// Everything the coupled run measured, for metrics.json and the tests. A checkpoint
/// keeps all of it but the wall-clock times.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct CoupledRun {
    /// Coupled steps taken (in a restarted run, since t = 0).
    pub steps: u64,
    /// Simulation time reached (s).
    pub time: f64,
    /// Interface candidate particles the particles' partner sent at set-up.
    pub particles: usize,
    /// Tied slave particles.
    pub slaves: usize,
    /// Interface nodes of the structure.
    pub structure_nodes: usize,
    /// Totals after the first step: the reference of the energy balance.
    pub initial: Option<Totals>,
    /// Totals after the last step.
    pub last: Totals,
    /// Largest |E − E₀| over the run (J).
    pub max_energy_error: f64,
    /// Energy scale of the balance (J): |E₀| plus the largest work external sources (a
    /// load-history mock) had done on the model, so that the balance
    /// ([`hvi_case::guards::energy_balance`]) of a model that creates energy grows past
    /// 1 instead of being divided by the energy it created.
    pub energy_scale: f64,
    /// Work done on the structure through the interface (J).
    pub interface_work: f64,
    /// Impulse delivered to the structure through the interface (N s): forces at tⁿ
    /// over the kick span ½(dt_prev + dt) of the central-difference update.
    pub impulse: Vec3,
    /// Deepest contact penetration (m).
    pub max_penetration: f64,
    /// Largest bonded-spring stretch (m).
    pub max_bond_stretch: f64,
    /// Time of first contact (s), when a contact interface touched.
    pub first_contact: Option<f64>,
    /// Particles the structure's hybrid elements turned into (handed to the particles).
    #[serde(default)]
    pub converted: u64,
    /// Bonded slaves released because their face left the surface.
    #[serde(default)]
    pub released_bonds: u64,
    /// Tied slaves released because their face left the surface.
    #[serde(default)]
    pub released_slaves: u64,
    /// Ids of those that became interface candidates (penalty contact), in order; they
    /// follow the `particles` candidates of the set-up.
    #[serde(default)]
    pub adopted_candidates: Vec<u64>,
    /// Wall time of the steps (s); in a restarted run, of its own steps.
    #[serde(skip)]
    pub step_wall_s: f64,
    /// Part of it not spent computing in a partner: transport, mapping, bookkeeping (s).
    #[serde(skip)]
    pub coupling_s: f64,
    /// Time the particles' partner spent answering `Prepare` and `Advance`, by its own
    /// clock (s). The two partners prepare at the same time, so the two computing times
    /// and `coupling_s` can add up to more than `step_wall_s`.
    #[serde(skip)]
    pub particles_compute_s: f64,
    /// The same for the structure's partner (s).
    #[serde(skip)]
    pub structure_compute_s: f64,
}

/// The two partners' summaries after a step, and the interface's own energy.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Totals {
    /// Time of the step's end (s).
    pub time: f64,
    /// The particles' partner's summary.
    pub particles: Summary,
    /// The structure's partner's summary.
    pub structure: Summary,
    /// Energy in the penalty springs plus what the interfaces spent so far: the
    /// dampers' dissipation, the springs released when their face went away, and the
    /// kinetic energy of the tied slaves' releases ([`crate::interface::Release`]) (J).
    pub interface: f64,
}

impl Totals {
    /// Kinetic + internal + hourglass + removed energy of both, plus the interface's (J).
    pub fn energy(&self) -> f64 {
        let e = |s: &Summary| s.kinetic + s.internal + s.hourglass + s.removed;
        e(&self.particles) + e(&self.structure) + self.interface
    }

    /// Total momentum of both partners (kg m/s); the interface forces are equal and
    /// opposite, so they leave it unchanged.
    pub fn momentum(&self) -> Vec3 {
        std::array::from_fn(|k| self.particles.momentum[k] + self.structure.momentum[k])
    }
}

/// Runs the coupled case with `particles` and `structure` to the case's end time, from
/// t = 0 or, with `restart`, from that checkpoint (whose outputs `output` continues).
pub fn run(
    loaded: &LoadedCase,
    particles: &mut Partner,
    structure: &mut Partner,
    output: Option<&mut Output>,
    options: &MasterOptions,
    restart: Option<&Restart>,
) -> Result<CoupledRun, CouplerError> {
    let mut master = Master::handshake(loaded, particles, structure, output)?;
    if let Some(restart) = restart {
        master.restart(restart)?;
    }
    let mut checkpoints = master.checkpoints(options.checkpoint.every)?;
    master.progress = Progress::new(ProgressMode::for_run(!options.progress), master.time);
    while master.running() {
        if options.stop.load(Ordering::Relaxed) {
            return Err(CouplerError::Interrupted {
                step: master.steps,
                time: master.time,
            });
        }
        if let Some(checkpoints) = &mut checkpoints {
            master.checkpoint_if_due(checkpoints)?;
        }
        master.step()?;
    }
    master.progress.finish();
    master.finalise()
}

/// The state of the master loop between two steps: the partners, the master's view of
/// both sides of the interface, the interfaces, and what the run measured so far.
struct Master<'a> {
    loaded: &'a LoadedCase,
    particles: &'a mut Partner,
    structure: &'a mut Partner,
    output: Option<&'a mut Output>,
    /// The particle candidates' states, from the particles' reports.
    particle_side: ParticleSide,
    /// The interface nodes' states and the structure's surface, from its reports.
    structure_side: StructureSide,
    coupling: Coupling,
    run: CoupledRun,
    /// Simulated time reached (s).
    time: f64,
    /// Steps completed: the number of the next step.
    steps: u64,
    /// Energy the interfaces spent so far: damper dissipation, springs released when
    /// their face went away, tied slaves' releases (J).
    spent: f64,
    /// The last step (s).
    dt_prev: f64,
    /// Time of the next `history.csv` row (s).
    next_history: f64,
    /// Mass the released tied slaves take off each node this step; zero but in the rare
    /// steps that release one, so it is kept across steps and cleared after those.
    node_mass_off: Vec<f64>,
    progress: Progress,
}

impl Master<'_> {
    /// One coupled step, tⁿ → tⁿ⁺¹, in the order of the algorithm (see the module
    /// documentation).
    fn step(&mut self) -> Result<(), CouplerError> {
        let wall = Instant::now();
        let reports = self.prepare_both()?;
        let dt = self.agree_dt(&reports)?;
        let loads = self.map_loads(dt);
        let (structure, new_particles) = self.advance_structure(dt, &loads, &reports.freed)?;
        let slave_velocity = self.map_kinematics();
        let particles =
            self.advance_particles(dt, &loads, &slave_velocity, &reports.freed, &new_particles)?;
        self.account_wall_time(wall, &reports, &structure, &particles);
        self.account(dt, &loads, particles.summary, structure.summary)
    }

    /// Whether the end time is still ahead.
    fn running(&self) -> bool {
        self.time < self.loaded.case.time.end * (1.0 - 1e-12)
    }
}
