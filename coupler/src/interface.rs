//! Interface mapping between particles and structure faces, all in the coupler (the
//! solvers only expose records): tied slaves (a conservative mapping of forces and a
//! consistent mapping of kinematics, [`Tied`]), bonded penalty ties and penalty contact.
//!
//! Indices: `particle` indexes the particle participant's candidate records, `node`
//! the structure's interface node records, both in the order of their `Interface`
//! messages (ascending id).
use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::geometry::{FaceGrid, Projection, Vec3, area, dot, norm, project, shape, sub};

/// Why an interface cannot be set up.
#[derive(Debug, thiserror::Error)]
pub enum InterfaceError {
    /// A slave particle has no master face within the interface's tolerance.
    #[error(
        "interfaces[{interface}]: slave particle {id} at ({:.6}, {:.6}, {:.6}) m has no master face of `{segments}` within {tolerance:.3e} m (nearest {nearest})",
        position[0], position[1], position[2]
    )]
    NoMaster {
        /// Index of the interface in the case's `interfaces`.
        interface: usize,
        /// Id of the slave particle.
        id: u64,
        /// Position of the slave particle (m).
        position: Vec3,
        /// Name of the segment set the master faces come from.
        segments: String,
        /// Largest distance from a slave to its master face (m).
        tolerance: f64,
        /// Distance to the nearest face of the set, as text (`"… m away"`).
        nearest: String,
    },
    /// The interface cannot be set up: `message` says why.
    #[error("interfaces[{interface}]: {message}")]
    Invalid {
        /// Index of the interface in the case's `interfaces`.
        interface: usize,
        /// What is wrong with it.
        message: String,
    },
}

/// A slave fixed to a face at parametric coordinates (ξ, η).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attachment {
    /// Index of the slave in the particle participant's candidate records.
    pub particle: usize,
    /// The face (index into its interface's faces).
    pub face: usize,
    /// The face's four corner nodes (indices into the structure's interface nodes).
    pub nodes: [usize; 4],
    /// Shape functions Nₐ(ξ, η) of the corners at the projection point (–, sum 1).
    pub weights: [f64; 4],
    /// Slave position minus its projection point at set-up (m), kept by the bonded tie.
    pub offset: Vec3,
}

/// Face corners by node index.
#[derive(Clone, Debug)]
pub struct Faces {
    /// Per face, its four corner nodes (indices into the structure's interface nodes),
    /// counter-clockwise seen from outside.
    pub nodes: Vec<[usize; 4]>,
}

impl Faces {
    /// The corner positions of face `f` (m), looked up in `positions` by node index.
    pub fn corners(&self, f: usize, positions: &[Vec3]) -> [Vec3; 4] {
        self.nodes[f].map(|n| positions[n])
    }
}

/// The master side of an interface: its faces, where their nodes are, and the name of
/// the segment set they came from (for messages).
#[derive(Clone, Copy, Debug)]
pub struct Masters<'a> {
    /// Name of the segment set the faces come from.
    pub segments: &'a str,
    /// The master faces.
    pub faces: &'a Faces,
    /// Positions of the structure's interface nodes (m).
    pub node_positions: &'a [Vec3],
}

/// Projects every particle of `slaves` onto its nearest face within `tolerance`.
pub fn attach(
    interface: usize,
    slaves: &[usize],
    particle_ids: &[u64],
    particle_positions: &[Vec3],
    masters: Masters<'_>,
    tolerance: f64,
) -> Result<Vec<Attachment>, InterfaceError> {
    let Masters {
        segments,
        faces,
        node_positions,
    } = masters;
    if faces.nodes.is_empty() {
        return Err(InterfaceError::Invalid {
            interface,
            message: format!("the segment set `{segments}` has no faces"),
        });
    }
    let corners: Vec<[Vec3; 4]> = (0..faces.nodes.len())
        .map(|f| faces.corners(f, node_positions))
        .collect();
    let grid = FaceGrid::new(&corners, tolerance);
    let mut out = Vec::with_capacity(slaves.len());
    for &s in slaves {
        let p = particle_positions[s];
        let best = grid
            .near(p)
            .iter()
            .map(|&f| (f as usize, project(&corners[f as usize], p)))
            .min_by(|a, b| a.1.distance.total_cmp(&b.1.distance).then(a.0.cmp(&b.0)));
        match best {
            Some((f, pr)) if pr.distance <= tolerance => out.push(Attachment {
                particle: s,
                face: f,
                nodes: faces.nodes[f],
                weights: shape(pr.xi, pr.eta),
                offset: sub(p, pr.point),
            }),
            _ => {
                let nearest = corners
                    .iter()
                    .map(|c| project(c, p).distance)
                    .fold(f64::INFINITY, f64::min);
                return Err(InterfaceError::NoMaster {
                    interface,
                    id: particle_ids[s],
                    position: p,
                    segments: segments.to_owned(),
                    tolerance,
                    nearest: format!("{nearest:.3e} m away"),
                });
            }
        }
    }
    Ok(out)
}

