//! The two sides of the interface as the master sees them: the particle candidates'
//! and the structure's node arrays, updated from each report, and the structure's face
//! groups and surface.
use std::collections::HashMap;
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
            ids: records.iter().map(|r| r.id).collect(),
            mass: Vec::new(),
            position: Vec::new(),
            velocity: Vec::new(),
            force: Vec::new(),
        };
        s.update(records);
        s
    }

    pub(crate) fn update(&mut self, records: &[Record]) {
        self.mass = records.iter().map(|r| r.mass).collect();
        self.position = records.iter().map(|r| r.position).collect();
        self.velocity = records.iter().map(|r| r.velocity).collect();
        self.force = records.iter().map(|r| r.force).collect();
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
