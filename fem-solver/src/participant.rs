//! The FE solver as a coupling participant (a structure): it offers the nodes and faces
//! of the segment sets that the case's interfaces name (with the latent faces of
//! [`crate::surface`] under penalty contact on a hybrid part, and each step the faces
//! whose state changed), takes external nodal forces and
//! the slave mass carried by its nodes (at `Couple`; an `Advance` record's `mass` takes
//! a released slave's share off again), and answers each step with its new nodal
//! kinematics.
//!
//! Elements of a hybrid part that erode during a step come back in `Advanced` as the
//! particles they turned into ([`crate::hybrid`]); the coupler hands them to the SPH side.
//!
//! Outputs (with an output folder): `history.csv`, `gauges.csv`, the `fem.pvd` series
//! and, at `finalise`, `metrics.json` and `timing.json` (the wall time of the nodal and
//! element updates and the element-steps, [`crate::StageTimes`], of this process's
//! steps), opened at the first `prepare` (with the frame of t = 0) or continued by
//! `restore`. `checkpoint(dir)` writes `dir/checkpoint.bin`
//! (solver `fem-participant` in the header): the solver state ([`FemCheckpoint`], with
//! the added mass), the metric recorder, the next frame and history times and where the
//! outputs stood ([`OutputMark`]); `restore(dir)` reads it back, refusing a file of
//! another case or solver.
use std::path::{Path, PathBuf};

use hvi_case::LoadedCase;
use hvi_case::coupling::{Interface, MockPartner};
use hvi_protocol::checkpoint::{self, FILE_NAME, Header};
use hvi_protocol::{
    Advanced, InterfaceDescription, NewParticle, Participant, ParticipantError, Record, Report,
    Role, Summary,
};
use serde::{Deserialize, Serialize};

use crate::hybrid::ElementParticle;
use crate::metrics::Recorder;
use crate::output::{Output, OutputMark};
use crate::solver::{FemCheckpoint, FemSolver};
use crate::surface::InterfaceSurface;
use crate::{FemError, metrics};

/// Name under which the FE solver joins a coupled run.
pub const NAME: &str = "fem-solver";

/// The `solver` of this participant's checkpoint headers.
const CHECKPOINT_SOLVER: &str = "fem-participant";

/// Everything in the participant's `checkpoint.bin` after its header.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Checkpoint {
    solver: FemCheckpoint,
    recorder: Option<Recorder>,
    next_frame: f64,
    next_history: f64,
    /// `None` for a participant without outputs.
    output: Option<OutputMark>,
}

/// An FE model driven by the coupler.
#[derive(Debug)]
pub struct FemParticipant {
    loaded: LoadedCase,
    solver: FemSolver,
    surface: InterfaceSurface,
    /// Interface nodes (node indices), ascending.
    nodes: Vec<u32>,
    out_dir: Option<PathBuf>,
    output: Option<Output>,
    recorder: Option<Recorder>,
    next_frame: f64,
    next_history: f64,
}

/// The FE segment sets the case couples to, in `[[interfaces]]` order (a load-history
/// mock adds its own set at the end).
pub fn coupled_segment_sets(loaded: &LoadedCase) -> Vec<(String, String)> {
    let mut sets: Vec<(String, String)> = loaded
        .case
        .interfaces
        .iter()
        .enumerate()
        .map(|(i, interface)| {
            let name = match interface {
                Interface::Tied(t) => &t.fe_segments,
                Interface::Penalty(p) => &p.fe_segments,
            };
            (format!("interfaces[{i}].fe_segments"), name.clone())
        })
        .collect();
    if let Some(MockPartner::LoadHistory(m)) = &loaded.case.mock {
        sets.push(("mock.fe_segments".to_owned(), m.fe_segments.clone()));
    }
    sets
}

/// Every FE segment set the case couples to ([`coupled_segment_sets`]) exists in the
/// mesh of `solver`; else an error naming the key and its line, with the sets there are
/// (also what `coupler check` reports).
pub fn check_segment_sets(
    loaded: &LoadedCase,
    solver: &FemSolver,
) -> Result<(), hvi_case::CaseError> {
    for (key, name) in coupled_segment_sets(loaded) {
        if solver.segment_set(&name).is_none() {
            let known: Vec<&str> = solver
                .mesh()
                .segment_sets
                .keys()
                .map(String::as_str)
                .collect();
            return Err(loaded.error(
                &key,
                &format!(
                    "no FE segment set named `{name}`; segment sets: {}",
                    known.join(", ")
                ),
            ));
        }
    }
    Ok(())
}

