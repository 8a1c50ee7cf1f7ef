//! The SPH participant driven directly through the `Participant` trait (no transport):
//! prescribed slaves, momentum from external forces, checkpoints, unknown ids, thread
//! independence, and the outputs of a participant and of `sph-solver run`.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use hvi_case::LoadedCase;
use hvi_protocol::{Participant, Record, Summary};
use hvi_sph_solver::SphParticipant;
use hvi_sph_solver::run::{RunOptions, run_case};

/// A fresh folder under Cargo's scratch folder for integration tests (in `target/`, so
/// that the runs' outputs do not pile up in the system's temporary folder).
fn temp_dir(name: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "sph-participant-test-{}-{name}",
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// A 4 × 4 × 3 mm Al block at 0.5 mm spacing (384 particles) moving at 50 m/s along z,
/// with `extra` TOML (interfaces, gauges) appended.
fn case(name: &str, extra: &str) -> LoadedCase {
    let library = concat!(env!("CARGO_MANIFEST_DIR"), "/../cases/materials.toml");
    let text = format!(
        r#"
name = "{name}"
material_library = "{library}"

[time]
end = 1.0e-6
output_interval = 0.1e-6
measure = 1.0e-6

[sph]
spacing = 0.5e-3
reorder_interval = 2

[[parts]]
name = "block"
material = "Al6061-T6"
shape = {{ box = {{ min = [0.0, 0.0, 0.0], max = [4.0e-3, 4.0e-3, 3.0e-3] }} }}
velocity = [0.0, 0.0, 50.0]
velocity_pulse = {{ axis = "z", center = 1.5e-3, width = 2.0e-3, amplitude = 5.0 }}

[metrics]
kind = "wave_speed"
part = "block"
axis = "z"
{extra}
"#
    );
    let path = temp_dir(name).join("case.toml");
    std::fs::write(&path, text).expect("case file");
    hvi_case::load(&path, None, &[]).expect("case loads")
}

/// Tied slaves: the bottom layer (z = 0.25 mm); penalty candidates: every particle.
const TIED_AND_PENALTY: &str = r#"
[[interfaces]]
type = "tied"
sph_part = "block"
fe_segments = "plate.zmax"
slaves = { min = [-1.0, -1.0, -1.0], max = [1.0, 1.0, 0.3e-3] }

[[interfaces]]
type = "penalty"
fe_segments = "plate.zmax"
"#;

/// Tied slaves only.
const TIED: &str = r#"
[[interfaces]]
type = "tied"
sph_part = "block"
fe_segments = "plate.zmax"
slaves = { min = [-1.0, -1.0, -1.0], max = [1.0, 1.0, 0.3e-3] }
"#;

/// Every particle a penalty candidate, none tied.
const PENALTY: &str = r#"
[[interfaces]]
type = "penalty"
fe_segments = "plate.zmax"
"#;

/// Slave ids: the candidates of the bottom layer.
fn bottom_layer(p: &mut SphParticipant) -> Vec<Record> {
    let interface = p.initialise().expect("initialise");
    interface
        .records
        .iter()
        .filter(|r| r.position[2] < 0.3e-3)
        .map(|r| Record {
            id: r.id,
            ..Record::default()
        })
        .collect()
}

/// What the participant answered over some steps: the stable steps, every candidate's
/// record at each `prepare` (what the master holds after the report), the summaries.
#[derive(Debug, Default, PartialEq)]
struct Trace {
    dts: Vec<f64>,
    reports: Vec<Vec<Record>>,
    summaries: Vec<Summary>,
}

/// The slaves' prescribed velocity (m/s).
const SLAVE_VELOCITY: [f64; 3] = [3.0, -2.0, 40.0];

/// The external force on free candidate `id` at `step` (N): on every fifth particle,
/// varying with the step.
fn force(id: u64, step: usize) -> [f64; 3] {
    if id.is_multiple_of(5) {
        let s = 1.0 + 0.1 * step as f64;
        [0.5 * s, -0.25 * s, 1.0 * s]
    } else {
        [0.0; 3]
    }
}

/// The `Advance` records of `step` as the coupler sends them: every slave at
/// `SLAVE_VELOCITY`, and the other candidates of `records` on which [`force`] acts;
/// with `dense`, also those without a force.
fn loads(records: &[Record], slaves: &[u64], step: usize, dense: bool) -> Vec<Record> {
    records
        .iter()
        .filter_map(|r| {
            if slaves.contains(&r.id) {
                Some(Record {
                    id: r.id,
                    velocity: SLAVE_VELOCITY,
                    ..Record::default()
                })
            } else {
                let f = force(r.id, step);
                (dense || f != [0.0; 3]).then_some(Record {
                    id: r.id,
                    force: f,
                    ..Record::default()
                })
            }
        })
        .collect()
}

/// Checks a `Report` against every candidate's record now (`all`) and before the step
/// (`before`, when known): it lists, in candidate order, exactly the records that
/// changed in some bit.
fn check_report(report: &[Record], all: &[Record], before: Option<&[Record]>) {
    let changed: Vec<Record> = match before {
        Some(b) => all
            .iter()
            .zip(b)
            .filter(|(now, then)| !now.same_bits(then))
            .map(|(now, _)| *now)
            .collect(),
        None => all.to_vec(),
    };
    assert_eq!(
        report.len(),
        changed.len(),
        "the report lists the changed records"
    );
    assert!(report.iter().zip(&changed).all(|(a, b)| a.same_bits(b)));
}

/// `steps` steps at the participant's own stable dt times `dt_scale`, slaves prescribed
/// at `SLAVE_VELOCITY`, external forces from [`force`] on the other candidates. `first`
/// numbers the steps for the forces. `before` is every candidate's record at the last
/// report, when the participant has reported since its `couple` or `restore`.
fn drive_from(
    p: &mut SphParticipant,
    slaves: &[u64],
    first: usize,
    steps: usize,
    dt_scale: f64,
    mut before: Option<Vec<Record>>,
) -> Trace {
    let mut trace = Trace::default();
    for step in first..first + steps {
        let report = p.prepare().expect("prepare");
        let all = p.candidate_records();
        check_report(&report.records, &all, before.as_deref());
        let dt = dt_scale * report.dt;
        let advanced = p
            .advance(dt, &loads(&all, slaves, step, false))
            .expect("advance");
        assert!(advanced.records.is_empty());
        trace.dts.push(dt);
        trace.reports.push(all.clone());
        trace.summaries.push(advanced.summary);
        before = Some(all);
    }
    trace
}

/// [`drive_from`] a participant that has not reported since its `couple` or `restore`.
fn drive(
    p: &mut SphParticipant,
    slaves: &[u64],
    first: usize,
    steps: usize,
    dt_scale: f64,
) -> Trace {
    drive_from(p, slaves, first, steps, dt_scale, None)
}

#[test]
fn tied_slaves_move_exactly_at_the_prescribed_velocity() {
    let c = case("slaves", TIED_AND_PENALTY);
    let mut p = SphParticipant::new(&c, 1, None).expect("participant");
    let couple = bottom_layer(&mut p);
    assert_eq!(couple.len(), 64, "one 8 × 8 layer");
    assert_eq!(
        p.candidates().len(),
        384,
        "the penalty interface offers every particle"
    );
    p.couple(&couple).expect("couple");
    let slaves: Vec<u64> = couple.iter().map(|r| r.id).collect();
    let trace = drive(&mut p, &slaves, 0, 12, 0.8);
    p.prepare().expect("prepare");
    let mut reports = trace.reports.clone();
    reports.push(p.candidate_records());
    for id in &slaves {
        let find = |records: &[Record]| *records.iter().find(|r| r.id == *id).expect("slave");
        let mut x = find(&reports[0]).position;
        for (n, dt) in trace.dts.iter().enumerate() {
            for k in 0..3 {
                x[k] += dt * SLAVE_VELOCITY[k];
            }
            let r = find(&reports[n + 1]);
            assert_eq!(r.position, x, "slave {id} after step {n}");
            assert_eq!(r.velocity, SLAVE_VELOCITY, "slave {id} after step {n}");
            assert!(r.mass > 0.0);
        }
    }
    // The slaves push the block: the free particles' momentum changes beyond the
    // external forces, and their own SPH forces are reported.
    assert!(
        reports[12]
            .iter()
            .filter(|r| slaves.contains(&r.id))
            .any(|r| r.force.iter().any(|f| f.abs() > 0.0))
    );
}

#[test]
fn a_released_slave_rejoins_the_balances_and_moves_on_its_own() {
    let c = case("release", TIED_AND_PENALTY);
    let mut p = SphParticipant::new(&c, 1, None).expect("participant");
    let couple = bottom_layer(&mut p);
    p.couple(&couple).expect("couple");
    let slaves: Vec<u64> = couple.iter().map(|r| r.id).collect();
    let trace = drive(&mut p, &slaves, 0, 3, 0.8);
    let before = trace.summaries[2];
    let freed = slaves[0];
    let report = p.prepare().expect("prepare");
    let all = p.candidate_records();
    check_report(
        &report.records,
        &all,
        trace.reports.last().map(Vec::as_slice),
    );
    let mass = all.iter().find(|r| r.id == freed).expect("slave").mass;
    let records: Vec<Record> = all
        .iter()
        .filter(|r| slaves.contains(&r.id))
        .map(|r| Record {
            id: r.id,
            mass: if r.id == freed { mass } else { 0.0 },
            velocity: SLAVE_VELOCITY,
            ..Record::default()
        })
        .collect();
    let after = p
        .advance(0.8 * report.dt, &records)
        .expect("advance")
        .summary;
    // Its mass is the particles' again; it was active all along.
    assert!(
        (after.mass - before.mass - mass).abs() <= 1e-12 * after.mass,
        "{} against {} + {mass}",
        after.mass,
        before.mass
    );
    assert_eq!(after.active, before.active);
    // The others follow their prescription; it kicks with its own SPH force.
    drive_from(&mut p, &slaves[1..], 4, 2, 0.8, Some(all));
    p.prepare().expect("prepare");
    let last = p.candidate_records();
    let velocity = |id: u64| last.iter().find(|r| r.id == id).expect("id").velocity;
    assert_eq!(velocity(slaves[1]), SLAVE_VELOCITY);
    assert_ne!(velocity(freed), SLAVE_VELOCITY);
}

#[test]
fn external_forces_change_momentum_by_their_impulse() {
    let c = case("momentum", PENALTY);
    let mut p = SphParticipant::new(&c, 1, None).expect("participant");
    let interface = p.initialise().expect("initialise");
    p.couple(&[]).expect("couple");
    let p0: [f64; 3] = interface.records.iter().fold([0.0; 3], |mut m, r| {
        for k in 0..3 {
            m[k] += r.mass * r.velocity[k];
        }
        m
    });
    let steps = 15;
    let trace = drive(&mut p, &[], 0, steps, 0.9);
    let (mut impulse, mut scale) = ([0.0; 3], 0.0);
    let mut dt_prev = 0.0;
    for (step, &dt) in trace.dts.iter().enumerate() {
        // The kick of step n spans ½(Δt^{n−½} + Δt^{n+½}).
        let dt_kick = 0.5 * (dt_prev + dt);
        dt_prev = dt;
        for r in &interface.records {
            let f = force(r.id, step);
            for k in 0..3 {
                impulse[k] += f[k] * dt_kick;
                scale += f[k].abs() * dt_kick;
            }
        }
        let m = trace.summaries[step].momentum;
        for k in 0..3 {
            let expected = p0[k] + impulse[k];
            assert!(
                (m[k] - expected).abs() <= 1e-11 * (scale + p0[2].abs()),
                "step {step}, component {k}: momentum {} vs {expected}",
                m[k]
            );
        }
    }
    assert!(
        impulse[2] > 0.0 && scale > 1e-3 * p0[2],
        "the forces matter"
    );
}

#[test]
fn restore_then_advance_repeats_bitwise() {
    let c = case("checkpoint", TIED_AND_PENALTY);
    let dir = temp_dir("checkpoint-state");
    let mut p = SphParticipant::new(&c, 2, None).expect("participant");
    let couple = bottom_layer(&mut p);
    p.couple(&couple).expect("couple");
    let slaves: Vec<u64> = couple.iter().map(|r| r.id).collect();
    let start = drive(&mut p, &slaves, 0, 4, 0.8);
    // At step 4 the next prepare reorders the particles (every second step) by the cell
    // order of the step before, which the checkpoint must therefore keep.
    p.checkpoint(&dir).expect("checkpoint");
    assert!(dir.join("checkpoint.bin").is_file());
    let first = drive_from(&mut p, &slaves, 4, 5, 0.8, start.reports.last().cloned());
    p.restore(&dir).expect("restore");
    let second = drive(&mut p, &slaves, 4, 5, 0.8);
    assert_eq!(first, second);
    // A fresh model of the case, coupled as the first, continues the same from the file.
    let mut q = SphParticipant::new(&c, 1, None).expect("participant");
    let couple = bottom_layer(&mut q);
    q.couple(&couple).expect("couple");
    q.restore(&dir).expect("restore into a fresh participant");
    assert_eq!(first, drive(&mut q, &slaves, 4, 5, 0.8));
    // A checkpoint between prepare and advance is refused.
    p.prepare().expect("prepare");
    let e = p.checkpoint(&dir).expect_err("mid-step checkpoint");
    assert!(e.to_string().contains("between steps"), "{e}");
    // Another case's participant refuses the file, naming it.
    let other = case("other", TIED);
    let mut r = SphParticipant::new(&other, 1, None).expect("participant");
    let e = r.restore(&dir).expect_err("another case").to_string();
    assert!(e.contains("checkpoint.bin") && e.contains("case"), "{e}");
    let e = r
        .restore(&temp_dir("empty"))
        .expect_err("no file")
        .to_string();
    assert!(e.contains("checkpoint.bin"), "{e}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn couple_with_an_unknown_id_names_it() {
    let c = case("unknown", TIED);
    let mut p = SphParticipant::new(&c, 1, None).expect("participant");
    let interface = p.initialise().expect("initialise");
    assert_eq!(interface.records.len(), 64);
    // Particle ids are creation indices; 383 is the top corner, not a candidate.
    assert!(interface.records.iter().all(|r| r.id != 383));
    for id in [383_u64, 999_999, u64::MAX] {
        let e = p
            .couple(&[Record {
                id,
                ..Record::default()
            }])
            .expect_err("not a candidate");
        assert!(e.to_string().contains(&format!("particle {id} ")), "{e}");
    }
}

#[test]
fn advance_records_in_any_order_or_with_their_zero_forces_give_the_same_step_and_an_unknown_id_is_named()
 {
    let c = case("order", PENALTY);
    let fresh = || {
        let mut p = SphParticipant::new(&c, 1, None).expect("participant");
        p.initialise().expect("initialise");
        p.couple(&[]).expect("couple");
        p
    };
    let (mut sparse, mut dense_reversed) = (fresh(), fresh());
    let same = |a: &[Record], b: &[Record]| {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.same_bits(y))
    };
    for step in 0..3 {
        let report = sparse.prepare().expect("prepare");
        let other = dense_reversed.prepare().expect("prepare");
        assert!(same(&report.records, &other.records) && report.dt == other.dt);
        let all = sparse.candidate_records();
        let records = loads(&all, &[], step, false);
        let mut dense = loads(&all, &[], step, true);
        assert!(
            records.len() < dense.len(),
            "forces on every fifth particle only"
        );
        dense.reverse();
        let dt = 0.9 * report.dt;
        let a = sparse.advance(dt, &records).expect("advance").summary;
        let b = dense_reversed.advance(dt, &dense).expect("advance").summary;
        assert_eq!(a, b, "step {step}");
    }
    sparse.prepare().expect("prepare");
    dense_reversed.prepare().expect("prepare");
    assert!(same(
        &sparse.candidate_records(),
        &dense_reversed.candidate_records()
    ));
    let mut p = fresh();
    p.prepare().expect("prepare");
    let e = p
        .advance(
            1e-9,
            &[Record {
                id: 999_999,
                ..Record::default()
            }],
        )
        .expect_err("not a candidate")
        .to_string();
    assert!(
        e.contains("particle 999999 ") && e.contains("Advance"),
        "{e}"
    );
}

/// A second block, at rest 6 mm beside the first: far beyond the kernel's reach.
const AT_REST: &str = r#"
[[parts]]
name = "at-rest"
material = "Al6061-T6"
shape = { box = { min = [10.0e-3, 0.0, 0.0], max = [12.0e-3, 2.0e-3, 2.0e-3] } }
"#;

#[test]
fn material_at_rest_is_reported_once_until_something_reaches_it() {
    let c = case("at-rest", &format!("{PENALTY}{AT_REST}"));
    let mut p = SphParticipant::new(&c, 1, None).expect("participant");
    let interface = p.initialise().expect("initialise");
    p.couple(&[]).expect("couple");
    let at_rest: Vec<u64> = interface
        .records
        .iter()
        .filter(|r| r.position[0] > 9e-3)
        .map(|r| r.id)
        .collect();
    assert_eq!(at_rest.len(), 64, "a 4 × 4 × 4 block");
    let pushed = at_rest[0];
    let mut before: Option<Vec<Record>> = None;
    let mut listed = Vec::new();
    for step in 0..8 {
        let report = p.prepare().expect("prepare");
        let all = p.candidate_records();
        check_report(&report.records, &all, before.as_deref());
        listed.push(
            report
                .records
                .iter()
                .filter(|r| at_rest.contains(&r.id))
                .count(),
        );
        // No forces, then from step 4 on a push on one particle of the resting block.
        let records: Vec<Record> = if step >= 4 {
            vec![Record {
                id: pushed,
                force: [1.0, 0.0, 0.0],
                ..Record::default()
            }]
        } else {
            Vec::new()
        };
        p.advance(0.8 * report.dt, &records).expect("advance");
        before = Some(all);
    }
    assert_eq!(listed[0], 64, "the first report lists every candidate");
    assert_eq!(&listed[1..5], [0; 4], "nothing reaches the resting block");
    assert!(
        listed[5..].iter().all(|&n| n > 1),
        "the pushed particle and the neighbours it pushes: {listed:?}"
    );
    // A restored participant lists every candidate in its first report.
    let dir = temp_dir("at-rest-checkpoint");
    p.checkpoint(&dir).expect("checkpoint");
    p.restore(&dir).expect("restore");
    let report = p.prepare().expect("prepare");
    check_report(&report.records, &p.candidate_records(), None);
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn one_and_two_threads_agree_bitwise() {
    let c = case("threads", TIED_AND_PENALTY);
    let run = |threads| {
        let mut p = SphParticipant::new(&c, threads, None).expect("participant");
        let couple = bottom_layer(&mut p);
        p.couple(&couple).expect("couple");
        let slaves: Vec<u64> = couple.iter().map(|r| r.id).collect();
        drive(&mut p, &slaves, 0, 8, 0.8)
    };
    assert_eq!(run(1), run(2));
}

const GAUGES: &str = r#"
[[sph.gauges]]
name = "mid"
point = [2.0e-3, 2.0e-3, 1.5e-3]

[[sph.gauges]]
name = "top"
point = [2.0e-3, 2.0e-3, 2.9e-3]
"#;

fn csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).expect("csv");
    let mut lines = text.lines();
    let header = lines
        .next()
        .expect("header")
        .split(',')
        .map(str::to_owned)
        .collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().expect("number")).collect())
        .collect();
    (header, rows)
}

