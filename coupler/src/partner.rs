//! The master's side of one participant: typed requests over a [`Channel`] with the
//! protocol checks (kind, step, version, failure reports) and the deadline.
use std::time::Duration;

use hvi_protocol::serve::kind_name;
use hvi_protocol::{Channel, Message, MessageKind, PROTOCOL_VERSION, Role, TransportError};

/// Why a coupled run stopped.
#[derive(Debug, thiserror::Error)]
pub enum CouplerError {
    /// A partner failed, died, hung or broke the protocol.
    #[error("{partner} at step {step}: {message}")]
    Partner {
        /// Name of the partner.
        partner: String,
        /// Step at which it happened.
        step: u64,
        /// What happened.
        message: String,
    },
    /// An interface cannot be set up (a slave without a master face, a bad entry).
    #[error(transparent)]
    Interface(#[from] crate::interface::InterfaceError),
    /// The case cannot be run as a coupled case.
    #[error("{0}")]
    Setup(String),
    /// Creating, reading or writing a file or folder failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder concerned.
        path: std::path::PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The run was asked to stop (Ctrl-C) and stopped between two steps.
    #[error("interrupted at step {step} (t = {time:.6e} s)")]
    Interrupted {
        /// Steps completed.
        step: u64,
        /// Time reached (s).
        time: f64,
    },
    /// A checkpoint to restart from is unusable (or one could not be written); names
    /// the file.
    #[error(transparent)]
    Checkpoint(#[from] hvi_protocol::checkpoint::CheckpointError),
}

impl CouplerError {
    /// An [`CouplerError::Io`] about `path`.
    pub fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        CouplerError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// One participant as the master sees it.
pub struct Partner {
    /// Name the coupler expects at the other end (`sph-solver`, `fem-solver`, …).
    pub name: String,
    /// Which side of the interface it plays.
    pub role: Role,
    /// Its output folder below the run's (`sph`, `fem`, `mock`): where its part of a
    /// coupled checkpoint goes.
    pub folder: String,
    channel: Box<dyn Channel>,
    deadline: Duration,
}

impl std::fmt::Debug for Partner {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Partner")
            .field("name", &self.name)
            .field("role", &self.role)
            .field("folder", &self.folder)
            .field("deadline", &self.deadline)
            .finish()
    }
}

impl Partner {
    /// `name` is what the coupler expects at the other end, `folder` its output folder
    /// below the run's; `deadline` bounds every wait for an answer.
    pub fn new(
        name: &str,
        role: Role,
        folder: &str,
        channel: Box<dyn Channel>,
        deadline: Duration,
    ) -> Self {
        Self {
            name: name.to_owned(),
            role,
            folder: folder.to_owned(),
            channel,
            deadline,
        }
    }

    fn error(&self, step: u64, message: impl Into<String>) -> CouplerError {
        CouplerError::Partner {
            partner: self.name.clone(),
            step,
            message: message.into(),
        }
    }

    fn transport(&self, step: u64, e: TransportError) -> CouplerError {
        let message = match e {
            TransportError::Timeout { waited, .. } => {
                format!(
                    "no answer within the deadline of {:.1} s (hung?)",
                    waited.as_secs_f64()
                )
            }
            TransportError::PartnerGone { reason, .. } => format!("partner gone: {reason}"),
            TransportError::Failed { reason, .. } => reason,
        };
        self.error(step, message)
    }

    /// Sends `message` to the participant.
    pub fn send(&mut self, message: Message) -> Result<(), CouplerError> {
        let step = message.header.step;
        self.channel
            .send(message)
            .map_err(|e| self.transport(step, e))
    }

    /// Waits for the answer of kind `expect` to step `step`.
    pub fn receive(&mut self, expect: MessageKind, step: u64) -> Result<Message, CouplerError> {
        let m = self
            .channel
            .receive(self.deadline)
            .map_err(|e| self.transport(step, e))?;
        let h = &m.header;
        if h.protocol_version != PROTOCOL_VERSION {
            return Err(self.error(
                step,
                format!(
                    "speaks protocol version {}, the coupler {PROTOCOL_VERSION}; refused",
                    h.protocol_version
                ),
            ));
        }
        if h.message_kind() == Some(MessageKind::Failed) || h.status != 0 {
            return Err(self.error(h.step, format!("failed: {}", h.text())));
        }
        if h.message_kind() != Some(expect) || h.step != step {
            return Err(self.error(
                step,
                format!(
                    "protocol violation: expected {expect:?} for step {step}, got {} for step {}",
                    kind_name(h),
                    h.step
                ),
            ));
        }
        if h.count != m.records.len() as u64 {
            return Err(self.error(
                step,
                format!(
                    "header announces {} records, the message has {}",
                    h.count,
                    m.records.len()
                ),
            ));
        }
        Ok(m)
    }

    /// Sends `message` and waits for the answer of kind `expect`.
    pub fn request(
        &mut self,
        message: Message,
        expect: MessageKind,
    ) -> Result<Message, CouplerError> {
        let step = message.header.step;
        self.send(message)?;
        self.receive(expect, step)
    }
}
