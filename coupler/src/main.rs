//! `coupler`: the hvi-cosim user command. Runs SPH-only, FE-only and coupled cases,
//! checks case files without running them, and plays mock partners.
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use hvi_case::LoadOptions;
use hvi_cli::{CliError, ParticipantArgs, RunArgs};
use hvi_coupler::coupled::run_coupled;
use hvi_coupler::launch::{LaunchSpec, Player, build, players};
use hvi_coupler::master::MasterOptions;
use hvi_sph_solver::commands::run_sph;

/// `println!` that gives up quietly once standard output has closed (`coupler run … |
/// head`): a run's record is its output folder, and a closed pipe must not end it with
/// a panic.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

// The multi-run commands; declared after `say!` so that they can use it.
#[path = "main/studies.rs"]
mod studies;

#[derive(Debug, Parser)]
#[command(
    name = "coupler",
    version,
    about = "hvi-cosim: coupled SPH–FE hypervelocity impact simulation"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// How coupled solvers talk to each other.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum Transport {
    /// Solvers on threads of this process.
    Threads,
    /// Solvers in separate processes over iceoryx2 shared memory.
    Shm,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Measure a debris-cloud case's metrics on a peer code's final particles (a LAMMPS
    /// text dump) by this project's definitions, and print them against the case's
    /// references (`scripts/peer-lammps.sh` runs the whole comparison).
    PeerMetrics {
        /// The case whose geometry, metric settings and references apply.
        case: std::path::PathBuf,
        /// The peer's dump: `write_dump all custom FILE id type mass x y z vx vy vz`.
        dump: std::path::PathBuf,
        /// Resolution preset of the case (its spacing gives each particle's h).
        #[arg(long)]
        resolution: Option<String>,
        /// The case's part for each of the peer's atom types, in type order.
        #[arg(long, value_delimiter = ',', default_value = "plate,projectile")]
        parts: Vec<String>,
        /// Time of the dump after first contact (s).
        #[arg(long = "time-s", default_value_t = 16.0e-6)]
        time_s: f64,
        /// Also write the peer's metrics as JSON (`metrics.json`'s schema) to this file.
        #[arg(long)]
        json: Option<std::path::PathBuf>,
    },
    /// Run a case and write its outputs.
    Run {
        #[command(flatten)]
        args: RunArgs,
        /// Transport between coupled solvers (ignored by single-solver cases).
        #[arg(long, value_enum, default_value = "threads")]
        transport: Transport,
        /// Longest wait for any one answer of a coupled partner (s); a partner silent
        /// for longer is taken as hung and the run stops.
        #[arg(long = "deadline-s", value_name = "SECONDS", default_value_t = 120.0)]
        deadline_s: f64,
    },
    /// Play the case's `[mock]` partner in a coupled run over shared memory (the
    /// coupler starts this itself with --transport shm).
    Mock {
        #[command(flatten)]
        args: ParticipantArgs,
    },
    /// Run the stress-test suite: every variant as its own `coupler run`, each either
    /// bounded (energy within 2 %, speeds within twice the initial) or stopped by a
    /// guard; writes `stress.md` and exits non-zero if any variant failed.
    Stress {
        /// Output folder (one sub-folder a variant, plus stress.md).
        #[arg(long, default_value = "runs/stress")]
        out: std::path::PathBuf,
        /// The short suite of the test command instead of the full one.
        #[arg(long)]
        quick: bool,
        /// Folder of the case files.
        #[arg(long, default_value = "cases")]
        cases: std::path::PathBuf,
        /// Only variants whose name contains this text.
        #[arg(long)]
        only: Option<String>,
        /// The fault campaign instead (signals, kills, two runs into one folder,
        /// damaged checkpoints): writes `faults.md`, and exits non-zero unless every
        /// case shows 0 panics, 0 hangs, 0 leaks and 0 data lost.
        #[arg(long)]
        faults: bool,
        /// Wall-clock limit of one variant (s); past it the variant counts as hung. The
        /// full suite's 1e5-step SPH elastic run alone takes about 12 min on one core.
        #[arg(long = "timeout-s", default_value_t = 3600.0)]
        timeout_s: f64,
    },
    /// Run time against error: run a case at several resolution presets (each as its
    /// own `coupler run` into `OUT/<resolution>/`) and write OUT/bench.md and
    /// OUT/bench.json (particles, elements, steps, wall time, each metric's error).
    Bench {
        /// Case file (TOML).
        case: std::path::PathBuf,
        /// Resolution presets, comma-separated, in the order to run them.
        #[arg(long, value_delimiter = ',', default_value = "coarse,medium,fine")]
        resolutions: Vec<String>,
        /// Output folder.
        #[arg(long, default_value = "runs/bench")]
        out: std::path::PathBuf,
        /// Worker threads of each run [default: all cores].
        #[arg(long)]
        threads: Option<usize>,
        /// Override a case value in every run (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// The simulation's ballistic limit d_c(V) of a Whipple case beside the BLE's: per
    /// velocity, bisect the projectile diameter between a run that does not perforate
    /// the rear wall and one that does (each an ordinary `coupler run` into
    /// OUT/v<V>_d<D>/, reused when finished); writes ballistic_limit.csv, tries.csv,
    /// ballistic_limit.md and ballistic_limit.png.
    BallisticLimit {
        /// Case file (TOML), a Whipple case with a sphere projectile.
        case: std::path::PathBuf,
        /// Impact speeds (km/s), comma-separated.
        #[arg(long, value_delimiter = ',', required = true)]
        velocities: Vec<f64>,
        #[arg(long)]
        resolution: Option<String>,
        /// Relative width of the final bracket, (P − NP) / midpoint.
        #[arg(long, default_value_t = 0.05)]
        tolerance: f64,
        /// Runs side by side; each gets the cores over this many threads.
        #[arg(long, default_value_t = 1)]
        jobs: usize,
        /// Override a case value in every run (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Output folder.
        #[arg(long, default_value = "runs/ballistic-limit")]
        out: std::path::PathBuf,
    },
    /// Validate a case and print its scene (parts, particles, estimated steps and memory) without running it.
    Check {
        /// Case file (TOML).
        case: std::path::PathBuf,
        #[arg(long)]
        resolution: Option<String>,
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Skip the load-time stability checks.
        #[arg(long = "unsafe")]
        allow_unsafe: bool,
        /// `--max-memory`, `--max-disk` (checked as `run` would).
        #[command(flatten)]
        budget: hvi_cli::budget::BudgetArgs,
    },
    /// Draw the PNG plots of a finished run folder into DIR/plots (energy and gauge
    /// histories, debris side views, mass–velocity histogram, FE von Mises fringes), or
    /// of a `coupler bench` folder (DIR/error_vs_wall_time.png from its bench.json).
    Plots {
        /// Run folder (the --out of `coupler run`).
        dir: std::path::PathBuf,
        /// The run's case file, for the part names in the side views' legend.
        #[arg(long)]
        case: Option<std::path::PathBuf>,
    },
}

/// `coupler plots`: writes DIR/plots/*.png and lists them.
fn plots(dir: &std::path::Path, case: Option<&std::path::Path>) -> Result<(), CliError> {
    if dir.join("bench.json").exists() {
        let path =
            hvi_coupler::report::redraw_bench(dir).map_err(|e| CliError::Failed(e.to_string()))?;
        say!("{}", path.display());
        return Ok(());
    }
    let mut options = hvi_plot::RunPlotOptions::default();
    if let Some(case) = case {
        let loaded = hvi_case::load_with(case, None, &[], &LoadOptions { allow_unsafe: true })?;
        options = hvi_coupler::report::options(&loaded);
    }
    let written =
        hvi_plot::plots_for_run(dir, &options).map_err(|e| CliError::Failed(e.to_string()))?;
    for path in &written {
        say!("{}", path.display());
    }
    Ok(())
}

/// Most steps `check` accepts for either solver's estimate: beyond this a material or a
/// spacing is off by orders of magnitude (the shipped cases take 300 to 6 000).
const MAX_STEPS: f64 = 1.0e9;

/// Refuses an estimated step count above [`MAX_STEPS`] (or not a number).
fn check_steps(solver: &str, end: f64, dt: f64) -> Result<u64, CliError> {
    let steps = (end / dt).ceil();
    if steps.is_finite() && (0.0..=MAX_STEPS).contains(&steps) {
        Ok(steps as u64)
    } else {
        Err(CliError::Usage(format!(
            "{solver}: time.end {end:.3e} s over a stable step of {dt:.3e} s is {steps:.3e} steps, \
             more than {MAX_STEPS:e}: check the materials' stiffness and the spacing"
        )))
    }
}

/// Particle-steps and element-steps per second and thread measured on the whipple-7.1
/// coarse run (docs/bench/run-times.md): the wall-time estimate of `check`.
const PARTICLE_STEPS_PER_S: f64 = 2.2e5;
const ELEMENT_STEPS_PER_S: f64 = 1.1e6;

fn check(
    case: &std::path::Path,
    resolution: Option<&str>,
    set: &[String],
    allow_unsafe: bool,
    budget: &hvi_cli::budget::BudgetArgs,
) -> Result<(), CliError> {
    let loaded = hvi_case::load_with(case, resolution, set, &LoadOptions { allow_unsafe })?;
    let sizes = hvi_case::sizes::Sizes::of(&loaded);
    let out = std::path::PathBuf::from("runs").join(format!(
        "{}-{}",
        loaded.case.name,
        loaded.resolution.as_deref().unwrap_or("default")
    ));
    budget.check(&sizes, &out)?;
    let c = &loaded.case;
    say!(
        "case {} ({}): {}",
        c.name,
        loaded.resolution.as_deref().unwrap_or("as written"),
        case.display()
    );
    if !c.description.is_empty() {
        say!("  {}", c.description);
    }
    say!(
        "  time: end {:.3} µs, measure {:.3} µs after contact, frames every {:.3} µs",
        c.time.end * 1e6,
        c.time.measure * 1e6,
        c.time.output_interval * 1e6
    );
    let scene = hvi_sph_solver::scene::summarise(&loaded);
    say!(
        "  {:<14} {:<20} {:<9} {:>11} {:>11} {:>11} {:>10}",
        "part",
        "material",
        "shape",
        "spacing mm",
        "particles",
        "mass g",
        "speed m/s"
    );
    for p in &scene.parts {
        say!(
            "  {:<14} {:<20} {:<9} {:>11.4} {:>11} {:>11.4} {:>10.1}",
            p.name,
            p.material,
            p.shape,
            p.spacing * 1e3,
            p.particles,
            p.mass * 1e3,
            p.speed
        );
    }
    for s in &c.symmetry {
        say!(
            "  symmetry plane {:?} = {} m, material {:?}",
            s.axis,
            s.position,
            s.keep
        );
    }
    if let Some(b) = &c.deactivation_box {
        say!("  deactivation box {:?} .. {:?} m", b.min, b.max);
    }
    let sph_steps = if scene.particles > 0 {
        check_steps("SPH", c.time.end, scene.estimated_dt)?
    } else {
        0
    };
    say!(
        "  total: {} particles; estimated dt {:.3e} s, about {} steps",
        scene.particles,
        scene.estimated_dt,
        sph_steps
    );
    for (i, interface) in c.interfaces.iter().enumerate() {
        match interface {
            hvi_case::coupling::Interface::Tied(t) => say!(
                "  interfaces[{i}]: tied, slaves of `{}` in {:?} .. {:?} m onto `{}`",
                t.sph_part,
                t.slaves.min,
                t.slaves.max,
                t.fe_segments
            ),
            hvi_case::coupling::Interface::Penalty(p) => say!(
                "  interfaces[{i}]: penalty{}, parts {:?} against `{}`, stiffness scale {}, damping {}",
                if p.bonded { " (bonded)" } else { "" },
                p.sph_parts,
                p.fe_segments,
                p.stiffness_scale,
                p.damping
            ),
        }
    }
    if let Some(m) = &c.mock {
        say!("  mock partner: {m:?}");
    }
    let mut element_steps = 0.0;
    if let Some(model) = &c.fem {
        let fem = hvi_fem_solver::FemSolver::new(&loaded, 1)
            .map_err(|e| CliError::Usage(e.to_string()))?;
        hvi_fem_solver::participant::check_segment_sets(&loaded, &fem)?;
        for w in fem.warnings() {
            say!("  warning: {w}");
        }
        let parts = fem.part_extents(model.parts.len());
        for (i, (part, extent)) in model.parts.iter().zip(&parts).enumerate() {
            let hybrid = match model.hybrid_target(&c.parts, i) {
                Some(target) => format!(
                    ", hybrid: failed elements become particles of `{}`",
                    c.parts[target].name
                ),
                None => String::new(),
            };
            say!(
                "  FE part {:<14} {:<20} {:>8} elements, mass {:.4} g, box {} mm{hybrid}",
                part.name,
                part.material,
                extent.elements,
                extent.mass * 1e3,
                extent.box_mm()
            );
        }
        if let Some(e) = &model.erosion {
            say!(
                "  FE erosion: effective plastic strain {}, on spall {}",
                e.plastic_strain
                    .map_or_else(|| "never".to_owned(), |s| s.to_string()),
                if e.on_spall { "yes" } else { "no" }
            );
        }
        let dt = fem.stable_dt();
        let fe_steps = check_steps("FE", c.time.end, dt)?;
        say!(
            "  FE: {} elements, {} nodes; stable dt {:.3e} s (smallest element), about {} steps",
            fem.element_count(),
            fem.positions().len(),
            dt,
            fe_steps
        );
        element_steps = fe_steps as f64 * fem.element_count() as f64;
    }
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
    let wall = (sph_steps as f64 * scene.particles as f64 / PARTICLE_STEPS_PER_S
        + element_steps / ELEMENT_STEPS_PER_S)
        / threads;
    say!(
        "  estimates: peak memory {}, outputs {} in {} frames, wall time about {wall:.0} s \
         on {threads} threads (at {PARTICLE_STEPS_PER_S:.1e} particle-steps/s and \
         {ELEMENT_STEPS_PER_S:.1e} element-steps/s per thread)",
        hvi_cli::budget::fmt_bytes(sizes.memory_bytes),
        hvi_cli::budget::fmt_bytes(sizes.disk_bytes),
        sizes.frames
    );
    Ok(())
}

/// Prints the metrics of a `metrics.json` document against its reference.
fn print_metrics(json: &serde_json::Value) {
    say!(
        "{:<40} {:>12} {:>12} {:>9}",
        "metric",
        "value",
        "reference",
        "error %"
    );
    if let Some(metrics) = json["metrics"].as_object() {
        for (name, value) in metrics {
            let reference = json["reference"][name]
                .as_f64()
                .map(|r| format!("{r:.4}"))
                .unwrap_or_default();
            let error = json["error_pct"][name]
                .as_f64()
                .map(|e| format!("{e:+.2}"))
                .unwrap_or_default();
            say!(
                "{name:<40} {:>12.4} {reference:>12} {error:>9}",
                value.as_f64().unwrap_or(f64::NAN)
            );
        }
    }
}

fn run_fem(args: &RunArgs, case: &hvi_case::LoadedCase) -> Result<(), CliError> {
    let out = args.out_dir(case);
    let options = hvi_fem_solver::run::RunOptions {
        out: Some(out.clone()),
        threads: args.thread_count()?,
        progress: !args.quiet,
        checkpoint: args.checkpoint_options()?,
        stop: hvi_cli::stop_flag(),
    };
    if !args.quiet {
        eprintln!(
            "running FE case {}, {} thread(s), output in {}",
            case.case.name,
            options.threads,
            out.display()
        );
    }
    let summary = hvi_fem_solver::run::run(case, &options).map_err(CliError::from)?;
    say!(
        "{}: {} elements, {} steps, {:.1} s wall",
        case.case.name,
        summary.elements,
        summary.steps,
        summary.wall_s
    );
    print_metrics(&summary.json);
    let relative = summary.relative_energy_error();
    end_of_run_guards(case, relative, None)
}

/// The guards judged on a finished run, outputs written: the energy balance
/// (`guards.energy_error`) and, for a coupled run, the deepest penetration behind a
/// penalty face against `guards.penetration` spacings of the finest penalty part.
fn end_of_run_guards(
    case: &hvi_case::LoadedCase,
    energy_balance: f64,
    penetration_m: Option<f64>,
) -> Result<(), CliError> {
    let guards = &case.case.guards;
    let failed = |message: String| CliError::Failed(format!("{}: {message}", case.case.name));
    guards
        .check_energy_balance(energy_balance)
        .map_err(failed)?;
    let spacing = case
        .case
        .interfaces
        .iter()
        .filter_map(|i| match i {
            hvi_case::coupling::Interface::Penalty(p) => Some(p),
            hvi_case::coupling::Interface::Tied(_) => None,
        })
        .flat_map(|p| {
            (0..case.case.parts.len()).filter(|&k| {
                p.sph_parts.is_empty() || p.sph_parts.contains(&case.case.parts[k].name)
            })
        })
        .chain(
            // A mock wall pushes every particle.
            case.case
                .mock
                .iter()
                .filter(|m| matches!(m, hvi_case::coupling::MockPartner::RigidWall(_)))
                .flat_map(|_| 0..case.case.parts.len()),
        )
        .map(|k| case.part_spacing(k))
        .fold(f64::INFINITY, f64::min);
    if let Some(depth) = penetration_m
        && spacing.is_finite()
        && (depth.is_nan() || depth > guards.penetration * spacing)
    {
        return Err(failed(format!(
            "stability guard: a particle got {depth:.3e} m behind a penalty face, more than guards.penetration \
             = {} spacing(s) ({:.3e} m): the contact did not hold; frames and history kept",
            guards.penetration,
            guards.penetration * spacing
        )));
    }
    Ok(())
}

fn coupler_error(e: hvi_coupler::partner::CouplerError) -> CliError {
    match e {
        hvi_coupler::partner::CouplerError::Interrupted { .. } => {
            CliError::Interrupted(e.to_string())
        }
        hvi_coupler::partner::CouplerError::Setup(_)
        | hvi_coupler::partner::CouplerError::Interface(_)
        | hvi_coupler::partner::CouplerError::Checkpoint(_) => CliError::Usage(e.to_string()),
        _ => CliError::Failed(e.to_string()),
    }
}

fn run_coupled_case(
    args: &RunArgs,
    case: &hvi_case::LoadedCase,
    transport: Transport,
    deadline_s: f64,
) -> Result<(), CliError> {
    let deadline = hvi_cli::budget::duration("--deadline-s", deadline_s)?;
    let spec = LaunchSpec {
        case: args.case.clone(),
        resolution: args.resolution.clone(),
        set: args.set.clone(),
        allow_unsafe: args.allow_unsafe,
        threads: args.thread_count()?,
        out: args.out_dir(case),
        deadline,
    };
    let transport = match transport {
        Transport::Threads => hvi_coupler::launch::Transport::Threads,
        Transport::Shm => hvi_coupler::launch::Transport::Shm,
    };
    let (p, s) = players(case).map_err(coupler_error)?;
    let options = MasterOptions {
        progress: !args.quiet,
        stop: hvi_cli::stop_flag(),
        checkpoint: args.checkpoint_options()?,
    };
    if !args.quiet {
        eprintln!(
            "running coupled case {}: {} + {} over {}, {} thread(s) each, output in {}",
            case.case.name,
            p.name(),
            s.name(),
            match transport {
                hvi_coupler::launch::Transport::Threads => "threads",
                hvi_coupler::launch::Transport::Shm => "shared memory",
            },
            spec.threads,
            spec.out.display()
        );
    }
    let summary = run_coupled(case, &spec, transport, &options).map_err(coupler_error)?;
    say!(
        "{}: {} steps, {:.1} s wall, energy balance {:.2e}",
        case.case.name,
        summary.run.steps,
        summary.wall_s,
        summary.json["energy"]["relative_error"]
            .as_f64()
            .unwrap_or(f64::NAN)
    );
    print_metrics(&summary.json);
    end_of_run_guards(
        case,
        summary.json["energy"]["relative_error"]
            .as_f64()
            .unwrap_or(f64::INFINITY),
        summary.json["interface"]["max_penetration_m"].as_f64(),
    )
}

/// `coupler mock`: serves the case's mock partner over shared memory.
fn mock(args: &ParticipantArgs) -> Result<(), CliError> {
    let loaded = hvi_case::load_with(
        &args.case,
        args.resolution.as_deref(),
        &args.set,
        &LoadOptions {
            allow_unsafe: args.allow_unsafe,
        },
    )?;
    let (p, s) = players(&loaded).map_err(coupler_error)?;
    let player = [p, s]
        .into_iter()
        .find(|x| matches!(x, Player::MockWall | Player::MockLoads))
        .ok_or_else(|| {
            CliError::Usage(format!("{}: the case has no [mock]", args.case.display()))
        })?;
    let mut participant = build(player, &loaded, 1, None).map_err(coupler_error)?;
    hvi_protocol::shm::serve_over_shm(
        participant.as_mut(),
        &args.connect,
        player.name(),
        hvi_cli::budget::duration("--deadline-s", args.deadline_s)?,
    )
    .map_err(|e| CliError::Failed(format!("{}: {e}", player.name())))
}

/// Which solvers a case runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Coupled,
    Fem,
    Sph,
}

