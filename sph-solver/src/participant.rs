//! The SPH solver as a coupling participant (particles): it offers the particles that
//! the case's `[[interfaces]]` can couple, takes the slaves the coupler picks among
//! them, and then, step by step, reports its own forces on them and advances with the
//! slaves' velocities prescribed and external (contact) forces on the others.
//!
//! Record semantics per message (see [`hvi_protocol::Record`]):
//!
//! | message | records |
//! |---|---|
//! | `Interface` | every candidate, ascending id: id, mass (kg), position x⁰ (m), velocity v^{−½} (m/s) |
//! | `Couple` | the slaves: id (any other field is ignored) |
//! | `Report` | the candidates whose record changed in any bit since the last `Report` (every candidate in the first after `couple` or `restore`, and an adopted candidate in the first after its adoption), ascending id: id, mass, position xⁿ, velocity v^{n−½}, force m·aⁿ (N, its own SPH sum, no external force). A candidate the deactivation box removed keeps its record with mass, velocity and force zero at its last position. |
//! | `Advance` | slaves: id, velocity v^{n+½} (prescribed); other candidates: id, force (N, external, this step only; a candidate left out has none); a slave's record with mass > 0 releases it: a free candidate from this step on, with its force. Records of removed particles are ignored. |
//! | `Advanced` | none; after hybrid particles (see `advance_with`), those that became candidates: id, mass, position, velocity |
//!
//! Candidates are the particles of each tied interface's `sph_part` inside its `slaves`
//! box, and of each penalty interface's `sph_parts` (every SPH part when empty; when
//! `bonded`, only those inside its `slaves` box), taken at t = 0. A slave keeps the last
//! velocity it was given when an `Advance` leaves it out.
//!
//! Outputs (with `out`): the ParaView series `particles.pvd`, `history.csv` and, when the
//! case has `[[sph.gauges]]`, `gauges.csv`, in the formats of `sph-solver run`, opened
//! at the first `prepare` (or continued by `restore`), written during `advance` at the
//! case's output and history intervals (gauges every step) and closed by `finalise`.
//! `history.csv` holds the balances that [`Summary`] reports, so prescribed particles'
//! mass, momentum and kinetic energy are not in it.
//!
//! `checkpoint(dir)` writes `dir/checkpoint.bin` (solver `sph-participant` in the
//! header): the solver state ([`crate::SolverState`], with the guards' references), the
//! slaves, the candidates' last positions, the output schedule, and the marks of
//! `history.csv` and `gauges.csv` and the frame list. `restore(dir)` reads it back
//! (refusing a file of another case or solver), and continues the outputs from those
//! marks.
//!
//! A case whose `[metrics]` are a `debris_cloud` or a `whipple` is measured here as in
//! `sph-solver run` (the debris, craters and holes are SPH material): at the first step
//! that reaches the measurement time, and at the frames before it. `finalise` writes
//! them to `metrics.json` in the output folder, where the coupler reads them; the
//! measurement so far travels with the checkpoint. The coupled run's wall time and
//! energy balance are the coupler's (the run's own `metrics.json`); this one's `wall_s`
//! and `energy` stay zero. `finalise` also writes `timing.json`: the wall time of each
//! stage of this process's steps and their particle-steps ([`crate::StageTimes`]), apart
//! from `metrics.json` so that the physics outputs of two runs compare byte for byte.

use std::path::{Path, PathBuf};

use hvi_analysis::{Measurement, MetricsReport};
use hvi_case::coupling::{Interface, SphGauge};
use hvi_case::{Aabb, LoadedCase, MetricsSettings, TimeSettings};
use hvi_materials::StressPoint;
use hvi_protocol::checkpoint::{self, Header};
use hvi_protocol::{
    Advanced, InterfaceDescription, NewParticle, Participant, ParticipantError, Record, Report,
    Role, Summary,
};
use serde::{Deserialize, Serialize};