/// Tied interface: a conservative mapping of forces and a consistent mapping of
/// kinematics between the slaves and the master nodes of their faces, both by the
/// face's shape functions Nₐ(ξₛ, ηₛ) at the slave's projection point.
///
/// - Forces (and mass) go conservatively from the slaves to the master nodes,
///   Fₐ = Σₛ Nₐ fₛ ([`add_forces`](Self::add_forces), [`add_mass`](Self::add_mass)):
///   the transpose of the kinematic map, so the total force and the work
///   Σₐ Fₐ·vₐ = Σₛ fₛ·vₛ are the same on both sides (Σₐ Nₐ = 1).
/// - Kinematics come back consistently from the master nodes to the slaves,
///   vₛ = Σₐ Nₐ vₐ ([`slave_velocities`](Self::slave_velocities)): a slave moves with
///   the point of the face it is tied to.
///
/// With one dt for both solvers this is the monolithic central-difference update of
/// the joined body.
///
/// The tie follows the structure's boundary: when a slave's face leaves the surface (the
/// element under it erodes, or the hybrid zone turns it into particles) the slave is
/// released for good ([`release`](Self::release)): its mass Nₐ mₛ comes off the master
/// nodes and it goes on as a free particle at its last velocity vₛ = Σₐ Nₐ vₐ, which
/// keeps the momentum exactly.
#[derive(Clone, Debug)]
pub struct Tied {
    /// The tied slaves and where they attach.
    pub slaves: Vec<Attachment>,
    /// Per face of the interface: on the structure's surface now.
    pub on_surface: Vec<bool>,
    /// Per slave: released (its face left the surface).
    pub released: Vec<bool>,
}

/// A tied slave let go by [`Tied::release`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Release {
    /// Particle index.
    pub particle: usize,
    /// Kinetic energy the release takes out of the joined body (J):
    /// ½ mₛ (Σₐ Nₐ |vₐ|² − |Σₐ Nₐ vₐ|²) ≥ 0, the motion of the face's nodes relative to
    /// the slave point that the slave's share of their mass carried. The free particle
    /// keeps ½ mₛ |vₛ|² of the ½ mₛ Σₐ Nₐ |vₐ|² the nodes lose.
    pub kinetic_loss: f64,
}

impl Tied {
    /// A tie of `slaves` on `faces` faces, all on the surface, none released.
    pub fn new(slaves: Vec<Attachment>, faces: usize) -> Self {
        Self {
            released: vec![false; slaves.len()],
            on_surface: vec![true; faces],
            slaves,
        }
    }

    /// mₐ += Σₛ Nₐ(ξₛ) mₛ over the slaves not released.
    pub fn add_mass(&self, particle_mass: &[f64], node_mass: &mut [f64]) {
        for s in self.held() {
            for a in 0..4 {
                node_mass[s.nodes[a]] += s.weights[a] * particle_mass[s.particle];
            }
        }
    }

    /// The conservative mapping of forces: Fₐ += Σₛ Nₐ fₛ over the held slaves, with fₛ
    /// the slave's force at tⁿ (its own SPH force, or a penalty force on it).
    pub fn add_forces(&self, particle_force: &[Vec3], node_force: &mut [Vec3]) {
        for s in self.held() {
            let f = particle_force[s.particle];
            for a in 0..4 {
                for k in 0..3 {
                    node_force[s.nodes[a]][k] += s.weights[a] * f[k];
                }
            }
        }
    }

