//! `sph-solver`: runs one SPH case directly.
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use hvi_cli::{CliError, ParticipantArgs, RunArgs};
use hvi_sph_solver::commands::{run_participant, run_sph_command};

#[derive(Debug, Parser)]
#[command(
    name = "sph-solver",
    version,
    about = "SPH solid-dynamics solver for hypervelocity impact"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run an SPH-only case and write its outputs.
    Run(RunArgs),
    /// Join a coupled run as the SPH participant (the coupler starts this).
    Participant(ParticipantArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result: Result<(), CliError> = match &cli.command {
        Command::Run(args) => run_sph_command(args),
        Command::Participant(args) => run_participant(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