fn kind(args: &RunArgs, case: &hvi_case::LoadedCase) -> Result<Kind, CliError> {
    let c = &case.case;
    if !c.interfaces.is_empty() || c.mock.is_some() {
        return Ok(Kind::Coupled);
    }
    match (c.fem.is_some(), c.parts.is_empty()) {
        (true, true) => Ok(Kind::Fem),
        (true, false) => Err(CliError::Usage(format!(
            "{}: the case has SPH parts and an FE model but no `[[interfaces]]` between them",
            args.case.display()
        ))),
        (false, _) => Ok(Kind::Sph),
    }
}

/// `coupler run`, as stages: load the case, remove what dead runs left in /dev/shm,
/// and run the solvers and the plots in an output folder this run owns
/// ([`hvi_cli::folder::run_in`]: refused if it holds another run's files, `run.json`,
/// `FAILED` on failure).
fn run(args: &RunArgs, transport: Transport, deadline_s: f64) -> Result<(), CliError> {
    // Bad options are refused before the folder is claimed: a refusal leaves nothing.
    hvi_cli::budget::duration("--deadline-s", deadline_s)?;
    let claim = args.claim()?;
    let case = args.load()?;
    let kind = kind(args, &case)?;
    remove_dead_shm_runs(args.quiet);
    let record = hvi_cli::RunRecord {
        case: &case,
        threads: args.thread_count()?,
        transport: match (kind, transport) {
            (Kind::Coupled, Transport::Threads) => "threads",
            (Kind::Coupled, Transport::Shm) => "shm",
            _ => "none",
        },
    };
    let out = args.out_dir(&case);
    hvi_cli::folder::run_in(
        &out,
        claim,
        &record,
        || check_restart(args, &case, kind),
        || {
            run_solvers(args, &case, kind, transport, deadline_s)?;
            hvi_coupler::report::add_plots(&out, &case)
                .map(|_| ())
                .map_err(|e| CliError::Failed(e.to_string()))
        },
    )
}

