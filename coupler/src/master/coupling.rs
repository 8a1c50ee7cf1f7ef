//! The interfaces of a coupled run, set up once from the partners' `Interface` records
//! and grown by the particles the hybrid zone adopts as contact candidates.
use std::collections::BTreeMap;
use std::ops::Range;

use hvi_case::LoadedCase;
use hvi_case::coupling::{Interface, MockPartner, PenaltyInterface, TiedInterface};
use hvi_protocol::Record;

use crate::interface::{Attachment, Bonded, Contact, Faces, InterfaceError, Masters, Tied, attach};
use crate::partner::CouplerError;
use crate::sides::{ParticleSide, StructureSide};

/// The interfaces of a run, set up once and grown by the hybrid zone's particles.
pub(super) struct Coupling {
    /// Tied interfaces: a conservative mapping of the slaves' forces onto the master
    /// nodes and a consistent mapping of the nodes' kinematics to the slaves.
    pub(super) tied: Vec<Tied>,
    pub(super) bonded: Vec<Bonded>,
    pub(super) contact: Vec<Contact>,
    /// Each tied interface's, bonded tie's and contact's faces among the structure's.
    pub(super) tied_faces: Vec<Range<usize>>,
    pub(super) bonded_faces: Vec<Range<usize>>,
    pub(super) contact_faces: Vec<Range<usize>>,
    /// Particle index → prescribed (tied slave).
    pub(super) prescribed: Vec<bool>,
}

/// Where the interfaces attach: the case and both sides at t = 0.
struct Sides<'a> {
    loaded: &'a LoadedCase,
    particles: &'a ParticleSide,
    structure: &'a StructureSide,
}

impl Sides<'_> {
    /// The face group of interface `i`.
    fn group(&self, i: usize) -> Result<&Faces, CouplerError> {
        self.structure.groups.get(i).ok_or_else(|| {
            CouplerError::Setup(format!(
                "the structure described {} face groups, the case has {} interfaces",
                self.structure.groups.len(),
                self.loaded.case.interfaces.len()
            ))
        })
    }

    /// The finest particle spacing of `parts` (every part when empty) (m).
    fn spacing(&self, parts: &[&str]) -> f64 {
        let loaded = self.loaded;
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

    /// Projects the particles `slaves` onto the faces of interface `i`'s group.
    fn attach(
        &self,
        i: usize,
        slaves: &[usize],
        segments: &str,
        tolerance: f64,
    ) -> Result<Vec<Attachment>, CouplerError> {
        let attached = attach(
            i,
            slaves,
            &self.particles.ids,
            &self.particles.position,
            Masters {
                segments,
                faces: self.group(i)?,
                node_positions: &self.structure.position,
            },
            tolerance,
        )?;
        Ok(attached)
    }
}

impl Coupling {
    /// The case's interfaces (and a load-history mock's load points) on the sides'
    /// t = 0 records.
    pub(super) fn set_up(
        loaded: &LoadedCase,
        particles: &ParticleSide,
        structure: &StructureSide,
    ) -> Result<Self, CouplerError> {
        let mut coupling = Self {
            tied: Vec::new(),
            bonded: Vec::new(),
            contact: Vec::new(),
            tied_faces: Vec::new(),
            bonded_faces: Vec::new(),
            contact_faces: Vec::new(),
            prescribed: vec![false; particles.ids.len()],
        };
        let sides = Sides {
            loaded,
            particles,
            structure,
        };
        for (i, interface) in loaded.case.interfaces.iter().enumerate() {
            match interface {
                Interface::Tied(tied) => coupling.add_tied(&sides, i, tied)?,
                Interface::Penalty(p) if p.bonded => coupling.add_bonded(&sides, i, p)?,
                Interface::Penalty(p) => coupling.add_contact(&sides, i, p)?,
            }
        }
        if let Some(MockPartner::LoadHistory(_)) = &loaded.case.mock {
            coupling.add_load_points(&sides)?;
        }
        Ok(coupling)
    }

    fn add_tied(
        &mut self,
        sides: &Sides<'_>,
        i: usize,
        tied: &TiedInterface,
    ) -> Result<(), CouplerError> {
        let spacing = sides.spacing(&[tied.sph_part.as_str()]);
        let tolerance = tied.tolerance.unwrap_or(0.75 * spacing);
        let slaves = sides.particles.inside(&tied.slaves);
        if slaves.is_empty() {
            return Err(InterfaceError::Invalid {
                interface: i,
                message: format!(
                    "no particle of `{}` lies inside `slaves` ({:?} .. {:?} m)",
                    tied.sph_part, tied.slaves.min, tied.slaves.max
                ),
            }
            .into());
        }
        let attached = sides.attach(i, &slaves, &tied.fe_segments, tolerance)?;
        for slave in &attached {
            if self.prescribed[slave.particle] {
                return Err(InterfaceError::Invalid {
                    interface: i,
                    message: format!(
                        "particle {} is already a slave of another interface",
                        sides.particles.ids[slave.particle]
                    ),
                }
                .into());
            }
            self.prescribed[slave.particle] = true;
        }
        self.tied
            .push(Tied::new(attached, sides.group(i)?.nodes.len()));
        self.tied_faces
            .push(sides.structure.group_ranges[i].clone());
        Ok(())
    }

