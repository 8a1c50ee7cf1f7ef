//! Runs an FE-only case to its end time and writes the outputs; with
//! `checkpoint.every` it writes `checkpoint.bin` now and then, and with
//! `checkpoint.restart` it continues from one (the `checkpoint` submodule says how).
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use hvi_case::LoadedCase;
use hvi_cli::progress::{Progress, ProgressMode};
use serde_json::json;

use crate::error::FemError;
use crate::metrics::{MetricValues, Recorder};
use crate::solver::{EnergyState, FemSolver};

mod checkpoint;

/// How to run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Output folder; `None` runs without writing files (tests, benchmarks).
    pub out: Option<std::path::PathBuf>,
    /// Worker threads of the element and node loops.
    pub threads: usize,
    /// Progress lines on stderr (only when stderr is a terminal).
    pub progress: bool,
    /// When to write `checkpoint.bin` (into `out`), and the checkpoint to continue from.
    pub checkpoint: hvi_protocol::checkpoint::CheckpointOptions,
    /// Set to true (e.g. by a signal handler) to stop the run cleanly at the next step,
    /// with a last frame.
    pub stop: Arc<AtomicBool>,
}

/// What a finished run reports.
#[derive(Clone, Debug)]
pub struct RunSummary {
    /// Steps taken since t = 0 (those before a restart included).
    pub steps: u64,
    /// Wall time of the run (s).
    pub wall_s: f64,
    /// Number of elements of the mesh (eroded ones included).
    pub elements: usize,
    /// Number of nodes of the mesh.
    pub nodes: usize,
    /// Energy at the first and the last recorded instant.
    pub initial: EnergyState,
    /// Energy at the last recorded instant.
    pub last: EnergyState,
    /// Largest |total − external work − initial (total − external work)| over the run (J).
    pub max_energy_error: f64,
    /// The case's metrics and their reference values.
    pub values: MetricValues,
    /// The `metrics.json` document.
    pub json: serde_json::Value,
}

impl RunSummary {
    /// Largest energy-balance error relative to the initial total energy.
    pub fn relative_energy_error(&self) -> f64 {
        self.max_energy_error / self.initial.balance().abs().max(f64::MIN_POSITIVE)
    }
}

/// Checks the checkpoint `path` that a restart of `loaded` would continue from (sound,
/// of this case and its settings, with steps left) before the run touches its folder.
pub fn check_restart(
    loaded: &LoadedCase,
    path: &Path,
) -> Result<(), hvi_protocol::checkpoint::CheckpointError> {
    checkpoint::check_restart(loaded, path)
}

/// Runs `loaded` from t = 0 to `time.end` with steps of `stable_dt()` (the last one
/// shortened to land on the end time). A run that fails leaves a `FAILED` file with the
/// reason in the output folder; one stopped by a stability guard ([`crate::guards`])
/// also writes a last frame of the offending state.
pub fn run(loaded: &LoadedCase, options: &RunOptions) -> Result<RunSummary, FemError> {
    let failed = options.out.as_ref().map(|dir| dir.join("FAILED"));
    if let Some(f) = &failed {
        let _ = std::fs::remove_file(f);
    }
    let result = run_inner(loaded, options);
    if let (Err(e), Some(f)) = (&result, &failed)
        && f.parent().is_some_and(Path::is_dir)
    {
        let _ = std::fs::write(f, format!("{e}\n"));
    }
    result
}

