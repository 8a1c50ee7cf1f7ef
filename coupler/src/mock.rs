//! Scripted partners that speak the real protocol, so each solver can be tested alone:
//! a rigid (or prescribed-motion) wall standing in for the structure, and a pressure
//! history standing in for the particles.
//!
//! Neither writes outputs; `checkpoint(dir)` still writes its state (the wall's position,
//! impulse and last step; the loads' time and work) to `dir/checkpoint.bin` with the
//! mock's name as solver, and `restore(dir)` reads it back.
use std::path::Path;

use hvi_case::coupling::{LoadHistoryMock, RigidWallMock};
use hvi_case::{LoadedCase, Side};
use hvi_protocol::checkpoint::{self, FILE_NAME, Header};
use hvi_protocol::{
    Advanced, InterfaceDescription, Participant, ParticipantError, Record, Report, Role, Summary,
};
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::geometry::{Vec3, area, cross, norm, sub};

/// The checkpoint header of mock `name` for `loaded`.
pub fn identity(loaded: &LoadedCase, name: &str) -> Header {
    Header {
        case: loaded.case.name.clone(),
        resolution: loaded.resolution.clone(),
        fingerprint: checkpoint::fingerprint(&loaded.resolved_text()),
        solver: name.into(),
        step: 0,
        time: 0.0,
    }
}

/// Writes a mock's `state` as `dir/checkpoint.bin` after `steps` steps at `time`.
fn save<T: Serialize>(
    identity: &Header,
    dir: &Path,
    steps: u64,
    time: f64,
    state: &T,
) -> Result<(), ParticipantError> {
    let fail = |e: String| ParticipantError::new(format!("{}: {e}", identity.solver));
    std::fs::create_dir_all(dir).map_err(|e| fail(format!("{}: {e}", dir.display())))?;
    let header = Header {
        step: steps,
        time,
        ..identity.clone()
    };
    checkpoint::write(&dir.join(FILE_NAME), &header, state).map_err(|e| fail(e.to_string()))
}

/// Reads a mock's state from `dir/checkpoint.bin`, checking it is of this case and mock.
fn load<T: DeserializeOwned>(
    identity: &Header,
    dir: &Path,
) -> Result<(Header, T), ParticipantError> {
    let fail = |e: String| ParticipantError::new(format!("{}: {e}", identity.solver));
    let path = dir.join(FILE_NAME);
    checkpoint::read_checked(&path, identity).map_err(|e| fail(e.to_string()))
}

/// A rigid wall of `divisions` quads moving with a prescribed velocity. It takes any
/// force (infinite nodal mass) and reports the impulse it received as its momentum, so
/// the run's momentum balance closes. The impulse of a force at tⁿ is taken over the
/// central-difference kick span ½(dt_prev + dt), the span over which the particles'
/// v^{n+½} feels it.
#[derive(Clone, Debug)]
pub struct MockWall {
    position: Vec<Vec3>,
    velocity: Vec3,
    faces: Vec<[u64; 4]>,
    groups: usize,
    impulse: Vec3,
    /// The previous step (s): a force at tⁿ acts over the kick span ½(dt_prev + dt).
    dt_prev: f64,
    /// Steps taken and time reached (s), for the checkpoint header.
    steps: u64,
    time: f64,
    identity: Header,
}