    /// The consistent mapping of kinematics: vₛ = Σₐ Nₐ vₐ^{n+½}, the held slaves'
    /// prescribed velocities.
    pub fn slave_velocities(&self, node_velocity: &[Vec3]) -> Vec<(usize, Vec3)> {
        self.held()
            .map(|s| (s.particle, interpolate(s, node_velocity)))
            .collect()
    }

    /// Releases the slaves whose face left the surface: their mass share Nₐ mₛ goes
    /// into `node_mass_off` (kg, to take off the nodes), and each released slave is
    /// returned with the kinetic energy its release takes (at the node velocities
    /// `node_velocity`, v^{n−½}, which its own velocity interpolates).
    pub fn release(
        &mut self,
        particle_mass: &[f64],
        node_velocity: &[Vec3],
        node_mass_off: &mut [f64],
    ) -> Vec<Release> {
        let mut out = Vec::new();
        for (s, released) in self.slaves.iter().zip(&mut self.released) {
            if *released || self.on_surface[s.face] {
                continue;
            }
            *released = true;
            let m = particle_mass[s.particle];
            let mut nodes_kinetic = 0.0;
            for a in 0..4 {
                node_mass_off[s.nodes[a]] += s.weights[a] * m;
                let v = node_velocity[s.nodes[a]];
                nodes_kinetic += s.weights[a] * dot(v, v);
            }
            let v = interpolate(s, node_velocity);
            out.push(Release {
                particle: s.particle,
                kinetic_loss: (0.5 * m * (nodes_kinetic - dot(v, v))).max(0.0),
            });
        }
        out
    }

    /// The slaves still held.
    fn held(&self) -> impl Iterator<Item = &Attachment> {
        self.slaves
            .iter()
            .zip(&self.released)
            .filter(|&(_, &released)| !released)
            .map(|(s, _)| s)
    }
}

/// The reduced mass m* of particle and face point (the particle's for a rigid face, of
/// infinite mass) (kg).
fn reduced_mass(particle_mass: f64, face_mass: f64) -> f64 {
    if face_mass.is_finite() {
        particle_mass * face_mass / (particle_mass + face_mass)
    } else {
        particle_mass
    }
}

/// Penalty spring constants for one step: k = scale · m* / dt², so the spring's
/// ω dt = √scale stays far inside the central-difference limit 2; c = 2ζ √(k m*).
fn spring(scale: f64, damping: f64, dt: f64, particle_mass: f64, face_mass: f64) -> (f64, f64) {
    let reduced = reduced_mass(particle_mass, face_mass);
    let k = scale * reduced / (dt * dt);
    (k, 2.0 * damping * (k * reduced).sqrt())
}

/// Kinematics of both sides at tⁿ (positions) and t^{n−½} (velocities).
#[derive(Clone, Copy, Debug)]
pub struct State<'a> {
    /// Particle positions at tⁿ (m).
    pub particle_position: &'a [Vec3],
    /// Particle velocities at t^{n−½} (m/s).
    pub particle_velocity: &'a [Vec3],
    /// Particle masses (kg).
    pub particle_mass: &'a [f64],
    /// Interface node positions at tⁿ (m).
    pub node_position: &'a [Vec3],
    /// Interface node velocities at t^{n−½} (m/s).
    pub node_velocity: &'a [Vec3],
    /// Interface node masses (kg; 0 for a node of no live element).
    pub node_mass: &'a [f64],
}

/// What a penalty evaluation did, for the interface figures and metrics.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PenaltyStep {
    /// Particle–face pairs in contact (or bonded pairs).
    pub pairs: usize,
    /// Deepest penetration (contact) or largest stretch (bonded) this step (m).
    pub max_gap: f64,
    /// Energy stored in the springs at tⁿ, ½ k g² summed (J).
    pub stored: f64,
    /// Power of the dampers, c ġ² summed (W): their dissipation is this times dt.
    pub damping_power: f64,
    /// Energy of the springs whose face went away since the last step (J): what they
    /// held at their last evaluation, which no motion can give back.
    pub released: f64,
}

fn interpolate(s: &Attachment, values: &[Vec3]) -> Vec3 {
    let mut out = [0.0; 3];
    for a in 0..4 {
        for k in 0..3 {
            out[k] += s.weights[a] * values[s.nodes[a]][k];
        }
    }
    out
}

fn face_mass(s: &Attachment, node_mass: &[f64]) -> f64 {
    (0..4).map(|a| s.weights[a] * node_mass[s.nodes[a]]).sum()
}

