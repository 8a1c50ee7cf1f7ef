//! In-process transport: crossbeam channels between threads. A participant thread that
//! ends (or panics) drops its end, and the master's next receive reports it gone.
use std::time::Duration;

use crossbeam::channel::{Receiver, RecvTimeoutError, Sender, bounded};

use crate::{Channel, Message, TransportError};

/// One end of an in-process link.
#[derive(Debug)]
pub struct ThreadChannel {
    partner: String,
    tx: Sender<Message>,
    rx: Receiver<Message>,
}

/// A connected pair: (master end, participant end). `participant` names the
/// participant (the master end's partner); the participant end's partner is `coupler`.
pub fn pair(participant: &str) -> (ThreadChannel, ThreadChannel) {
    // Lockstep alternation needs one slot per direction; two leave room for a failure
    // notice sent while an answer is still unread.
    let (to_participant, from_master) = bounded(2);
    let (to_master, from_participant) = bounded(2);
    (
        ThreadChannel {
            partner: participant.to_owned(),
            tx: to_participant,
            rx: from_participant,
        },
        ThreadChannel {
            partner: "coupler".to_owned(),
            tx: to_master,
            rx: from_master,
        },
    )
}

impl Channel for ThreadChannel {
    fn partner(&self) -> &str {
        &self.partner
    }

    fn send(&mut self, message: Message) -> Result<(), TransportError> {
        // Bounded: a full queue blocks rather than dropping; a partner that reads
        // nothing within the deadline is reported as hung.
        self.tx
            .send_timeout(message, Duration::from_secs(60))
            .map_err(|e| match e {
                crossbeam::channel::SendTimeoutError::Timeout(_) => TransportError::Timeout {
                    partner: self.partner.clone(),
                    waited: Duration::from_secs(60),
                },
                crossbeam::channel::SendTimeoutError::Disconnected(_) => {
                    TransportError::PartnerGone {
                        partner: self.partner.clone(),
                        reason: "its thread ended".to_owned(),
                    }
                }
            })
    }

    fn receive(&mut self, deadline: Duration) -> Result<Message, TransportError> {
        self.rx.recv_timeout(deadline).map_err(|e| match e {
            RecvTimeoutError::Timeout => TransportError::Timeout {
                partner: self.partner.clone(),
                waited: deadline,
            },
            RecvTimeoutError::Disconnected => TransportError::PartnerGone {
                partner: self.partner.clone(),
                reason: "its thread ended".to_owned(),
            },
        })
    }
}
