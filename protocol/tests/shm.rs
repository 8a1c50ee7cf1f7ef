//! The iceoryx2 transport: lockstep exchange of messages of any size, a partner that
//! is killed or hangs, and cleanup of every file a run leaves.
//!
//! Cross-process tests start this test binary again as the participant: with
//! `HVI_SHM_CHILD_PREFIX` set, [`child_participant`] serves an echo participant over
//! that run instead of passing trivially.
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use hvi_protocol::shm::{ShmChannel, ShmRun, serve_over_shm};
use hvi_protocol::{
    Advanced, Channel, Header, InterfaceDescription, Message, MessageKind, Participant,
    ParticipantError, Record, Report, Role, Summary, TransportError,
};

const CHILD_PREFIX: &str = "HVI_SHM_CHILD_PREFIX";
const CHILD_NAME: &str = "HVI_SHM_CHILD_NAME";
const DEADLINE: Duration = Duration::from_secs(10);

/// Answers every step with the records it was given, so the test can compare them.
struct Echo {
    name: String,
    interface: Vec<Record>,
}

impl Echo {
    fn new(name: &str) -> Self {
        Self {
            name: name.to_owned(),
            interface: records(5, 1),
        }
    }
}

impl Participant for Echo {
    fn name(&self) -> &str {
        &self.name
    }
    fn role(&self) -> Role {
        Role::Particles
    }
    fn initialise(&mut self) -> Result<InterfaceDescription, ParticipantError> {
        Ok(InterfaceDescription {
            records: self.interface.clone(),
            ..InterfaceDescription::default()
        })
    }
    fn couple(&mut self, _records: &[Record]) -> Result<(), ParticipantError> {
        Ok(())
    }
    fn prepare(&mut self) -> Result<Report, ParticipantError> {
        Ok(Report {
            dt: 1e-7,
            records: self.interface.clone(),
            ..Report::default()
        })
    }
    fn advance(&mut self, _dt: f64, records: &[Record]) -> Result<Advanced, ParticipantError> {
        Ok(Advanced {
            records: records.to_vec(),
            summary: Summary::default(),
            particles: Vec::new(),
        })
    }
    fn checkpoint(&mut self, _dir: &Path) -> Result<(), ParticipantError> {
        Ok(())
    }
    fn restore(&mut self, _dir: &Path) -> Result<(), ParticipantError> {
        Ok(())
    }
    fn finalise(&mut self) -> Result<(), ParticipantError> {
        Ok(())
    }
}

/// `n` records whose floats include bit patterns that `==` would not tell apart
/// (signed zeros, NaN payloads, subnormals), so equality below is bitwise.
fn records(n: usize, seed: u64) -> Vec<Record> {
    let odd = [
        -0.0,
        f64::from_bits(0x7ff8_0000_dead_beef),
        f64::MIN_POSITIVE / 3.0,
        f64::INFINITY,
    ];
    (0..n as u64)
        .map(|i| {
            let x = (i ^ seed) as f64 * 1.25e-3;
            Record {
                id: i.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ seed,
                mass: odd[(i % 4) as usize],
                position: [x, -x, x * x],
                velocity: [seed as f64, i as f64, -1.0],
                force: [f64::from_bits(i ^ seed), 0.0, odd[((i + 1) % 4) as usize]],
            }
        })
        .collect()
}

fn bits(r: &Record) -> [u64; 11] {
    let f = |v: f64| v.to_bits();
    [
        r.id,
        f(r.mass),
        f(r.position[0]),
        f(r.position[1]),
        f(r.position[2]),
        f(r.velocity[0]),
        f(r.velocity[1]),
        f(r.velocity[2]),
        f(r.force[0]),
        f(r.force[1]),
        f(r.force[2]),
    ]
}

fn assert_bitwise_equal(got: &[Record], sent: &[Record]) {
    assert_eq!(got.len(), sent.len());
    for (i, (g, s)) in got.iter().zip(sent).enumerate() {
        assert_eq!(bits(g), bits(s), "record {i} differs");
    }
}

/// Where a run's files would be: its prefix and its own root folder.
fn place(run: &ShmRun) -> (String, PathBuf) {
    (run.prefix().to_owned(), run.root_folder())
}

