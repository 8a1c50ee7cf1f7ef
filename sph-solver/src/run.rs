//! Runs a loaded SPH case to its end time and writes the outputs of docs/design.md
//! (Outputs) into an output folder: `history.csv`, the ParaView series, `gauges.csv`
//! (when the case has `[[sph.gauges]]`), `metrics.json` and `report.md`.
//!
//! With `checkpoint.every` the run writes `checkpoint.bin` now and then, and with
//! `checkpoint.restart` it continues from one (the `checkpoint` submodule says how).
//!
//! `metrics.json` and `report.md` are written only when the run completes; a run that
//! fails or is interrupted leaves a `FAILED` file with the reason instead, so a
//! half-written folder is never presented as a result. A run stopped by a stability
//! guard ([`crate::guards`]) also writes a last ParaView frame of the offending state.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use hvi_analysis::Measurement;
use hvi_analysis::report::{EnergyBalance, MetricsReport, write_report_md};
use hvi_case::LoadedCase;
use hvi_cli::progress::{Progress, ProgressMode};
use hvi_protocol::checkpoint::CheckpointError;

use crate::output::{HistoryRow, OutputError};
use crate::{Solver, SphError};

mod checkpoint;

/// How to run a case.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Output folder (created if missing).
    pub out: PathBuf,
    /// Worker threads (≥ 1).
    pub threads: usize,
    /// No progress line even on a terminal.
    pub quiet: bool,
    /// Set to true (e.g. by a signal handler) to stop the run cleanly at the next step.
    pub stop: Arc<AtomicBool>,
    /// When to write `checkpoint.bin`, and the checkpoint to continue from.
    pub checkpoint: hvi_protocol::checkpoint::CheckpointOptions,
}

/// Why a run did not complete.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The solver failed (set-up or a stability guard).
    #[error(transparent)]
    Solver(#[from] SphError),
    /// An output file could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The stop flag (Ctrl-C) was set: the run stopped at `step`, time `time`.
    #[error("interrupted at step {step}, t = {time:.6e} s")]
    Interrupted {
        /// Steps completed.
        step: u64,
        /// Simulation time reached (s).
        time: f64,
    },
}

fn write_failure(out: &Path, message: &str) {
    let _ = std::fs::write(out.join("FAILED"), format!("{message}\n"));
}

/// Checks the checkpoint `path` that a restart of `case` would continue from (sound,
/// of this case and its settings, with steps left) before the run touches its folder.
pub fn check_restart(case: &LoadedCase, path: &Path) -> Result<(), CheckpointError> {
    checkpoint::check_restart(case, path)
}

/// Runs `case` and writes its outputs; returns the metrics report.
pub fn run_case(case: &LoadedCase, options: &RunOptions) -> Result<MetricsReport, RunError> {
    let out = &options.out;
    std::fs::create_dir_all(out).map_err(|e| OutputError::Io {
        path: out.clone(),
        source: e,
    })?;
    // A restart continues the gauges.csv it finds.
    let keep = usize::from(options.checkpoint.restart.is_some());
    for stale in ["metrics.json", "report.md", "FAILED", "gauges.csv"]
        .split_at(4 - keep)
        .0
    {
        let _ = std::fs::remove_file(out.join(stale));
    }
    let result = run_inner(case, options);
    if let Err(e) = &result {
        write_failure(out, &e.to_string());
    }
    result
}

