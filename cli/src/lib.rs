//! The command line that the hvi-cosim binaries share: the options of a run
//! ([`RunArgs`], `coupler run` and `sph-solver run`) and of a participant process
//! ([`ParticipantArgs`], `sph-solver participant` and `coupler mock`), the failed
//! command and its exit code ([`CliError`]: 0 done, 1 a run that did not complete, 2
//! bad input, 130 interrupted), the [`stop_flag`] that SIGINT, SIGTERM and SIGHUP set,
//! and the output folder a run owns ([`folder`]: refused when not empty, the lock,
//! `run.json`, `FAILED`).
//!
//! The types live here, below the solvers and the coupler, because both the SPH
//! solver's binary and the coupler parse them: the coupler runs SPH cases through the
//! SPH solver's driver with the same options, and plays mock partners with the
//! participant's. What drives a solver from these options stays with the solver
//! (`hvi_sph_solver::commands`: `run_sph`, `run_participant`).

pub mod budget;
#[cfg(test)]
mod fuzz;
pub mod progress;

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, OnceLock, PoisonError};

use hvi_case::{CaseError, LoadOptions, LoadedCase};
use hvi_protocol::checkpoint::CheckpointOptions;

pub mod folder;

pub use folder::{Claim, RunFolder, RunRecord};

/// Options of a run command.
#[derive(Clone, Debug, clap::Args)]
pub struct RunArgs {
    /// Case file (TOML).
    pub case: PathBuf,
    /// Output folder (default: `runs/<case name>-<resolution>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Resolution preset from the case's `[resolutions]` (default: the case's default_resolution).
    #[arg(long)]
    pub resolution: Option<String>,
    /// Override a case value, e.g. --set sph.cfl=0.2 or --set parts.plate.spacing=2e-4 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Worker threads [default: all cores].
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress line.
    #[arg(long)]
    pub quiet: bool,
    /// Skip the load-time stability checks (e.g. CFL above 1).
    #[arg(long = "unsafe")]
    pub allow_unsafe: bool,
    /// Write OUT/checkpoint.bin (replacing the one before) at the first step at or after
    /// each multiple of this simulated time (s).
    #[arg(long = "checkpoint-every", value_name = "SECONDS")]
    pub checkpoint_every: Option<f64>,
    /// Continue the run from this checkpoint file (written by --checkpoint-every with
    /// the same case, preset and --set values); the outputs go on in --out.
    #[arg(long, value_name = "FILE")]
    pub restart: Option<PathBuf>,
    /// Clear a non-empty output folder first (without it, a folder that holds files is
    /// refused unless --restart continues the run in it).
    #[arg(long)]
    pub force: bool,
    /// `--max-memory`, `--max-disk`.
    #[command(flatten)]
    pub budget: budget::BudgetArgs,
}

/// A failed command: bad input (exit 2), a run that did not complete (exit 1), or one
/// stopped by a signal (exit 130).
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// The case file could not be loaded (exit 2).
    #[error(transparent)]
    Case(#[from] CaseError),
    /// Bad arguments, or input that the run refused, such as an unusable checkpoint
    /// (exit 2; the message).
    #[error("{0}")]
    Usage(String),
    /// A run that did not complete (exit 1; the message).
    #[error("{0}")]
    Failed(String),
    /// A run stopped by SIGINT, SIGTERM or SIGHUP (exit 130; the message).
    #[error("{0}")]
    Interrupted(String),
    /// A participant process failed at `step` (loading, building, serving).
    #[error("{step}: {message}")]
    Participant {
        /// What it was doing.
        step: &'static str,
        /// Why it failed, on one line.
        message: String,
        /// The case or the arguments were at fault (exit 2) rather than the run (exit 1).
        bad_input: bool,
    },
}

impl CliError {
    /// The process exit code: 0 done, 1 a run that did not complete (guard, partner,
    /// I/O), 2 bad input, 130 interrupted (the same in every binary, docs/cli.md).
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Case(_) | CliError::Usage(_) => 2,
            CliError::Participant { bad_input, .. } => 1 + u8::from(*bad_input),
            CliError::Failed(_) => 1,
            CliError::Interrupted(_) => EXIT_INTERRUPTED,
        }
    }

    /// What `run.json` calls the end of a run that failed so.
    pub fn outcome(&self) -> &'static str {
        match self {
            CliError::Interrupted(_) => "interrupted",
            _ => "failed",
        }
    }

    /// The failure of a participant process at `step`, on one line (line breaks of the
    /// message become `; `).
    pub fn participant(step: &'static str, bad_input: bool, e: impl std::fmt::Display) -> Self {
        let message = e
            .to_string()
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .collect::<Vec<_>>()
            .join("; ");
        CliError::Participant {
            step,
            message,
            bad_input,
        }
    }
}

/// Worker threads: `threads` (at most [`budget::THREADS_PER_CORE`] per core), or every
/// core.
pub fn thread_count(threads: Option<usize>) -> Result<usize, CliError> {
    budget::thread_count(threads)
}

impl RunArgs {
    /// Loads the case with the presets and overrides of these arguments, and refuses
    /// one whose estimated memory or outputs exceed the limits ([`budget`]).
    pub fn load(&self) -> Result<LoadedCase, CliError> {
        let options = LoadOptions {
            allow_unsafe: self.allow_unsafe,
        };
        let loaded =
            hvi_case::load_with(&self.case, self.resolution.as_deref(), &self.set, &options)?;
        let sizes = hvi_case::sizes::Sizes::of(&loaded);
        self.budget.check(&sizes, &self.out_dir(&loaded))?;
        Ok(loaded)
    }