/// Applies f to the particle and −Nₐ f to the face nodes: equal and opposite.
fn apply(s: &Attachment, f: Vec3, particle_force: &mut [Vec3], node_force: &mut [Vec3]) {
    for k in 0..3 {
        particle_force[s.particle][k] += f[k];
    }
    for a in 0..4 {
        for k in 0..3 {
            node_force[s.nodes[a]][k] -= s.weights[a] * f[k];
        }
    }
}

/// Bonded penalty tie: each slave is held to its projection point (plus its set-up
/// offset) by a damped spring in every direction.
///
/// The tie follows the structure's boundary: when its face leaves the surface (the
/// element under it erodes, or the hybrid zone turns it into particles) the slave is
/// released for good, a free particle from then on, and the energy its spring held,
/// ½ k |d|² at that step, is booked as [`PenaltyStep::released`].
#[derive(Clone, Debug)]
pub struct Bonded {
    /// The bonded slaves, each with its set-up offset from its projection point.
    pub slaves: Vec<Attachment>,
    /// Penalty stiffness as a fraction of the step's stability limit (–):
    /// k = scale · m* / dt² with m* the reduced mass of particle and face point, so
    /// ω dt = √scale.
    pub stiffness_scale: f64,
    /// Damping as a fraction of critical damping of each spring (–): c = 2ζ √(k m*).
    pub damping: f64,
    /// Per face of the interface: on the structure's surface now.
    pub on_surface: Vec<bool>,
    /// Per slave: released (its face left the surface).
    pub released: Vec<bool>,
}

impl Bonded {
    /// Adds the bonded springs' forces at tⁿ: on each held slave f = −k d − c ḋ, with d
    /// its position minus its anchor Σₐ Nₐ xₐ minus its set-up offset and ḋ the relative
    /// velocity vₛ − Σₐ Nₐ vₐ, and −Nₐ f on the face's nodes (k and c from
    /// `stiffness_scale` and `damping` at this step's dt). A slave whose face left the
    /// surface is released instead and its spring's energy ½ k |d|² booked as
    /// [`PenaltyStep::released`]. Returns what the springs did this step.
    pub fn add_forces(
        &mut self,
        dt: f64,
        state: &State<'_>,
        particle_force: &mut [Vec3],
        node_force: &mut [Vec3],
    ) -> PenaltyStep {
        let mut step = PenaltyStep::default();
        for (s, released) in self.slaves.iter().zip(&mut self.released) {
            if *released {
                continue;
            }
            let (k, c) = spring(
                self.stiffness_scale,
                self.damping,
                dt,
                state.particle_mass[s.particle],
                face_mass(s, state.node_mass),
            );
            let anchor = interpolate(s, state.node_position);
            let stretch = sub(sub(state.particle_position[s.particle], anchor), s.offset);
            if !self.on_surface[s.face] {
                *released = true;
                step.released += 0.5 * k * dot(stretch, stretch);
                continue;
            }
            let rate = sub(
                state.particle_velocity[s.particle],
                interpolate(s, state.node_velocity),
            );
            let f = std::array::from_fn(|i| -k * stretch[i] - c * rate[i]);
            apply(s, f, particle_force, node_force);
            step.pairs += 1;
            step.max_gap = step.max_gap.max(norm(stretch));
            step.stored += 0.5 * k * dot(stretch, stretch);
            step.damping_power += c * dot(rate, rate);
        }
        step
    }
}

