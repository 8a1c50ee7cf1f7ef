//! What the command line runs on the SPH solver: an SPH case ([`run_sph`], for
//! `sph-solver run` and `coupler run`) and the SPH side of a coupled run
//! ([`run_participant`], for `sph-solver participant`). Their options, errors and exit
//! codes are `hvi_cli`'s.

use std::time::Duration;

use hvi_analysis::MetricsReport;
use hvi_analysis::report::metrics_table;
use hvi_case::{LoadOptions, LoadedCase};
use hvi_cli::{CliError, ParticipantArgs, RunArgs, stop_flag, thread_count};

use crate::SphParticipant;
use crate::output::OutputError;
use crate::participant::NAME;
use crate::run::{RunError, RunOptions, run_case};

/// Loads the case, builds the SPH participant and serves the coupler over shared
/// memory until it finalises the run.
pub fn run_participant(args: &ParticipantArgs) -> Result<(), CliError> {
    let deadline = Duration::try_from_secs_f64(args.deadline_s)
        .ok()
        .filter(|d| !d.is_zero())
        .ok_or_else(|| {
            CliError::participant(
                "arguments",
                true,
                format!(
                    "--deadline-s must be a positive number of seconds, got {}",
                    args.deadline_s
                ),
            )
        })?;
    let threads =
        thread_count(args.threads).map_err(|e| CliError::participant("arguments", true, e))?;
    let case = hvi_case::load_with(
        &args.case,
        args.resolution.as_deref(),
        &args.set,
        &LoadOptions {
            allow_unsafe: args.allow_unsafe,
        },
    )
    .map_err(|e| CliError::participant("loading the case", true, e))?;
    let mut participant = SphParticipant::new(&case, threads, Some(args.out.clone()))
        .map_err(|e| CliError::participant("building the SPH model", true, e))?;
    hvi_protocol::shm::serve_over_shm(&mut participant, &args.connect, NAME, deadline)
        .map_err(|e| CliError::participant("serving the coupler", false, e))
}

/// A run that did not complete as a command's failure: an unusable checkpoint is bad
/// input (exit 2), an interrupt exits 130, anything else is a failed run (exit 1).
fn run_error(e: RunError) -> CliError {
    match e {
        RunError::Output(OutputError::Checkpoint(_)) => CliError::Usage(e.to_string()),
        RunError::Interrupted { .. } => CliError::Interrupted(e.to_string()),
        _ => CliError::Failed(e.to_string()),
    }
}

/// `sph-solver run`: loads the case and runs it ([`run_sph`]) in an output folder the
/// run owns ([`hvi_cli::folder::run_in`]).
pub fn run_sph_command(args: &RunArgs) -> Result<(), CliError> {
    let claim = args.claim()?;
    let case = args.load()?;
    let record = hvi_cli::RunRecord {
        case: &case,
        threads: args.thread_count()?,
        transport: "none",
    };
    let check = || match args.restart.as_deref() {
        Some(path) => {
            crate::run::check_restart(&case, path).map_err(|e| CliError::Usage(e.to_string()))
        }
        None => Ok(()),
    };
    hvi_cli::folder::run_in(&args.out_dir(&case), claim, &record, check, || {
        run_sph(args, &case).map(|_| ())
    })
}

/// Runs an SPH case from the command line and prints its metrics table (the folder
/// is the caller's to own).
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
    let report = run_case(case, &options).map_err(run_error)?;
    print!("{}", metrics_table(&report));
    // The energy guard on the finished run (`guards.energy_error`), frames and history kept (a failed run leaves no metrics.json).
    case.case
        .guards
        .check_energy_balance(report.energy.relative_error)
        .map_err(|m| CliError::Failed(format!("{}: {m}", case.case.name)))?;
    Ok(report)
}
