//! Unit tests of the interface mapping: tied, bonded and contact.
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

/// One 1 kg particle at `position` moving at `velocity` by the rigid square at rest
/// at `x`.
fn on_the_square<'a>(x: &'a [Vec3], position: &'a [Vec3], velocity: &'a [Vec3]) -> State<'a> {
    State {
        particle_position: position,
        particle_velocity: velocity,
        particle_mass: &[1.0],
        node_position: x,
        node_velocity: &[[0.0; 3]; 4],
        node_mass: &[f64::INFINITY; 4],
    }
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

/// Particles 0 and 1 (ids 7, 8) tied to the unit square, 0.05 m above it.
fn two_slaves_on_the_square() -> Tied {
    let (faces, x) = square();
    let p = vec![[0.25, 0.6, 0.05], [0.9, 0.1, 0.05]];
    let masters = Masters {
        segments: "s",
        faces: &faces,
        node_positions: &x,
    };
    Tied::new(attach(0, &[0, 1], &[7, 8], &p, masters, 0.1).unwrap(), 1)
}

#[test]
fn tied_mapping_conserves_mass_and_force_and_interpolates_velocity() {
    let tied = two_slaves_on_the_square();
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

/// Node velocities of a unit square face that stretches, shears and moves along z.
const STRETCHING: [Vec3; 4] = [
    [-1.0, 0.0, 2.0],
    [1.0, 0.5, 2.0],
    [1.5, 1.0, 3.0],
    [-0.5, 0.0, 4.0],
];

#[test]
fn a_released_slave_takes_its_mass_share_and_momentum_off_the_nodes_once() {
    let mass = [2.0, 3.0];
    let mut tied = two_slaves_on_the_square();
    let mut off = vec![0.0; 4];
    assert!(tied.release(&mass, &STRETCHING, &mut off).is_empty());
    assert_eq!(off, vec![0.0; 4], "nothing leaves while the face stands");
    let before = tied.slave_velocities(&STRETCHING);
    tied.on_surface[0] = false;
    let released = tied.release(&mass, &STRETCHING, &mut off);
    assert_eq!(
        released.iter().map(|r| r.particle).collect::<Vec<_>>(),
        vec![0, 1]
    );
    assert!((off.iter().sum::<f64>() - 5.0).abs() < 1e-15);
    // The nodes lose Σₐ offₐ vₐ of momentum; the free slaves carry mₛ vₛ of it.
    for k in 0..3 {
        let nodes: f64 = (0..4).map(|a| off[a] * STRETCHING[a][k]).sum();
        let slaves: f64 = before.iter().map(|&(i, v)| mass[i] * v[k]).sum();
        assert!(
            (nodes - slaves).abs() < 1e-14,
            "{k}: {nodes} against {slaves}"
        );
    }
    // The loss is the nodes' kinetic energy share less the free slaves'.
    let nodes: f64 = (0..4)
        .map(|a| 0.5 * off[a] * dot(STRETCHING[a], STRETCHING[a]))
        .sum();
    let slaves: f64 = before.iter().map(|&(i, v)| 0.5 * mass[i] * dot(v, v)).sum();
    let loss: f64 = released.iter().map(|r| r.kinetic_loss).sum();
    assert!(
        loss > 0.0 && (loss - (nodes - slaves)).abs() < 1e-13,
        "{loss}"
    );
    // Released for good: no mass, force or velocity any more, and no second release.
    assert!(tied.slave_velocities(&STRETCHING).is_empty());
    let mut m = vec![0.0; 4];
    tied.add_mass(&mass, &mut m);
    assert_eq!(m, vec![0.0; 4]);
    let mut again = vec![0.0; 4];
    assert!(tied.release(&mass, &STRETCHING, &mut again).is_empty());
    assert_eq!(again, vec![0.0; 4]);
}

#[test]
fn a_slave_released_from_a_rigidly_moving_face_takes_no_kinetic_energy() {
    let (faces, x) = square();
    let masters = Masters {
        segments: "s",
        faces: &faces,
        node_positions: &x,
    };
    let p = vec![[0.3, 0.7, 0.05]];
    let mut tied = Tied::new(attach(0, &[0], &[1], &p, masters, 0.1).unwrap(), 1);
    tied.on_surface[0] = false;
    let released = tied.release(&[2.0], &[[1.0, -2.0, 0.5]; 4], &mut [0.0; 4]);
    assert_eq!(released.len(), 1);
    assert!(released[0].kinetic_loss.abs() < 1e-14, "{:?}", released[0]);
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
        let state = on_the_square(&x, &[[0.5, 0.5, 0.01]], &[[0.0; 3]]);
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
    let state = on_the_square(&x, &[[0.5, 0.5, 0.05]], &[[0.0, 0.0, -1.0]]);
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
