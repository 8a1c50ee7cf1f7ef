//! The progress of a run on standard error, one format for SPH-only, FE-only and coupled
//! runs:
//!
//! ```text
//! t = 12.345 / 30.000 µs  step 1234  dt 3.210e-9 s  wall 45.2 s  ETA 1 min 05 s
//! ```
//!
//! - On a terminal the line is redrawn in place (`\r`) at most twice a second, and ends
//!   with a newline when the run ends.
//! - Without a terminal (a scheduler's log, `coupler run … > log 2>&1`) the same words
//!   go out as a line of their own every [`DEFAULT_LINE_INTERVAL_S`] of wall time, or
//!   every `HVI_PROGRESS_EVERY_S` seconds when that environment variable holds a
//!   positive number, and once more when the run ends, so a log always shows the last
//!   state.
//! - `--quiet` silences both.
//!
//! The ETA extrapolates the wall time per simulated second since the run (or its
//! restart) began: `wall · (t_end − t) / (t − t_start)`.
use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

/// Wall time between two progress lines in a log (s).
pub const DEFAULT_LINE_INTERVAL_S: f64 = 10.0;

/// The environment variable that sets the wall time between two progress lines in a
/// log (s).
pub const LINE_INTERVAL_VAR: &str = "HVI_PROGRESS_EVERY_S";

/// Where progress goes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ProgressMode {
    /// Nowhere (`--quiet`).
    Off,
    /// One line redrawn in place on a terminal.
    Terminal,
    /// A line of its own every `every` of wall time (a log file or pipe).
    Lines {
        /// Wall time between two lines.
        every: Duration,
    },
}

impl ProgressMode {
    /// The mode for a run: off when `quiet`, else by whether standard error is a
    /// terminal, with the log interval from [`LINE_INTERVAL_VAR`].
    pub fn for_run(quiet: bool) -> Self {
        if quiet {
            ProgressMode::Off
        } else if std::io::stderr().is_terminal() {
            ProgressMode::Terminal
        } else {
            let every = std::env::var(LINE_INTERVAL_VAR)
                .ok()
                .and_then(|s| s.trim().parse::<f64>().ok())
                .filter(|s| s.is_finite() && *s > 0.0 && *s < 1e6)
                .unwrap_or(DEFAULT_LINE_INTERVAL_S);
            ProgressMode::Lines {
                every: Duration::from_secs_f64(every),
            }
        }
    }
}

/// A run's progress reporter.
#[derive(Debug)]
pub struct Progress {
    mode: ProgressMode,
    /// When the run (or its restart) started.
    start: Instant,
    /// Simulated time the run started from (s).
    start_time: f64,
    /// When progress was last shown.
    last: Instant,
    /// The last state given to [`Progress::update`]: time (s), end time (s), step, dt (s).
    latest: Option<(f64, f64, u64, f64)>,
    /// A terminal line is drawn and not yet ended.
    drawn: bool,
}

impl Progress {
    /// Progress of a run that starts now from simulated time `start_time` (s).
    pub fn new(mode: ProgressMode, start_time: f64) -> Self {
        let now = Instant::now();
        Self {
            mode,
            start: now,
            start_time,
            last: now,
            latest: None,
            drawn: false,
        }
    }

    /// No progress at all.
    pub fn off() -> Self {
        Self::new(ProgressMode::Off, 0.0)
    }

    /// The state after a step: simulated time `time` of `t_end` (s), step count, and
    /// the step's `dt` (s). Shown when the mode's interval has passed.
    pub fn update(&mut self, time: f64, t_end: f64, step: u64, dt: f64) {
        self.latest = Some((time, t_end, step, dt));
        let due = match self.mode {
            ProgressMode::Off => return,
            ProgressMode::Terminal => Duration::from_millis(500),
            ProgressMode::Lines { every } => every,
        };
        if self.last.elapsed() >= due {
            self.last = Instant::now();
            self.show();
        }
    }