#[test]
fn participant_writes_series_history_and_gauges() {
    let c = case("outputs", &format!("{PENALTY}{GAUGES}"));
    let out = temp_dir("participant-out");
    let mut p = SphParticipant::new(&c, 1, Some(out.clone())).expect("participant");
    p.initialise().expect("initialise");
    p.couple(&[]).expect("couple");
    let trace = drive(&mut p, &[], 0, 6, 1.0);
    p.finalise().expect("finalise");
    let (header, rows) = csv(&out.join("gauges.csv"));
    assert_eq!(header.len(), 1 + 2 * 7);
    assert_eq!(header[1], "mid_vx");
    assert_eq!(header[14], "top_szz");
    assert_eq!(rows.len(), 6, "one row per step");
    // The block moves at 50 m/s plus the pulse (≤ 5 m/s) along z.
    assert!(rows.iter().all(|r| r[3] > 45.0 && r[3] < 56.0), "{rows:?}");
    let (_, history) = csv(&out.join("history.csv"));
    assert_eq!(history.len(), 6, "history_interval 0: every step");
    assert_eq!(history[5][9], trace.summaries[5].momentum[2]);
    let pvd = std::fs::read_to_string(out.join("particles.pvd")).expect("pvd");
    assert!(pvd.matches("<DataSet").count() >= 2, "{pvd}");
    let _ = std::fs::remove_dir_all(out);
}

