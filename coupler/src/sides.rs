//! The two sides of the interface as the master sees them: the particle candidates'
//! and the structure's node arrays, updated from each report, and the structure's face
//! groups and surface.
use std::collections::{BTreeMap, HashMap};
use std::ops::Range;

use hvi_case::Aabb;
use hvi_protocol::{InterfaceDescription, Record};

use crate::geometry::Vec3;
use crate::interface::Faces;
use crate::partner::CouplerError;

/// The particle side of the interface, as arrays over the candidate records.
pub(crate) struct ParticleSide {
    pub(crate) ids: Vec<u64>,
    pub(crate) mass: Vec<f64>,
    pub(crate) position: Vec<Vec3>,
    pub(crate) velocity: Vec<Vec3>,
    pub(crate) force: Vec<Vec3>,
}

impl ParticleSide {
    pub(crate) fn new(records: &[Record]) -> Self {
        let mut s = Self {
            ids: Vec::with_capacity(records.len()),
            mass: Vec::with_capacity(records.len()),
            position: Vec::with_capacity(records.len()),
            velocity: Vec::with_capacity(records.len()),
            force: Vec::with_capacity(records.len()),
        };
        for r in records {
            s.push(r);
        }
        s
    }

    /// A candidate after the others, with the state of `r`.
    pub(crate) fn push(&mut self, r: &Record) {
        self.ids.push(r.id);
        self.mass.push(r.mass);
        self.position.push(r.position);
        self.velocity.push(r.velocity);
        self.force.push(r.force);
    }

    /// Takes a `Report`'s records: some of the candidates, in their order, each
    /// replacing its candidate's state; the others keep theirs (protocol version 7).
    /// `Err` with the id of the first record that names no candidate after the record
    /// before it.
    pub(crate) fn update(&mut self, records: &[Record]) -> Result<(), u64> {
        let mut next = 0;
        for r in records {
            let Some(k) = self.ids[next..].iter().position(|&id| id == r.id) else {
                return Err(r.id);
            };
            let i = next + k;
            self.mass[i] = r.mass;
            self.position[i] = r.position;
            self.velocity[i] = r.velocity;
            self.force[i] = r.force;
            next = i + 1;
        }
        Ok(())
    }

    /// The particles' `Advance` records (protocol version 7), in candidate order: every
    /// held slave (`slave_velocity`, by candidate index) with its prescribed velocity
    /// (`force` may add to it: the particles ignore it), every slave `freed` this step
    /// with its mass, and every other candidate that a force acts on. A candidate left
    /// out has no external force, so material that nothing touches costs the exchange
    /// nothing.
    pub(crate) fn advance_records(
        &self,
        slave_velocity: &BTreeMap<usize, Vec3>,
        force: &[Vec3],
        freed: &[usize],
    ) -> Vec<Record> {
        let mut sent: Vec<usize> = (0..force.len())
            .filter(|&i| force[i].iter().any(|&f| f != 0.0))
            .chain(slave_velocity.keys().copied())
            .chain(freed.iter().copied())
            .collect();
        sent.sort_unstable();
        sent.dedup();
        sent.into_iter()
            .map(|i| Record {
                id: self.ids[i],
                mass: if freed.contains(&i) {
                    self.mass[i]
                } else {
                    0.0
                },
                velocity: slave_velocity.get(&i).copied().unwrap_or_default(),
                force: force[i],
                ..Record::default()
            })
            .collect()
    }

    pub(crate) fn inside(&self, b: &Aabb) -> Vec<usize> {
        (0..self.ids.len())
            .filter(|&i| {
                (0..3).all(|k| self.position[i][k] >= b.min[k] && self.position[i][k] <= b.max[k])
            })
            .collect()
    }
}

/// The structure side: node arrays and the face groups, one per interface.
pub(crate) struct StructureSide {
    pub(crate) ids: Vec<u64>,
    pub(crate) mass: Vec<f64>,
    pub(crate) position: Vec<Vec3>,
    pub(crate) velocity: Vec<Vec3>,
    pub(crate) groups: Vec<Faces>,
    /// Each group's faces among all of the description's.
    pub(crate) group_ranges: Vec<Range<usize>>,
    /// Per face of the description: latent (inside the structure at the start).
    pub(crate) latent: Vec<bool>,
    /// Per face: on the surface now (its start state unless the last report flipped it).
    pub(crate) on_surface: Vec<bool>,
}