use crate::gauges::GaugeRecorder;
use crate::output::{HistoryRow, HistoryWriter, OutputError, ParaviewSeries};
use crate::{Adopted, Solver, SphError};

mod restart;

/// Name under which the SPH solver joins a coupled run.
pub const NAME: &str = "sph-solver";

/// The `solver` of this participant's checkpoint headers.
const CHECKPOINT_SOLVER: &str = "sph-participant";

/// Marks a particle id without an array index (removed by reordering).
const GONE: u32 = u32::MAX;

/// When the next outputs are due (s).
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
struct Schedule {
    next_frame: f64,
    last_frame: f64,
    next_history: f64,
}

#[derive(Debug)]
struct Outputs {
    series: ParaviewSeries,
    history: HistoryWriter,
    gauges: Option<GaugeRecorder>,
}

/// An SPH model driven by the coupler.
#[derive(Debug)]
pub struct SphParticipant {
    solver: Solver,
    /// Candidate particle ids, ascending.
    candidates: Vec<u32>,
    /// Per candidate: whether it is a slave (prescribed).
    slave: Vec<bool>,
    /// Per candidate: its position when last seen active (m).
    last_position: Vec<[f64; 3]>,
    /// Per candidate: the record it last reported; `None` until its first `Report`
    /// after `couple`, `restore` or its adoption.
    reported: Vec<Option<Record>>,
    /// Array index of each particle id (`GONE` when reordered away); valid from the last
    /// `prepare` (or `couple`) until the next `prepare` reorders.
    index: Vec<u32>,
    coupled: bool,
    prepared: bool,
    out: Option<PathBuf>,
    outputs: Option<Outputs>,
    gauges: Vec<SphGauge>,
    time: TimeSettings,
    schedule: Schedule,
    /// Case, resolution and fingerprint of the checkpoints this participant writes and
    /// reads.
    identity: Header,
    measurement: Option<CaseMeasurement>,
    /// Per SPH part: its material index (for adopted particles) and whether it is in
    /// penalty contact (its adopted particles become candidates).
    part_material: Vec<u16>,
    part_in_contact: Vec<bool>,
}

/// The measurement of a coupled run (debris cloud or Whipple shield).
#[derive(Clone, Debug, Serialize, Deserialize)]
struct CaseMeasurement {
    measurement: Measurement,
    /// First contact (s).
    contact: f64,
    /// Measurement time: contact + the case's `time.measure`, at most its end (s).
    at: f64,
    /// Time of the step that took it (s).
    taken: Option<f64>,
    case: String,
    resolution: String,
    reference: std::collections::BTreeMap<String, f64>,
}

fn inside(b: &Aabb, x: &[f64; 3]) -> bool {
    (0..3).all(|k| x[k] >= b.min[k] && x[k] <= b.max[k])
}

fn output_error(e: OutputError) -> ParticipantError {
    ParticipantError::new(format!("{NAME} outputs: {e}"))
}