impl MockWall {
    /// The wall of `m`, offered to each of the case's `interfaces` interfaces;
    /// `identity` heads its checkpoints (see [`identity`]).
    pub fn new(
        m: &RigidWallMock,
        interfaces: usize,
        identity: Header,
    ) -> Result<Self, ParticipantError> {
        let a = m.axis.index();
        let (b, c) = match a {
            0 => (1, 2),
            1 => (0, 2),
            _ => (0, 1),
        };
        let [nb, nc] = m.divisions;
        if nb == 0
            || nc == 0
            || (0..2).any(|i| m.max[i] <= m.min[i] || m.max[i].is_nan() || m.min[i].is_nan())
        {
            return Err(ParticipantError::new(
                "mock.divisions must be ≥ 1 and mock.max must exceed mock.min",
            ));
        }
        let mut position = Vec::with_capacity((nb + 1) * (nc + 1));
        for j in 0..=nc {
            for i in 0..=nb {
                let mut x = [0.0; 3];
                x[a] = m.position;
                x[b] = m.min[0] + (m.max[0] - m.min[0]) * i as f64 / nb as f64;
                x[c] = m.min[1] + (m.max[1] - m.min[1]) * j as f64 / nc as f64;
                position.push(x);
            }
        }
        // Corner order so that the right-hand normal points to the material side.
        let mut e = [[0.0; 3]; 2];
        e[0][b] = 1.0;
        e[1][c] = 1.0;
        let up = cross(e[0], e[1])[a] > 0.0;
        let towards_material = m.keep == Side::Above;
        let node = |i: usize, j: usize| (j * (nb + 1) + i) as u64;
        let mut faces = Vec::with_capacity(nb * nc);
        for j in 0..nc {
            for i in 0..nb {
                let f = [
                    node(i, j),
                    node(i + 1, j),
                    node(i + 1, j + 1),
                    node(i, j + 1),
                ];
                faces.push(if up == towards_material {
                    f
                } else {
                    [f[0], f[3], f[2], f[1]]
                });
            }
        }
        Ok(Self {
            position,
            velocity: m.velocity,
            faces,
            groups: interfaces,
            impulse: [0.0; 3],
            dt_prev: 0.0,
            steps: 0,
            time: 0.0,
            identity,
        })
    }

    fn records(&self) -> Vec<Record> {
        self.position
            .iter()
            .enumerate()
            .map(|(n, x)| Record {
                id: n as u64,
                mass: f64::INFINITY,
                position: *x,
                velocity: self.velocity,
                force: [0.0; 3],
            })
            .collect()
    }
}

impl Participant for MockWall {
    fn name(&self) -> &str {
        "mock-wall"
    }

    fn role(&self) -> Role {
        Role::Structure
    }

    fn initialise(&mut self) -> Result<InterfaceDescription, ParticipantError> {
        let mut faces = Vec::new();
        for _ in 0..self.groups {
            faces.extend_from_slice(&self.faces);
        }
        Ok(InterfaceDescription {
            records: self.records(),
            faces,
            face_groups: vec![self.faces.len() as u64; self.groups],
            latent_faces: Vec::new(),
        })
    }

    fn couple(&mut self, _records: &[Record]) -> Result<(), ParticipantError> {
        // A rigid wall carries any added mass without changing its motion.
        Ok(())
    }

    fn prepare(&mut self) -> Result<Report, ParticipantError> {
        Ok(Report {
            dt: f64::INFINITY,
            records: self.records(),
            ..Report::default()
        })
    }

    fn advance(&mut self, dt: f64, records: &[Record]) -> Result<Advanced, ParticipantError> {
        let span = 0.5 * (self.dt_prev + dt);
        self.dt_prev = dt;
        for r in records {
            for k in 0..3 {
                self.impulse[k] += r.force[k] * span;
            }
        }
        for x in &mut self.position {
            for k in 0..3 {
                x[k] += dt * self.velocity[k];
            }
        }
        self.steps += 1;
        self.time += dt;
        Ok(Advanced {
            records: self.records(),
            summary: Summary {
                momentum: self.impulse,
                ..Summary::default()
            },
            particles: Vec::new(),
        })
    }

    fn checkpoint(&mut self, dir: &Path) -> Result<(), ParticipantError> {
        let state = (&self.position, self.impulse, self.dt_prev, self.time);
        save(&self.identity, dir, self.steps, self.time, &state)
    }

    fn restore(&mut self, dir: &Path) -> Result<(), ParticipantError> {
        let (found, (position, impulse, dt_prev, time)): (Header, (Vec<Vec3>, Vec3, f64, f64)) =
            load(&self.identity, dir)?;
        if position.len() != self.position.len() {
            return Err(ParticipantError::new(format!(
                "{}: {} wall nodes in the checkpoint, {} in this wall",
                dir.join(FILE_NAME).display(),
                position.len(),
                self.position.len()
            )));
        }
        self.position = position;
        self.impulse = impulse;
        self.dt_prev = dt_prev;
        self.time = time;
        self.steps = found.step;
        Ok(())
    }

    fn finalise(&mut self) -> Result<(), ParticipantError> {
        Ok(())
    }
}