    /// The run has ended: a terminal line is ended with a newline, and a log gets the
    /// last state as its final line.
    pub fn finish(&mut self) {
        match self.mode {
            ProgressMode::Off => {}
            ProgressMode::Terminal => {
                if self.drawn {
                    self.show();
                    eprintln!();
                    self.drawn = false;
                }
            }
            ProgressMode::Lines { .. } => {
                if self.latest.is_some() {
                    self.show();
                }
            }
        }
    }

    fn show(&mut self) {
        let Some((time, t_end, step, dt)) = self.latest else {
            return;
        };
        let wall = self.start.elapsed().as_secs_f64();
        let text = line(
            time,
            t_end,
            step,
            dt,
            wall,
            eta(wall, time, self.start_time, t_end),
        );
        let mut err = std::io::stderr().lock();
        let _ = match self.mode {
            ProgressMode::Terminal => {
                self.drawn = true;
                write!(err, "\r{text}   ")
            }
            _ => writeln!(err, "{text}"),
        };
        let _ = err.flush();
    }
}

/// Wall time still to go (s): the wall time per simulated second so far times the
/// simulated time left; `None` before any simulated time has passed.
pub fn eta(wall: f64, time: f64, start_time: f64, t_end: f64) -> Option<f64> {
    let done = time - start_time;
    (done > 0.0 && wall.is_finite()).then(|| (wall * (t_end - time).max(0.0) / done).max(0.0))
}

/// The progress words: simulated time of end time (µs), step, dt (s), wall time (s) and
/// the ETA.
pub fn line(time: f64, t_end: f64, step: u64, dt: f64, wall: f64, eta: Option<f64>) -> String {
    format!(
        "t = {:.3} / {:.3} µs  step {step}  dt {dt:.3e} s  wall {wall:.1} s  ETA {}",
        time * 1e6,
        t_end * 1e6,
        eta.map_or_else(|| "unknown".to_owned(), duration)
    )
}

/// A duration for people: `42 s`, `3 min 05 s`, `2 h 07 min`.
pub fn duration(seconds: f64) -> String {
    if !seconds.is_finite() {
        return "unknown".to_owned();
    }
    let s = seconds.round() as u64;
    match s {
        0..60 => format!("{s} s"),
        60..3600 => format!("{} min {:02} s", s / 60, s % 60),
        _ => format!("{} h {:02} min", s / 3600, (s % 3600) / 60),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_line_gives_time_of_end_step_dt_wall_and_eta() {
        let text = line(12.345e-6, 30.0e-6, 1234, 3.21e-9, 45.24, Some(65.0));
        assert_eq!(
            text,
            "t = 12.345 / 30.000 µs  step 1234  dt 3.210e-9 s  wall 45.2 s  ETA 1 min 05 s"
        );
        assert!(line(0.0, 1e-6, 0, 1e-9, 0.0, None).ends_with("ETA unknown"));
    }

    #[test]
    fn the_eta_extrapolates_wall_time_per_simulated_second_since_the_start() {
        let close = |a: Option<f64>, b: f64| a.is_some_and(|a| (a - b).abs() <= 1e-9 * b.max(1.0));
        // 10 s of wall for 5 µs of 20 µs: 30 s to go.
        assert!(close(eta(10.0, 5e-6, 0.0, 20e-6), 30.0));
        // A restart from 4 µs: 10 s of wall for 1 µs, 15 µs to go.
        assert!(close(eta(10.0, 5e-6, 4e-6, 20e-6), 150.0));
        assert_eq!(eta(10.0, 0.0, 0.0, 20e-6), None);
        assert_eq!(eta(10.0, 25e-6, 0.0, 20e-6), Some(0.0));
    }

    #[test]
    fn durations_read_as_seconds_minutes_or_hours() {
        assert_eq!(duration(42.4), "42 s");
        assert_eq!(duration(185.0), "3 min 05 s");
        assert_eq!(duration(7620.0), "2 h 07 min");
        assert_eq!(duration(f64::NAN), "unknown");
    }

    #[test]
    fn a_quiet_run_shows_nothing() {
        assert_eq!(ProgressMode::for_run(true), ProgressMode::Off);
        let mut p = Progress::off();
        p.update(1e-6, 2e-6, 1, 1e-9);
        p.finish();
        assert!(!p.drawn);
    }
}
