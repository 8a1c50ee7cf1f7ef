//! The participant side of the protocol: a loop that answers the master's messages by
//! calling a [`Participant`], over any [`Channel`].
use std::time::Duration;

use crate::{
    Channel, Header, Message, MessageKind, PROTOCOL_VERSION, Participant, ParticipantError,
    TransportError,
};

/// Why a participant's loop ended early.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    /// The channel failed: a timeout, the master gone, or a transport error.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// The master speaks another [`PROTOCOL_VERSION`].
    #[error("the coupler speaks protocol version {theirs}, this participant {PROTOCOL_VERSION}")]
    Version {
        /// The master's protocol version.
        theirs: u32,
    },
    /// A message a participant does not answer (a participant-to-master kind, or an
    /// unknown code).
    #[error("unexpected {kind} message at step {step}")]
    Unexpected {
        /// The message kind, as [`kind_name`] prints it.
        kind: String,
        /// Step of the message.
        step: u64,
    },
    /// The participant failed; the reason it gave, also sent to the master as `Failed`.
    #[error("{0}")]
    Participant(String),
}

/// Serves `participant` until the master sends `Finalise` (Ok) or something fails.
/// `deadline` bounds each wait for the master's next message. A participant failure is
/// sent to the master as `Failed` before the loop returns it.
pub fn serve(
    participant: &mut dyn Participant,
    channel: &mut dyn Channel,
    deadline: Duration,
) -> Result<(), ServeError> {
    loop {
        let message = channel.receive(deadline)?;
        let header = message.header;
        if header.protocol_version != PROTOCOL_VERSION {
            let e = ServeError::Version {
                theirs: header.protocol_version,
            };
            channel.send(Message::failure(header.step, &e.to_string()))?;
            return Err(e);
        }
        let clock = std::time::Instant::now();
        let answer = match header.message_kind() {
            Some(MessageKind::Initialise) => participant.initialise().map(|d| {
                let mut m = d.into_message(header.step);
                m.header.role = participant.role() as u32;
                m.header.set_text(participant.name());
                m
            }),
            Some(MessageKind::Couple) => participant
                .couple(&message.records)
                .map(|()| Message::new(MessageKind::Coupled, header.step, Vec::new())),
            Some(MessageKind::Prepare) => participant.prepare().map(|r| {
                let mut m = r.into_message(header.step);
                m.header.time = header.time;
                m
            }),
            Some(MessageKind::Advance) => match crate::split_particles(&message) {
                Some((records, particles)) => participant
                    .advance_with(header.dt, records, &particles)
                    .map(|a| {
                        let mut m = Message::new(MessageKind::Advanced, header.step, a.records);
                        crate::attach_particles(&mut m, &a.particles);
                        m.header.summary = a.summary;
                        m.header.dt = header.dt;
                        m.header.time = header.time + header.dt;
                        m
                    }),
                None => Err(ParticipantError::new(format!(
                    "Advance announces {} particles, it carries {} records",
                    header.particles,
                    message.records.len()
                ))),
            },
            Some(kind @ (MessageKind::Checkpoint | MessageKind::Restore)) => message
                .folder()
                .ok_or_else(|| ParticipantError::new(format!("{kind:?} names no folder")))
                .and_then(|dir| match kind {
                    MessageKind::Checkpoint => participant.checkpoint(&dir),
                    _ => participant.restore(&dir),
                })
                .map(|()| Message::new(MessageKind::Done, header.step, Vec::new())),
            Some(MessageKind::Finalise) => {
                let result = participant.finalise();
                let answer = match &result {
                    Ok(()) => Message::new(MessageKind::Done, header.step, Vec::new()),
                    Err(e) => Message::failure(header.step, &e.0),
                };
                channel.send(answer)?;
                return result.map_err(|e| ServeError::Participant(e.0));
            }
            _ => {
                let e = ServeError::Unexpected {
                    kind: kind_name(&header),
                    step: header.step,
                };
                channel.send(Message::failure(header.step, &e.to_string()))?;
                return Err(e);
            }
        };
        match answer {
            Ok(mut m) => {
                m.header.compute_s = clock.elapsed().as_secs_f64();
                channel.send(m)?
            }
            Err(e) => {
                channel.send(Message::failure(header.step, &e.0))?;
                return Err(ServeError::Participant(e.0));
            }
        }
    }
}