/// Removes the /dev/shm files and iceoryx2 folders of hvi runs whose process is gone.
fn remove_dead_shm_runs(quiet: bool) {
    let dead = hvi_protocol::shm::remove_dead_runs();
    if !quiet && !dead.removed.is_empty() {
        eprintln!(
            "removed the shared-memory leftovers of {} dead run(s): {}",
            dead.removed.len(),
            dead.removed.join(", ")
        );
    }
    for failed in &dead.failed {
        eprintln!("warning: shared-memory leftovers of a dead run stay: {failed}");
    }
}

/// With `--restart`: the checkpoint must be one this run can continue, checked before
/// anything in the output folder changes.
fn check_restart(args: &RunArgs, case: &hvi_case::LoadedCase, kind: Kind) -> Result<(), CliError> {
    let Some(path) = args.restart.as_deref() else {
        return Ok(());
    };
    let usage = |e: hvi_protocol::checkpoint::CheckpointError| CliError::Usage(e.to_string());
    match kind {
        Kind::Coupled => hvi_coupler::checkpoint::check_restart(case, path).map_err(coupler_error),
        Kind::Fem => hvi_fem_solver::run::check_restart(case, path).map_err(usage),
        Kind::Sph => hvi_sph_solver::run::check_restart(case, path).map_err(usage),
    }
}