impl SphParticipant {
    /// Builds the particles of `case` on `threads` threads and selects the interface
    /// candidates; outputs go to `out` when given.
    pub fn new(case: &LoadedCase, threads: usize, out: Option<PathBuf>) -> Result<Self, SphError> {
        let solver = Solver::new(case, threads)?;
        let part_of = |key: String, name: &str| {
            case.part_index(name)
                .ok_or_else(|| SphError::Setup(format!("{key}: no SPH part named `{name}`")))
        };
        let p = &solver.particles;
        let mut selected = vec![false; p.len()];
        for (n, interface) in case.case.interfaces.iter().enumerate() {
            let (parts, slaves) = match interface {
                Interface::Tied(t) => (
                    vec![part_of(format!("interfaces[{n}].sph_part"), &t.sph_part)?],
                    Some(&t.slaves),
                ),
                Interface::Penalty(c) => {
                    let parts = if c.sph_parts.is_empty() {
                        (0..case.case.parts.len()).collect()
                    } else {
                        c.sph_parts
                            .iter()
                            .enumerate()
                            .map(|(j, name)| {
                                part_of(format!("interfaces[{n}].sph_parts[{j}]"), name)
                            })
                            .collect::<Result<Vec<_>, _>>()?
                    };
                    let slaves = match (c.bonded, &c.slaves) {
                        (true, Some(b)) => Some(b),
                        (true, None) => {
                            return Err(SphError::Setup(format!(
                                "interfaces[{n}]: a bonded penalty interface needs `slaves`"
                            )));
                        }
                        (false, _) => None,
                    };
                    (parts, slaves)
                }
            };
            let mut found = false;
            for i in 0..p.len() {
                let chosen = p.active[i]
                    && parts.contains(&(p.part[i] as usize))
                    && slaves.is_none_or(|b| inside(b, &p.position[i]));
                if chosen {
                    selected[p.id[i] as usize] = true;
                    found = true;
                }
            }
            if !found {
                return Err(SphError::Setup(format!(
                    "interfaces[{n}]: selects no particle (check its parts and `slaves` box)"
                )));
            }
        }
        let candidates: Vec<u32> = (0..p.len() as u32)
            .filter(|&id| selected[id as usize])
            .collect();
        let measurement = match &case.case.metrics {
            MetricsSettings::DebrisCloud(_) | MetricsSettings::Whipple(_) => {
                let (measurement, contact) = Measurement::new(case, &solver.snapshot().view())?;
                let c = &case.case;
                Some(CaseMeasurement {
                    measurement,
                    contact,
                    at: c.time.measurement_time(contact),
                    taken: None,
                    case: c.name.clone(),
                    resolution: case.resolution.clone().unwrap_or_default(),
                    reference: c.reference.clone(),
                })
            }
            _ => None,
        };
        let mut part_material = Vec::with_capacity(case.case.parts.len());
        for part in &case.case.parts {
            let m = crate::particles::material_of(&solver.material_names, part)?;
            part_material.push(m as u16);
        }
        let part_in_contact = case
            .case
            .parts
            .iter()
            .map(|p| hvi_case::coupling::in_contact(&case.case.interfaces, &p.name))
            .collect();
        let mut participant = Self {
            part_material,
            part_in_contact,
            slave: vec![false; candidates.len()],
            last_position: vec![[0.0; 3]; candidates.len()],
            reported: vec![None; candidates.len()],
            candidates,
            index: Vec::new(),
            coupled: false,
            prepared: false,
            out,
            outputs: None,
            gauges: case.case.sph.gauges.clone(),
            time: case.case.time.clone(),
            schedule: Schedule {
                next_frame: 0.0,
                last_frame: f64::NEG_INFINITY,
                next_history: 0.0,
            },
            identity: Header {
                case: case.case.name.clone(),
                resolution: case.resolution.clone(),
                fingerprint: checkpoint::fingerprint(&case.resolved_text()),
                solver: CHECKPOINT_SOLVER.into(),
                step: 0,
                time: 0.0,
            },
            measurement,
            solver,
        };
        participant.refresh_index();
        Ok(participant)
    }

    /// The model.
    pub fn solver(&self) -> &Solver {
        &self.solver
    }

    /// Every candidate's record now, in candidate order: what a `Report` that listed
    /// them all would carry.
    pub fn candidate_records(&self) -> Vec<Record> {
        (0..self.candidates.len()).map(|c| self.record(c)).collect()
    }

    /// The candidate particle ids, ascending.
    pub fn candidates(&self) -> &[u32] {
        &self.candidates
    }

