//! What hangs off the step loop: the handshake before it, the restart from a coupled
//! checkpoint, the checkpoints between steps, and the finalise after it.
use std::path::Path;

use hvi_case::LoadedCase;
use hvi_protocol::checkpoint::Cadence;
use hvi_protocol::{InterfaceDescription, Message, MessageKind, Record, Role};

use super::{CoupledRun, Coupling, Master, Progress};
use crate::checkpoint::{LoopState, Restart};
use crate::output::Output;
use crate::partner::{CouplerError, Partner};
use crate::sides::{ParticleSide, StructureSide};

/// The checkpoint cadence of a run and the `Checkpoint` messages, one per partner, that
/// name each partner's folder.
pub(super) struct Checkpoints {
    cadence: Cadence,
    messages: [Message; 2],
}

impl<'a> Master<'a> {
    /// The handshake: `Initialise` to both, their `Interface` records back (both
    /// compute theirs at once), the interfaces set up on them, and `Couple`: the tied
    /// slaves' ids to the particles and their mass to the master nodes.
    pub(super) fn handshake(
        loaded: &'a LoadedCase,
        particles: &'a mut Partner,
        structure: &'a mut Partner,
        output: Option<&'a mut Output>,
    ) -> Result<Self, CouplerError> {
        particles.send(Message::new(MessageKind::Initialise, 0, Vec::new()))?;
        structure.send(Message::new(MessageKind::Initialise, 0, Vec::new()))?;
        let particle_interface = particles.receive(MessageKind::Interface, 0)?;
        let structure_interface = structure.receive(MessageKind::Interface, 0)?;
        check_role(particles, &particle_interface, Role::Particles)?;
        check_role(structure, &structure_interface, Role::Structure)?;
        let description =
            InterfaceDescription::from_message(&structure_interface).ok_or_else(|| {
                CouplerError::Partner {
                    partner: structure.name.clone(),
                    step: 0,
                    message: "its Interface message's face counts do not add up".into(),
                }
            })?;
        let particle_side = ParticleSide::new(&particle_interface.records);
        let structure_side = StructureSide::new(&description, &structure.name)?;
        let coupling = Coupling::set_up(loaded, &particle_side, &structure_side)?;

        let slave_records = coupling.slave_records(&particle_side);
        let mass_records = coupling.mass_records(&particle_side, &structure_side);
        let run = CoupledRun {
            particles: particle_side.ids.len(),
            slaves: slave_records.len(),
            structure_nodes: structure_side.ids.len(),
            ..CoupledRun::default()
        };
        particles.send(Message::new(MessageKind::Couple, 0, slave_records))?;
        structure.send(Message::new(MessageKind::Couple, 0, mass_records))?;
        particles.receive(MessageKind::Coupled, 0)?;
        structure.receive(MessageKind::Coupled, 0)?;
        Ok(Self {
            loaded,
            particles,
            structure,
            output,
            node_mass_off: vec![0.0; structure_side.ids.len()],
            particle_side,
            structure_side,
            coupling,
            run,
            time: 0.0,
            steps: 0,
            spent: 0.0,
            dt_prev: 0.0,
            next_history: 0.0,
            progress: Progress::off(),
        })
    }

    /// Continues the coupled checkpoint `restart` after the handshake: checks that its
    /// interface is this run's, has both partners restore theirs, and takes the
    /// master's loop state and measurements from it.
    pub(super) fn restart(&mut self, restart: &Restart) -> Result<(), CouplerError> {
        let saved = &restart.state.run;
        let run = &self.run;
        if (saved.particles, saved.slaves, saved.structure_nodes)
            != (run.particles, run.slaves, run.structure_nodes)
        {
            return Err(CouplerError::Setup(format!(
                "{}: the checkpoint's interface ({} candidate particles, {} slaves, {} \
                 nodes) is not this run's ({}, {}, {})",
                restart.file.display(),
                saved.particles,
                saved.slaves,
                saved.structure_nodes,
                run.particles,
                run.slaves,
                run.structure_nodes
            )));
        }
        self.restore_partners(restart)?;
        // Their state comes with the first report, which after a restore lists every
        // candidate.
        for &id in &saved.adopted_candidates {
            let record = Record {
                id,
                ..Record::default()
            };
            self.coupling.adopt(&mut self.particle_side, &record);
        }
        self.run = CoupledRun {
            step_wall_s: 0.0,
            coupling_s: 0.0,
            ..saved.clone()
        };
        self.resume(restart.state.clone());
        Ok(())
    }

