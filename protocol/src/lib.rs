//! The hvi-cosim coupling protocol.
//!
//! A coupled run has one *master* (the coupler) and one *participant* per solver, in
//! the spirit of an FMI co-simulation component: the master initialises every
//! participant, learns its interface, tells it which of its records are coupled, and
//! then drives it step by step in lockstep. Every message is a [`Header`] and a slice
//! of [`Record`]s; both are `#[repr(C)]` plain data, so the same bytes travel over
//! crossbeam channels between threads ([`threads`]) and over iceoryx2 shared memory
//! between processes ([`shm`]).
//!
//! One step n, seen from the master:
//! 1. [`MessageKind::Prepare`] to every participant: each computes its internal forces
//!    at tⁿ and answers [`MessageKind::Report`] with its stable time step and its
//!    interface records at tⁿ.
//! 2. The master agrees dt = min of the proposals, maps the interface (tied: slave
//!    forces to master nodes; penalty: contact forces), and sends
//!    [`MessageKind::Advance`] with dt and the records to apply, first to the structure
//!    (it answers with its new interface kinematics), then to the particles.
//! 3. Each answers [`MessageKind::Advanced`] with its records and energy summary.
//!
//! The headers carry the step number, so a message of the wrong step, kind or protocol
//! version is an error that stops the run.
//!
//! Between two steps the master may send [`MessageKind::Checkpoint`]: each participant
//! writes its complete state into the folder that the header's text names (see
//! [`Message::with_folder`]) and answers [`MessageKind::Done`]. A restarted run sends
//! [`MessageKind::Restore`] with the folder of such a checkpoint right after `Couple`,
//! before the first `Prepare`; the participant reads its state back and continues its
//! outputs from there (see [`Participant::restore`]).
pub mod checkpoint;
pub mod serve;
pub mod shm;
pub mod threads;

use std::path::{Path, PathBuf};
use std::time::Duration;

use iceoryx2::prelude::ZeroCopySend;

/// Version of this protocol; a partner of another version is refused at the handshake.
/// Version 3: `Checkpoint` and `Restore` name a folder in their text; `Summary` carries
/// the mass. Version 4: `Advanced` from the structure and `Advance` to the particles
/// carry the particles of the hybrid zone ([`Header::particles`], [`NewParticle`]).
/// Version 5: the structure's `Interface` names its latent faces and its `Report` the
/// faces whose state changed ([`Header::face_states`]). Version 6: `Advance` releases
/// tied slaves through the records' `mass` (see [`Record`]). Version 7: the particles'
/// `Report` lists only the candidates whose record changed, and their `Advance` only the
/// slaves and the candidates with a force (see [`Record`]): material that nothing has
/// reached costs the exchange nothing.
pub const PROTOCOL_VERSION: u32 = 7;

/// Bytes of free text in a header (error messages, partner names, checkpoint folders).
pub const TEXT_LEN: usize = 512;

/// What a message is. Master → participant: `Initialise`, `Couple`, `Prepare`,
/// `Advance`, `Checkpoint`, `Restore`, `Finalise`. Participant → master: `Interface`,
/// `Coupled`, `Report`, `Advanced`, `Done`, and `Failed` in answer to anything.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MessageKind {
    /// Master → participant, before step 0: describe your interface.
    Initialise = 1,
    /// Participant → master, answer to `Initialise`: its [`InterfaceDescription`], its
    /// [`Role`] in `role` and its name in the text.
    Interface = 2,
    /// Master → participant: the coupled records (particles: the slave ids; structure: the
    /// nodes with the slave mass they carry).
    Couple = 3,
    /// Participant → master, answer to `Couple`.
    Coupled = 4,
    /// Master → participant, start of step n: compute your forces at tⁿ.
    Prepare = 5,
    /// Participant → master, answer to `Prepare`: the stable time step proposed (s) in `dt`
    /// and the interface records at tⁿ (see [`Report`]).
    Report = 6,
    /// Master → participant: advance by the agreed `dt` (s) with the records to apply.
    Advance = 7,
    /// Participant → master, answer to `Advance`: the records at the new time level and the
    /// energy [`Summary`] (see [`Advanced`]).
    Advanced = 8,
    /// Master → participant, between steps: write your complete state into the folder the
    /// text names.
    Checkpoint = 9,
    /// Master → participant, in a restarted run after `Couple`: read your state back from the
    /// folder the text names.
    Restore = 10,
    /// Master → participant, at the end: write your outputs and stop.
    Finalise = 11,
    /// Participant → master, answer to `Checkpoint`, `Restore` and `Finalise`.
    Done = 12,
    /// Participant → master, in answer to anything: the request failed; `status` is nonzero
    /// and the text says why.
    Failed = 13,
}