impl FemParticipant {
    /// Builds the FE model of `loaded` on `threads` threads; outputs go to `out` (its
    /// history, gauges, VTK series and metrics) when given.
    pub fn new(
        loaded: &LoadedCase,
        threads: usize,
        out: Option<PathBuf>,
    ) -> Result<Self, FemError> {
        let solver = FemSolver::new(loaded, threads)?;
        for w in solver.warnings() {
            eprintln!("warning: {w}");
        }
        let sets = coupled_segment_sets(loaded);
        check_segment_sets(loaded, &solver)?;
        let names: Vec<String> = sets.into_iter().map(|(_, name)| name).collect();
        let surface = InterfaceSurface::new(loaded, &solver, &names);
        let mut nodes: Vec<u32> = surface.faces().iter().flatten().copied().collect();
        nodes.sort_unstable();
        nodes.dedup();
        let recorder = match loaded.case.metrics {
            hvi_case::MetricsSettings::InterfaceShock(_) => Some(Recorder::new(loaded, &solver)?),
            _ => None,
        };
        Ok(Self {
            loaded: loaded.clone(),
            solver,
            surface,
            nodes,
            out_dir: out,
            output: None,
            recorder,
            next_frame: 0.0,
            next_history: 0.0,
        })
    }

    /// The model.
    pub fn solver(&self) -> &FemSolver {
        &self.solver
    }

    fn node_record(&self, n: u32) -> Record {
        let i = n as usize;
        Record {
            id: u64::from(n),
            mass: self.solver.nodal_masses()[i] + self.solver.added_masses()[i],
            position: self.solver.positions()[i],
            velocity: self.solver.velocities()[i],
            force: [0.0; 3],
        }
    }

    fn node_index(&self, id: u64) -> Result<usize, ParticipantError> {
        let n = u32::try_from(id)
            .ok()
            .filter(|n| self.nodes.binary_search(n).is_ok());
        n.map(|n| n as usize).ok_or_else(|| {
            ParticipantError::new(format!(
                "node {id} is not an interface node of the FE model"
            ))
        })
    }

    fn fail(e: FemError) -> ParticipantError {
        ParticipantError::new(e.to_string())
    }

    /// Case, resolution and fingerprint of this participant's checkpoints.
    fn identity(&self, step: u64, time: f64) -> Header {
        Header {
            case: self.loaded.case.name.clone(),
            resolution: self.loaded.resolution.clone(),
            fingerprint: checkpoint::fingerprint(&self.loaded.resolved_text()),
            solver: CHECKPOINT_SOLVER.into(),
            step,
            time,
        }
    }

    /// Creates the outputs afresh (if there is a folder and they are not open yet) with
    /// the frame of the current state.
    fn open_outputs(&mut self) -> Result<(), FemError> {
        let Some(dir) = self.out_dir.as_ref().filter(|_| self.output.is_none()) else {
            return Ok(());
        };
        let mut o = Output::new(dir, &self.solver)?;
        o.frame(&self.solver)?;
        self.output = Some(o);
        self.next_frame = self.loaded.case.time.output_interval;
        Ok(())
    }

    /// Frames, history and gauge rows after a step, at the case's intervals.
    fn write_outputs(&mut self, dt: f64) -> Result<(), FemError> {
        let Some(o) = self.output.as_mut() else {
            return Ok(());
        };
        let time = &self.loaded.case.time;
        if let Some(s) = self.solver.energy_state()
            && s.time >= self.next_history
        {
            o.history_row(&s, dt, self.solver.eroded_count())?;
            self.next_history = s.time + time.history_interval;
        }
        o.gauge_row(&self.solver)?;
        if self.solver.time() >= self.next_frame * (1.0 - 1e-9) {
            o.frame(&self.solver)?;
            self.next_frame += time.output_interval;
        }
        Ok(())
    }

    fn summary(&self) -> Summary {
        let s = self.solver.energy_state().unwrap_or_default();
        let masses = self.solver.nodal_masses();
        let added = self.solver.added_masses();
        let mut momentum = [0.0; 3];
        let mut mass = 0.0;
        for (n, v) in self.solver.velocities().iter().enumerate() {
            mass += masses[n] + added[n];
            for k in 0..3 {
                momentum[k] += (masses[n] + added[n]) * v[k];
            }
        }
        Summary {
            kinetic: s.kinetic,
            internal: s.internal,
            hourglass: s.hourglass,
            removed: s.eroded + s.converted,
            momentum,
            mass,
            active: (self.solver.element_count() - self.solver.eroded_count()) as u64,
        }
    }
}

