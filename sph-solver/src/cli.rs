//! Command-line front end shared by `sph-solver run` and `coupler run` for SPH cases,
//! and `sph-solver participant`, which joins a coupled run.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use hvi_case::{CaseError, LoadOptions, LoadedCase};
use hvi_protocol::checkpoint::CheckpointOptions;

use hvi_analysis::MetricsReport;
use hvi_analysis::report::metrics_table;

use crate::SphParticipant;
use crate::output::OutputError;
use crate::participant::NAME;
use crate::run::{RunError, RunOptions, run_case};

/// Options of a run command.
#[derive(Clone, Debug, clap::Args)]
pub struct RunArgs {
    /// Case file (TOML).
    pub case: PathBuf,
    /// Output folder [default: runs/<case name>-<resolution>].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Resolution preset from the case's [resolutions] (default: the case's default_resolution).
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
}

/// A failed command: bad input (exit 2) or a run that did not complete (exit 1).
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error(transparent)]
    Case(#[from] CaseError),
    #[error("{0}")]
    Run(#[from] RunError),
    #[error("{0}")]
    Usage(String),
    /// Another solver's run failed (its message).
    #[error("{0}")]
    Failed(String),
    /// `sph-solver participant` failed at `step` (loading, building, serving).
    #[error("{step}: {message}")]
    Participant {
        step: &'static str,
        message: String,
        /// The case or the arguments were at fault (exit 2) rather than the run (exit 1).
        bad_input: bool,
    },
}

impl CliError {
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Case(_)
            | CliError::Usage(_)
            | CliError::Run(RunError::Output(OutputError::Checkpoint(_))) => 2,
            CliError::Participant { bad_input, .. } => 1 + u8::from(*bad_input),
            CliError::Run(_) | CliError::Failed(_) => 1,
        }
    }
}

/// Worker threads: `threads`, or every core.
fn thread_count(threads: Option<usize>) -> Result<usize, CliError> {
    match threads {
        Some(0) => Err(CliError::Usage("--threads must be at least 1".into())),
        Some(n) => Ok(n),
        None => Ok(std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)),
    }
}

impl RunArgs {
    /// Loads the case with the presets and overrides of these arguments.
    pub fn load(&self) -> Result<LoadedCase, CliError> {
        let options = LoadOptions {
            allow_unsafe: self.allow_unsafe,
        };
        Ok(hvi_case::load_with(
            &self.case,
            self.resolution.as_deref(),
            &self.set,
            &options,
        )?)
    }

    /// The output folder: `--out`, or `runs/<case name>-<resolution>`.
    pub fn out_dir(&self, case: &LoadedCase) -> PathBuf {
        self.out.clone().unwrap_or_else(|| {
            let res = case.resolution.as_deref().unwrap_or("default");
            PathBuf::from("runs").join(format!("{}-{res}", case.case.name))
        })
    }

    pub fn thread_count(&self) -> Result<usize, CliError> {
        thread_count(self.threads)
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
    /// Resolution preset from the case's [resolutions] (default: the case's default_resolution).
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

/// The failure of `sph-solver participant` at `step`, on one line (line breaks of the
/// message become `; `).
fn participant_error(step: &'static str, bad_input: bool, e: impl std::fmt::Display) -> CliError {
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

/// Loads the case, builds the SPH participant and serves the coupler over shared
/// memory until it finalises the run.
pub fn run_participant(args: &ParticipantArgs) -> Result<(), CliError> {
    let deadline = Duration::try_from_secs_f64(args.deadline_s)
        .ok()
        .filter(|d| !d.is_zero())
        .ok_or_else(|| {
            participant_error(
                "arguments",
                true,
                format!(
                    "--deadline-s must be a positive number of seconds, got {}",
                    args.deadline_s
                ),
            )
        })?;
    let threads =
        thread_count(args.threads).map_err(|e| participant_error("arguments", true, e))?;
    let case = hvi_case::load_with(
        &args.case,
        args.resolution.as_deref(),
        &args.set,
        &LoadOptions {
            allow_unsafe: args.allow_unsafe,
        },
    )
    .map_err(|e| participant_error("loading the case", true, e))?;
    let mut participant = SphParticipant::new(&case, threads, Some(args.out.clone()))
        .map_err(|e| participant_error("building the SPH model", true, e))?;
    hvi_protocol::shm::serve_over_shm(&mut participant, &args.connect, NAME, deadline)
        .map_err(|e| participant_error("serving the coupler", false, e))
}

/// A flag that the first Ctrl-C (SIGINT) or SIGTERM sets, so the run stops cleanly at
/// the next step; a second signal ends the process at once.
pub fn stop_flag() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let handler_flag = flag.clone();
    let installed = ctrlc::set_handler(move || {
        if handler_flag.swap(true, Ordering::SeqCst) {
            std::process::exit(130);
        }
    });
    if installed.is_err() {
        eprintln!("warning: no signal handler installed; Ctrl-C ends the run without cleanup");
    }
    flag
}

/// Runs an SPH case from the command line and prints its metrics table.
pub fn run_sph(args: &RunArgs, case: &LoadedCase) -> Result<MetricsReport, CliError> {
    let out = args.out_dir(case);
    let options = RunOptions {
        out: out.clone(),
        threads: args.thread_count()?,
        quiet: args.quiet,
        stop: stop_flag(),
        checkpoint: args.checkpoint_options()?,
    };
    if !args.quiet {
        eprintln!(
            "running {} ({}), {} thread(s), output in {}",
            case.case.name,
            case.resolution.as_deref().unwrap_or("as written"),
            options.threads,
            out.display()
        );
    }
    let report = run_case(case, &options)?;
    print!("{}", metrics_table(&report));
    Ok(report)
}