fn run_inner(case: &LoadedCase, options: &RunOptions) -> Result<MetricsReport, RunError> {
    let wall = Instant::now();
    let c = &case.case;
    let mut solver = Solver::new(case, options.threads)?;
    let particles = solver.particles.len();
    let (mut measurement, contact) =
        Measurement::new(case, &solver.snapshot().view()).map_err(SphError::from)?;
    let t_end = c.time.end;
    let t_measure = c.time.measurement_time(contact);

    let (mut outputs, restart) =
        checkpoint::open(case, &options.out, options.checkpoint.restart.as_deref())?;
    if let Some(r) = &restart {
        r.restore(&mut solver, &mut measurement);
    }
    let mut cadence =
        hvi_protocol::checkpoint::Cadence::new(options.checkpoint.every, solver.time());
    let mut progress = Progress::new(ProgressMode::for_run(options.quiet), solver.time());
    let eps = 1e-9 * t_end;
    let checkpoint::LoopVars {
        mut next_output,
        mut last_frame,
        mut next_history,
        mut measured_at,
        mut initial_energy,
        mut last_row,
    } = restart.map_or_else(checkpoint::LoopVars::start, |r| r.vars);
    if let Some(path) = options.checkpoint.restart.as_deref() {
        let taken = measurement
            .resume(measured_at, t_measure, solver.time(), eps)
            .map_err(|message| {
                OutputError::Checkpoint(CheckpointError::Mismatch {
                    path: path.to_owned(),
                    message,
                })
            })?;
        if !taken {
            measured_at = None;
        }
    }
    loop {
        let t = solver.time();
        if t < t_end - eps && cadence.as_mut().is_some_and(|k| k.due(t)) {
            let vars = checkpoint::LoopVars {
                next_output,
                last_frame,
                next_history,
                measured_at,
                initial_energy,
                last_row,
            };
            checkpoint::save(
                case,
                &options.out,
                &solver,
                vars,
                &measurement,
                &mut outputs,
            )?;
        }
        if t >= next_output - eps {
            let snap = solver.snapshot();
            outputs.series.write_frame(&snap.view())?;
            last_frame = t;
            next_output += c.time.output_interval;
            if t > contact + eps && t < t_measure - eps {
                measurement.at_frame(&snap.view());
            }
        }
        if measured_at.is_none() && t >= t_measure - eps {
            measured_at = Some(t_measure);
            measurement.at_measure_time(&solver.snapshot().view());
        }
        if t >= t_end - eps {
            if last_frame < t {
                outputs.series.write_frame(&solver.snapshot().view())?;
            }
            break;
        }
        if options.stop.load(Ordering::Relaxed) {
            progress.finish();
            return Err(RunError::Interrupted {
                step: solver.step_count(),
                time: t,
            });
        }
        let record = c.time.history_interval == 0.0 || t >= next_history - eps;
        if record {
            match &mut measurement {
                Measurement::Shock(tracker) if t >= contact => {
                    tracker.record(&solver.snapshot().view())
                }
                Measurement::Wave(tracker) => tracker.record(&solver.snapshot().view()),
                _ => {}
            }
        }
        let mut target = next_output.min(t_end);
        if measured_at.is_none() {
            target = target.min(t_measure);
        }
        solver.prepare();
        if let Some(g) = outputs.gauges.as_mut() {
            g.record(&solver)?;
        }
        let info = match solver.advance_towards((target - t).max(eps)) {
            Ok(info) => info,
            Err(e @ SphError::Guard(_)) => {
                progress.finish();
                outputs.series.write_frame(&solver.snapshot().view())?;
                outputs.history.finish()?;
                return Err(e.into());
            }
            Err(e) => return Err(e.into()),
        };
        let row = HistoryRow::from_energies(&info.energies, solver.step_count() - 1, info.dt);
        initial_energy.get_or_insert(row.total_j);
        if record {
            outputs.history.write(&row)?;
            while next_history <= t + eps && c.time.history_interval > 0.0 {
                next_history += c.time.history_interval;
            }
        }
        progress.update(solver.time(), t_end, solver.step_count(), info.dt);
        last_row = row;
    }
    progress.finish();
    outputs.history.finish()?;
    if let Some(g) = outputs.gauges {
        g.finish()?;
    }

    let mut report =
        MetricsReport::new(c.name.clone(), case.resolution.clone().unwrap_or_default());
    report.t_end_s = solver.time();
    report.steps = solver.step_count();
    report.particles = particles;
    report.threads = solver.threads();
    report.measure_time_s = Some(c.time.measure);
    report.contact_time_s = Some(contact);
    let initial = initial_energy.unwrap_or(0.0);
    report.energy = EnergyBalance::new(initial, last_row.total_j);
    let metrics = measurement.finish(&mut report);
    report.set_metrics(metrics, c.reference.clone());
    solver.stage_times().add_to(&mut report);
    report.add_diagnostic("removed_particles", solver.removed().count as f64);
    report.add_diagnostic("quiet_particle_step_share", solver.quiet_share());
    report.add_diagnostic(
        "mass_initial_kg",
        solver.particles.mass.iter().sum::<f64>() + solver.removed().mass,
    );
    report.wall_s = wall.elapsed().as_secs_f64();
    report.add_diagnostic(
        "particle_steps_per_s_per_thread",
        particles as f64 * report.steps as f64 / report.wall_s / report.threads as f64,
    );
    report
        .write(&options.out.join("metrics.json"))
        .map_err(OutputError::from)?;
    write_report_md(&options.out.join("report.md"), &report, &[]).map_err(OutputError::from)?;
    Ok(report)
}