impl MessageKind {
    /// The kind with wire code `code`, if any.
    pub fn from_code(code: u32) -> Option<Self> {
        use MessageKind::*;
        [
            Initialise, Interface, Couple, Coupled, Prepare, Report, Advance, Advanced, Checkpoint,
            Restore, Finalise, Done, Failed,
        ]
        .into_iter()
        .find(|k| *k as u32 == code)
    }
}

/// What a participant is on the interface.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Particles (SPH, or a scripted load history standing in for it).
    Particles = 1,
    /// A structure with nodes and faces (FE, or a mocked wall).
    Structure = 2,
}

impl Role {
    /// The role with wire code `code`, if any.
    pub fn from_code(code: u32) -> Option<Self> {
        match code {
            1 => Some(Role::Particles),
            2 => Some(Role::Structure),
            _ => None,
        }
    }
}

/// Energy and momentum a participant reports with each step (J, kg m/s), for the
/// coupled run's history and energy balance.
#[repr(C)]
#[derive(
    Clone, Copy, Debug, Default, PartialEq, ZeroCopySend, serde::Serialize, serde::Deserialize,
)]
pub struct Summary {
    /// Kinetic energy (J).
    pub kinetic: f64,
    /// Internal energy (J).
    pub internal: f64,
    /// Hourglass energy (FE); zero for particles.
    pub hourglass: f64,
    /// Energy that left the model (deactivated particles, eroded elements).
    pub removed: f64,
    /// Linear momentum (kg m/s), global frame.
    pub momentum: [f64; 3],
    /// Mass the participant accounts for (kg): its material, whether still active or
    /// removed, plus the mass it carries for the other side (a structure's added slave
    /// mass); the two sides' sum is the model's mass.
    pub mass: f64,
    /// Active particles or elements.
    pub active: u64,
}

/// Header of every message.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
pub struct Header {
    /// [`PROTOCOL_VERSION`] of the sender.
    pub protocol_version: u32,
    /// [`MessageKind`] code.
    pub kind: u32,
    /// Step the message belongs to (the step being taken, n → n + 1).
    pub step: u64,
    /// Time tⁿ (s).
    pub time: f64,
    /// Time step (s): the proposal in a `Report`, the agreed step in an `Advance`.
    pub dt: f64,
    /// Number of records that follow.
    pub count: u64,
    /// `Interface` from a structure: how many of the records are face corners (four per
    /// face, after the node records); zero otherwise.
    pub face_corners: u64,
    /// `Interface` from a structure: how many face groups follow the corners (one
    /// record each, `id` = its number of faces); zero otherwise.
    pub face_groups: u64,
    /// `Interface` from a structure: how many latent-face records end it (`id` = index
    /// of the face in the description: inside the structure at the start, a face the
    /// hybrid zone may uncover). `Report` from a structure: how many face records end
    /// it (`id` = face index), the faces whose state is not their start state.
    pub face_states: u64,
    /// `Advanced` from a structure, `Advance` to the particles: how many particles of the
    /// hybrid zone follow the records ([`NewParticle`], two records each, at the end);
    /// zero otherwise.
    pub particles: u64,
    /// 0: ok; otherwise the message is a failure and `text` says why.
    pub status: u32,
    /// [`Role`] code of the sender (participants) or 0 (master).
    pub role: u32,
    /// Answers: wall time the participant spent computing the answer (s), so the master
    /// can tell its own coupling cost from the partners' work.
    pub compute_s: f64,
    /// `Advanced`: the participant's energies, momentum and mass after the step; zero
    /// otherwise.
    pub summary: Summary,
    /// UTF-8 text, zero padded: the participant's name in `Interface`, the reason in
    /// `Failed`, the folder in `Checkpoint` and `Restore`.
    pub text: [u8; TEXT_LEN],
}

