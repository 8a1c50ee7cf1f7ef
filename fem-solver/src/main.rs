//! `fem-solver`: runs an FE-only case, or exports a case's FE mesh.
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use hvi_cli::{Claim, CliError, RunRecord};
use hvi_fem_solver::run::RunOptions;

#[derive(Debug, Parser)]
#[command(
    name = "fem-solver",
    version,
    about = "Explicit hex8 FE solver of hvi-cosim"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run an FE-only case and write history.csv, gauges.csv, fem.pvd + .vtu and metrics.json.
    Run {
        /// Case file (TOML).
        case: PathBuf,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Resolution preset from the case's `[resolutions]`.
        #[arg(long)]
        resolution: Option<String>,
        /// Override a case value: --set key.path=value (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Worker threads of the element and node loops.
        #[arg(long, default_value_t = 1)]
        threads: usize,
        /// No progress output.
        #[arg(long)]
        quiet: bool,
        /// Write OUT/checkpoint.bin (replacing the one before) at the first step at or
        /// after each multiple of this simulated time (s).
        #[arg(long = "checkpoint-every", value_name = "SECONDS")]
        checkpoint_every: Option<f64>,
        /// Continue the run from this checkpoint file (same case, preset and --set
        /// values); the outputs go on in --out.
        #[arg(long, value_name = "FILE")]
        restart: Option<PathBuf>,
        /// Clear a non-empty output folder first (without it, a folder that holds files
        /// is refused unless --restart continues the run in it).
        #[arg(long)]
        force: bool,
    },
    /// Join a coupled run as its structure (the coupler starts this with --transport shm).
    Participant {
        /// Case file (TOML).
        case: PathBuf,
        /// Shared-memory run prefix of the coupler to join.
        #[arg(long)]
        connect: String,
        /// Output folder of the FE side.
        #[arg(long)]
        out: PathBuf,
        #[arg(long)]
        resolution: Option<String>,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        #[arg(long, default_value_t = 1)]
        threads: usize,
        /// Longest wait for the coupler's next message (s).
        #[arg(long = "deadline-s", value_name = "SECONDS", default_value_t = 120.0)]
        deadline_s: f64,
        /// Skip the load-time stability checks.
        #[arg(long = "unsafe")]
        allow_unsafe: bool,
    },
    /// Write the case's FE mesh (generated or read) as an LS-DYNA keyword file.
    Mesh {
        case: PathBuf,
        /// Keyword file to write.
        #[arg(long)]
        out: PathBuf,
        #[arg(long)]
        resolution: Option<String>,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
}

/// Serves the case's FE model to the coupler over shared memory.
#[allow(clippy::too_many_arguments)]
fn participant(
    case: &std::path::Path,
    connect: &str,
    out: PathBuf,
    resolution: Option<&str>,
    set: &[String],
    threads: usize,
    deadline_s: f64,
    allow_unsafe: bool,
) -> Result<(), CliError> {
    let loaded = hvi_case::load_with(
        case,
        resolution,
        set,
        &hvi_case::LoadOptions { allow_unsafe },
    )
    .map_err(|e| CliError::participant("loading the case", true, e))?;
    if !(deadline_s.is_finite() && deadline_s > 0.0) {
        return Err(CliError::participant(
            "arguments",
            true,
            format!("--deadline-s must be a positive number of seconds, got {deadline_s}"),
        ));
    }
    let mut p =
        hvi_fem_solver::participant::FemParticipant::new(&loaded, threads.max(1), Some(out))
            .map_err(|e| CliError::participant("building the FE model", true, e))?;
    hvi_protocol::shm::serve_over_shm(
        &mut p,
        connect,
        hvi_fem_solver::participant::NAME,
        std::time::Duration::from_secs_f64(deadline_s),
    )
    .map_err(|e| CliError::participant("serving the coupler", false, e))
}

/// The options of `fem-solver run`.
#[derive(Debug)]
struct RunCommand {
    case: PathBuf,
    out: PathBuf,
    resolution: Option<String>,
    set: Vec<String>,
    threads: usize,
    quiet: bool,
    checkpoint_every: Option<f64>,
    restart: Option<PathBuf>,
    force: bool,
}

/// `fem-solver run`, as stages: check the options, load the case, and run it in an
/// output folder the run owns ([`hvi_cli::folder::run_in`]: refused if it holds
/// another run's files, `run.json`, `FAILED` on failure, Ctrl-C / SIGTERM / SIGHUP stop
/// it cleanly with exit 130).
fn run(command: RunCommand) -> Result<(), CliError> {
    if let Some(t) = command
        .checkpoint_every
        .filter(|t| !(t.is_finite() && *t > 0.0))
    {
        return Err(CliError::Usage(format!(
            "--checkpoint-every must be a positive number of seconds, got {t}"
        )));
    }
    if command.threads == 0 {
        return Err(CliError::Usage("--threads must be at least 1".into()));
    }
    let claim = match (command.force, &command.restart) {
        (true, Some(_)) => {
            return Err(CliError::Usage(
                "--force and --restart exclude each other: a restart continues the outputs \
                 that --force would clear"
                    .into(),
            ));
        }
        (true, None) => Claim::Force,
        (false, Some(file)) => Claim::Restart(file.clone()),
        (false, None) => Claim::Fresh,
    };
    let loaded = hvi_case::load(&command.case, command.resolution.as_deref(), &command.set)?;
    let options = RunOptions {
        out: Some(command.out.clone()),
        threads: command.threads,
        progress: !command.quiet,
        checkpoint: hvi_protocol::checkpoint::CheckpointOptions {
            every: command.checkpoint_every,
            restart: command.restart.clone(),
        },
        stop: hvi_cli::stop_flag(),
    };
    let record = RunRecord {
        case: &loaded,
        threads: command.threads,
        transport: "none",
    };
    let check = || match command.restart.as_deref() {
        Some(path) => hvi_fem_solver::run::check_restart(&loaded, path)
            .map_err(|e| CliError::Usage(e.to_string())),
        None => Ok(()),
    };
    let summary = hvi_cli::folder::run_in(&command.out, claim, &record, check, || {
        Ok(hvi_fem_solver::run::run(&loaded, &options)?)
    })?;
    if !command.quiet {
        eprintln!(
            "{} steps, {} elements, {:.2} s wall; metrics in {}",
            summary.steps,
            summary.elements,
            summary.wall_s,
            command.out.join("metrics.json").display()
        );
        for (k, v) in &summary.values.metrics {
            match summary.values.reference.get(k) {
                Some(r) => eprintln!(
                    "  {k} = {v:.6} (reference {r}, {:+.2} %)",
                    100.0 * (v - r) / r
                ),
                None => eprintln!("  {k} = {v:.6}"),
            }
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run {
            case,
            out,
            resolution,
            set,
            threads,
            quiet,
            checkpoint_every,
            restart,
            force,
        } => run(RunCommand {
            case,
            out,
            resolution,
            set,
            threads,
            quiet,
            checkpoint_every,
            restart,
            force,
        }),
        Command::Participant {
            case,
            connect,
            out,
            resolution,
            set,
            threads,
            deadline_s,
            allow_unsafe,
        } => participant(
            &case,
            &connect,
            out,
            resolution.as_deref(),
            &set,
            threads,
            deadline_s,
            allow_unsafe,
        ),
        Command::Mesh {
            case,
            out,
            resolution,
            set,
        } => hvi_fem_solver::model::export_keyword(&case, resolution.as_deref(), &set, &out)
            .map_err(CliError::from),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
