//! The stages of one coupled step, in their order (see `Master::step`).
use std::collections::BTreeMap;
use std::time::Instant;

use hvi_protocol::{
    Message, MessageKind, NewParticle, Record, Summary, attach_particles, split_face_states,
    split_particles,
};

use super::{Master, Totals};
use crate::geometry::Vec3;
use crate::interface::{PenaltyStep, State};
use crate::output::HistoryRow;
use crate::partner::CouplerError;

/// What the two `Report`s of a step's prepare tell the rest of the step.
pub(super) struct Reports {
    /// The stable steps the particles and the structure propose (s).
    proposed_dt: [f64; 2],
    /// The particles' and the structure's computing time for `Prepare` (s).
    compute_s: [f64; 2],
    /// The tied slaves released this step (candidate indices): their face left the
    /// surface.
    pub(super) freed: Vec<usize>,
}

/// The loads of a step, at tⁿ.
pub(super) struct Loads {
    /// On the interface nodes: the tied slaves' forces and the penalty forces (N).
    node_force: Vec<Vec3>,
    /// On the candidates: the penalty forces (N).
    particle_force: Vec<Vec3>,
    /// What the penalty interfaces did, all together.
    penalty: PenaltyStep,
}

/// A partner's `Advanced`, as far as the accounting needs it.
pub(super) struct Advanced {
    pub(super) summary: Summary,
    /// Its computing time for `Advance` (s).
    compute_s: f64,
}

impl Advanced {
    fn of(message: &Message) -> Self {
        Self {
            summary: message.header.summary,
            compute_s: message.header.compute_s,
        }
    }
}