/// Every path of the run at `place` in /dev/shm and under iceoryx2's root folder (the
/// parent of the run's own root folder).
fn files_of((prefix, root): &(String, PathBuf)) -> Vec<PathBuf> {
    fn walk(dir: &Path, prefix: &str, depth: usize, found: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            if entry.file_name().to_string_lossy().contains(prefix) {
                found.push(path.clone());
            }
            if depth > 0 && path.is_dir() {
                walk(&path, prefix, depth - 1, found);
            }
        }
    }
    let mut found = Vec::new();
    walk(Path::new("/dev/shm"), prefix, 0, &mut found);
    let iceoryx2_root = root.parent().expect("the run folder has a parent");
    walk(iceoryx2_root, prefix, 6, &mut found);
    found
}

/// Sends `message` and returns the answer.
fn exchange(channel: &mut ShmChannel, message: Message) -> Message {
    channel.send(message).expect("send");
    channel.receive(DEADLINE).expect("receive")
}

fn advance(step: u64, records: Vec<Record>) -> Message {
    let mut m = Message::new(MessageKind::Advance, step, records);
    m.header.dt = 1e-7;
    m
}

/// Initialise, then Advance with `sizes` records, checking every answer bitwise.
fn echo_steps(master: &mut ShmChannel, sizes: impl IntoIterator<Item = usize>) {
    let interface = exchange(master, Message::new(MessageKind::Initialise, 0, Vec::new()));
    assert_eq!(
        interface.header.message_kind(),
        Some(MessageKind::Interface)
    );
    assert_bitwise_equal(&interface.records, &records(5, 1));
    for (step, n) in sizes.into_iter().enumerate() {
        let sent = records(n, step as u64);
        let answer = exchange(master, advance(step as u64, sent.clone()));
        assert_eq!(answer.header.message_kind(), Some(MessageKind::Advanced));
        assert_eq!(answer.header.step, step as u64);
        assert_eq!(answer.header.count, n as u64);
        assert_bitwise_equal(&answer.records, &sent);
    }
}

fn finalise(master: &mut ShmChannel) {
    let done = exchange(master, Message::new(MessageKind::Finalise, 9, Vec::new()));
    assert_eq!(done.header.message_kind(), Some(MessageKind::Done));
}

#[test]
fn threads_echo_messages_of_every_size() {
    let run = ShmRun::new().unwrap();
    let place = place(&run);
    let prefix = run.prefix().to_owned();
    let participant = std::thread::spawn(move || {
        serve_over_shm(&mut Echo::new("echo"), &prefix, "echo", DEADLINE)
    });
    let mut master = ShmChannel::master(&run, "echo", Box::new(|| None), DEADLINE).unwrap();
    assert_eq!(master.partner(), "echo");
    let live_files = files_of(&place);
    assert!(
        live_files.iter().any(|p| p.starts_with("/dev/shm")) && place.1.is_dir(),
        "the run's files are where the test looks: {live_files:?}"
    );
    let sizes = [0, 1, 2, 17, 4095, 4096, 4097, 10_000, 3];
    let mut steps: Vec<usize> = (0..300).map(|i| sizes[i % sizes.len()]).collect();
    steps[100] = 200_000;
    steps[101] = 0;
    steps[200] = 200_000;
    echo_steps(&mut master, steps);
    finalise(&mut master);
    participant.join().unwrap().unwrap();
    drop(master);
    run.close().unwrap();
    assert_eq!(files_of(&place), Vec::<PathBuf>::new());
}

