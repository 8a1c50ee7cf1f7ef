//! The master algorithm: handshake, interface set-up, and the lockstep step loop of
//! docs/design.md (Coupling, "The step"): Prepare both → agree dt → map loads → advance
//! the structure → interpolate kinematics → advance the particles. The particles that
//! the structure's hybrid elements turned into during its advance go to the particles
//! with theirs; those that become candidates join every penalty contact.
//!
//! With [`MasterOptions::checkpoint`] the loop writes coupled checkpoints, and
//! given a [`Restart`] it continues from one (see [`crate::checkpoint`]).
use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::ops::Range;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use hvi_case::LoadedCase;
use hvi_case::coupling::{Interface, MockPartner};
use hvi_protocol::checkpoint::{Cadence, CheckpointOptions};
use hvi_protocol::{
    InterfaceDescription, Message, MessageKind, Record, Role, Summary, attach_particles,
    split_face_states, split_particles,
};
use serde::{Deserialize, Serialize};

use crate::checkpoint::{LoopState, Restart};
use crate::geometry::Vec3;
use crate::interface::{
    Bonded, Contact, Faces, InterfaceError, Masters, PenaltyStep, State, Tied, attach,
};
use crate::output::{HistoryRow, Output};
use crate::partner::{CouplerError, Partner};
use crate::sides::{ParticleSide, StructureSide};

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
    pub steps: u64,
    pub time: f64,
    pub particles: usize,
    pub slaves: usize,
    pub structure_nodes: usize,
    pub initial: Option<Totals>,
    pub last: Totals,
    /// Largest |E − E₀| over the run (J).
    pub max_energy_error: f64,
    /// Energy scale of the balance: the larger of |E₀| and the largest kinetic plus
    /// internal energy seen (J); a run that starts at rest is judged against the latter.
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
    pub time: f64,
    pub particles: Summary,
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

    pub fn momentum(&self) -> Vec3 {
        std::array::from_fn(|k| self.particles.momentum[k] + self.structure.momentum[k])
    }
}

/// The interfaces of a run, set up once and grown by the hybrid zone's particles.
struct Coupling {
    tied: Vec<Tied>,
    bonded: Vec<Bonded>,
    contact: Vec<Contact>,
    /// Each tied interface's, bonded tie's and contact's faces among the structure's.
    tied_faces: Vec<Range<usize>>,
    bonded_faces: Vec<Range<usize>>,
    contact_faces: Vec<Range<usize>>,
    /// Particle index → prescribed (tied slave).
    prescribed: Vec<bool>,
}

impl Coupling {
    /// A hybrid particle that became a candidate with the state of `record` (its part
    /// is in penalty contact): a free particle of every contact interface, like the
    /// candidates of the set-up.
    fn adopt(&mut self, particles: &mut ParticleSide, record: &Record) {
        let index = particles.ids.len();
        particles.push(record);
        self.prescribed.push(false);
        for c in &mut self.contact {
            c.particles.push(index);
        }
    }
}

fn interface_spacing(loaded: &LoadedCase, parts: &[&str]) -> f64 {
    let names: Vec<&str> = if parts.is_empty() {
        loaded.case.parts.iter().map(|p| p.name.as_str()).collect()
    } else {
        parts.to_vec()
    };
    names
        .iter()
        .filter_map(|n| loaded.part_index(n))
        .map(|i| loaded.part_spacing(i))
        .fold(f64::INFINITY, f64::min)
}

