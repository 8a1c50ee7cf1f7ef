//! The FE solver as a coupling participant (a structure): it offers the nodes and faces
//! of the segment sets that the case's interfaces name, takes external nodal forces and
//! the slave mass carried by its nodes, and answers each step with its new nodal
//! kinematics.
use std::path::PathBuf;

use hvi_case::LoadedCase;
use hvi_case::coupling::{Interface, MockPartner};
use hvi_protocol::{
    Advanced, InterfaceDescription, Participant, ParticipantError, Record, Report, Role, Summary,
};

use crate::metrics::Recorder;
use crate::output::Output;
use crate::solver::{FemCheckpoint, FemSolver};
use crate::{FemError, metrics};

/// Name under which the FE solver joins a coupled run.
pub const NAME: &str = "fem-solver";

/// An FE model driven by the coupler.
#[derive(Debug)]
pub struct FemParticipant {
    loaded: LoadedCase,
    solver: FemSolver,
    /// Interface nodes (node indices), ascending.
    nodes: Vec<u32>,
    out_dir: Option<PathBuf>,
    output: Option<Output>,
    recorder: Option<Recorder>,
    next_frame: f64,
    next_history: f64,
    checkpoint: Option<FemCheckpoint>,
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

impl FemParticipant {
    /// Builds the FE model of `loaded` on `threads` threads; outputs go to `out` (its
    /// history, gauges, VTK series and metrics) when given.
    pub fn new(
        loaded: &LoadedCase,
        threads: usize,
        out: Option<PathBuf>,
    ) -> Result<Self, FemError> {
        let solver = FemSolver::new(loaded, threads)?;
        let mut nodes: Vec<u32> = Vec::new();
        for (key, name) in coupled_segment_sets(loaded) {
            let Some(faces) = solver.segment_set(&name) else {
                let known: Vec<&str> = solver
                    .mesh()
                    .segment_sets
                    .keys()
                    .map(String::as_str)
                    .collect();
                return Err(FemError::case(
                    &loaded.path,
                    key,
                    format!(
                        "no FE segment set named `{name}`; segment sets: {}",
                        known.join(", ")
                    ),
                ));
            };
            nodes.extend(faces.iter().flatten());
        }
        nodes.sort_unstable();
        nodes.dedup();
        let recorder = match loaded.case.metrics {
            hvi_case::MetricsSettings::InterfaceShock(_) => Some(Recorder::new(loaded, &solver)?),
            _ => None,
        };
        Ok(Self {
            loaded: loaded.clone(),
            solver,
            nodes,
            out_dir: out,
            output: None,
            recorder,
            next_frame: 0.0,
            next_history: 0.0,
            checkpoint: None,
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
            removed: s.eroded,
            momentum,
            mass,
            active: (self.solver.element_count() - self.solver.eroded_count()) as u64,
        }
    }
}

impl Participant for FemParticipant {
    fn name(&self) -> &str {
        NAME
    }

    fn role(&self) -> Role {
        Role::Structure
    }

    fn initialise(&mut self) -> Result<InterfaceDescription, ParticipantError> {
        if let Some(dir) = &self.out_dir {
            let mut o = Output::new(dir, &self.solver).map_err(Self::fail)?;
            o.frame(&self.solver).map_err(Self::fail)?;
            self.output = Some(o);
            self.next_frame = self.loaded.case.time.output_interval;
        }
        let mut faces = Vec::new();
        let mut face_groups = Vec::new();
        for (_, name) in coupled_segment_sets(&self.loaded) {
            let set = self.solver.segment_set(&name).unwrap_or_default();
            faces.extend(set.iter().map(|f| f.map(u64::from)));
            face_groups.push(set.len() as u64);
        }
        Ok(InterfaceDescription {
            records: self.nodes.iter().map(|&n| self.node_record(n)).collect(),
            faces,
            face_groups,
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

    fn prepare(&mut self) -> Result<Report, ParticipantError> {
        Ok(Report {
            dt: self.solver.stable_dt(),
            records: self.nodes.iter().map(|&n| self.node_record(n)).collect(),
        })
    }

    fn advance(&mut self, dt: f64, records: &[Record]) -> Result<Advanced, ParticipantError> {
        let mut forces = vec![[0.0; 3]; self.solver.positions().len()];
        for r in records {
            let n = self.node_index(r.id)?;
            for k in 0..3 {
                forces[n][k] += r.force[k];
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
        Ok(Advanced {
            records: self.nodes.iter().map(|&n| self.node_record(n)).collect(),
            summary: self.summary(),
        })
    }

    fn checkpoint(&mut self) -> Result<(), ParticipantError> {
        self.checkpoint = Some(self.solver.checkpoint());
        Ok(())
    }

    fn restore(&mut self) -> Result<(), ParticipantError> {
        let c = self
            .checkpoint
            .as_ref()
            .ok_or_else(|| ParticipantError::new("restore without a checkpoint"))?;
        self.solver.restore(c);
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
        }
        Ok(())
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
            "external_work_j": last.external_work,
        },
        "eroded_elements": solver.eroded_count(),
        "metrics": values.metrics,
        "reference": values.reference,
        "error_pct": values.error_pct(),
    })
}