#[test]
fn header_of_another_version_passes_through_unchanged() {
    let run = ShmRun::new().unwrap();
    let place = place(&run);
    let prefix = run.prefix().to_owned();
    let participant = std::thread::spawn(move || {
        let mut end = ShmChannel::participant(&prefix, "mirror", DEADLINE).unwrap();
        assert_eq!(end.partner(), "coupler");
        let message = end.receive(DEADLINE).unwrap();
        end.send(message).unwrap();
        // Stay connected until the coupler has read the answer.
        end.receive(DEADLINE).unwrap()
    });
    let mut master = ShmChannel::master(&run, "mirror", Box::new(|| None), DEADLINE).unwrap();
    let mut header = Header::new(MessageKind::Report, 77);
    header.protocol_version = 99;
    header.kind = 4242;
    header.time = 1.5;
    header.dt = -2.5e-9;
    header.count = 12345;
    header.face_corners = 8;
    header.status = 3;
    header.role = 2;
    header.summary.momentum = [1.0, -2.0, 3.0];
    header.summary.active = 42;
    header.set_text("fremd — 他の");
    let sent = Message {
        header,
        records: records(3, 7),
    };
    let answer = exchange(&mut master, sent.clone());
    assert_eq!(answer.header, sent.header);
    assert_bitwise_equal(&answer.records, &sent.records);
    master
        .send(Message::new(MessageKind::Finalise, 78, Vec::new()))
        .unwrap();
    participant.join().unwrap();
    drop(master);
    run.close().unwrap();
    assert_eq!(files_of(&place), Vec::<PathBuf>::new());
}

#[test]
fn hung_participant_gives_timeout_at_the_deadline() {
    let run = ShmRun::new().unwrap();
    let place = place(&run);
    let prefix = run.prefix().to_owned();
    let participant = std::thread::spawn(move || {
        let end = ShmChannel::participant(&prefix, "sleeper", DEADLINE).unwrap();
        std::thread::sleep(Duration::from_millis(1500));
        drop(end);
    });
    let mut master = ShmChannel::master(&run, "sleeper", Box::new(|| None), DEADLINE).unwrap();
    master
        .send(Message::new(MessageKind::Prepare, 0, Vec::new()))
        .unwrap();
    let started = Instant::now();
    let deadline = Duration::from_millis(300);
    let error = master.receive(deadline).unwrap_err();
    let waited = started.elapsed();
    assert_eq!(
        error,
        TransportError::Timeout {
            partner: "sleeper".to_owned(),
            waited: deadline
        }
    );
    assert!(
        waited >= deadline && waited < Duration::from_secs(1),
        "{waited:?}"
    );
    participant.join().unwrap();
    drop(master);
    run.close().unwrap();
    assert_eq!(files_of(&place), Vec::<PathBuf>::new());
}

#[test]
fn connecting_without_a_partner_is_bounded() {
    let run = ShmRun::new().unwrap();
    let place = place(&run);
    let started = Instant::now();
    let error =
        ShmChannel::participant(run.prefix(), "lonely", Duration::from_millis(200)).unwrap_err();
    assert!(matches!(error, TransportError::Timeout { ref partner, .. } if partner == "coupler"));
    let error = ShmChannel::master(
        &run,
        "never-started",
        Box::new(|| None),
        Duration::from_millis(200),
    )
    .unwrap_err();
    assert!(
        matches!(error, TransportError::Timeout { ref partner, .. } if partner == "never-started")
    );
    let mut looks = 0;
    let error = ShmChannel::master(
        &run,
        "crashes-at-start",
        Box::new(move || {
            looks += 1;
            (looks > 3).then(|| "it exited with status 3".to_owned())
        }),
        DEADLINE,
    )
    .unwrap_err();
    assert_eq!(
        error,
        TransportError::PartnerGone {
            partner: "crashes-at-start".to_owned(),
            reason: "it exited with status 3".to_owned()
        }
    );
    assert!(started.elapsed() < Duration::from_secs(2));
    assert!(matches!(
        ShmChannel::participant("no/such prefix", "x", DEADLINE),
        Err(TransportError::Failed { .. })
    ));
    run.close().unwrap();
    assert_eq!(files_of(&place), Vec::<PathBuf>::new());
}

/// The participant process of the cross-process tests; passes trivially when run as a
/// test of its own.
#[test]
fn child_participant() {
    let (Ok(prefix), Ok(name)) = (std::env::var(CHILD_PREFIX), std::env::var(CHILD_NAME)) else {
        return;
    };
    serve_over_shm(&mut Echo::new(&name), &prefix, &name, DEADLINE).unwrap();
}