/// A uniform pressure history p(t) on an FE segment set, played as massless load
/// points at the face centres: each pushes −p A n into the structure (n the outward
/// face normal, A the face area).
#[derive(Clone, Debug)]
pub struct MockLoads {
    points: Vec<Vec3>,
    /// A n of each face (m²), outward.
    area_normals: Vec<Vec3>,
    pressure: Vec<[f64; 2]>,
    time: f64,
    /// Work done on the structure so far (J).
    delivered: f64,
    /// Steps taken, for the checkpoint header.
    steps: u64,
    identity: Header,
}

impl MockLoads {
    /// Load points on the faces of `m.fe_segments` of the case's FE model.
    pub fn new(loaded: &LoadedCase, m: &LoadHistoryMock) -> Result<Self, ParticipantError> {
        let fem = hvi_fem_solver::FemSolver::new(loaded, 1)
            .map_err(|e| ParticipantError::new(e.to_string()))?;
        let faces = fem.segment_set(&m.fe_segments).ok_or_else(|| {
            ParticipantError::new(format!(
                "mock.fe_segments: no FE segment set named `{}`",
                m.fe_segments
            ))
        })?;
        let x = fem.positions();
        let mut points = Vec::with_capacity(faces.len());
        let mut area_normals = Vec::with_capacity(faces.len());
        for f in faces {
            let c: [Vec3; 4] = f.map(|n| x[n as usize]);
            points.push(std::array::from_fn(|k| {
                0.25 * (c[0][k] + c[1][k] + c[2][k] + c[3][k])
            }));
            let n = cross(sub(c[2], c[0]), sub(c[3], c[1]));
            let len = norm(n);
            let a = area(&c);
            area_normals.push(n.map(|v| a * v / len));
        }
        Ok(Self {
            points,
            area_normals,
            pressure: m.pressure.clone(),
            time: 0.0,
            delivered: 0.0,
            steps: 0,
            identity: identity(loaded, "mock-loads"),
        })
    }

    /// p(t), linear between the script's points, zero outside them.
    pub fn pressure(&self, t: f64) -> f64 {
        let s = &self.pressure;
        match s.iter().position(|p| p[0] > t) {
            Some(0) | None => {
                if s.last().is_some_and(|p| p[0] == t) {
                    s[s.len() - 1][1]
                } else {
                    0.0
                }
            }
            Some(k) => {
                let ([t0, p0], [t1, p1]) = (s[k - 1], s[k]);
                p0 + (p1 - p0) * (t - t0) / (t1 - t0)
            }
        }
    }

    fn records(&self) -> Vec<Record> {
        let p = self.pressure(self.time);
        self.points
            .iter()
            .zip(&self.area_normals)
            .enumerate()
            .map(|(i, (x, an))| Record {
                id: i as u64,
                mass: 0.0,
                position: *x,
                velocity: [0.0; 3],
                force: an.map(|v| -p * v),
            })
            .collect()
    }
}

impl Participant for MockLoads {
    fn name(&self) -> &str {
        "mock-loads"
    }

    fn role(&self) -> Role {
        Role::Particles
    }

    fn initialise(&mut self) -> Result<InterfaceDescription, ParticipantError> {
        Ok(InterfaceDescription {
            records: self.records(),
            ..InterfaceDescription::default()
        })
    }

    fn couple(&mut self, records: &[Record]) -> Result<(), ParticipantError> {
        if records.len() != self.points.len() {
            return Err(ParticipantError::new(format!(
                "{} load points, {} tied",
                self.points.len(),
                records.len()
            )));
        }
        Ok(())
    }

    fn prepare(&mut self) -> Result<Report, ParticipantError> {
        Ok(Report {
            dt: f64::INFINITY,
            records: self.records(),
            ..Report::default()
        })
    }

    /// `records` carry the face velocities at the load points; the work of the loads
    /// is booked as energy that left this source (negative `removed`), so the pair's
    /// energy balance closes. The summary holds the work up to tⁿ, the time at which
    /// the solvers' summaries give their energies (kinetic from ½(v^{n−½} + v^{n+½})).
    fn advance(&mut self, dt: f64, records: &[Record]) -> Result<Advanced, ParticipantError> {
        let until_now = self.delivered;
        for (load, r) in self.records().iter().zip(records) {
            for k in 0..3 {
                self.delivered += load.force[k] * r.velocity[k] * dt;
            }
        }
        self.time += dt;
        self.steps += 1;
        Ok(Advanced {
            records: Vec::new(),
            summary: Summary {
                removed: -until_now,
                ..Summary::default()
            },
            particles: Vec::new(),
        })
    }