impl Header {
    /// A header of `kind` for `step` with everything else zero.
    pub fn new(kind: MessageKind, step: u64) -> Self {
        Self {
            protocol_version: PROTOCOL_VERSION,
            kind: kind as u32,
            step,
            time: 0.0,
            dt: 0.0,
            count: 0,
            face_corners: 0,
            face_groups: 0,
            face_states: 0,
            particles: 0,
            status: 0,
            role: 0,
            compute_s: 0.0,
            summary: Summary::default(),
            text: [0; TEXT_LEN],
        }
    }

    /// The message kind, if the code is known.
    pub fn message_kind(&self) -> Option<MessageKind> {
        MessageKind::from_code(self.kind)
    }

    /// Writes `text` (cut at [`TEXT_LEN`] bytes on a character boundary).
    pub fn set_text(&mut self, text: &str) {
        let mut end = text.len().min(TEXT_LEN);
        while !text.is_char_boundary(end) {
            end -= 1;
        }
        self.text = [0; TEXT_LEN];
        self.text[..end].copy_from_slice(&text.as_bytes()[..end]);
    }

    /// Writes `text` whole, or fails (leaving the field as it was) when it is longer
    /// than [`TEXT_LEN`] bytes or holds a zero byte.
    pub fn try_set_text(&mut self, text: &str) -> Result<(), TextError> {
        if text.len() > TEXT_LEN {
            return Err(TextError::TooLong { len: text.len() });
        }
        if text.contains('\0') {
            return Err(TextError::Zero);
        }
        self.set_text(text);
        Ok(())
    }

    /// The text field up to its first zero byte.
    pub fn text(&self) -> String {
        let end = self.text.iter().position(|&b| b == 0).unwrap_or(TEXT_LEN);
        String::from_utf8_lossy(&self.text[..end]).into_owned()
    }
}

/// One interface record: a particle, a node or a face corner. Which fields mean what
/// depends on the message:
///
/// | message | particles | structure |
/// |---|---|---|
/// | `Interface` | candidate particles: id, mass, position, velocity | nodes: id, mass, position, velocity; then 4 records per face (corner node ids in `id`, counter-clockwise seen from outside); then one record per face group (`id` = its face count); then one record per latent face (`id` = face index) |
/// | `Couple` | slave (prescribed) particles: id | nodes with added mass: id, mass |
/// | `Report` | the candidates whose record differs in any bit from the one they last reported (every candidate in the first `Report` after `Couple` or `Restore`), in their `Interface` order: id, mass, position, velocity (v^{n−½}), force (its own SPH sum at tⁿ); a candidate left out keeps its last record | id, mass (own plus added), position, velocity; then one record per face not in its start state (`id` = face index) |
/// | `Advance` | every held slave: id, velocity (prescribed); the other candidates with a nonzero force: id, force (external); mass > 0 (its own): a slave released from this step on, a free particle with a force like the others; a candidate left out has no external force this step | id, force (external); mass: added mass taken off the node from this step on (kg, ≥ 0; the released slaves' shares) |
/// | `Advanced` | none | id, position (x^{n+1}), velocity (v^{n+½}) |
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
pub struct Record {
    /// Particle id, node id or (face and latent-face records) a face corner's node id, a
    /// face count or a face index; see the table above.
    pub id: u64,
    /// Mass (kg): a particle's or node's own, a node's added slave mass, or a flag (`Advance`
    /// to the particles: > 0 releases a slave); see the table above.
    pub mass: f64,
    /// Position (m), global frame.
    pub position: [f64; 3],
    /// Velocity (m/s), global frame, at the half step (v^{n−½} in `Report`, v^{n+½} in
    /// `Advanced`).
    pub velocity: [f64; 3],
    /// Force (N), global frame: a particle's own SPH force in `Report`, the external force to
    /// apply in `Advance`.
    pub force: [f64; 3],
}

impl Record {
    /// Whether `other` holds the same bits in every field: unlike `==`, +0 and −0 differ
    /// and a NaN equals itself, so a `Report` that leaves out the unchanged records
    /// leaves the master exactly the state a full one would.
    pub fn same_bits(&self, other: &Record) -> bool {
        let same = |a: &[f64; 3], b: &[f64; 3]| (0..3).all(|k| a[k].to_bits() == b[k].to_bits());
        self.id == other.id
            && same(&self.position, &other.position)
            && same(&self.velocity, &other.velocity)
            && same(&self.force, &other.force)
            && self.mass.to_bits() == other.mass.to_bits()
    }
}