/// Starts this test binary as participant `name` of `run`.
fn spawn_child(run: &ShmRun, name: &str) -> Arc<Mutex<Child>> {
    let child = Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            // The test's path in the crate's one test binary (tests/main.rs).
            "shm::child_participant",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD_PREFIX, run.prefix())
        .env(CHILD_NAME, name)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    Arc::new(Mutex::new(child))
}

/// What the coupler passes as liveness: a look at its child that also reaps it.
fn child_liveness(child: &Arc<Mutex<Child>>) -> Box<dyn FnMut() -> Option<String> + Send> {
    let child = Arc::clone(child);
    Box::new(move || match child.lock().unwrap().try_wait() {
        Ok(Some(status)) => Some(format!("it exited ({status})")),
        Ok(None) => None,
        Err(e) => Some(format!("it cannot be waited for ({e})")),
    })
}

/// Kills the participant while a big message is on its way and checks that the
/// coupler hears of it within 2 s and that closing the run leaves no file.
/// `watch_child`: with the coupler's child check, or with the node check alone.
fn killed_participant(name: &str, watch_child: bool) {
    let run = ShmRun::new().unwrap();
    let place = place(&run);
    let child = spawn_child(&run, name);
    let liveness = if watch_child {
        child_liveness(&child)
    } else {
        Box::new(|| None)
    };
    let mut master = ShmChannel::master(&run, name, liveness, DEADLINE).unwrap();
    echo_steps(&mut master, [10, 1000, 0, 5000]);
    master.send(advance(4, records(200_000, 4))).unwrap();
    child.lock().unwrap().kill().unwrap();
    let started = Instant::now();
    let error = loop {
        match master.receive(DEADLINE) {
            // The answer may have left before the kill landed.
            Ok(answer) => assert_eq!(answer.header.step, 4),
            Err(e) => break e,
        }
    };
    let waited = started.elapsed();
    assert!(
        matches!(error, TransportError::PartnerGone { ref partner, .. } if partner == name),
        "{error:?}"
    );
    assert!(waited < Duration::from_secs(2), "{waited:?}");
    println!("{name}: {error} after {waited:?}");
    drop(master);
    child.lock().unwrap().wait().unwrap();
    if watch_child {
        run.close().unwrap();
    } else {
        // Dropping cleans up as closing does, without a report.
        drop(run);
    }
    assert_eq!(files_of(&place), Vec::<PathBuf>::new());
}

#[test]
fn killed_participant_is_reported_by_the_child_check_and_cleaned() {
    killed_participant("killed-child", true);
}

#[test]
fn killed_participant_is_reported_by_its_dead_node_and_cleaned() {
    killed_participant("killed-node", false);
}

/// Mean round trip of `n` records through the echo participant.
fn round_trip(master: &mut ShmChannel, n: usize, repeats: u32) -> Duration {
    let sent = records(n, 3);
    exchange(master, advance(0, sent.clone()));
    let started = Instant::now();
    for step in 0..repeats {
        let answer = exchange(master, advance(u64::from(step), sent.clone()));
        assert_eq!(answer.records.len(), n);
    }
    started.elapsed() / repeats
}

#[test]
fn clean_cross_process_run_leaves_no_files() {
    let run = ShmRun::new().unwrap();
    let place = place(&run);
    let child = spawn_child(&run, "clean");
    let mut master = ShmChannel::master(&run, "clean", child_liveness(&child), DEADLINE).unwrap();
    echo_steps(&mut master, [0, 1, 200_000, 3]);
    for step in 0..3 {
        let report = exchange(
            &mut master,
            Message::new(MessageKind::Prepare, step, Vec::new()),
        );
        assert_eq!(report.header.message_kind(), Some(MessageKind::Report));
        assert_eq!(report.header.dt, 1e-7);
    }
    for n in [0, 10_000, 100_000] {
        let rt = round_trip(&mut master, n, 20);
        println!(
            "cross-process round trip, {n} records: {rt:?} (one way about {:?})",
            rt / 2
        );
    }
    finalise(&mut master);
    let status = child.lock().unwrap().wait().unwrap();
    assert!(status.success(), "{status}");
    drop(master);
    run.close().unwrap();
    assert_eq!(files_of(&place), Vec::<PathBuf>::new());
}