impl StructureSide {
    pub(crate) fn new(d: &InterfaceDescription, partner: &str) -> Result<Self, CouplerError> {
        let index: HashMap<u64, usize> = d
            .records
            .iter()
            .enumerate()
            .map(|(i, r)| (r.id, i))
            .collect();
        let mut faces = Vec::with_capacity(d.faces.len());
        for f in &d.faces {
            let mut nodes = [0; 4];
            for (a, id) in f.iter().enumerate() {
                nodes[a] = *index.get(id).ok_or_else(|| {
                    CouplerError::Setup(format!(
                        "{partner}: an interface face names node {id}, which it did not describe"
                    ))
                })?;
            }
            faces.push(nodes);
        }
        let mut groups = Vec::new();
        let mut group_ranges = Vec::new();
        let mut start = 0;
        for &n in &d.face_groups {
            let end = start + n as usize;
            groups.push(Faces {
                nodes: faces[start..end].to_vec(),
            });
            group_ranges.push(start..end);
            start = end;
        }
        let mut latent = vec![false; faces.len()];
        for &f in &d.latent_faces {
            latent[f as usize] = true;
        }
        let mut s = Self {
            ids: d.records.iter().map(|r| r.id).collect(),
            mass: Vec::new(),
            position: Vec::new(),
            velocity: Vec::new(),
            groups,
            group_ranges,
            on_surface: latent.iter().map(|l| !l).collect(),
            latent,
        };
        s.update(&d.records);
        Ok(s)
    }

    /// The surface after a report that names `flipped` (face indices) as not in their
    /// start state; `false` when an index is out of range.
    pub(crate) fn flip(&mut self, flipped: &[u64]) -> bool {
        for (on, latent) in self.on_surface.iter_mut().zip(&self.latent) {
            *on = !latent;
        }
        for &f in flipped {
            match self.on_surface.get_mut(f as usize) {
                Some(on) => *on = self.latent[f as usize],
                None => return false,
            }
        }
        true
    }

    pub(crate) fn update(&mut self, records: &[Record]) {
        self.mass = records.iter().map(|r| r.mass).collect();
        self.position = records.iter().map(|r| r.position).collect();
        self.velocity = records.iter().map(|r| r.velocity).collect();
    }

    /// Kinematics after `Advanced` (mass unchanged).
    pub(crate) fn update_kinematics(&mut self, records: &[Record]) {
        self.position = records.iter().map(|r| r.position).collect();
        self.velocity = records.iter().map(|r| r.velocity).collect();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(id: u64, x: f64) -> Record {
        Record {
            id,
            mass: 1.0,
            position: [x, 0.0, 0.0],
            ..Record::default()
        }
    }

    #[test]
    fn a_report_replaces_the_candidates_it_names_and_keeps_the_others() {
        let mut side = ParticleSide::new(&[record(4, 0.0), record(7, 1.0), record(9, 2.0)]);
        side.update(&[record(4, 0.5), record(9, 2.5)])
            .expect("in order");
        assert_eq!(
            side.position.iter().map(|x| x[0]).collect::<Vec<_>>(),
            [0.5, 1.0, 2.5]
        );
        side.update(&[]).expect("nothing changed");
        assert_eq!(side.position[1][0], 1.0);
        // Out of order, twice, or not a candidate: the record is named.
        assert_eq!(side.update(&[record(9, 3.0), record(7, 3.0)]), Err(7));
        assert_eq!(side.update(&[record(7, 3.0), record(7, 3.0)]), Err(7));
        assert_eq!(side.update(&[record(5, 3.0)]), Err(5));
        side.push(&record(11, 4.0));
        side.update(&[record(11, 4.5)])
            .expect("an adopted candidate");
        assert_eq!((side.ids.len(), side.position[3][0]), (4, 4.5));
    }

    #[test]
    fn an_advance_lists_the_slaves_the_freed_and_the_forced_in_candidate_order() {
        let side = ParticleSide::new(&[
            record(4, 0.0),
            record(7, 1.0),
            record(9, 2.0),
            record(12, 3.0),
        ]);
        let slaves = BTreeMap::from([(3, [0.0, 0.0, 5.0])]);
        // Candidate 0 was freed this step and is pushed, candidate 1 has no force,
        // candidate 2 has one.
        let force = [[0.0, 0.0, -2.0], [0.0; 3], [0.5, 0.0, 0.0], [0.0; 3]];
        let records = side.advance_records(&slaves, &force, &[0]);
        let ids: Vec<u64> = records.iter().map(|r| r.id).collect();
        assert_eq!(ids, [4, 9, 12]);
        assert_eq!((records[0].mass, records[0].force), (1.0, [0.0, 0.0, -2.0]));
        assert_eq!((records[1].mass, records[1].force), (0.0, [0.5, 0.0, 0.0]));
        assert_eq!(
            (records[2].mass, records[2].velocity),
            (0.0, [0.0, 0.0, 5.0])
        );
        assert!(
            side.advance_records(&BTreeMap::new(), &[[0.0; 3]; 4], &[])
                .is_empty()
        );
    }
}