/// Node-to-surface penalty contact: a particle closer than `thickness` to the outer
/// side of a face (its lattice half-spacing, the particle's extent) is pushed out
/// along the face normal; no adhesion. Only faces on the structure's surface take
/// contact (`on_surface`, from the structure's report): a face whose elements have
/// gone (eroded, or turned into particles by the hybrid zone) is off it, and a latent
/// face inside the structure joins it when the element across has gone, so the surface
/// follows a crater's wall. A face with a corner node without mass takes no contact
/// either, which would push on a node that cannot answer.
///
/// The particle must lie over the face: its closest point is inside the face, or, where
/// that point is on the face's edge, the particle is at most 45° off the normal
/// (`over_the_face`). A particle beside a free edge, level with the face (the rim of a
/// crater whose elements eroded or turned into particles, the inner edge of an FE ring
/// round an SPH zone), is within `thickness` of that edge. Its normal gap would read
/// the full `thickness`, and the spring, stiff enough to stop a particle within the
/// contact layer, would throw it along the normal. On `hybrid-plate` such pairs stored
/// up to 7 J in a single step, against 51 J of impact energy.
///
/// A particle with its centre behind the face is pushed only if it entered the contact
/// layer from the outside and has stayed in it since (`engaged`): one that reaches the
/// back of a face from inside the structure (before the crater wall it crossed was
/// uncovered, or past the wall's edge) is not material arriving at the surface, and its
/// gap (up to twice the thickness) would again store energy no motion paid for.
///
/// A pair's spring stiffness is fixed when its particle engages, k = scale · m* / dt²
/// at that step, and kept until it leaves the layer. The stored energy ½ k g² is part
/// of the energy balance, and a stiffness that followed the step would change it with
/// no force doing work: when the impact shrinks the step (on `hybrid-plate` from 6.3 to
/// 2.9 ns while the first pairs load), k grows 4.7-fold under a compressed spring,
/// which then pushes back more than it took (+3.9 % of the impact energy in 8 steps).
/// With k fixed and the step shrinking, ω dt only falls; should the step grow past
/// 1/√scale times its engagement value, k is held at m*/dt² (ω dt = 1) for stability.
///
/// A spring starts unloaded at the gap g₀ its particle engages at, and pushes on the
/// compression g − g₀ beyond it; g₀ follows the particle when it backs out, so the
/// spring never pulls (the treatment of initial penetrations of LS-DYNA's contact
/// option IGNORE). A pair is found inside the layer, not at its edge: by the distance
/// its particle crossed in the step, and wholly when the face has just been uncovered
/// or the particle just made by a conversion. A spring loaded by its full gap at
/// engagement would hold ½ k g₀² that no force paid for; on `hybrid-plate`, where
/// conversions uncover the crater's wall under particles already against it, new
/// pairs held up to 0.2 J each, 2.9 J in all against 51 J of impact energy.
///
/// A face goes away when the element under it erodes or the hybrid zone turns it into
/// particles. The springs still pressing on it
/// held ½ k g² at their last evaluation, and nothing can take that back into motion: it
/// is booked as [`PenaltyStep::released`], as an eroded element's energy is booked as
/// eroded, and the particle is free. On `hybrid-plate` these springs held up to 0.54 J
/// at a conversion, against 51 J of impact energy.
#[derive(Clone, Debug)]
pub struct Contact {
    /// The particles (indices into the particle arrays) that may touch the faces.
    pub particles: Vec<usize>,
    /// The structure's faces that take contact.
    pub faces: Faces,
    /// Per face: on the structure's surface now.
    pub on_surface: Vec<bool>,
    /// Particle half-extent (m): contact starts when the centre is this close.
    pub thickness: f64,
    /// Penalty stiffness at engagement as a fraction of the step's stability limit (–):
    /// k = scale · m* / dt², with m* the reduced mass of particle and face point.
    pub stiffness_scale: f64,
    /// Damping as a fraction of critical damping of each spring (–): c = 2ζ √(k m*).
    pub damping: f64,
    /// The particles (indices into the particle arrays) that entered the contact layer
    /// from the outside of a face and have not left it since.
    pub engaged: BTreeMap<usize, Engagement>,
}

/// A particle's spring in a [`Contact`], from the step it entered the contact layer.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Engagement {
    /// Spring stiffness fixed at engagement (N/m).
    pub stiffness: f64,
    /// The face (index into the contact's faces) it pressed on at its last evaluation.
    pub face: usize,
    /// Energy the spring held at its last evaluation, ½ k (g − g₀)² (J).
    pub stored: f64,
    /// The gap g₀ at which the spring is unloaded (m, ≤ 0): the gap at engagement,
    /// following the particle as it backs out (see [`Contact`]).
    pub free_gap: f64,
}