impl Master<'_> {
    /// Prepare both sides: `Prepare` to both (they compute at once), their `Report`s
    /// back, and the master's view of the sides updated from them: the candidates'
    /// states, the structure's surface and nodes; the tied slaves whose face left the
    /// surface are released.
    pub(super) fn prepare_both(&mut self) -> Result<Reports, CouplerError> {
        let step = self.steps;
        let mut prepare = Message::new(MessageKind::Prepare, step, Vec::new());
        prepare.header.time = self.time;
        self.particles.send(prepare.clone())?;
        self.structure.send(prepare)?;
        let particle_report = self.particles.receive(MessageKind::Report, step)?;
        let structure_report = self.structure.receive(MessageKind::Report, step)?;
        self.update_sides(&particle_report, &structure_report)?;
        let freed = self.release_tied_slaves();
        let (particles, structure) = (&particle_report.header, &structure_report.header);
        Ok(Reports {
            proposed_dt: [particles.dt, structure.dt],
            compute_s: [particles.compute_s, structure.compute_s],
            freed,
        })
    }

    /// Takes both `Report`s into the master's view of the sides: the candidates' new
    /// states, the structure's surface (and so each interface's faces) and its nodes.
    fn update_sides(
        &mut self,
        particle_report: &Message,
        structure_report: &Message,
    ) -> Result<(), CouplerError> {
        let step = self.steps;
        let Some((node_records, flipped)) = split_face_states(structure_report) else {
            return Err(CouplerError::Partner {
                partner: self.structure.name.clone(),
                step,
                message: format!(
                    "its report announces {} faces in {} records",
                    structure_report.header.face_states,
                    structure_report.records.len()
                ),
            });
        };
        if node_records.len() != self.structure_side.ids.len() {
            return Err(CouplerError::Setup(format!(
                "step {step}: the report carries {} node records, the interface has {}",
                node_records.len(),
                self.structure_side.ids.len()
            )));
        }
        if let Err(id) = self.particle_side.update(&particle_report.records) {
            return Err(CouplerError::Partner {
                partner: self.particles.name.clone(),
                step,
                message: format!(
                    "its report names particle {id}, which is not a candidate after the \
                     record before it (a report lists candidates in their interface order)"
                ),
            });
        }
        if !self.structure_side.flip(&flipped) {
            return Err(CouplerError::Partner {
                partner: self.structure.name.clone(),
                step,
                message: format!(
                    "its report names a face beyond the {} it described",
                    self.structure_side.latent.len()
                ),
            });
        }
        self.coupling.follow_surface(&self.structure_side);
        self.structure_side.update(node_records);
        Ok(())
    }

    /// Tied slaves whose face went: their mass leaves the nodes (with the next
    /// `Advance`), they go on free, and the kinetic energy of the release is spent.
    fn release_tied_slaves(&mut self) -> Vec<usize> {
        let mut freed = Vec::new();
        for tied in &mut self.coupling.tied {
            let releases = tied.release(
                &self.particle_side.mass,
                &self.structure_side.velocity,
                &mut self.node_mass_off,
            );
            for release in releases {
                self.coupling.prescribed[release.particle] = false;
                self.spent += release.kinetic_loss;
                freed.push(release.particle);
            }
        }
        self.run.released_slaves += freed.len() as u64;
        freed
    }

    /// Agree dt: the smaller of the two proposals, stepped towards the end time.
    pub(super) fn agree_dt(&self, reports: &Reports) -> Result<f64, CouplerError> {
        let [particles, structure] = reports.proposed_dt;
        let t_end = self.loaded.case.time.end;
        let dt = hvi_case::step_towards(particles.min(structure), t_end - self.time);
        if !(dt.is_finite() && dt > 0.0) {
            return Err(CouplerError::Setup(format!(
                "step {}: no usable time step (particles propose {particles:e} s, structure \
                 {structure:e} s)",
                self.steps
            )));
        }
        Ok(dt)
    }

    /// Map loads at tⁿ: each tied interface's conservative mapping of its slaves' own
    /// SPH forces onto the master nodes, Fₐ += Σₛ Nₐ fₛ (the nodes' forces do the
    /// slaves' work), then the bonded and contact penalty forces on both sides, equal
    /// and opposite. A penalty force on a tied slave acts on the joined body, so it is
    /// mapped onto the master nodes the same way (the particles ignore forces on
    /// slaves).
    pub(super) fn map_loads(&mut self, dt: f64) -> Loads {
        let mut loads = Loads {
            node_force: vec![[0.0; 3]; self.structure_side.ids.len()],
            particle_force: vec![[0.0; 3]; self.particle_side.ids.len()],
            penalty: PenaltyStep::default(),
        };
        for tied in &self.coupling.tied {
            tied.add_forces(&self.particle_side.force, &mut loads.node_force);
        }
        self.add_penalty_forces(dt, &mut loads);
        let penalty = &loads.penalty;
        self.spent += penalty.damping_power * dt + penalty.released;
        for tied in &self.coupling.tied {
            tied.add_forces(&loads.particle_force, &mut loads.node_force);
        }
        loads
    }

    /// The bonded ties' and the contacts' penalty forces, and their tallies.
    fn add_penalty_forces(&mut self, dt: f64, loads: &mut Loads) {
        let (particles, structure) = (&self.particle_side, &self.structure_side);
        let state = State {
            particle_position: &particles.position,
            particle_velocity: &particles.velocity,
            particle_mass: &particles.mass,
            node_position: &structure.position,
            node_velocity: &structure.velocity,
            node_mass: &structure.mass,
        };
        let run = &mut self.run;
        for bonded in &mut self.coupling.bonded {
            let bond =
                bonded.add_forces(dt, &state, &mut loads.particle_force, &mut loads.node_force);
            run.max_bond_stretch = run.max_bond_stretch.max(bond.max_gap);
            tally(&mut loads.penalty, &bond);
        }
        for contact in &mut self.coupling.contact {
            let touch =
                contact.add_forces(dt, &state, &mut loads.particle_force, &mut loads.node_force);
            run.max_penetration = run.max_penetration.max(touch.max_gap);
            if touch.pairs > 0 && run.first_contact.is_none() {
                run.first_contact = Some(self.time);
            }
            tally(&mut loads.penalty, &touch);
        }
    }

    /// Advance the structure from tⁿ by `dt` under the nodes' loads, taking the mass
    /// of the slaves `freed` this step off the nodes. Returns its `Advanced` and the
    /// particles its hybrid elements turned into.
    pub(super) fn advance_structure(
        &mut self,
        dt: f64,
        loads: &Loads,
        freed: &[usize],
    ) -> Result<(Advanced, Vec<NewParticle>), CouplerError> {
        let nodes = self.structure_side.ids.len();
        let node_records: Vec<Record> = (0..nodes)
            .map(|n| Record {
                id: self.structure_side.ids[n],
                mass: self.node_mass_off[n],
                force: loads.node_force[n],
                ..Record::default()
            })
            .collect();
        if !freed.is_empty() {
            self.node_mass_off.fill(0.0);
        }
        let mut advance = Message::new(MessageKind::Advance, self.steps, node_records);
        advance.header.time = self.time;
        advance.header.dt = dt;
        let answer = self.structure.request(advance, MessageKind::Advanced)?;
        let Some((node_records, new_particles)) =
            split_particles(&answer).filter(|(r, _)| r.len() == nodes)
        else {
            return Err(CouplerError::Partner {
                partner: self.structure.name.clone(),
                step: self.steps,
                message: format!(
                    "answered with {} records announcing {} particles, the interface has {} \
                     nodes",
                    answer.records.len(),
                    answer.header.particles,
                    nodes
                ),
            });
        };
        self.structure_side.update_kinematics(node_records);
        Ok((Advanced::of(&answer), new_particles))
    }

    /// Map kinematics: each tied interface's consistent mapping of the master nodes'
    /// velocities v^{n+½} to its held slaves, vₛ = Σₐ Nₐ vₐ (by candidate index).
    pub(super) fn map_kinematics(&self) -> BTreeMap<usize, Vec3> {
        let mut slave_velocity = BTreeMap::new();
        for tied in &self.coupling.tied {
            slave_velocity.extend(tied.slave_velocities(&self.structure_side.velocity));
        }
        slave_velocity
    }

    /// Advance the particles from tⁿ by `dt`: the held slaves at their mapped
    /// velocities, the slaves `freed` this step let go, the penalty forces on the
    /// candidates, and the structure's `new_particles` added. The new particles that
    /// the particles return as candidates join every contact.
    pub(super) fn advance_particles(
        &mut self,
        dt: f64,
        loads: &Loads,
        slave_velocity: &BTreeMap<usize, Vec3>,
        freed: &[usize],
        new_particles: &[NewParticle],
    ) -> Result<Advanced, CouplerError> {
        let records =
            self.particle_side
                .advance_records(slave_velocity, &loads.particle_force, freed);
        let mut advance = Message::new(MessageKind::Advance, self.steps, records);
        attach_particles(&mut advance, new_particles);
        advance.header.time = self.time;
        advance.header.dt = dt;
        let answer = self.particles.request(advance, MessageKind::Advanced)?;
        self.run.converted += new_particles.len() as u64;
        for record in &answer.records {
            self.coupling.adopt(&mut self.particle_side, record);
            self.run.adopted_candidates.push(record.id);
        }
        Ok(Advanced::of(&answer))
    }

    /// Account the step's wall time since `wall`: what the partners spent computing by
    /// their own clocks and the rest (transport, mapping, bookkeeping).
    pub(super) fn account_wall_time(
        &mut self,
        wall: Instant,
        reports: &Reports,
        structure: &Advanced,
        particles: &Advanced,
    ) {
        let step_wall = wall.elapsed().as_secs_f64();
        let [particles_prepare, structure_prepare] = reports.compute_s;
        let computing =
            particles_prepare.max(structure_prepare) + structure.compute_s + particles.compute_s;
        let run = &mut self.run;
        run.step_wall_s += step_wall;
        run.coupling_s += (step_wall - computing).max(0.0);
        run.particles_compute_s += particles_prepare + particles.compute_s;
        run.structure_compute_s += structure_prepare + structure.compute_s;
    }

    /// Account the step: the interface's work and impulse, the clock, the energy
    /// totals, the `interface.csv` and `history.csv` rows, and progress.
    pub(super) fn account(
        &mut self,
        dt: f64,
        loads: &Loads,
        particles: Summary,
        structure: Summary,
    ) -> Result<(), CouplerError> {
        let (work, impulse) = self.interface_work(dt, &loads.node_force);
        self.time += dt;
        self.steps += 1;
        let totals = Totals {
            time: self.time,
            particles,
            structure,
            interface: loads.penalty.stored + self.spent,
        };
        let energy_error = self.account_energy(totals);
        let last = !self.running();
        if let Some(output) = self.output.as_deref_mut() {
            output.interface_row(
                self.steps,
                self.time,
                dt,
                work,
                self.run.interface_work,
                impulse,
                loads.penalty.pairs,
            )?;
            if self.time >= self.next_history || last {
                output.history_row(&HistoryRow {
                    totals: &totals,
                    dt,
                    energy_error,
                    interface_work: self.run.interface_work,
                })?;
                self.next_history = self.time + self.loaded.case.time.history_interval;
            }
        }
        let t_end = self.loaded.case.time.end;
        self.progress.update(self.time, t_end, self.steps, dt);
        Ok(())
    }

    /// The work the nodes' forces do over the step, Σ F·v^{n+½} dt (J), and the impulse
    /// they deliver over the kick span ½(dt_prev + dt) of the central-difference update
    /// (N s), both added to the run's.
    fn interface_work(&mut self, dt: f64, node_force: &[Vec3]) -> (f64, Vec3) {
        let mut work = 0.0;
        let mut impulse = [0.0; 3];
        let span = 0.5 * (self.dt_prev + dt);
        self.dt_prev = dt;
        for (force, velocity) in node_force.iter().zip(&self.structure_side.velocity) {
            for k in 0..3 {
                work += force[k] * velocity[k] * dt;
                impulse[k] += force[k] * span;
            }
        }
        self.run.interface_work += work;
        for k in 0..3 {
            self.run.impulse[k] += impulse[k];
        }
        (work, impulse)
    }

    /// Books the step's `totals` as the last (and, on the first step, the initial) and
    /// tracks the energy balance; returns the energy error E − E₀ (J).
    fn account_energy(&mut self, totals: Totals) -> f64 {
        let run = &mut self.run;
        let initial = run.initial.get_or_insert(totals).energy();
        let energy_error = totals.energy() - initial;
        run.max_energy_error = run.max_energy_error.max(energy_error.abs());
        // A load history books the work it did as negative `removed` energy of its side.
        let external_work =
            (-totals.particles.removed).max(0.0) + (-totals.structure.removed).max(0.0);
        run.energy_scale = run.energy_scale.max(initial.abs() + external_work);
        run.last = totals;
        energy_error
    }
}

/// Adds one penalty interface's step to the step's total.
fn tally(total: &mut PenaltyStep, step: &PenaltyStep) {
    total.pairs += step.pairs;
    total.stored += step.stored;
    total.damping_power += step.damping_power;
    total.released += step.released;
}
