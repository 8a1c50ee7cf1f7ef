//! Interface mapping between particles and structure faces, all in the coupler (the
//! solvers only expose records): tied slaves, bonded penalty ties and penalty contact.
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
    #[error(
        "interfaces[{interface}]: slave particle {id} at ({:.6}, {:.6}, {:.6}) m has no master face of `{segments}` within {tolerance:.3e} m (nearest {nearest})",
        position[0], position[1], position[2]
    )]
    NoMaster {
        interface: usize,
        id: u64,
        position: Vec3,
        segments: String,
        tolerance: f64,
        nearest: String,
    },
    #[error("interfaces[{interface}]: {message}")]
    Invalid { interface: usize, message: String },
}

/// A slave fixed to a face at parametric coordinates (ξ, η).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Attachment {
    pub particle: usize,
    /// The face (index into its interface's faces).
    pub face: usize,
    pub nodes: [usize; 4],
    pub weights: [f64; 4],
    /// Slave position minus its projection point at set-up (m), kept by the bonded tie.
    pub offset: Vec3,
}

/// Face corners by node index.
#[derive(Clone, Debug)]
pub struct Faces {
    pub nodes: Vec<[usize; 4]>,
}

impl Faces {
    pub fn corners(&self, f: usize, positions: &[Vec3]) -> [Vec3; 4] {
        self.nodes[f].map(|n| positions[n])
    }
}

/// The master side of an interface: its faces, where their nodes are, and the name of
/// the segment set they came from (for messages).
#[derive(Clone, Copy, Debug)]
pub struct Masters<'a> {
    pub segments: &'a str,
    pub faces: &'a Faces,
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

/// Tied interface: the slaves' mass and forces go to the master nodes by the shape
/// functions, and the master-node velocities come back to the slaves. With one dt for
/// both solvers this is the monolithic central-difference update of the joined body.
#[derive(Clone, Debug)]
pub struct Tied {
    pub slaves: Vec<Attachment>,
}

impl Tied {
    /// mₐ += Σₛ Nₐ(ξₛ) mₛ, once before step 0.
    pub fn add_mass(&self, particle_mass: &[f64], node_mass: &mut [f64]) {
        for s in &self.slaves {
            for a in 0..4 {
                node_mass[s.nodes[a]] += s.weights[a] * particle_mass[s.particle];
            }
        }
    }

    /// Fₐ += Σₛ Nₐ fₛ with fₛ the slave's own SPH force at tⁿ.
    pub fn add_forces(&self, particle_force: &[Vec3], node_force: &mut [Vec3]) {
        for s in &self.slaves {
            let f = particle_force[s.particle];
            for a in 0..4 {
                for k in 0..3 {
                    node_force[s.nodes[a]][k] += s.weights[a] * f[k];
                }
            }
        }
    }

    /// vₛ = Σₐ Nₐ vₐ^{n+½}, the slaves' prescribed velocities.
    pub fn slave_velocities(&self, node_velocity: &[Vec3]) -> Vec<(usize, Vec3)> {
        self.slaves
            .iter()
            .map(|s| {
                let mut v = [0.0; 3];
                for a in 0..4 {
                    for k in 0..3 {
                        v[k] += s.weights[a] * node_velocity[s.nodes[a]][k];
                    }
                }
                (s.particle, v)
            })
            .collect()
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
    pub particle_position: &'a [Vec3],
    pub particle_velocity: &'a [Vec3],
    pub particle_mass: &'a [f64],
    pub node_position: &'a [Vec3],
    pub node_velocity: &'a [Vec3],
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
    pub slaves: Vec<Attachment>,
    pub stiffness_scale: f64,
    pub damping: f64,
    /// Per face of the interface: on the structure's surface now.
    pub on_surface: Vec<bool>,
    /// Per slave: released (its face left the surface).
    pub released: Vec<bool>,
}

impl Bonded {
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
/// ([`over_the_face`]). A particle beside a free edge, level with the face (the rim of a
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
    pub particles: Vec<usize>,
    pub faces: Faces,
    /// Per face: on the structure's surface now.
    pub on_surface: Vec<bool>,
    /// Particle half-extent (m): contact starts when the centre is this close.
    pub thickness: f64,
    pub stiffness_scale: f64,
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
mod tests {
    use super::*;

    fn square() -> (Faces, Vec<Vec3>) {
        (
            Faces {
                nodes: vec![[0, 1, 2, 3]],
            },
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 1.0, 0.0],
            ],
        )
    }