    fn add_bonded(
        &mut self,
        sides: &Sides<'_>,
        i: usize,
        penalty: &PenaltyInterface,
    ) -> Result<(), CouplerError> {
        let parts: Vec<&str> = penalty.sph_parts.iter().map(String::as_str).collect();
        let spacing = sides.spacing(&parts);
        let slaves = penalty
            .slaves
            .as_ref()
            .map(|b| sides.particles.inside(b))
            .unwrap_or_default();
        let tolerance = penalty.tolerance.unwrap_or(0.75 * spacing);
        let attached = sides.attach(i, &slaves, &penalty.fe_segments, tolerance)?;
        self.bonded.push(Bonded {
            released: vec![false; attached.len()],
            slaves: attached,
            stiffness_scale: penalty.stiffness_scale,
            damping: penalty.damping,
            on_surface: vec![true; sides.group(i)?.nodes.len()],
        });
        self.bonded_faces
            .push(sides.structure.group_ranges[i].clone());
        Ok(())
    }

    fn add_contact(
        &mut self,
        sides: &Sides<'_>,
        i: usize,
        penalty: &PenaltyInterface,
    ) -> Result<(), CouplerError> {
        let parts: Vec<&str> = penalty.sph_parts.iter().map(String::as_str).collect();
        let spacing = sides.spacing(&parts);
        let faces = sides.group(i)?.clone();
        self.contact.push(Contact {
            particles: (0..sides.particles.ids.len()).collect(),
            on_surface: vec![true; faces.nodes.len()],
            faces,
            thickness: penalty.tolerance.unwrap_or(0.5 * spacing),
            stiffness_scale: penalty.stiffness_scale,
            damping: penalty.damping,
            engaged: BTreeMap::new(),
        });
        self.contact_faces
            .push(sides.structure.group_ranges[i].clone());
        Ok(())
    }

    /// A load-history mock's load points, tied to the face centres of the last group.
    fn add_load_points(&mut self, sides: &Sides<'_>) -> Result<(), CouplerError> {
        let structure = sides.structure;
        let faces = structure.groups.last().ok_or_else(|| {
            CouplerError::Setup("the structure described no faces for the load history".into())
        })?;
        let all: Vec<usize> = (0..sides.particles.ids.len()).collect();
        let size = structure
            .position
            .iter()
            .flat_map(|p| p.iter())
            .fold(0.0_f64, |m, c| m.max(c.abs()));
        let attached = attach(
            sides.loaded.case.interfaces.len(),
            &all,
            &sides.particles.ids,
            &sides.particles.position,
            Masters {
                segments: "mock.fe_segments",
                faces,
                node_positions: &structure.position,
            },
            1e-9 * size.max(1e-3),
        )?;
        for slave in &attached {
            self.prescribed[slave.particle] = true;
        }
        self.tied.push(Tied::new(attached, faces.nodes.len()));
        self.tied_faces
            .push(structure.group_ranges.last().cloned().unwrap_or_default());
        Ok(())
    }

    /// The `Couple` records for the particles: the ids of the tied slaves.
    pub(super) fn slave_records(&self, particles: &ParticleSide) -> Vec<Record> {
        (0..particles.ids.len())
            .filter(|&i| self.prescribed[i])
            .map(|i| Record {
                id: particles.ids[i],
                ..Record::default()
            })
            .collect()
    }

    /// The `Couple` records for the structure: the mass the tied slaves add to each
    /// master node, mₐ += Σₛ Nₐ mₛ, for the nodes that take some.
    pub(super) fn mass_records(
        &self,
        particles: &ParticleSide,
        structure: &StructureSide,
    ) -> Vec<Record> {
        let mut added = vec![0.0; structure.ids.len()];
        for tied in &self.tied {
            tied.add_mass(&particles.mass, &mut added);
        }
        (0..structure.ids.len())
            .filter(|&n| added[n] != 0.0)
            .map(|n| Record {
                id: structure.ids[n],
                mass: added[n],
                ..Record::default()
            })
            .collect()
    }

    /// A hybrid particle that became a candidate with the state of `record` (its part
    /// is in penalty contact): a free particle of every contact interface, like the
    /// candidates of the set-up.
    pub(super) fn adopt(&mut self, particles: &mut ParticleSide, record: &Record) {
        let index = particles.ids.len();
        particles.push(record);
        self.prescribed.push(false);
        for contact in &mut self.contact {
            contact.particles.push(index);
        }
    }

    /// Copies the structure's surface into each interface's faces: a face that left it
    /// releases its slaves and stops taking contact.
    pub(super) fn follow_surface(&mut self, structure: &StructureSide) {
        let on_surface = &structure.on_surface;
        for (tied, range) in self.tied.iter_mut().zip(&self.tied_faces) {
            tied.on_surface.copy_from_slice(&on_surface[range.clone()]);
        }
        for (bonded, range) in self.bonded.iter_mut().zip(&self.bonded_faces) {
            bonded
                .on_surface
                .copy_from_slice(&on_surface[range.clone()]);
        }
        for (contact, range) in self.contact.iter_mut().zip(&self.contact_faces) {
            contact
                .on_surface
                .copy_from_slice(&on_surface[range.clone()]);
        }
    }
}