    fn checkpoint(&mut self, dir: &Path) -> Result<(), ParticipantError> {
        save(
            &self.identity,
            dir,
            self.steps,
            self.time,
            &(self.time, self.delivered),
        )
    }

    fn restore(&mut self, dir: &Path) -> Result<(), ParticipantError> {
        let (found, state): (Header, (f64, f64)) = load(&self.identity, dir)?;
        (self.time, self.delivered) = state;
        self.steps = found.step;
        Ok(())
    }

    fn finalise(&mut self) -> Result<(), ParticipantError> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn test_identity(solver: &str) -> Header {
        Header {
            case: "mock".into(),
            resolution: None,
            fingerprint: 1,
            solver: solver.into(),
            step: 0,
            time: 0.0,
        }
    }

    #[test]
    fn a_wall_checkpoint_round_trips_and_is_refused_by_another_mock() {
        let dir = std::env::temp_dir().join(format!("hvi-mock-ckpt-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let m = RigidWallMock {
            axis: hvi_case::Axis::Z,
            position: 0.0,
            keep: Side::Above,
            min: [0.0, 0.0],
            max: [1.0, 1.0],
            divisions: [2, 2],
            velocity: [0.0, 0.0, 1.5],
        };
        let mut wall = MockWall::new(&m, 1, test_identity("mock-wall")).unwrap();
        let push = |n: usize| {
            (0..9)
                .map(|id| Record {
                    id,
                    force: [0.0, 0.0, 0.1 * (n + 1) as f64],
                    ..Record::default()
                })
                .collect::<Vec<_>>()
        };
        for n in 0..3 {
            wall.advance(1e-3 * (n + 1) as f64, &push(n)).unwrap();
        }
        wall.checkpoint(&dir).unwrap();
        let go_on = |w: &mut MockWall| {
            (3..6)
                .map(|n| w.advance(1e-3, &push(n)).unwrap())
                .collect::<Vec<_>>()
        };
        let first = go_on(&mut wall);
        let mut fresh = MockWall::new(&m, 1, test_identity("mock-wall")).unwrap();
        fresh.restore(&dir).unwrap();
        assert_eq!(go_on(&mut fresh), first);
        let mut loads = MockLoads {
            points: Vec::new(),
            area_normals: Vec::new(),
            pressure: Vec::new(),
            time: 0.0,
            delivered: 0.0,
            steps: 0,
            identity: test_identity("mock-loads"),
        };
        let e = loads.restore(&dir).unwrap_err().to_string();
        assert!(
            e.contains("checkpoint.bin") && e.contains("mock-wall"),
            "{e}"
        );
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn pressure_history_is_piecewise_linear_and_zero_outside() {
        let m = MockLoads {
            points: Vec::new(),
            area_normals: Vec::new(),
            pressure: vec![[1.0, 0.0], [2.0, 10.0], [3.0, 10.0]],
            time: 0.0,
            delivered: 0.0,
            steps: 0,
            identity: test_identity("mock-loads"),
        };
        assert_eq!(m.pressure(0.5), 0.0);
        assert_eq!(m.pressure(1.5), 5.0);
        assert_eq!(m.pressure(2.5), 10.0);
        assert_eq!(m.pressure(3.0), 10.0);
        assert_eq!(m.pressure(3.5), 0.0);
    }

    #[test]
    fn wall_faces_point_to_the_material() {
        for keep in [Side::Above, Side::Below] {
            let wall = MockWall::new(
                &RigidWallMock {
                    axis: hvi_case::Axis::Y,
                    position: 0.0,
                    keep,
                    min: [0.0, 0.0],
                    max: [1.0, 1.0],
                    divisions: [2, 3],
                    velocity: [0.0; 3],
                },
                1,
                test_identity("mock-wall"),
            )
            .unwrap();
            let x = &wall.position;
            for f in &wall.faces {
                let c = f.map(|n| x[n as usize]);
                let n = cross(sub(c[1], c[0]), sub(c[3], c[0]));
                assert_eq!(n[1] > 0.0, keep == Side::Above);
            }
            assert_eq!(wall.faces.len(), 6);
        }
    }
}