/// Why a text does not fit a header.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum TextError {
    /// The text is longer than [`TEXT_LEN`] bytes.
    #[error("{len} bytes, a message holds at most {TEXT_LEN}")]
    TooLong {
        /// Length of the text (bytes).
        len: usize,
    },
    /// The text holds a zero byte, which would end it early.
    #[error("it holds a zero byte")]
    Zero,
    /// The text is not valid UTF-8 (a path that is not).
    #[error("it is not UTF-8")]
    NotUtf8,
}

/// A header and its records.
#[derive(Clone, Debug, PartialEq)]
pub struct Message {
    /// Header: kind, step, time, step size, counts and text.
    pub header: Header,
    /// Records that follow the header (`header.count` of them).
    pub records: Vec<Record>,
}

impl Message {
    /// A message of `kind` for `step` carrying `records`.
    pub fn new(kind: MessageKind, step: u64, records: Vec<Record>) -> Self {
        let mut header = Header::new(kind, step);
        header.count = records.len() as u64;
        Self { header, records }
    }

    /// A `Checkpoint` or `Restore` message for `step` naming the folder `dir` in its
    /// text (the path as given, UTF-8, at most [`TEXT_LEN`] bytes: anything else is an
    /// error, never a cut path).
    pub fn with_folder(kind: MessageKind, step: u64, dir: &Path) -> Result<Self, FolderError> {
        let mut m = Self::new(kind, step, Vec::new());
        let error = |reason| FolderError {
            dir: dir.to_owned(),
            reason,
        };
        let text = dir.to_str().ok_or_else(|| error(TextError::NotUtf8))?;
        m.header.try_set_text(text).map_err(error)?;
        Ok(m)
    }

    /// The folder a `Checkpoint` or `Restore` names; `None` when the text is empty.
    pub fn folder(&self) -> Option<PathBuf> {
        let text = self.header.text();
        (!text.is_empty()).then(|| PathBuf::from(text))
    }

    /// A `Failed` answer for `step` with `reason`.
    pub fn failure(step: u64, reason: &str) -> Self {
        let mut m = Self::new(MessageKind::Failed, step, Vec::new());
        m.header.status = 1;
        m.header.set_text(reason);
        m
    }
}

/// A folder that cannot travel in a `Checkpoint` or `Restore` message.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("checkpoint folder {}: {reason}", dir.display())]
pub struct FolderError {
    /// The folder, as given.
    pub dir: PathBuf,
    /// Why its path does not fit a header's text.
    pub reason: TextError,
}

/// What a participant offers at the interface, before step 0.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct InterfaceDescription {
    /// Particles: the candidates for slaves and contact. Structure: the interface nodes.
    pub records: Vec<Record>,
    /// Structure only: the interface faces as four node ids each, counter-clockwise seen
    /// from outside the structure (so the right-hand normal points out).
    pub faces: Vec<[u64; 4]>,
    /// Structure only: `faces` split into consecutive groups, one per `[[interfaces]]`
    /// entry of the case in its order (the faces of that entry's `fe_segments`).
    pub face_groups: Vec<u64>,
    /// Structure only: the latent faces (indices into `faces`), inside the structure at
    /// the start: they take no contact until a [`Report`] names them uncovered. Every
    /// other face starts on the surface.
    pub latent_faces: Vec<u64>,
}

impl InterfaceDescription {
    /// Packs the description into `Interface` records: nodes, then four corner records
    /// per face (`id` = node id), then one record per face group (`id` = face count),
    /// then one record per latent face (`id` = face index).
    pub fn into_message(self, step: u64) -> Message {
        let mut records = self.records;
        for face in &self.faces {
            records.extend(face.iter().map(|&id| Record {
                id,
                ..Record::default()
            }));
        }
        records.extend(self.face_groups.iter().map(|&id| Record {
            id,
            ..Record::default()
        }));
        let mut m = Message::new(MessageKind::Interface, step, records);
        attach_face_states(&mut m, &self.latent_faces);
        m.header.face_corners = 4 * self.faces.len() as u64;
        m.header.face_groups = self.face_groups.len() as u64;
        m
    }