    /// Rebuilds the id → array index map and the candidates' last positions.
    fn refresh_index(&mut self) {
        let p = &self.solver.particles;
        let ids = p.id.iter().map(|&id| id as usize + 1).max().unwrap_or(0);
        self.index.clear();
        self.index.resize(ids, GONE);
        for (i, &id) in p.id.iter().enumerate() {
            self.index[id as usize] = i as u32;
        }
        for (c, &id) in self.candidates.iter().enumerate() {
            if let Some(i) = self.active_index(id) {
                self.last_position[c] = p.position[i];
            }
        }
    }

    /// Array index of the active particle `id`, if it still is.
    fn active_index(&self, id: u32) -> Option<usize> {
        let i = *self.index.get(id as usize)?;
        (i != GONE && self.solver.particles.active[i as usize]).then_some(i as usize)
    }

    /// Position of `id` among the candidates.
    fn candidate(&self, id: u64) -> Option<usize> {
        let id = u32::try_from(id).ok()?;
        self.candidates.binary_search(&id).ok()
    }

    fn not_candidate(&self, id: u64, message: &str) -> ParticipantError {
        ParticipantError::new(format!(
            "{NAME}, step {}: particle {id} in the {message} records is not one of the {} \
             interface candidates",
            self.solver.step_count(),
            self.candidates.len()
        ))
    }

    fn record(&self, c: usize) -> Record {
        let id = self.candidates[c];
        let p = &self.solver.particles;
        match self.active_index(id) {
            Some(i) => Record {
                id: u64::from(id),
                mass: p.mass[i],
                position: p.position[i],
                velocity: p.velocity[i],
                force: self.solver.sph_force(i),
            },
            None => Record {
                id: u64::from(id),
                position: self.last_position[c],
                ..Record::default()
            },
        }
    }

    /// Tolerance on output times (s).
    fn eps(&self) -> f64 {
        1e-9 * self.time.end
    }

    /// The error that stops the run on a solver error; a tripped guard first gets a last
    /// frame of the offending state (with outputs).
    fn stopped(&mut self, e: SphError) -> ParticipantError {
        if let (SphError::Guard(_), Some(o)) = (&e, self.outputs.as_mut())
            && let Err(w) = o.series.write_frame(&self.solver.snapshot().view())
        {
            return ParticipantError::new(format!("{NAME}: {e}; last frame: {w}"));
        }
        ParticipantError::new(format!("{NAME}: {e}"))
    }

    /// Creates the outputs afresh in `out` (if any, and not open yet).
    fn open_outputs(&mut self) -> Result<(), OutputError> {
        let Some(dir) = self.out.as_ref().filter(|_| self.outputs.is_none()) else {
            return Ok(());
        };
        let _ = std::fs::remove_file(dir.join("gauges.csv"));
        let series = ParaviewSeries::create(dir)?;
        let history = HistoryWriter::create(dir.join("history.csv"), 64)?;
        let gauges = GaugeRecorder::create(dir.join("gauges.csv"), &self.gauges)?;
        self.outputs = Some(Outputs {
            series,
            history,
            gauges,
        });
        Ok(())
    }

    /// Gauge row and, when due, a frame of the prepared state at tⁿ.
    fn write_before_step(&mut self) -> Result<(), OutputError> {
        let (t, eps) = (self.solver.time(), self.eps());
        let Some(o) = self.outputs.as_mut() else {
            return Ok(());
        };
        if let Some(g) = o.gauges.as_mut() {
            g.record(&self.solver)?;
        }
        if t >= self.schedule.next_frame - eps {
            let snap = self.solver.snapshot();
            o.series.write_frame(&snap.view())?;
            if let Some(d) = self.measurement.as_mut()
                && t > d.contact + eps
                && t < d.at - eps
            {
                d.measurement.at_frame(&snap.view());
            }
            self.schedule.last_frame = t;
            while self.schedule.next_frame <= t + eps && self.time.output_interval > 0.0 {
                self.schedule.next_frame += self.time.output_interval;
            }
        }
        Ok(())
    }
}

impl Participant for SphParticipant {
    fn name(&self) -> &str {
        NAME
    }

    fn role(&self) -> Role {
        Role::Particles
    }