    /// Contact of `particles` with the unit square, thickness 0.1 m, k = 1e5 N/m for a
    /// 1 kg particle at dt = 1 ms against the rigid square; the particles `engaged`
    /// came in from the outside, their springs unloaded at the layer's edge.
    fn square_contact(particles: usize, engaged: &[usize]) -> (Contact, Vec<Vec3>) {
        let (faces, x) = square();
        let contact = Contact {
            particles: (0..particles).collect(),
            on_surface: vec![true; faces.nodes.len()],
            faces,
            thickness: 0.1,
            stiffness_scale: 0.1,
            damping: 0.0,
            engaged: engaged
                .iter()
                .map(|&i| {
                    let e = Engagement {
                        stiffness: 1e5,
                        face: 0,
                        stored: 0.0,
                        free_gap: 0.0,
                    };
                    (i, e)
                })
                .collect(),
        };
        (contact, x)
    }

    /// Contact forces on 1 kg particles at rest at `positions` against the rigid square,
    /// at dt = 1 ms.
    fn push(contact: &mut Contact, x: &[Vec3], positions: &[Vec3]) -> (Vec<Vec3>, PenaltyStep) {
        push_at(contact, x, positions, 1e-3, [f64::INFINITY; 4])
    }

    /// As [`push`], at step `dt` with the square's nodes of mass `node_mass`.
    fn push_at(
        contact: &mut Contact,
        x: &[Vec3],
        positions: &[Vec3],
        dt: f64,
        node_mass: [f64; 4],
    ) -> (Vec<Vec3>, PenaltyStep) {
        let n = positions.len();
        let state = State {
            particle_position: positions,
            particle_velocity: &vec![[0.0; 3]; n],
            particle_mass: &vec![1.0; n],
            node_position: x,
            node_velocity: &[[0.0; 3]; 4],
            node_mass: &node_mass,
        };
        let mut fp = vec![[0.0; 3]; n];
        let mut fnode = vec![[0.0; 3]; 4];
        let step = contact.add_forces(dt, &state, &mut fp, &mut fnode);
        (fp, step)
    }