fn set_up(
    loaded: &LoadedCase,
    particles: &ParticleSide,
    structure: &StructureSide,
) -> Result<Coupling, CouplerError> {
    let mut c = Coupling {
        tied: Vec::new(),
        bonded: Vec::new(),
        contact: Vec::new(),
        tied_faces: Vec::new(),
        bonded_faces: Vec::new(),
        contact_faces: Vec::new(),
        prescribed: vec![false; particles.ids.len()],
    };
    let group = |i: usize| -> Result<&Faces, CouplerError> {
        structure.groups.get(i).ok_or_else(|| {
            CouplerError::Setup(format!(
                "the structure described {} face groups, the case has {} interfaces",
                structure.groups.len(),
                loaded.case.interfaces.len()
            ))
        })
    };
    for (i, interface) in loaded.case.interfaces.iter().enumerate() {
        match interface {
            Interface::Tied(t) => {
                let spacing = interface_spacing(loaded, &[t.sph_part.as_str()]);
                let tolerance = t.tolerance.unwrap_or(0.75 * spacing);
                let slaves = particles.inside(&t.slaves);
                if slaves.is_empty() {
                    return Err(InterfaceError::Invalid {
                        interface: i,
                        message: format!(
                            "no particle of `{}` lies inside `slaves` ({:?} .. {:?} m)",
                            t.sph_part, t.slaves.min, t.slaves.max
                        ),
                    }
                    .into());
                }
                let attached = attach(
                    i,
                    &slaves,
                    &particles.ids,
                    &particles.position,
                    Masters {
                        segments: &t.fe_segments,
                        faces: group(i)?,
                        node_positions: &structure.position,
                    },
                    tolerance,
                )?;
                for s in &attached {
                    if c.prescribed[s.particle] {
                        return Err(InterfaceError::Invalid {
                            interface: i,
                            message: format!(
                                "particle {} is already a slave of another interface",
                                particles.ids[s.particle]
                            ),
                        }
                        .into());
                    }
                    c.prescribed[s.particle] = true;
                }
                c.tied.push(Tied::new(attached, group(i)?.nodes.len()));
                c.tied_faces.push(structure.group_ranges[i].clone());
            }
            Interface::Penalty(p) => {
                let parts: Vec<&str> = p.sph_parts.iter().map(String::as_str).collect();
                let spacing = interface_spacing(loaded, &parts);
                if p.bonded {
                    let slaves = p
                        .slaves
                        .as_ref()
                        .map(|b| particles.inside(b))
                        .unwrap_or_default();
                    let tolerance = p.tolerance.unwrap_or(0.75 * spacing);
                    let attached = attach(
                        i,
                        &slaves,
                        &particles.ids,
                        &particles.position,
                        Masters {
                            segments: &p.fe_segments,
                            faces: group(i)?,
                            node_positions: &structure.position,
                        },
                        tolerance,
                    )?;
                    c.bonded.push(Bonded {
                        released: vec![false; attached.len()],
                        slaves: attached,
                        stiffness_scale: p.stiffness_scale,
                        damping: p.damping,
                        on_surface: vec![true; group(i)?.nodes.len()],
                    });
                    c.bonded_faces.push(structure.group_ranges[i].clone());
                } else {
                    let faces = group(i)?.clone();
                    c.contact.push(Contact {
                        particles: (0..particles.ids.len()).collect(),
                        on_surface: vec![true; faces.nodes.len()],
                        faces,
                        thickness: p.tolerance.unwrap_or(0.5 * spacing),
                        stiffness_scale: p.stiffness_scale,
                        damping: p.damping,
                        engaged: BTreeMap::new(),
                    });
                    c.contact_faces.push(structure.group_ranges[i].clone());
                }
            }
        }
    }
    if let Some(MockPartner::LoadHistory(_)) = &loaded.case.mock {
        // The scripted loads sit on the face centres of the last group.
        let faces = structure.groups.last().ok_or_else(|| {
            CouplerError::Setup("the structure described no faces for the load history".into())
        })?;
        let all: Vec<usize> = (0..particles.ids.len()).collect();
        let size = structure
            .position
            .iter()
            .flat_map(|p| p.iter())
            .fold(0.0_f64, |m, c| m.max(c.abs()));
        let attached = attach(
            loaded.case.interfaces.len(),
            &all,
            &particles.ids,
            &particles.position,
            Masters {
                segments: "mock.fe_segments",
                faces,
                node_positions: &structure.position,
            },
            1e-9 * size.max(1e-3),
        )?;
        for s in &attached {
            c.prescribed[s.particle] = true;
        }
        c.tied.push(Tied::new(attached, faces.nodes.len()));
        c.tied_faces
            .push(structure.group_ranges.last().cloned().unwrap_or_default());
    }
    Ok(c)
}

fn check_role(p: &Partner, m: &Message, role: Role) -> Result<(), CouplerError> {
    let err = |message: String| CouplerError::Partner {
        partner: p.name.clone(),
        step: 0,
        message,
    };
    if Role::from_code(m.header.role) != Some(role) {
        return Err(err(format!(
            "joined as role code {}, expected {role:?}",
            m.header.role
        )));
    }
    Ok(())
}