    /// Offers the candidates (the outputs open at the first `prepare`).
    fn initialise(&mut self) -> Result<InterfaceDescription, ParticipantError> {
        Ok(InterfaceDescription {
            records: self.candidate_records(),
            ..InterfaceDescription::default()
        })
    }

    /// Makes the listed candidates slaves, prescribed from now on at their current
    /// velocity until an `Advance` gives them another; once per run.
    fn couple(&mut self, records: &[Record]) -> Result<(), ParticipantError> {
        if self.coupled {
            return Err(ParticipantError::new(format!("{NAME}: coupled twice")));
        }
        self.refresh_index();
        let mut slaves = Vec::with_capacity(records.len());
        for r in records {
            slaves.push(
                self.candidate(r.id)
                    .ok_or_else(|| self.not_candidate(r.id, "Couple"))?,
            );
        }
        for c in slaves {
            self.slave[c] = true;
            if let Some(i) = self.active_index(self.candidates[c]) {
                let v = self.solver.particles.velocity[i];
                self.solver.prescribe(i, v);
            }
        }
        self.coupled = true;
        Ok(())
    }

    /// Neighbour search, stress update and SPH forces at tⁿ; the stable step and the
    /// records of the candidates whose record changed (see the module table). The first opens the outputs, unless a
    /// `restore` continued them.
    fn prepare(&mut self) -> Result<Report, ParticipantError> {
        self.open_outputs().map_err(output_error)?;
        self.solver.prepare();
        self.refresh_index();
        self.prepared = true;
        let dt = self
            .solver
            .guarded_stable_dt()
            .map_err(|e| self.stopped(e))?;
        let mut records = Vec::new();
        for c in 0..self.candidates.len() {
            let r = self.record(c);
            if !self.reported[c].is_some_and(|last| last.same_bits(&r)) {
                self.reported[c] = Some(r);
                records.push(r);
            }
        }
        Ok(Report {
            dt,
            records,
            ..Report::default()
        })
    }

