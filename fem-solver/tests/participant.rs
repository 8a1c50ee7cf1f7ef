//! The FE solver driven through the coupling protocol's `Participant` trait: interface
//! description, added mass, external forces, checkpoint/restore.
use hvi_fem_solver::participant::FemParticipant;
use hvi_protocol::{Participant, Record, Summary};

fn participant() -> FemParticipant {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../cases/interface-pulse.toml");
    let loaded = hvi_case::load(std::path::Path::new(path), Some("coarse"), &[])
        .unwrap_or_else(|e| panic!("{e}"));
    FemParticipant::new(&loaded, 1, None).unwrap_or_else(|e| panic!("{e}"))
}

/// The participant coupled with twice each interface node's own mass added.
fn with_twice_its_mass_added() -> FemParticipant {
    let mut p = participant();
    let d = p.initialise().unwrap();
    let added: Vec<Record> = d
        .records
        .iter()
        .map(|r| Record {
            id: r.id,
            mass: 2.0 * r.mass,
            ..Record::default()
        })
        .collect();
    p.couple(&added).unwrap();
    p
}

/// A push along +z on every interface node, growing with the step (small enough to
/// keep the nodes below the speed guard's bound).
fn loads(nodes: &[Record], step: usize) -> Vec<Record> {
    nodes
        .iter()
        .map(|n| Record {
            id: n.id,
            force: [0.0, 0.0, 1.0 * (1 + step) as f64],
            ..Record::default()
        })
        .collect()
}

fn steps(p: &mut FemParticipant, from: usize, count: usize) -> Vec<(Vec<Record>, Summary)> {
    (from..from + count)
        .map(|k| {
            let report = p.prepare().unwrap();
            let a = p
                .advance(0.5 * report.dt, &loads(&report.records, k))
                .unwrap();
            (a.records, a.summary)
        })
        .collect()
}

#[test]
fn interface_is_the_named_segment_set_with_outward_faces() {
    let mut p = participant();
    let d = p.initialise().unwrap();
    // Coarse: 2 × 2 faces on z = 20 mm, 3 × 3 nodes.
    assert_eq!(d.faces.len(), 4);
    assert_eq!(d.face_groups, vec![4]);
    assert_eq!(d.records.len(), 9);
    let z: Vec<f64> = d.records.iter().map(|r| r.position[2]).collect();
    assert!(z.iter().all(|&z| (z - 20.0e-3).abs() < 1e-12), "{z:?}");
    let x = |id: u64| d.records.iter().find(|r| r.id == id).unwrap().position;
    for f in &d.faces {
        let [a, b, _, c] = f.map(x);
        let (u, v) = (
            [b[0] - a[0], b[1] - a[1], b[2] - a[2]],
            [c[0] - a[0], c[1] - a[1], c[2] - a[2]],
        );
        // The zmin face of the bar points to −z, towards the SPH side.
        assert!(u[0] * v[1] - u[1] * v[0] < 0.0);
    }
}

#[test]
fn external_forces_give_exactly_their_impulse_and_added_mass_slows_the_nodes() {
    let mut p = with_twice_its_mass_added();
    let mut dt_prev = 0.0;
    let mut impulse = 0.0;
    let mut momentum = 0.0;
    for k in 0..20 {
        let report = p.prepare().unwrap();
        // Nodes report their own mass plus what the slaves added.
        let n = report.records[0].id as usize;
        assert_eq!(report.records[0].mass, 3.0 * p.solver().nodal_masses()[n]);
        let dt = 0.5 * report.dt;
        let f = loads(&report.records, k);
        impulse += f.iter().map(|r| r.force[2]).sum::<f64>() * 0.5 * (dt_prev + dt);
        dt_prev = dt;
        momentum = p.advance(dt, &f).unwrap().summary.momentum[2];
    }
    assert!(
        (momentum - impulse).abs() <= 1e-12 * impulse,
        "{momentum} vs {impulse}"
    );
}

#[test]
fn restore_returns_to_the_checkpoint_bitwise() {
    let dir = std::env::temp_dir().join(format!("fem-participant-ckpt-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut p = participant();
    p.initialise().unwrap();
    steps(&mut p, 0, 5);
    p.checkpoint(&dir).unwrap();
    assert!(dir.join("checkpoint.bin").is_file());
    let first = steps(&mut p, 5, 6);
    p.restore(&dir).unwrap();
    let again = steps(&mut p, 5, 6);
    assert_eq!(first, again);
    // A fresh model of the case continues the same from the file.
    let mut q = participant();
    q.initialise().unwrap();
    q.restore(&dir).unwrap();
    assert_eq!(first, steps(&mut q, 5, 6));
    // A checkpoint of another preset is refused, naming the file.
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../cases/interface-pulse.toml");
    let medium = hvi_case::load(std::path::Path::new(path), Some("medium"), &[]).unwrap();
    let mut r = FemParticipant::new(&medium, 1, None).unwrap();
    let e = r.restore(&dir).unwrap_err().to_string();
    assert!(e.contains("checkpoint.bin") && e.contains("medium"), "{e}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn unknown_nodes_are_refused_with_their_id() {
    let mut p = participant();
    p.initialise().unwrap();
    let bad = [Record {
        id: 999_999,
        mass: 1.0,
        ..Record::default()
    }];
    let e = p.couple(&bad).unwrap_err().to_string();
    assert!(e.contains("999999"), "{e}");
    let e = p.advance(1e-9, &bad).unwrap_err().to_string();
    assert!(e.contains("999999"), "{e}");
}

#[test]
fn released_slave_mass_leaves_the_nodes_and_no_more_than_they_carry() {
    let mut p = with_twice_its_mass_added();
    let report = p.prepare().unwrap();
    let n = report.records[0].id;
    let own = p.solver().nodal_masses()[n as usize];
    let mut f = loads(&report.records, 0);
    f[0].mass = 2.0 * own;
    let total: f64 = p.solver().nodal_masses().iter().sum::<f64>()
        + p.solver().added_masses().iter().sum::<f64>();
    let summary = p.advance(0.5 * report.dt, &f).unwrap().summary;
    assert_eq!(p.solver().added_masses()[n as usize], 0.0);
    let expected = total - 2.0 * own;
    assert!(
        (summary.mass - expected).abs() <= 1e-14 * total,
        "{} against {expected}",
        summary.mass
    );
    let report = p.prepare().unwrap();
    assert_eq!(report.records[0].mass, own);
    let mut f = loads(&report.records, 1);
    f[0].mass = 0.01 * own;
    let e = p.advance(0.5 * report.dt, &f).unwrap_err().to_string();
    assert!(
        e.contains(&format!("node {n}")) && e.contains("released mass"),
        "{e}"
    );
}