#[test]
fn sph_run_writes_gauges() {
    let c = case("run-gauges", GAUGES);
    let out = temp_dir("run-out");
    let options = RunOptions {
        out: out.clone(),
        threads: 1,
        quiet: true,
        stop: Arc::new(AtomicBool::new(false)),
        checkpoint: Default::default(),
    };
    let report = run_case(&c, &options).expect("run");
    let (header, rows) = csv(&out.join("gauges.csv"));
    assert_eq!(header[0], "t");
    assert_eq!(rows.len() as u64, report.steps, "one row per step");
    assert!(rows.windows(2).all(|w| w[1][0] > w[0][0]), "times increase");
    let _ = std::fs::remove_dir_all(out);
}

/// The gauged block's participant writing into `out`, initialised and coupled (no
/// slaves).
fn gauged(c: &LoadedCase, out: &std::path::Path) -> SphParticipant {
    let mut p = SphParticipant::new(c, 1, Some(out.to_owned())).expect("participant");
    p.initialise().expect("initialise");
    p.couple(&[]).expect("couple");
    p
}

/// The output files of a participant's folder, sorted by name (the checkpoint and the
/// wall-clock `timing.json` aside).
fn outputs(dir: &std::path::Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .expect("folder")
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n != "checkpoint.bin" && n != "timing.json")
        .map(|n| (n.clone(), std::fs::read(dir.join(&n)).expect("file")))
        .collect();
    files.sort();
    files
}