/// A `Checkpoint` or `Restore` message naming `dir`; a folder the message cannot carry
/// is a set-up error.
fn folder_message(kind: MessageKind, step: u64, dir: &Path) -> Result<Message, CouplerError> {
    Message::with_folder(kind, step, dir).map_err(|e| CouplerError::Setup(e.to_string()))
}

/// Sends `Checkpoint` (`messages`, one each, for step `step` at `time`) to both
/// partners and waits for both to be done.
fn checkpoint_partners(
    particles: &mut Partner,
    structure: &mut Partner,
    messages: &[Message; 2],
    step: u64,
    time: f64,
) -> Result<(), CouplerError> {
    for (p, m) in [&mut *particles, &mut *structure].into_iter().zip(messages) {
        let mut m = m.clone();
        m.header.step = step;
        m.header.time = time;
        p.send(m)?;
    }
    particles.receive(MessageKind::Done, step)?;
    structure.receive(MessageKind::Done, step)?;
    Ok(())
}

/// Sends `Restore` to both partners, each naming its folder beside the master's
/// checkpoint; a partner that cannot restore is a set-up error (bad input).
fn restore_partners(
    particles: &mut Partner,
    structure: &mut Partner,
    restart: &Restart,
) -> Result<(), CouplerError> {
    let step = restart.state.step;
    for p in [&mut *particles, &mut *structure] {
        let dir = restart.partner_dir(&p.folder)?;
        let mut m = folder_message(MessageKind::Restore, step, &dir)?;
        m.header.time = restart.state.time;
        p.request(m, MessageKind::Done).map_err(|e| match e {
            CouplerError::Partner {
                partner, message, ..
            } => CouplerError::Setup(format!(
                "{partner} cannot restart from {}: {message}",
                dir.display()
            )),
            e => e,
        })?;
    }
    Ok(())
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
    let start = Instant::now();
    let mut output = output;
    // Handshake: both compute their interface at once.
    particles.send(Message::new(MessageKind::Initialise, 0, Vec::new()))?;
    structure.send(Message::new(MessageKind::Initialise, 0, Vec::new()))?;
    let pm = particles.receive(MessageKind::Interface, 0)?;
    let sm = structure.receive(MessageKind::Interface, 0)?;
    check_role(particles, &pm, Role::Particles)?;
    check_role(structure, &sm, Role::Structure)?;
    let sd = InterfaceDescription::from_message(&sm).ok_or_else(|| CouplerError::Partner {
        partner: structure.name.clone(),
        step: 0,
        message: "its Interface message's face counts do not add up".into(),
    })?;
    let mut ps = ParticleSide::new(&pm.records);
    let mut ss = StructureSide::new(&sd, &structure.name)?;
    let mut coupling = set_up(loaded, &ps, &ss)?;

    // Slave ids to the particles, slave mass to the master nodes.
    let slave_records: Vec<Record> = (0..ps.ids.len())
        .filter(|&i| coupling.prescribed[i])
        .map(|i| Record {
            id: ps.ids[i],
            ..Record::default()
        })
        .collect();
    let mut added = vec![0.0; ss.ids.len()];
    for t in &coupling.tied {
        t.add_mass(&ps.mass, &mut added);
    }
    let mass_records: Vec<Record> = (0..ss.ids.len())
        .filter(|&n| added[n] != 0.0)
        .map(|n| Record {
            id: ss.ids[n],
            mass: added[n],
            ..Record::default()
        })
        .collect();
    let mut run = CoupledRun {
        particles: ps.ids.len(),
        slaves: slave_records.len(),
        structure_nodes: ss.ids.len(),
        ..CoupledRun::default()
    };
    particles.send(Message::new(MessageKind::Couple, 0, slave_records))?;
    structure.send(Message::new(MessageKind::Couple, 0, mass_records))?;
    particles.receive(MessageKind::Coupled, 0)?;
    structure.receive(MessageKind::Coupled, 0)?;

    let t_end = loaded.case.time.end;
    let history_interval = loaded.case.time.history_interval;
    let LoopState {
        mut time,
        mut step,
        mut spent,
        mut dt_prev,
        mut next_history,
        contact_engaged,
        bonds_released,
        slaves_released,
        run: _,
    } = match restart {
        Some(r) => {
            let saved = &r.state.run;
            if (saved.particles, saved.slaves, saved.structure_nodes)
                != (run.particles, run.slaves, run.structure_nodes)
            {
                return Err(CouplerError::Setup(format!(
                    "{}: the checkpoint's interface ({} candidate particles, {} slaves, {} \
                     nodes) is not this run's ({}, {}, {})",
                    r.file.display(),
                    saved.particles,
                    saved.slaves,
                    saved.structure_nodes,
                    run.particles,
                    run.slaves,
                    run.structure_nodes
                )));
            }
            restore_partners(particles, structure, r)?;
            // Their state comes with the first report, which after a restore lists
            // every candidate.
            for &id in &saved.adopted_candidates {
                let record = Record {
                    id,
                    ..Record::default()
                };
                coupling.adopt(&mut ps, &record);
            }
            run = CoupledRun {
                step_wall_s: 0.0,
                coupling_s: 0.0,
                ..saved.clone()
            };
            r.state.clone()
        }
        None => LoopState::default(),
    };
    for (c, engaged) in coupling.contact.iter_mut().zip(contact_engaged) {
        c.engaged = engaged.into_iter().collect();
    }
    for (b, released) in coupling.bonded.iter_mut().zip(bonds_released) {
        for j in released {
            b.released[j] = true;
        }
    }
    for (t, released) in coupling.tied.iter_mut().zip(slaves_released) {
        for j in released {
            t.released[j] = true;
            coupling.prescribed[t.slaves[j].particle] = false;
        }
    }
    let start_time = time;
    let mut cadence = Cadence::new(options.checkpoint.every, time);
    let checkpoint_messages = match (&cadence, output.as_deref()) {
        (None, _) => None,
        (Some(_), None) => {
            return Err(CouplerError::Setup(
                "checkpoints need the run's output folder".into(),
            ));
        }
        (Some(_), Some(o)) => Some([
            folder_message(
                MessageKind::Checkpoint,
                step,
                &o.dir().join(&particles.folder),
            )?,
            folder_message(
                MessageKind::Checkpoint,
                step,
                &o.dir().join(&structure.folder),
            )?,
        ]),
    };
    let progress = options.progress && std::io::stderr().is_terminal();
    let mut last_progress = Instant::now();
    // Mass the released tied slaves take off each node this step; zero but in the rare
    // steps that release one, so it is kept across steps and cleared after those.
    let mut node_mass_off = vec![0.0; ss.ids.len()];
    while time < t_end * (1.0 - 1e-12) {
        if options.stop.load(Ordering::Relaxed) {
            return Err(CouplerError::Interrupted { step, time });
        }
        if let (Some(c), Some(messages), Some(o)) = (
            cadence.as_mut(),
            checkpoint_messages.as_ref(),
            output.as_deref_mut(),
        ) && c.due(time)
        {
            checkpoint_partners(particles, structure, messages, step, time)?;
            let state = LoopState {
                time,
                step,
                spent,
                dt_prev,
                next_history,
                contact_engaged: coupling
                    .contact
                    .iter()
                    .map(|c| c.engaged.iter().map(|(&i, &e)| (i, e)).collect())
                    .collect(),
                bonds_released: coupling
                    .bonded
                    .iter()
                    .map(|b| (0..b.released.len()).filter(|&j| b.released[j]).collect())
                    .collect(),
                slaves_released: coupling
                    .tied
                    .iter()
                    .map(|t| (0..t.released.len()).filter(|&j| t.released[j]).collect())
                    .collect(),
                run: run.clone(),
            };
            crate::checkpoint::write(loaded, o, &state)?;
        }
        let step_clock = Instant::now();
        let mut prepare = Message::new(MessageKind::Prepare, step, Vec::new());
        prepare.header.time = time;
        particles.send(prepare.clone())?;
        structure.send(prepare)?;
        let pr = particles.receive(MessageKind::Report, step)?;
        let sr = structure.receive(MessageKind::Report, step)?;
        let Some((node_records, flipped)) = split_face_states(&sr) else {
            return Err(CouplerError::Partner {
                partner: structure.name.clone(),
                step,
                message: format!(
                    "its report announces {} faces in {} records",
                    sr.header.face_states,
                    sr.records.len()
                ),
            });
        };
        if node_records.len() != ss.ids.len() {
            return Err(CouplerError::Setup(format!(
                "step {step}: the report carries {} node records, the interface has {}",
                node_records.len(),
                ss.ids.len()
            )));
        }
        if let Err(id) = ps.update(&pr.records) {
            return Err(CouplerError::Partner {
                partner: particles.name.clone(),
                step,
                message: format!(
                    "its report names particle {id}, which is not a candidate after the \
                     record before it (a report lists candidates in their interface order)"
                ),
            });
        }
        if !ss.flip(&flipped) {
            return Err(CouplerError::Partner {
                partner: structure.name.clone(),
                step,
                message: format!(
                    "its report names a face beyond the {} it described",
                    ss.latent.len()
                ),
            });
        }
        for (t, range) in coupling.tied.iter_mut().zip(&coupling.tied_faces) {
            t.on_surface.copy_from_slice(&ss.on_surface[range.clone()]);
        }
        for (b, range) in coupling.bonded.iter_mut().zip(&coupling.bonded_faces) {
            b.on_surface.copy_from_slice(&ss.on_surface[range.clone()]);
        }
        for (c, range) in coupling.contact.iter_mut().zip(&coupling.contact_faces) {
            c.on_surface.copy_from_slice(&ss.on_surface[range.clone()]);
        }
        ss.update(node_records);
        // Tied slaves whose face went: their mass leaves the nodes, they go on free.
        let mut freed = Vec::new();
        for t in &mut coupling.tied {
            for r in t.release(&ps.mass, &ss.velocity, &mut node_mass_off) {
                coupling.prescribed[r.particle] = false;
                spent += r.kinetic_loss;
                freed.push(r.particle);
            }
        }
        run.released_slaves += freed.len() as u64;
        let dt = hvi_case::step_towards(pr.header.dt.min(sr.header.dt), t_end - time);
        if !(dt.is_finite() && dt > 0.0) {
            return Err(CouplerError::Setup(format!(
                "step {step}: no usable time step (particles propose {:e} s, structure {:e} s)",
                pr.header.dt, sr.header.dt
            )));
        }
        let mut node_force = vec![[0.0; 3]; ss.ids.len()];
        let mut particle_force = vec![[0.0; 3]; ps.ids.len()];
        for t in &coupling.tied {
            t.add_forces(&ps.force, &mut node_force);
        }
        let state = State {
            particle_position: &ps.position,
            particle_velocity: &ps.velocity,
            particle_mass: &ps.mass,
            node_position: &ss.position,
            node_velocity: &ss.velocity,
            node_mass: &ss.mass,
        };
        let mut penalty = PenaltyStep::default();
        for b in &mut coupling.bonded {
            let s = b.add_forces(dt, &state, &mut particle_force, &mut node_force);
            run.max_bond_stretch = run.max_bond_stretch.max(s.max_gap);
            penalty.pairs += s.pairs;
            penalty.stored += s.stored;
            penalty.damping_power += s.damping_power;
            penalty.released += s.released;
        }
        for c in &mut coupling.contact {
            let s = c.add_forces(dt, &state, &mut particle_force, &mut node_force);
            run.max_penetration = run.max_penetration.max(s.max_gap);
            if s.pairs > 0 && run.first_contact.is_none() {
                run.first_contact = Some(time);
            }
            penalty.pairs += s.pairs;
            penalty.stored += s.stored;
            penalty.damping_power += s.damping_power;
            penalty.released += s.released;
        }
        spent += penalty.damping_power * dt + penalty.released;
        // A contact force on a tied slave acts on the joined body: its master nodes take
        // it, as they take the slave's own SPH force (the particles ignore forces on
        // slaves).
        for t in &coupling.tied {
            t.add_forces(&particle_force, &mut node_force);
        }

        let node_records: Vec<Record> = (0..ss.ids.len())
            .map(|n| Record {
                id: ss.ids[n],
                mass: node_mass_off[n],
                force: node_force[n],
                ..Record::default()
            })
            .collect();
        if !freed.is_empty() {
            node_mass_off.fill(0.0);
        }
        let mut advance = Message::new(MessageKind::Advance, step, node_records);
        advance.header.time = time;
        advance.header.dt = dt;
        let sa = structure.request(advance, MessageKind::Advanced)?;
        let Some((node_records, new_particles)) =
            split_particles(&sa).filter(|(r, _)| r.len() == ss.ids.len())
        else {
            return Err(CouplerError::Partner {
                partner: structure.name.clone(),
                step,
                message: format!(
                    "answered with {} records announcing {} particles, the interface has {} \
                     nodes",
                    sa.records.len(),
                    sa.header.particles,
                    ss.ids.len()
                ),
            });
        };
        ss.update_kinematics(node_records);
        let mut slave_velocity = BTreeMap::new();
        for t in &coupling.tied {
            slave_velocity.extend(t.slave_velocities(&ss.velocity));
        }
        let particle_records = ps.advance_records(&slave_velocity, &particle_force, &freed);
        let mut advance = Message::new(MessageKind::Advance, step, particle_records);
        attach_particles(&mut advance, &new_particles);
        advance.header.time = time;
        advance.header.dt = dt;
        let pa = particles.request(advance, MessageKind::Advanced)?;
        run.converted += new_particles.len() as u64;
        for r in &pa.records {
            coupling.adopt(&mut ps, r);
            run.adopted_candidates.push(r.id);
        }
        let step_wall = step_clock.elapsed().as_secs_f64();
        let computing = pr.header.compute_s.max(sr.header.compute_s)
            + sa.header.compute_s
            + pa.header.compute_s;
        run.step_wall_s += step_wall;
        run.coupling_s += (step_wall - computing).max(0.0);
        run.particles_compute_s += pr.header.compute_s + pa.header.compute_s;
        run.structure_compute_s += sr.header.compute_s + sa.header.compute_s;

        let mut work = 0.0;
        let mut impulse = [0.0; 3];
        let span = 0.5 * (dt_prev + dt);
        dt_prev = dt;
        for n in 0..ss.ids.len() {
            for k in 0..3 {
                work += node_force[n][k] * ss.velocity[n][k] * dt;
                impulse[k] += node_force[n][k] * span;
            }
        }
        run.interface_work += work;
        for k in 0..3 {
            run.impulse[k] += impulse[k];
        }
        time += dt;
        step += 1;
        let totals = Totals {
            time,
            particles: pa.header.summary,
            structure: sa.header.summary,
            interface: penalty.stored + spent,
        };
        let e0 = run.initial.get_or_insert(totals).energy();
        run.max_energy_error = run.max_energy_error.max((totals.energy() - e0).abs());
        let (p, st) = (&totals.particles, &totals.structure);
        run.energy_scale = run
            .energy_scale
            .max(e0.abs())
            .max(p.kinetic + p.internal + st.kinetic + st.internal);
        run.last = totals;
        if let Some(o) = output.as_deref_mut() {
            o.interface_row(
                step,
                time,
                dt,
                work,
                run.interface_work,
                impulse,
                penalty.pairs,
            )?;
            if time >= next_history || time >= t_end * (1.0 - 1e-12) {
                o.history_row(&HistoryRow {
                    totals: &totals,
                    dt,
                    energy_error: totals.energy() - e0,
                    interface_work: run.interface_work,
                })?;
                next_history = time + history_interval;
            }
        }
        if progress && last_progress.elapsed().as_secs_f64() > 1.0 {
            last_progress = Instant::now();
            let wall = start.elapsed().as_secs_f64();
            eprintln!(
                "t = {time:.3e} s  step {step}  dt = {dt:.3e} s  wall {wall:.1} s  ETA {:.0} s",
                wall * (t_end - time) / (time - start_time)
            );
        }
    }
    run.steps = step;
    run.time = time;
    run.released_bonds = coupling
        .bonded
        .iter()
        .flat_map(|b| &b.released)
        .filter(|&&r| r)
        .count() as u64;
    particles.request(
        Message::new(MessageKind::Finalise, step, Vec::new()),
        MessageKind::Done,
    )?;
    structure.request(
        Message::new(MessageKind::Finalise, step, Vec::new()),
        MessageKind::Done,
    )?;
    Ok(run)
}