impl FemParticipant {
    /// Takes the released slaves' mass `r.mass` (kg) off node index `n`. The coupler
    /// sums the shares in another order than at `Couple`, so a node losing all its
    /// slaves may be left a round-off residue, never a negative mass.
    fn release_mass(&mut self, n: usize, r: &Record) -> Result<(), ParticipantError> {
        let added = self.solver.added_masses()[n];
        if !(r.mass.is_finite() && r.mass >= 0.0 && r.mass <= added * (1.0 + 1e-9)) {
            return Err(ParticipantError::new(format!(
                "{NAME}, step {}: released mass {} kg on node {} is not a finite mass \
                 between 0 and the {added} kg it carries",
                self.solver.steps(),
                r.mass,
                r.id,
            )));
        }
        self.solver.added_mass_mut()[n] = (added - r.mass).max(0.0);
        Ok(())
    }
}

impl Participant for FemParticipant {
    fn name(&self) -> &str {
        NAME
    }

    fn role(&self) -> Role {
        Role::Structure
    }

    /// The interface nodes and faces (the outputs open at the first `prepare`).
    fn initialise(&mut self) -> Result<InterfaceDescription, ParticipantError> {
        Ok(InterfaceDescription {
            records: self.nodes.iter().map(|&n| self.node_record(n)).collect(),
            faces: self
                .surface
                .faces()
                .iter()
                .map(|f| f.map(u64::from))
                .collect(),
            face_groups: self.surface.groups().to_vec(),
            latent_faces: self.surface.latent(),
        })
    }

    fn couple(&mut self, records: &[Record]) -> Result<(), ParticipantError> {
        let mut added = vec![0.0; self.solver.positions().len()];
        for r in records {
            let n = self.node_index(r.id)?;
            if !(r.mass.is_finite() && r.mass >= 0.0) {
                return Err(ParticipantError::new(format!(
                    "added mass {} on node {} is not a finite mass ≥ 0",
                    r.mass, r.id
                )));
            }
            added[n] += r.mass;
        }
        self.solver.added_mass_mut().copy_from_slice(&added);
        Ok(())
    }

    /// The stable step and the interface nodes; the first opens the outputs, unless a
    /// `restore` continued them.
    fn prepare(&mut self) -> Result<Report, ParticipantError> {
        self.open_outputs().map_err(Self::fail)?;
        Ok(Report {
            dt: self.solver.stable_dt(),
            records: self.nodes.iter().map(|&n| self.node_record(n)).collect(),
            flipped_faces: self.surface.flipped(self.solver.element_eroded()),
        })
    }

    fn advance(&mut self, dt: f64, records: &[Record]) -> Result<Advanced, ParticipantError> {
        let mut forces = vec![[0.0; 3]; self.solver.positions().len()];
        for r in records {
            let n = self.node_index(r.id)?;
            for k in 0..3 {
                forces[n][k] += r.force[k];
            }
            if r.mass != 0.0 {
                self.release_mass(n, r)?;
            }
        }
        self.solver.external_forces_mut().copy_from_slice(&forces);
        if let Err(e) = self.solver.step(dt) {
            if let (FemError::Guard(_), Some(o)) = (&e, self.output.as_mut()) {
                o.frame(&self.solver).map_err(Self::fail)?;
                o.flush().map_err(Self::fail)?;
            }
            return Err(Self::fail(e));
        }
        if let Some(r) = self.recorder.as_mut() {
            r.observe(&self.solver, dt);
        }
        self.write_outputs(dt).map_err(Self::fail)?;
        let particles = self
            .solver
            .take_emitted()
            .iter()
            .map(new_particle)
            .collect();
        Ok(Advanced {
            records: self.nodes.iter().map(|&n| self.node_record(n)).collect(),
            summary: self.summary(),
            particles,
        })
    }