#[test]
fn outputs_continue_bitwise_after_a_restore_elsewhere_and_in_place() {
    let c = case("resume-outputs", &format!("{PENALTY}{GAUGES}"));
    let (whole, first, second) = (
        temp_dir("resume-whole"),
        temp_dir("resume-first"),
        temp_dir("resume-second"),
    );
    let mut p = gauged(&c, &whole);
    drive(&mut p, &[], 0, 10, 1.0);
    p.finalise().expect("finalise");
    let expected = outputs(&whole);
    assert!(expected.iter().filter(|(n, _)| n.ends_with(".vtp")).count() >= 3);
    // Checkpoint at step 4, then go on to step 7 and stop without finalising.
    let mut p = gauged(&c, &first);
    let start = drive(&mut p, &[], 0, 4, 1.0);
    p.checkpoint(&first).expect("checkpoint");
    let e = p.checkpoint(&second).expect_err("another folder");
    assert!(e.to_string().contains("not the output folder"), "{e}");
    drive_from(&mut p, &[], 4, 3, 1.0, start.reports.last().cloned());
    drop(p);
    // Into another folder: the files up to the checkpoint are copied from `first`.
    let mut q = gauged(&c, &second);
    q.restore(&first).expect("restore");
    drive(&mut q, &[], 4, 6, 1.0);
    q.finalise().expect("finalise");
    assert!(
        outputs(&second) == expected,
        "outputs after a restore elsewhere differ"
    );
    // In place: the files of `first` are cut back to the checkpoint.
    let mut r = gauged(&c, &first);
    r.restore(&first).expect("restore");
    drive(&mut r, &[], 4, 6, 1.0);
    r.finalise().expect("finalise");
    assert!(
        outputs(&first) == expected,
        "outputs after a restore in place differ"
    );
    for d in [whole, first, second] {
        let _ = std::fs::remove_dir_all(d);
    }
}