    /// Unpacks an `Interface` message; `None` when its counts do not add up or a latent
    /// face index is out of range.
    pub fn from_message(m: &Message) -> Option<Self> {
        let (records, latent_faces) = split_face_states(m)?;
        let corners = usize::try_from(m.header.face_corners).ok()?;
        let groups = usize::try_from(m.header.face_groups).ok()?;
        let nodes = records.len().checked_sub(corners.checked_add(groups)?)?;
        if !corners.is_multiple_of(4) {
            return None;
        }
        let faces: Vec<[u64; 4]> = records[nodes..nodes + corners]
            .chunks_exact(4)
            .map(|c| [c[0].id, c[1].id, c[2].id, c[3].id])
            .collect();
        let face_groups: Vec<u64> = records[nodes + corners..].iter().map(|r| r.id).collect();
        if face_groups.iter().sum::<u64>() != faces.len() as u64
            || latent_faces.iter().any(|&f| f >= faces.len() as u64)
        {
            return None;
        }
        Some(Self {
            records: records[..nodes].to_vec(),
            faces,
            face_groups,
            latent_faces,
        })
    }
}

/// What a participant reports after computing its forces at tⁿ.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Report {
    /// Largest stable time step (s) the participant accepts for this step.
    pub dt: f64,
    /// The interface records at tⁿ (see the `Report` row of [`Record`]).
    pub records: Vec<Record>,
    /// Structure only: the faces (indices into its [`InterfaceDescription::faces`])
    /// whose state is not their start state: faces of the surface whose elements have
    /// gone, latent faces uncovered. Empty for particles.
    pub flipped_faces: Vec<u64>,
}

impl Report {
    /// The `Report` message of `step` (the time is the master's to set).
    pub fn into_message(self, step: u64) -> Message {
        let mut m = Message::new(MessageKind::Report, step, self.records);
        attach_face_states(&mut m, &self.flipped_faces);
        m.header.dt = self.dt;
        m
    }
}

/// Appends one record per face index (`id`) to `message` and counts them in its header
/// (`face_states`).
fn attach_face_states(message: &mut Message, faces: &[u64]) {
    message.records.extend(faces.iter().map(|&id| Record {
        id,
        ..Record::default()
    }));
    message.header.face_states = faces.len() as u64;
    message.header.count = message.records.len() as u64;
}

/// Splits the face records that end `message` off it (see [`Header::face_states`]): its
/// other records and the face indices; `None` when the count does not fit the records.
pub fn split_face_states(message: &Message) -> Option<(&[Record], Vec<u64>)> {
    let n = usize::try_from(message.header.face_states).ok()?;
    let own = message.records.len().checked_sub(n)?;
    let faces = message.records[own..].iter().map(|r| r.id).collect();
    Some((&message.records[..own], faces))
}

/// What a participant answers after advancing.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Advanced {
    /// The records at the new time level (see the `Advanced` row of [`Record`]).
    pub records: Vec<Record>,
    /// Energies and momentum after the step.
    pub summary: Summary,
    /// Structure: the particles its hybrid elements turned into during the step (the
    /// coupler hands them to the particles); empty for particles.
    pub particles: Vec<NewParticle>,
}

/// A particle of the hybrid zone: the state of an FE element at t^{n+1} when it eroded,
/// which the particle participant adds to its SPH part `part` (docs/design.md, Coupling).
/// Velocity at the half step n + ½ like every other record.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NewParticle {
    /// Index of the SPH part (the case's `[[parts]]`) the particle joins.
    pub part: u64,
    /// Mass (kg).
    pub mass: f64,
    /// Position x^{n+1} (m).
    pub position: [f64; 3],
    /// Velocity v^{n+½} (m/s).
    pub velocity: [f64; 3],
    /// Specific internal energy (J/kg).
    pub internal_energy: f64,
    /// Density (kg/m³).
    pub density: f64,
    /// Smoothing length (m).
    pub smoothing_length: f64,
    /// Deviatoric Cauchy stress (Pa): xx, yy, zz, xy, yz, zx.
    pub deviatoric: [f64; 6],
    /// Effective plastic strain (–).
    pub plastic_strain: f64,
    /// Temperature (K).
    pub temperature: f64,
    /// Pressure (Pa).
    pub pressure: f64,
    /// Longitudinal wave speed (m/s).
    pub sound_speed: f64,
    /// Spalled (failed in tension).
    pub failed: bool,
}