    /// Sends `Restore` to both partners, each naming its folder beside the master's
    /// checkpoint; a partner that cannot restore is a set-up error (bad input).
    fn restore_partners(&mut self, restart: &Restart) -> Result<(), CouplerError> {
        let step = restart.state.step;
        for partner in [&mut *self.particles, &mut *self.structure] {
            let dir = restart.partner_dir(&partner.folder)?;
            let mut message = folder_message(MessageKind::Restore, step, &dir)?;
            message.header.time = restart.state.time;
            partner
                .request(message, MessageKind::Done)
                .map_err(|e| match e {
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

    /// Takes the loop variables and the interfaces' state from a checkpoint's `state`
    /// (its measurements are [`restart`](Self::restart)'s).
    fn resume(&mut self, state: LoopState) {
        let LoopState {
            time,
            step,
            spent,
            dt_prev,
            next_history,
            contact_engaged,
            bonds_released,
            slaves_released,
            run: _,
        } = state;
        (self.time, self.steps, self.spent) = (time, step, spent);
        (self.dt_prev, self.next_history) = (dt_prev, next_history);
        let coupling = &mut self.coupling;
        for (contact, engaged) in coupling.contact.iter_mut().zip(contact_engaged) {
            contact.engaged = engaged.into_iter().collect();
        }
        for (bonded, released) in coupling.bonded.iter_mut().zip(bonds_released) {
            for slave in released {
                bonded.released[slave] = true;
            }
        }
        for (tied, released) in coupling.tied.iter_mut().zip(slaves_released) {
            for slave in released {
                tied.released[slave] = true;
                coupling.prescribed[tied.slaves[slave].particle] = false;
            }
        }
    }

    /// The loop variables and the interfaces' state for a checkpoint.
    fn loop_state(&self) -> LoopState {
        let coupling = &self.coupling;
        LoopState {
            time: self.time,
            step: self.steps,
            spent: self.spent,
            dt_prev: self.dt_prev,
            next_history: self.next_history,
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
            run: self.run.clone(),
        }
    }

    /// The checkpoint cadence for `every` (s) from the time reached, `None` without
    /// checkpoints; checkpoints need the run's output folder.
    pub(super) fn checkpoints(
        &self,
        every: Option<f64>,
    ) -> Result<Option<Checkpoints>, CouplerError> {
        let Some(cadence) = Cadence::new(every, self.time) else {
            return Ok(None);
        };
        let Some(output) = self.output.as_deref() else {
            return Err(CouplerError::Setup(
                "checkpoints need the run's output folder".into(),
            ));
        };
        let message = |partner: &Partner| {
            let dir = output.dir().join(&partner.folder);
            folder_message(MessageKind::Checkpoint, self.steps, &dir)
        };
        Ok(Some(Checkpoints {
            cadence,
            messages: [message(&*self.particles)?, message(&*self.structure)?],
        }))
    }

    /// Writes a coupled checkpoint when one is due at the time reached: both partners
    /// write theirs, then the master its own.
    pub(super) fn checkpoint_if_due(
        &mut self,
        checkpoints: &mut Checkpoints,
    ) -> Result<(), CouplerError> {
        if !checkpoints.cadence.due(self.time) {
            return Ok(());
        }
        for (partner, message) in [&mut *self.particles, &mut *self.structure]
            .into_iter()
            .zip(&checkpoints.messages)
        {
            let mut message = message.clone();
            message.header.step = self.steps;
            message.header.time = self.time;
            partner.send(message)?;
        }
        self.particles.receive(MessageKind::Done, self.steps)?;
        self.structure.receive(MessageKind::Done, self.steps)?;
        let state = self.loop_state();
        if let Some(output) = self.output.as_deref_mut() {
            crate::checkpoint::write(self.loaded, output, &state)?;
        }
        Ok(())
    }

    /// After the last step: the run's counts, and `Finalise` to both partners.
    pub(super) fn finalise(mut self) -> Result<CoupledRun, CouplerError> {
        self.run.steps = self.steps;
        self.run.time = self.time;
        self.run.released_bonds = self
            .coupling
            .bonded
            .iter()
            .flat_map(|b| &b.released)
            .filter(|&&r| r)
            .count() as u64;
        for partner in [&mut *self.particles, &mut *self.structure] {
            partner.request(
                Message::new(MessageKind::Finalise, self.steps, Vec::new()),
                MessageKind::Done,
            )?;
        }
        Ok(self.run)
    }
}

fn check_role(partner: &Partner, message: &Message, role: Role) -> Result<(), CouplerError> {
    if Role::from_code(message.header.role) != Some(role) {
        return Err(CouplerError::Partner {
            partner: partner.name.clone(),
            step: 0,
            message: format!(
                "joined as role code {}, expected {role:?}",
                message.header.role
            ),
        });
    }
    Ok(())
}

/// A `Checkpoint` or `Restore` message naming `dir`; a folder the message cannot carry
/// is a set-up error.
fn folder_message(kind: MessageKind, step: u64, dir: &Path) -> Result<Message, CouplerError> {
    Message::with_folder(kind, step, dir).map_err(|e| CouplerError::Setup(e.to_string()))
}
