//! Errors of the FE solver. None of them is a panic: a bad case or mesh file, an
//! tripped stability guard or a failed output write all come back as a [`FemError`].
use std::path::PathBuf;

/// A mesh file that cannot be read. Displays as `FILE:LINE: MESSAGE`.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}{}: {message}", file.display(), line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct MeshError {
    /// The mesh file.
    pub file: PathBuf,
    /// 1-based line, where known.
    pub line: Option<usize>,
    /// What is wrong in it.
    pub message: String,
}

/// Everything that stops an FE run.
#[derive(Debug, thiserror::Error)]
pub enum FemError {
    /// The case asks for something the FE model cannot do.
    #[error("{}: key `{key}`: {message}", file.display())]
    Case {
        /// The case file.
        file: PathBuf,
        /// Dotted key path of the offending value (`fem.constraints[0].node_set`).
        key: String,
        /// What is wrong, for the user.
        message: String,
    },
    /// A mesh file that cannot be read.
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// The case file did not load or validate.
    #[error(transparent)]
    Load(#[from] hvi_case::CaseError),
    /// A stability guard tripped (see [`crate::guards`]).
    #[error(transparent)]
    Guard(Box<hvi_case::guards::GuardViolation>),
    /// A time step the solver cannot take.
    #[error("time step {dt:e} s is not a finite positive number")]
    BadStep {
        /// The step asked for (s).
        dt: f64,
    },
    /// Creating or writing an output file or folder failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// The run was told to stop (a signal) before its end time.
    #[error("interrupted at step {step}, t = {time:.6e} s")]
    Interrupted {
        /// Steps completed.
        step: u64,
        /// Simulated time reached (s).
        time: f64,
    },
    /// A checkpoint, or an output file to continue from one, is unusable.
    #[error(transparent)]
    Checkpoint(#[from] hvi_protocol::checkpoint::CheckpointError),
}

/// An FE error as a command's failure: a bad case, mesh or checkpoint is bad input
/// (exit 2), an interrupt exits 130, anything else is a failed run (exit 1).
impl From<FemError> for hvi_cli::CliError {
    fn from(e: FemError) -> Self {
        match e {
            FemError::Checkpoint(_) | FemError::Case { .. } | FemError::Mesh(_) => {
                Self::Usage(e.to_string())
            }
            FemError::Load(e) => Self::Case(e),
            FemError::Interrupted { .. } => Self::Interrupted(e.to_string()),
            FemError::Guard(_) | FemError::BadStep { .. } | FemError::Io { .. } => {
                Self::Failed(e.to_string())
            }
        }
    }
}

impl FemError {
    pub(crate) fn case(
        file: &std::path::Path,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        FemError::Case {
            file: file.to_path_buf(),
            key: key.into(),
            message: message.into(),
        }
    }

    pub(crate) fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        FemError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}