    /// Prescribes the slaves' v^{n+½}, applies the external forces on the others and
    /// advances by `dt` (s). The [`Summary`]: `kinetic` Σ ½ m |½(v^{n−½} + v^{n+½})|²
    /// (J, at tⁿ) and `momentum` Σ m v^{n+½} plus what the deactivation box removed
    /// (kg m/s), both over the free particles only — the slaves' mass travels with the
    /// structure, which reports their motion, so counting them here would count them
    /// twice; `internal` Σ m e of every active particle, slaves included (J); `removed`
    /// the kinetic plus internal energy of deactivated particles (J); `active` the active
    /// particles, slaves included; `hourglass` zero.
    fn advance(&mut self, dt: f64, records: &[Record]) -> Result<Advanced, ParticipantError> {
        let step = self.solver.step_count();
        if !self.prepared {
            return Err(ParticipantError::new(format!(
                "{NAME}, step {step}: advance without prepare"
            )));
        }
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(ParticipantError::new(format!(
                "{NAME}, step {step}: time step {dt:e} s is not positive and finite"
            )));
        }
        let mut loads = Vec::with_capacity(records.len());
        let mut next = 0;
        for r in records {
            // The coupler sends the records in candidate order: search after the last
            // one first, everywhere only when a record is out of order.
            let after = self.candidates.get(next..).unwrap_or_default();
            let c = match u32::try_from(r.id).map(|id| after.binary_search(&id)) {
                Ok(Ok(k)) => next + k,
                _ => self
                    .candidate(r.id)
                    .ok_or_else(|| self.not_candidate(r.id, "Advance"))?,
            };
            next = c + 1;
            if self.slave[c] && r.mass > 0.0 {
                self.slave[c] = false;
                if let Some(i) = self.active_index(self.candidates[c]) {
                    self.solver.release(i);
                }
            }
            let (what, value) = if self.slave[c] {
                ("velocity", r.velocity)
            } else {
                ("force", r.force)
            };
            if !value.iter().all(|x| x.is_finite()) {
                return Err(ParticipantError::new(format!(
                    "{NAME}, step {step}: {what} {value:?} of particle {} is not finite",
                    r.id
                )));
            }
            if let Some(i) = self.active_index(self.candidates[c]) {
                loads.push((i, self.slave[c], value));
            }
        }
        for (i, slave, value) in loads {
            if slave {
                self.solver.prescribe(i, value);
            } else {
                self.solver.add_external_force(i, value);
            }
        }
        let t = self.solver.time();
        let record =
            self.time.history_interval == 0.0 || t >= self.schedule.next_history - self.eps();
        self.write_before_step().map_err(output_error)?;
        let info = self.solver.advance(dt).map_err(|e| self.stopped(e))?;
        self.prepared = false;
        let now = self.solver.time();
        if let Some(d) = self.measurement.as_mut()
            && d.taken.is_none()
            && now >= d.at - 1e-9 * self.time.end
        {
            d.measurement
                .at_measure_time(&self.solver.snapshot().view());
            d.taken = Some(now);
        }
        if record && let Some(o) = self.outputs.as_mut() {
            let row = HistoryRow::from_energies(&info.energies, step, dt);
            o.history.write(&row).map_err(output_error)?;
            while self.schedule.next_history <= t + self.eps() && self.time.history_interval > 0.0 {
                self.schedule.next_history += self.time.history_interval;
            }
        }
        let e = &info.energies;
        Ok(Advanced {
            records: Vec::new(),
            summary: Summary {
                kinetic: e.kinetic,
                internal: e.internal,
                hourglass: 0.0,
                removed: e.removed,
                momentum: e.momentum,
                mass: e.mass,
                active: e.active as u64,
            },
            particles: Vec::new(),
        })
    }

    /// [`advance`](Self::advance), then adds the hybrid zone's `particles` (state at
    /// t^{n+1}, v^{n+½}: the time level the step just reached) to their parts, with
    /// the material of the part; the next `prepare`'s neighbour search finds them. Those
    /// of a part in penalty contact ([`hvi_case::coupling::in_contact`]) become interface
    /// candidates (after every earlier one, so the ids stay ascending) and come back as
    /// the answer's records (id, mass, position, velocity). The summary's mass and
    /// momentum include them at once (they left the structure's in the same step); their
    /// energies join the balances from the next step on, when the structure's, which
    /// are reported at tⁿ, stop counting their element.
    fn advance_with(
        &mut self,
        dt: f64,
        records: &[Record],
        particles: &[NewParticle],
    ) -> Result<Advanced, ParticipantError> {
        let mut answer = self.advance(dt, records)?;
        let step = self.solver.step_count();
        let mut adopted = Vec::with_capacity(particles.len());
        for (k, q) in particles.iter().enumerate() {
            let part = usize::try_from(q.part)
                .ok()
                .filter(|&i| i < self.part_material.len())
                .ok_or_else(|| {
                    ParticipantError::new(format!(
                        "{NAME}, step {step}: hybrid particle {k} names SPH part {}, the model has {}",
                        q.part,
                        self.part_material.len()
                    ))
                })?;
            let finite = q.mass > 0.0
                && q.density > 0.0
                && q.smoothing_length > 0.0
                && [q.mass, q.density, q.smoothing_length, q.internal_energy]
                    .iter()
                    .chain(&q.position)
                    .chain(&q.velocity)
                    .chain(&q.deviatoric)
                    .all(|x| x.is_finite());
            if !finite {
                return Err(ParticipantError::new(format!(
                    "{NAME}, step {step}: hybrid particle {k} has a non-finite or non-positive \
                     mass, density, smoothing length or state"
                )));
            }
            adopted.push(Adopted {
                part: part as u16,
                material: self.part_material[part],
                position: q.position,
                velocity: q.velocity,
                mass: q.mass,
                density: q.density,
                smoothing_length: q.smoothing_length,
                internal_energy: q.internal_energy,
                stress: StressPoint {
                    deviatoric: q.deviatoric,
                    plastic_strain: q.plastic_strain,
                    temperature: q.temperature,
                    // The hybrid message carries no damage (the record pair of
                    // docs/design.md, Protocol, is full): an element that converts before
                    // it fails starts undamaged.
                    damage: 0.0,
                    failed: q.failed,
                },
                pressure: q.pressure,
                sound_speed: q.sound_speed,
            });
        }
        let ids = self.solver.adopt(&adopted);
        let before = self.candidates.len();
        let summary = &mut answer.summary;
        for (a, &id) in adopted.iter().zip(&ids) {
            summary.mass += a.mass;
            for k in 0..3 {
                summary.momentum[k] += a.mass * a.velocity[k];
            }
            summary.active += 1;
            if self.part_in_contact[a.part as usize] {
                self.candidates.push(id);
                self.slave.push(false);
                self.last_position.push(a.position);
                self.reported.push(None);
            }
        }
        self.refresh_index();
        answer.records = (before..self.candidates.len())
            .map(|c| self.record(c))
            .collect();
        Ok(answer)
    }

    /// Writes `dir/checkpoint.bin` (see the module documentation); only between steps
    /// (after `advance`, before the next `prepare`). With outputs, `dir` must be their
    /// folder: the marks are lengths of the files there.
    fn checkpoint(&mut self, dir: &Path) -> Result<(), ParticipantError> {
        self.write_checkpoint(dir)
    }

    /// Reads `dir/checkpoint.bin` and returns to its state; the next call must be
    /// `prepare`. The outputs go on from the checkpoint's marks (in `dir` when it is the
    /// output folder, copied from `dir` otherwise); the output schedule goes back with
    /// the state.
    fn restore(&mut self, dir: &Path) -> Result<(), ParticipantError> {
        self.read_checkpoint(dir)
    }

    /// Writes the last frame (unless one was written at this time) and closes the files.
    fn finalise(&mut self) -> Result<(), ParticipantError> {
        let Some(mut o) = self.outputs.take() else {
            return Ok(());
        };
        if self.schedule.last_frame < self.solver.time() {
            o.series
                .write_frame(&self.solver.snapshot().view())
                .map_err(output_error)?;
        }
        o.history.finish().map_err(output_error)?;
        if let Some(g) = o.gauges {
            g.finish().map_err(output_error)?;
        }
        if let Some(dir) = &self.out {
            let mut timing = serde_json::to_value(self.solver.stage_times()).unwrap_or_default();
            timing["quiet_particle_step_share"] = self.solver.quiet_share().into();
            let text = serde_json::to_string_pretty(&timing).unwrap_or_default() + "\n";
            crate::output::write_atomic(&dir.join("timing.json"), text.as_bytes())
                .map_err(output_error)?;
        }
        if let (Some(d), Some(dir)) = (&self.measurement, &self.out) {
            let mut report = MetricsReport::new(d.case.clone(), d.resolution.clone());
            report.t_end_s = self.solver.time();
            report.steps = self.solver.step_count();
            report.particles = self.solver.particles.len();
            report.threads = self.solver.threads();
            report.transport = "coupled".into();
            report.measure_time_s = Some(self.time.measure);
            report.contact_time_s = Some(d.contact);
            let metrics = d.measurement.finish(&mut report);
            if let Some(taken) = d.taken {
                report.add_diagnostic("measured_at_s", taken);
            }
            report.add_diagnostic("quiet_particle_step_share", self.solver.quiet_share());
            report.set_metrics(metrics, d.reference.clone());
            report
                .write(&dir.join("metrics.json"))
                .map_err(|e| output_error(e.into()))?;
        }
        Ok(())
    }
}