    #[test]
    fn tied_mapping_conserves_mass_and_force_and_interpolates_velocity() {
        let (faces, x) = square();
        let p = vec![[0.25, 0.6, 0.05], [0.9, 0.1, 0.05]];
        let masters = Masters {
            segments: "s",
            faces: &faces,
            node_positions: &x,
        };
        let tied = Tied {
            slaves: attach(0, &[0, 1], &[7, 8], &p, masters, 0.1).unwrap(),
        };
        let mut m = vec![0.0; 4];
        tied.add_mass(&[2.0, 3.0], &mut m);
        assert!((m.iter().sum::<f64>() - 5.0).abs() < 1e-15);
        let mut f = vec![[0.0; 3]; 4];
        tied.add_forces(&[[1.0, 2.0, 3.0], [-4.0, 0.5, 1.0]], &mut f);
        for k in 0..3 {
            let total: f64 = f.iter().map(|v| v[k]).sum();
            assert!((total - [-3.0, 2.5, 4.0][k]).abs() < 1e-14);
        }
        // A rigid translation of the face moves every slave with it.
        let v = tied.slave_velocities(&[[1.0, -2.0, 0.5]; 4]);
        for (_, vs) in v {
            for k in 0..3 {
                assert!((vs[k] - [1.0, -2.0, 0.5][k]).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn a_slave_without_a_face_in_reach_is_refused_with_its_id() {
        let (faces, x) = square();
        let masters = Masters {
            segments: "bar.zmin",
            faces: &faces,
            node_positions: &x,
        };
        let err = attach(2, &[0], &[42], &[[0.5, 0.5, 0.3]], masters, 0.1)
            .unwrap_err()
            .to_string();
        assert!(err.contains("interfaces[2]") && err.contains("42") && err.contains("bar.zmin"));
    }

    #[test]
    fn only_a_particle_over_the_face_is_in_contact_not_one_beside_its_edge() {
        // Particles 1 and 2 came in from the outside.
        let (mut contact, x) = square_contact(4, &[1, 2]);
        // Beside the edge x = 1 level with the face; just beyond the edge above it;
        // behind the face's inside (an overshoot of the contact layer); beside the edge
        // below the face.
        let (fp, step) = push(
            &mut contact,
            &x,
            &[
                [1.05, 0.5, 0.0],
                [1.02, 0.5, 0.05],
                [0.5, 0.5, -0.02],
                [1.03, 0.5, -0.02],
            ],
        );
        assert_eq!(step.pairs, 2);
        assert_eq!(fp[0], [0.0; 3]);
        assert_eq!(fp[3], [0.0; 3]);
        // k = 1e5 N/m: gap 0.05 m over the edge, 0.12 m behind the inside.
        assert!((fp[1][2] - 5e3).abs() < 1e-9, "{:?}", fp[1]);
        assert!((fp[2][2] - 1.2e4).abs() < 1e-9, "{:?}", fp[2]);
        assert!((step.max_gap - 0.12).abs() < 1e-12);
    }

    #[test]
    fn a_particle_behind_a_face_is_pushed_only_if_it_came_from_the_outside() {
        let (mut contact, x) = square_contact(2, &[]);
        let mut forces = |positions: &[Vec3]| push(&mut contact, &x, positions).0;
        // Particle 0 enters the layer from the front, at its edge, and goes on in;
        // particle 1 appears behind the face.
        let fp = forces(&[[0.5, 0.5, 0.1], [0.3, 0.3, -0.05]]);
        assert_eq!(fp, vec![[0.0; 3]; 2]);
        let fp = forces(&[[0.5, 0.5, 0.05], [0.3, 0.3, -0.05]]);
        assert!(fp[0][2] > 0.0 && fp[1] == [0.0; 3], "{fp:?}");
        // Particle 0 overshoots the face: still pushed, by its whole gap.
        let fp = forces(&[[0.5, 0.5, -0.01], [0.3, 0.3, -0.05]]);
        assert!(
            (fp[0][2] - 1.1e4).abs() < 1e-9 && fp[1] == [0.0; 3],
            "{fp:?}"
        );
        // Once out of the layer (through the back), it is free; back in from behind,
        // it is not pushed.
        let fp = forces(&[[0.5, 0.5, -0.3], [0.3, 0.3, -0.05]]);
        assert_eq!(fp, vec![[0.0; 3]; 2]);
        let fp = forces(&[[0.5, 0.5, -0.05], [0.3, 0.3, -0.05]]);
        assert_eq!(fp, vec![[0.0; 3]; 2]);
    }

    #[test]
    fn a_spring_found_inside_the_layer_starts_unloaded_and_never_pulls() {
        let (mut contact, x) = square_contact(1, &[]);
        let mut at = |z: f64| push(&mut contact, &x, &[[0.5, 0.5, z]]);
        // Found 0.05 m inside the layer: no force, nothing stored.
        let (fp, step) = at(0.05);
        assert_eq!((fp[0], step.pairs, step.stored), ([0.0; 3], 1, 0.0));
        // 0.01 m deeper: k = 1e5 N/m on the 0.01 m beyond.
        let (fp, step) = at(0.04);
        assert!((fp[0][2] - 1e3).abs() < 1e-9, "{fp:?}");
        assert!((step.stored - 5.0).abs() < 1e-9);
        // Backing out to 0.07 m: unloaded again, and the spring's zero follows it, so
        // going back to 0.06 m pushes on 0.01 m only.
        let (fp, step) = at(0.07);
        assert_eq!((fp[0], step.stored), ([0.0; 3], 0.0));
        let (fp, _) = at(0.06);
        assert!((fp[0][2] - 1e3).abs() < 1e-9, "{fp:?}");
    }

    #[test]
    fn a_spring_keeps_the_stiffness_it_engaged_with_when_the_step_shrinks() {
        let (mut contact, x) = square_contact(1, &[0]);
        // k = 0.1 · 1 kg / (1 ms)² = 1e5 N/m at engagement, gap 0.05 m.
        let (fp, step) = push(&mut contact, &x, &[[0.5, 0.5, 0.05]]);
        assert!((fp[0][2] - 5e3).abs() < 1e-9, "{fp:?}");
        assert!((step.stored - 125.0).abs() < 1e-9);
        // Gap 0.06 m at another step.
        let mut deeper_at = |dt: f64| {
            push_at(
                &mut contact,
                &x,
                &[[0.5, 0.5, 0.04]],
                dt,
                [f64::INFINITY; 4],
            )
        };
        // Half the step: k would be four times larger if it followed dt.
        let (fp, step) = deeper_at(0.5e-3);
        assert!((fp[0][2] - 6e3).abs() < 1e-9, "{fp:?}");
        assert!((step.stored - 180.0).abs() < 1e-9);
        // Ten times the step: held at m*/dt² = 1e4 N/m (ω dt = 1).
        let (fp, _) = deeper_at(1e-2);
        assert!((fp[0][2] - 6e2).abs() < 1e-9, "{fp:?}");
    }

    #[test]
    fn the_springs_on_a_face_that_went_away_are_released_into_the_account() {
        let heavy = [1e30; 4];
        // The face goes away: the structure reports its element gone, or a corner node
        // lost its mass. The energy its spring held is booked, the particle is free.
        let goes_away = |report_gone: bool, node_mass: [f64; 4]| {
            let (mut contact, x) = square_contact(1, &[0]);
            let (_, step) = push_at(&mut contact, &x, &[[0.5, 0.5, 0.04]], 1e-3, heavy);
            assert_eq!(step.released, 0.0);
            let held = step.stored;
            assert!(held > 0.0);
            contact.on_surface[0] = !report_gone;
            let (fp, step) = push_at(&mut contact, &x, &[[0.5, 0.5, 0.03]], 1e-3, node_mass);
            assert_eq!(fp, vec![[0.0; 3]]);
            assert_eq!((step.pairs, step.stored), (0, 0.0));
            assert!((step.released - held).abs() <= 1e-12 * held);
            assert!(contact.engaged.is_empty());
            // Booked once: the next step releases nothing.
            let (_, step) = push_at(&mut contact, &x, &[[0.5, 0.5, 0.03]], 1e-3, node_mass);
            assert_eq!(step.released, 0.0);
        };
        goes_away(true, heavy);
        goes_away(false, [1e30, 0.0, 1e30, 1e30]);
    }

    #[test]
    fn a_bond_whose_face_leaves_the_surface_is_released_with_its_energy_booked_once() {
        let (faces, x) = square();
        let mut bonded = Bonded {
            slaves: vec![Attachment {
                particle: 0,
                face: 0,
                nodes: faces.nodes[0],
                weights: shape(0.0, 0.0),
                offset: [0.0; 3],
            }],
            stiffness_scale: 0.1,
            damping: 0.0,
            on_surface: vec![true],
            released: vec![false],
        };
        let pull = |bonded: &mut Bonded| {
            let state = State {
                particle_position: &[[0.5, 0.5, 0.01]],
                particle_velocity: &[[0.0; 3]],
                particle_mass: &[1.0],
                node_position: &x,
                node_velocity: &[[0.0; 3]; 4],
                node_mass: &[f64::INFINITY; 4],
            };
            let mut fp = vec![[0.0; 3]];
            let mut fnode = vec![[0.0; 3]; 4];
            let step = bonded.add_forces(1e-3, &state, &mut fp, &mut fnode);
            (fp[0], step)
        };
        // k = 0.1 · 1 kg / (1 ms)² = 1e5 N/m on a 0.01 m stretch.
        let (f, step) = pull(&mut bonded);
        assert!((f[2] + 1e3).abs() < 1e-9, "{f:?}");
        assert_eq!((step.pairs, step.released), (1, 0.0));
        // The element under the face turned into particles: the slave is free, and the
        // 5 J its spring held are booked once.
        bonded.on_surface[0] = false;
        let (f, step) = pull(&mut bonded);
        assert_eq!((f, step.pairs), ([0.0; 3], 0));
        assert!((step.released - 5.0).abs() < 1e-9, "{step:?}");
        let (f, step) = pull(&mut bonded);
        assert_eq!((f, step.pairs, step.released), ([0.0; 3], 0, 0.0));
        assert_eq!(bonded.released, vec![true]);
    }

    #[test]
    fn a_face_off_the_surface_takes_contact_only_once_uncovered() {
        let (mut contact, x) = square_contact(1, &[]);
        contact.on_surface[0] = false;
        let inside = [[0.5, 0.5, 0.06]];
        let (fp, step) = push(&mut contact, &x, &inside);
        assert_eq!((fp, step.pairs), (vec![[0.0; 3]], 0));
        assert!(contact.engaged.is_empty());
        // The element across has gone: the face is the crater's wall now, and the
        // particle already inside its layer meets it unloaded.
        contact.on_surface[0] = true;
        let (fp, step) = push(&mut contact, &x, &inside);
        assert_eq!((fp, step.pairs, step.stored), (vec![[0.0; 3]], 1, 0.0));
        let (fp, _) = push(&mut contact, &x, &[[0.5, 0.5, 0.05]]);
        assert!((fp[0][2] - 1e3).abs() < 1e-9, "{fp:?}");
    }

    #[test]
    fn contact_forces_are_equal_and_opposite_and_push_out() {
        let (mut contact, x) = square_contact(1, &[0]);
        let state = State {
            particle_position: &[[0.5, 0.5, 0.05]],
            particle_velocity: &[[0.0, 0.0, -1.0]],
            particle_mass: &[1.0],
            node_position: &x,
            node_velocity: &[[0.0; 3]; 4],
            node_mass: &[f64::INFINITY; 4],
        };
        let mut fp = vec![[0.0; 3]];
        let mut fnode = vec![[0.0; 3]; 4];
        let step = contact.add_forces(1e-3, &state, &mut fp, &mut fnode);
        assert_eq!(step.pairs, 1);
        assert!((step.max_gap - 0.05).abs() < 1e-15);
        assert!(fp[0][2] > 0.0);
        // k = 0.1 · 1 / 1e-6 = 1e5 N/m, times 0.05 m.
        assert!((fp[0][2] - 5e3).abs() < 1e-9);
        for k in 0..3 {
            let total: f64 = fnode.iter().map(|f| f[k]).sum::<f64>() + fp[0][k];
            assert!(total.abs() < 1e-12);
        }
    }
}