    /// Writes `dir/checkpoint.bin` (see the module documentation); with outputs, `dir`
    /// must be their folder (the marks are lengths of the files there).
    fn checkpoint(&mut self, dir: &Path) -> Result<(), ParticipantError> {
        let step = self.solver.steps();
        let fail = |e: String| ParticipantError::new(format!("{NAME}, step {step}: {e}"));
        self.open_outputs().map_err(|e| fail(e.to_string()))?;
        std::fs::create_dir_all(dir).map_err(|e| fail(format!("{}: {e}", dir.display())))?;
        let output = match self.output.as_mut() {
            Some(o) => {
                if !same_folder(o.dir(), dir) {
                    return Err(fail(format!(
                        "checkpoint folder {} is not the output folder {}",
                        dir.display(),
                        o.dir().display()
                    )));
                }
                Some(o.mark().map_err(|e| fail(e.to_string()))?)
            }
            None => None,
        };
        let body = Checkpoint {
            solver: self.solver.checkpoint(),
            recorder: self.recorder.clone(),
            next_frame: self.next_frame,
            next_history: self.next_history,
            output,
        };
        let header = self.identity(step, self.solver.time());
        checkpoint::write(&dir.join(FILE_NAME), &header, &body).map_err(|e| fail(e.to_string()))
    }

    /// Reads `dir/checkpoint.bin`, returns to its state and continues the outputs from
    /// its marks (in `dir` when it is the output folder, copied from `dir` otherwise).
    fn restore(&mut self, dir: &Path) -> Result<(), ParticipantError> {
        let path = dir.join(FILE_NAME);
        let fail = |e: String| ParticipantError::new(format!("{NAME}: {e}"));
        let (_, c): (Header, Checkpoint) = checkpoint::read_checked(&path, &self.identity(0, 0.0))
            .map_err(|e| fail(e.to_string()))?;
        if let Some(out) = self.out_dir.clone() {
            let mark = c.output.as_ref().ok_or_else(|| {
                fail(format!(
                    "{}: the checkpoint has no output marks (written without outputs)",
                    path.display()
                ))
            })?;
            // Flush and close what is open before its files are cut back.
            drop(self.output.take());
            self.output = Some(Output::resume(&out, dir, mark).map_err(|e| fail(e.to_string()))?);
        }
        self.solver.restore(&c.solver);
        self.recorder = c.recorder;
        self.next_frame = c.next_frame;
        self.next_history = c.next_history;
        Ok(())
    }

    fn finalise(&mut self) -> Result<(), ParticipantError> {
        let values = self
            .recorder
            .as_ref()
            .map(|r| r.finish(&self.loaded, &self.solver))
            .unwrap_or_default();
        if let Some(o) = self.output.as_mut() {
            o.frame(&self.solver).map_err(Self::fail)?;
            o.flush().map_err(Self::fail)?;
            let json = metrics_json(&self.loaded, &self.solver, &values);
            o.metrics(&json).map_err(Self::fail)?;
            o.timing(self.solver.stage_times()).map_err(Self::fail)?;
        }
        Ok(())
    }
}

/// The protocol form of a hybrid element's particle.
fn new_particle(p: &ElementParticle) -> NewParticle {
    NewParticle {
        part: p.sph_part as u64,
        mass: p.mass,
        position: p.position,
        velocity: p.velocity,
        internal_energy: p.internal_energy,
        density: p.density,
        smoothing_length: p.smoothing_length,
        deviatoric: p.point.deviatoric,
        plastic_strain: p.point.plastic_strain,
        temperature: p.point.temperature,
        pressure: p.pressure,
        sound_speed: p.sound_speed,
        failed: p.point.failed,
    }
}

/// Whether `a` and `b` are the same existing folder.
fn same_folder(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// The FE side's `metrics.json` in a coupled run.
fn metrics_json(
    loaded: &LoadedCase,
    solver: &FemSolver,
    values: &metrics::MetricValues,
) -> serde_json::Value {
    let last = solver.energy_state().unwrap_or_default();
    serde_json::json!({
        "case": loaded.case.name,
        "resolution": loaded.resolution,
        "steps": solver.steps(),
        "elements": solver.element_count(),
        "nodes": solver.positions().len(),
        "energy": {
            "kinetic_j": last.kinetic,
            "internal_j": last.internal,
            "hourglass_j": last.hourglass,
            "eroded_j": last.eroded,
            "converted_j": last.converted,
            "external_work_j": last.external_work,
        },
        "eroded_elements": solver.eroded_count(),
        "converted_elements": solver.converted_count(),
        "metrics": values.metrics,
        "reference": values.reference,
        "error_pct": values.error_pct(),
    })
}