impl NewParticle {
    /// The two records the particle travels as: (part, mass, position, velocity,
    /// [e, ρ, h]) and (failed, ε̄p, S[0..3], S[3..6], [T, p, c]).
    pub fn to_records(&self) -> [Record; 2] {
        let s = &self.deviatoric;
        [
            Record {
                id: self.part,
                mass: self.mass,
                position: self.position,
                velocity: self.velocity,
                force: [self.internal_energy, self.density, self.smoothing_length],
            },
            Record {
                id: u64::from(self.failed),
                mass: self.plastic_strain,
                position: [s[0], s[1], s[2]],
                velocity: [s[3], s[4], s[5]],
                force: [self.temperature, self.pressure, self.sound_speed],
            },
        ]
    }

    /// The particle of two records written by [`to_records`](Self::to_records).
    pub fn from_records(a: &Record, b: &Record) -> Self {
        Self {
            part: a.id,
            mass: a.mass,
            position: a.position,
            velocity: a.velocity,
            internal_energy: a.force[0],
            density: a.force[1],
            smoothing_length: a.force[2],
            deviatoric: [
                b.position[0],
                b.position[1],
                b.position[2],
                b.velocity[0],
                b.velocity[1],
                b.velocity[2],
            ],
            plastic_strain: b.mass,
            temperature: b.force[0],
            pressure: b.force[1],
            sound_speed: b.force[2],
            failed: b.id != 0,
        }
    }
}

/// Appends `particles` to `message` as record pairs and counts them in its header.
pub fn attach_particles(message: &mut Message, particles: &[NewParticle]) {
    message
        .records
        .extend(particles.iter().flat_map(NewParticle::to_records));
    message.header.particles = particles.len() as u64;
    message.header.count = message.records.len() as u64;
}

/// Splits the particles that [`attach_particles`] appended off `message`: its own
/// records and the particles; `None` when the header's count does not fit the records.
pub fn split_particles(message: &Message) -> Option<(&[Record], Vec<NewParticle>)> {
    let n = usize::try_from(message.header.particles).ok()?;
    let own = message.records.len().checked_sub(n.checked_mul(2)?)?;
    let particles = message.records[own..]
        .chunks_exact(2)
        .map(|c| NewParticle::from_records(&c[0], &c[1]))
        .collect();
    Some((&message.records[..own], particles))
}

/// A participant's failure, reported to the master as a `Failed` message.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct ParticipantError(pub String);

impl ParticipantError {
    /// A failure with `message`.
    pub fn new(message: impl Into<String>) -> Self {
        Self(message.into())
    }
}

/// A solver component seen by the coupler. The master calls the methods in this order:
/// `initialise`, `couple`, then per step `prepare` and `advance`, and at the end
/// `finalise`; `checkpoint` between steps, and `restore` (in a restarted run) after
/// `couple`, before the first `prepare`.
///
/// A participant with output files opens them at the first `prepare` (afresh) or at
/// `restore` (continued), not at `initialise`: a run restarted in the folder of its
/// checkpoint must find the files as the checkpoint left them.
pub trait Participant {
    /// Short name used in messages (`sph-solver`, `fem-solver`, `mock-wall`).
    fn name(&self) -> &str;
    /// [`Role::Particles`] or [`Role::Structure`], sent with the `Interface` answer.
    fn role(&self) -> Role;
    /// The interface records (and faces) of this participant.
    fn initialise(&mut self) -> Result<InterfaceDescription, ParticipantError>;
    /// Which records are coupled: particles get their slave ids, the structure its
    /// interface nodes with the slave mass they carry.
    fn couple(&mut self, records: &[Record]) -> Result<(), ParticipantError>;
    /// Internal forces at tⁿ; the stable step and the interface records.
    fn prepare(&mut self) -> Result<Report, ParticipantError>;
    /// Applies `records` (see [`Record`]) and advances by `dt`.
    fn advance(&mut self, dt: f64, records: &[Record]) -> Result<Advanced, ParticipantError>;
    /// [`advance`](Self::advance), then adds `particles` (the hybrid zone's, at the new
    /// time level). `Advanced::records` then lists the added particles that became
    /// interface candidates (id, mass, position, velocity), in their order. A participant
    /// that cannot take particles (the default) refuses any.
    fn advance_with(
        &mut self,
        dt: f64,
        records: &[Record],
        particles: &[NewParticle],
    ) -> Result<Advanced, ParticipantError> {
        if !particles.is_empty() {
            return Err(ParticipantError::new(format!(
                "{} cannot take the {} particles of the hybrid zone",
                self.name(),
                particles.len()
            )));
        }
        self.advance(dt, records)
    }
    /// Writes the complete state between two steps to `dir/checkpoint.bin`
    /// ([`crate::checkpoint::FILE_NAME`], in the format of [`crate::checkpoint`]), with where its
    /// output files stood; `dir` is the participant's own output folder when it has one
    /// (the lengths recorded refer to the files there). Creates `dir` if needed.
    fn checkpoint(&mut self, dir: &Path) -> Result<(), ParticipantError>;
    /// Reads `dir/checkpoint.bin` (written by `checkpoint` of the same case), returns to
    /// that state and continues its outputs from it: cut back to their recorded lengths
    /// when its output folder is `dir`, copied up to them from `dir` otherwise.
    fn restore(&mut self, dir: &Path) -> Result<(), ParticipantError>;
    /// Writes the participant's outputs.
    fn finalise(&mut self) -> Result<(), ParticipantError>;
}