fn run_inner(loaded: &LoadedCase, options: &RunOptions) -> Result<RunSummary, FemError> {
    let start = Instant::now();
    let mut solver = FemSolver::new(loaded, options.threads)?;
    let mut recorder = Recorder::new(loaded, &solver)?;
    let (mut out, resumed) = checkpoint::open(loaded, options, &mut solver, &mut recorder)?;
    for w in solver.warnings() {
        eprintln!("warning: {w}");
    }
    let time = &loaded.case.time;
    let t_end = time.end;
    let checkpoint::LoopVars {
        mut next_frame,
        mut next_history,
        mut initial,
        mut max_error,
    } = match resumed {
        Some(vars) => vars,
        None => {
            if let Some(o) = out.as_mut() {
                o.frame(&solver)?;
            }
            checkpoint::LoopVars::start(time.output_interval)
        }
    };
    let mut cadence =
        hvi_protocol::checkpoint::Cadence::new(options.checkpoint.every, solver.time());
    let mut progress = Progress::new(ProgressMode::for_run(!options.progress), solver.time());
    while solver.time() < t_end * (1.0 - 1e-12) {
        if options.stop.load(Ordering::Relaxed) {
            if let Some(o) = out.as_mut() {
                o.frame(&solver)?;
                o.flush()?;
            }
            return Err(FemError::Interrupted {
                step: solver.steps(),
                time: solver.time(),
            });
        }
        if let Some(o) = out.as_mut()
            && cadence.as_mut().is_some_and(|k| k.due(solver.time()))
        {
            let vars = checkpoint::LoopVars {
                next_frame,
                next_history,
                initial,
                max_error,
            };
            checkpoint::save(loaded, o, &solver, &recorder, vars)?;
        }
        let dt = hvi_case::step_towards(solver.stable_dt(), t_end - solver.time());
        if let Err(e) = solver.step(dt) {
            progress.finish();
            if let (FemError::Guard(_), Some(o)) = (&e, out.as_mut()) {
                o.frame(&solver)?;
                o.flush()?;
            }
            return Err(e);
        }
        recorder.observe(&solver, dt);
        if let Some(s) = solver.energy_state() {
            let e0 = *initial.get_or_insert(s);
            max_error = max_error.max((s.balance() - e0.balance()).abs());
            if s.time >= next_history {
                if let Some(o) = out.as_mut() {
                    o.history_row(&s, dt, solver.eroded_count())?;
                }
                next_history = s.time + time.history_interval;
            }
        }
        if let Some(o) = out.as_mut() {
            o.gauge_row(&solver)?;
            if solver.time() >= next_frame * (1.0 - 1e-9) {
                o.frame(&solver)?;
                next_frame += time.output_interval;
            }
        }
        progress.update(solver.time(), t_end, solver.steps(), dt);
    }
    progress.finish();
    let values = recorder.finish(loaded, &solver);
    let wall_s = start.elapsed().as_secs_f64();
    let initial = initial.unwrap_or_default();
    let last = solver.energy_state().unwrap_or_default();
    let relative = max_error / initial.balance().abs().max(f64::MIN_POSITIVE);
    let json = json!({
        "case": loaded.case.name,
        "resolution": loaded.resolution,
        "t_end_s": t_end,
        "steps": solver.steps(),
        "wall_s": wall_s,
        "particles": 0,
        "elements": solver.element_count(),
        "nodes": solver.positions().len(),
        "threads": solver.threads(),
        "transport": "none",
        "energy": {
            "initial_j": initial.balance(),
            "final_total_j": last.balance(),
            "relative_error": relative,
            "kinetic_j": last.kinetic,
            "internal_j": last.internal,
            "hourglass_j": last.hourglass,
            "eroded_j": last.eroded,
            "external_work_j": last.external_work,
        },
        "eroded_elements": solver.eroded_count(),
        "warnings": solver.warnings(),
        "metrics": values.metrics,
        "reference": values.reference,
        "error_pct": values.error_pct(),
    });
    if let Some(o) = out.as_mut() {
        if let Some(s) = solver.energy_state() {
            o.history_row(&s, solver.stable_dt(), solver.eroded_count())?;
        }
        o.frame(&solver)?;
        o.flush()?;
        o.metrics(&json)?;
    }
    Ok(RunSummary {
        steps: solver.steps(),
        wall_s,
        elements: solver.element_count(),
        nodes: solver.positions().len(),
        initial,
        last,
        max_energy_error: max_error,
        values,
        json,
    })
}

/// Loads a case file with `hvi_case::load` and runs it.
pub fn run_file(
    case: &Path,
    resolution: Option<&str>,
    overrides: &[String],
    options: &RunOptions,
) -> Result<RunSummary, FemError> {
    let loaded = hvi_case::load(case, resolution, overrides)?;
    run(&loaded, options)
}