fn run_solvers(
    args: &RunArgs,
    case: &hvi_case::LoadedCase,
    kind: Kind,
    transport: Transport,
    deadline_s: f64,
) -> Result<(), CliError> {
    match kind {
        Kind::Coupled => run_coupled_case(args, case, transport, deadline_s),
        Kind::Fem => run_fem(args, case),
        Kind::Sph => {
            if transport == Transport::Shm && !args.quiet {
                eprintln!(
                    "note: `{}` is a single-solver case; --transport shm has nothing to connect",
                    case.case.name
                );
            }
            run_sph(args, case).map(|_| ())
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Run {
            args,
            transport,
            deadline_s,
        } => run(args, *transport, *deadline_s),
        Command::Mock { args } => mock(args),
        Command::Stress {
            out,
            quick,
            cases,
            only,
            faults,
            timeout_s,
        } => {
            if *faults {
                studies::fault_campaign(out, *quick, cases, only.as_deref(), *timeout_s)
            } else {
                studies::stress(out, *quick, cases, only.as_deref(), *timeout_s)
            }
        }
        Command::Bench {
            case,
            resolutions,
            out,
            threads,
            set,
        } => studies::bench(case, resolutions, out, *threads, set),
        Command::Check {
            case,
            resolution,
            set,
            allow_unsafe,
            budget,
        } => check(case, resolution.as_deref(), set, *allow_unsafe, budget),
        Command::Plots { dir, case } => plots(dir, case.as_deref()),
        Command::PeerMetrics {
            case,
            dump,
            resolution,
            parts,
            time_s,
            json,
        } => studies::peer_metrics(
            case,
            resolution.as_deref(),
            dump,
            parts,
            *time_s,
            json.as_deref(),
        ),
        Command::BallisticLimit {
            case,
            velocities,
            resolution,
            tolerance,
            jobs,
            set,
            out,
        } => studies::coupler_exe().and_then(|exe| {
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            let jobs = (*jobs).max(1);
            studies::ballistic_limit(hvi_coupler::ballistic::StudySpec {
                exe,
                case: case.clone(),
                resolution: resolution.clone(),
                set: set.clone(),
                velocities_km_s: velocities.clone(),
                tolerance: *tolerance,
                jobs,
                threads: (cores / jobs).max(1),
                out: out.clone(),
            })
        }),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