/// Why a message did not arrive or could not be sent.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TransportError {
    /// No message arrived within the deadline.
    #[error("{partner} sent nothing within {waited:?}")]
    Timeout {
        /// Name of the other end.
        partner: String,
        /// How long the receiver waited.
        waited: Duration,
    },
    /// The other end has ended: its thread or process is gone, or its link closed.
    #[error("{partner} is gone ({reason})")]
    PartnerGone {
        /// Name of the other end.
        partner: String,
        /// What the transport saw.
        reason: String,
    },
    /// The transport itself failed (e.g. shared memory could not be written).
    #[error("transport to {partner}: {reason}")]
    Failed {
        /// Name of the other end; `iceoryx2` for a failure of the run's own
        /// shared-memory setup.
        partner: String,
        /// The transport's error.
        reason: String,
    },
}

/// One end of a bidirectional message link (master side or participant side).
pub trait Channel: Send {
    /// Who is at the other end.
    fn partner(&self) -> &str;
    /// Sends `message`; never silently overwrites an unread one.
    fn send(&mut self, message: Message) -> Result<(), TransportError>;
    /// Waits at most `deadline` for the next message, checking that the partner lives.
    fn receive(&mut self, deadline: Duration) -> Result<Message, TransportError>;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn node(id: u64) -> Record {
        Record {
            id,
            mass: 1.0,
            position: [id as f64, 0.0, 0.0],
            ..Record::default()
        }
    }

    #[test]
    fn an_interface_description_travels_with_its_latent_faces() {
        let d = InterfaceDescription {
            records: (10..16).map(node).collect(),
            faces: vec![[10, 11, 12, 13], [12, 13, 14, 15], [13, 12, 14, 15]],
            face_groups: vec![1, 2],
            latent_faces: vec![2],
        };
        let m = d.clone().into_message(0);
        assert_eq!(m.header.count, m.records.len() as u64);
        assert_eq!(InterfaceDescription::from_message(&m), Some(d.clone()));
        // A latent face beyond the faces, or a count beyond the records, is refused.
        let mut beyond = d.clone();
        beyond.latent_faces = vec![3];
        assert_eq!(
            InterfaceDescription::from_message(&beyond.into_message(0)),
            None
        );
        let mut m = d.into_message(0);
        m.header.face_states = m.records.len() as u64 + 1;
        assert_eq!(InterfaceDescription::from_message(&m), None);
    }

    #[test]
    fn a_report_carries_its_flipped_faces_after_its_records() {
        let r = Report {
            dt: 1e-9,
            records: (0..3).map(node).collect(),
            flipped_faces: vec![4, 7],
        };
        let m = r.clone().into_message(5);
        assert_eq!((m.header.dt, m.header.step), (1e-9, 5));
        let (records, flipped) = split_face_states(&m).expect("counts fit");
        assert_eq!((records, flipped), (r.records.as_slice(), r.flipped_faces));
        let plain = Report::default().into_message(0);
        assert_eq!(split_face_states(&plain), Some((&[][..], Vec::new())));
    }

    #[test]
    fn records_are_the_same_only_bit_for_bit() {
        let a = node(3);
        assert!(a.same_bits(&a));
        let mut b = a;
        b.force[2] = -0.0;
        assert!(a == b && !a.same_bits(&b), "-0 is another record");
        b.force[2] = 1e-300;
        assert!(!a.same_bits(&b));
        let nan = Record {
            velocity: [f64::NAN; 3],
            ..a
        };
        assert!(nan != nan && nan.same_bits(&nan), "a NaN is unchanged");
        assert!(!a.same_bits(&node(4)), "another id");
    }
}