    /// The output folder: `--out`, or `runs/<case name>-<resolution>`.
    pub fn out_dir(&self, case: &LoadedCase) -> PathBuf {
        self.out.clone().unwrap_or_else(|| {
            let res = case.resolution.as_deref().unwrap_or("default");
            PathBuf::from("runs").join(format!("{}-{res}", case.case.name))
        })
    }

    /// Worker threads: `--threads`, or every core.
    pub fn thread_count(&self) -> Result<usize, CliError> {
        thread_count(self.threads)
    }

    /// How this run may treat a non-empty output folder (`--force`, `--restart`);
    /// both at once is refused.
    pub fn claim(&self) -> Result<Claim, CliError> {
        match (self.force, &self.restart) {
            (true, Some(_)) => Err(CliError::Usage(
                "--force and --restart exclude each other: a restart continues the outputs \
                 that --force would clear"
                    .into(),
            )),
            (true, None) => Ok(Claim::Force),
            (false, Some(file)) => Ok(Claim::Restart(file.clone())),
            (false, None) => Ok(Claim::Fresh),
        }
    }

    /// `--checkpoint-every` and `--restart`; the interval must be a positive time.
    pub fn checkpoint_options(&self) -> Result<CheckpointOptions, CliError> {
        if let Some(every) = self.checkpoint_every
            && !(every.is_finite() && every > 0.0)
        {
            return Err(CliError::Usage(format!(
                "--checkpoint-every must be a positive number of seconds, got {every}"
            )));
        }
        Ok(CheckpointOptions {
            every: self.checkpoint_every,
            restart: self.restart.clone(),
        })
    }
}

/// Options of `sph-solver participant`, which the coupler starts for a coupled run.
#[derive(Clone, Debug, clap::Args)]
pub struct ParticipantArgs {
    /// Case file (TOML).
    pub case: PathBuf,
    /// Service prefix of the coupler's shared-memory run to join.
    #[arg(long)]
    pub connect: String,
    /// Output folder of the SPH side.
    #[arg(long)]
    pub out: PathBuf,
    /// Resolution preset from the case's `[resolutions]` (default: the case's default_resolution).
    #[arg(long)]
    pub resolution: Option<String>,
    /// Override a case value, e.g. --set sph.cfl=0.2 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Worker threads [default: all cores].
    #[arg(long)]
    pub threads: Option<usize>,
    /// Longest wait for the coupler's next message (s).
    #[arg(long = "deadline-s", value_name = "SECONDS", default_value_t = 120.0)]
    pub deadline_s: f64,
    /// Skip the load-time stability checks (as the coupler was told).
    #[arg(long = "unsafe")]
    pub allow_unsafe: bool,
}

/// Exit code of a run stopped by a signal (128 + SIGINT, as shells report it).
pub const EXIT_INTERRUPTED: u8 = 130;

/// The folder of the run that has begun, which a second signal marks before it ends
/// the process.
static MARK_ON_SECOND_SIGNAL: Mutex<Option<PathBuf>> = Mutex::new(None);

/// Sets (or clears) the folder a second signal marks ([`RunFolder::begin`]).
pub(crate) fn mark_on_second_signal(path: Option<PathBuf>) {
    *MARK_ON_SECOND_SIGNAL
        .lock()
        .unwrap_or_else(PoisonError::into_inner) = path;
}

/// The flag that the first SIGINT (Ctrl-C), SIGTERM or SIGHUP sets, so the run stops
/// cleanly at the next step (a last frame, `FAILED`, partners stopped, exit 130). A
/// second signal ends the process at once, after writing `FAILED` into the folder of
/// the run that has begun. The handler is installed once a process; every call gives
/// the same flag.
pub fn stop_flag() -> Arc<AtomicBool> {
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let handler_flag = flag.clone();
        let installed = ctrlc::set_handler(move || {
            if handler_flag.swap(true, Ordering::SeqCst) {
                second_signal();
            }
        });
        if installed.is_err() {
            eprintln!("warning: no signal handler installed; Ctrl-C ends the run without cleanup");
        }
        flag
    })
    .clone()
}

/// A second signal: `FAILED` into the run's folder, then exit 130 at once. (ctrlc runs
/// its handler on a thread of its own, not in signal context, so file I/O is safe.)
fn second_signal() -> ! {
    let mark = MARK_ON_SECOND_SIGNAL
        .lock()
        .unwrap_or_else(PoisonError::into_inner)
        .clone();
    if let Some(dir) = mark {
        folder::mark_interrupted(&dir);
    }
    eprintln!("error: interrupted: a second signal ended the process at once");
    std::process::exit(i32::from(EXIT_INTERRUPTED));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_input_exits_2_and_a_failed_run_1() {
        assert_eq!(CliError::Usage("bad".into()).exit_code(), 2);
        assert_eq!(CliError::Failed("broke".into()).exit_code(), 1);
        assert_eq!(CliError::Interrupted("stop".into()).exit_code(), 130);
        assert_eq!(
            CliError::participant("loading the case", true, "x").exit_code(),
            2
        );
        assert_eq!(
            CliError::participant("serving the coupler", false, "x").exit_code(),
            1
        );
    }

    #[test]
    fn a_participant_failure_is_one_line() {
        let e = CliError::participant("building the SPH model", true, "first\n  second \n\nthird");
        assert_eq!(
            e.to_string(),
            "building the SPH model: first; second; third"
        );
    }

    #[test]
    fn threads_are_at_least_one() {
        assert!(matches!(thread_count(Some(0)), Err(CliError::Usage(_))));
        assert_eq!(thread_count(Some(3)).unwrap(), 3);
        assert!(thread_count(None).unwrap() >= 1);
    }
}