impl Contact {
    /// Adds the contact forces at tⁿ: each particle within `thickness` of the outer side
    /// of a live face it lies over is pushed along the face normal n by
    /// max(0, −k (g − g₀) − c ġ), with g its gap to the contact layer (negative inside
    /// it), g₀ its spring's unloaded gap and ġ = (vₚ − Σₐ Nₐ vₐ)·n, and the face's nodes
    /// take −Nₐ times that force (see [`Contact`] for engagement, stiffness and
    /// release). Returns what the springs did this step.
    pub fn add_forces(
        &mut self,
        dt: f64,
        state: &State<'_>,
        particle_force: &mut [Vec3],
        node_force: &mut [Vec3],
    ) -> PenaltyStep {
        let alive = |f: usize| {
            self.on_surface[f]
                && self.faces.nodes[f]
                    .iter()
                    .all(|&n| state.node_mass[n] > 0.0)
        };
        let live: Vec<usize> = (0..self.faces.nodes.len()).filter(|&f| alive(f)).collect();
        let corners: Vec<[Vec3; 4]> = live
            .iter()
            .map(|&f| self.faces.corners(f, state.node_position))
            .collect();
        let mut step = PenaltyStep::default();
        self.engaged.retain(|_, e| {
            let kept = alive(e.face);
            if !kept {
                step.released += e.stored;
            }
            kept
        });
        if corners.is_empty() {
            return step;
        }
        let grid = FaceGrid::new(&corners, self.thickness);
        for &i in &self.particles {
            let p = state.particle_position[i];
            // The nearest face whose outer side the particle is within `thickness` of.
            let best = grid
                .near(p)
                .iter()
                .map(|&f| (f as usize, project(&corners[f as usize], p)))
                .filter(|(_, pr)| {
                    pr.distance <= self.thickness && over_the_face(p, pr, self.thickness)
                })
                .min_by(|a, b| a.1.distance.total_cmp(&b.1.distance).then(a.0.cmp(&b.0)));
            let Some((f, pr)) = best else {
                self.engaged.remove(&i);
                continue;
            };
            let along = dot(sub(p, pr.point), pr.normal);
            let s = Attachment {
                particle: i,
                face: live[f],
                nodes: self.faces.nodes[live[f]],
                weights: shape(pr.xi, pr.eta),
                offset: [0.0; 3],
            };
            let reduced = reduced_mass(state.particle_mass[i], face_mass(&s, state.node_mass));
            let gap = along - self.thickness;
            let engaged = if along > 0.0 {
                self.engaged.entry(i).or_insert(Engagement {
                    stiffness: self.stiffness_scale * reduced / (dt * dt),
                    face: live[f],
                    stored: 0.0,
                    free_gap: gap,
                })
            } else if let Some(e) = self.engaged.get_mut(&i) {
                e
            } else {
                continue;
            };
            engaged.free_gap = engaged.free_gap.max(gap);
            let compression = gap - engaged.free_gap;
            let k = engaged.stiffness.min(reduced / (dt * dt));
            engaged.face = live[f];
            engaged.stored = 0.5 * k * compression * compression;
            let c = 2.0 * self.damping * (k * reduced).sqrt();
            let rate = dot(
                sub(
                    state.particle_velocity[i],
                    interpolate(&s, state.node_velocity),
                ),
                pr.normal,
            );
            let magnitude = (-k * compression - c * rate).max(0.0);
            apply(
                &s,
                pr.normal.map(|n| magnitude * n),
                particle_force,
                node_force,
            );
            step.pairs += 1;
            step.max_gap = step.max_gap.max(-gap);
            step.stored += engaged.stored;
            if magnitude > 0.0 {
                step.damping_power += c * rate * rate;
            }
        }
        step
    }
}

/// Total area of the faces at `positions` (m²).
pub fn total_area(faces: &Faces, positions: &[Vec3]) -> f64 {
    (0..faces.nodes.len())
        .map(|f| area(&faces.corners(f, positions)))
        .sum()
}

/// Whether `p` lies over the face it projects onto as `pr`: the offset from the closest
/// point along the face (zero where that point is inside the face, up to round-off of
/// the projection, which `1e-3 · thickness` allows) is at most the offset along the
/// outward normal. So a particle beyond an edge counts within 45° of the normal, which
/// also covers the wedge over a convex fold between two faces up to 90°.
fn over_the_face(p: Vec3, pr: &Projection, thickness: f64) -> bool {
    let offset = sub(p, pr.point);
    let along = dot(offset, pr.normal);
    let lateral = norm(sub(offset, pr.normal.map(|n| n * along)));
    lateral <= (1e-3 * thickness).max(along)
}

#[cfg(test)]
mod tests;
