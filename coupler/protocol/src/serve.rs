//! The participant side of the protocol: a loop that answers the master's messages by
//! calling a [`Participant`], over any [`Channel`].
use std::time::Duration;

use crate::{Channel, Header, Message, MessageKind, PROTOCOL_VERSION, Participant, TransportError};

/// Why a participant's loop ended early.
#[derive(Debug, thiserror::Error)]
pub enum ServeError {
    #[error(transparent)]
    Transport(#[from] TransportError),
    #[error("the coupler speaks protocol version {theirs}, this participant {PROTOCOL_VERSION}")]
    Version { theirs: u32 },
    #[error("unexpected {kind} message at step {step}")]
    Unexpected { kind: String, step: u64 },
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
                let mut m = Message::new(MessageKind::Report, header.step, r.records);
                m.header.dt = r.dt;
                m.header.time = header.time;
                m
            }),
            Some(MessageKind::Advance) => {
                participant.advance(header.dt, &message.records).map(|a| {
                    let mut m = Message::new(MessageKind::Advanced, header.step, a.records);
                    m.header.summary = a.summary;
                    m.header.dt = header.dt;
                    m.header.time = header.time + header.dt;
                    m
                })
            }
            Some(MessageKind::Checkpoint) => participant
                .checkpoint()
                .map(|()| Message::new(MessageKind::Done, header.step, Vec::new())),
            Some(MessageKind::Restore) => participant
                .restore()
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