/// Printable kind of a header, also for unknown codes.
pub fn kind_name(header: &Header) -> String {
    match header.message_kind() {
        Some(k) => format!("{k:?}"),
        None => format!("unknown kind {}", header.kind),
    }
}

#[cfg(test)]
mod tests {
    use std::path::{Path, PathBuf};

    use super::*;
    use crate::{Advanced, InterfaceDescription, Record, Report, Role, TEXT_LEN};

    /// Keeps the folders it was asked to checkpoint into and restore from.
    #[derive(Default)]
    struct Folders {
        saved: Vec<PathBuf>,
        restored: Vec<PathBuf>,
    }

    impl Participant for Folders {
        fn name(&self) -> &str {
            "folders"
        }
        fn role(&self) -> Role {
            Role::Particles
        }
        fn initialise(&mut self) -> Result<InterfaceDescription, ParticipantError> {
            Ok(InterfaceDescription::default())
        }
        fn couple(&mut self, _: &[Record]) -> Result<(), ParticipantError> {
            Ok(())
        }
        fn prepare(&mut self) -> Result<Report, ParticipantError> {
            Ok(Report::default())
        }
        fn advance(&mut self, _: f64, _: &[Record]) -> Result<Advanced, ParticipantError> {
            Ok(Advanced::default())
        }
        fn checkpoint(&mut self, dir: &Path) -> Result<(), ParticipantError> {
            self.saved.push(dir.to_owned());
            Ok(())
        }
        fn restore(&mut self, dir: &Path) -> Result<(), ParticipantError> {
            self.restored.push(dir.to_owned());
            Ok(())
        }
        fn finalise(&mut self) -> Result<(), ParticipantError> {
            Ok(())
        }
    }

    #[test]
    fn checkpoint_and_restore_carry_their_folder() {
        let (mut master, mut end) = crate::threads::pair("folders");
        let server = std::thread::spawn(move || {
            let mut p = Folders::default();
            let r = serve(&mut p, &mut end, Duration::from_secs(10));
            (p.saved, p.restored, r.is_ok())
        });
        let wait = Duration::from_secs(10);
        let dir = Path::new("runs/x y/sph-é");
        for kind in [MessageKind::Checkpoint, MessageKind::Restore] {
            let m = Message::with_folder(kind, 4, dir).unwrap();
            assert_eq!(m.folder().as_deref(), Some(dir));
            master.send(m).unwrap();
            let done = master.receive(wait).unwrap();
            assert_eq!(done.header.message_kind(), Some(MessageKind::Done));
        }
        // Without a folder: a failure naming the message.
        master
            .send(Message::new(MessageKind::Checkpoint, 5, Vec::new()))
            .unwrap();
        let failed = master.receive(wait).unwrap();
        assert_eq!(failed.header.message_kind(), Some(MessageKind::Failed));
        assert!(failed.header.text().contains("names no folder"));
        let (saved, restored, ok) = server.join().unwrap();
        assert_eq!(
            (saved, restored, ok),
            (vec![dir.into()], vec![dir.into()], false)
        );
    }

    #[test]
    fn a_folder_longer_than_the_text_is_refused_not_cut() {
        let long = PathBuf::from("d".repeat(TEXT_LEN + 1));
        let e = Message::with_folder(MessageKind::Checkpoint, 0, &long).unwrap_err();
        assert!(e.to_string().contains("at most 512"), "{e}");
        let fits = PathBuf::from("d".repeat(TEXT_LEN));
        let m = Message::with_folder(MessageKind::Restore, 0, &fits).unwrap();
        assert_eq!(m.folder(), Some(fits));
    }
}
