//! What a run may take of the machine: the estimated peak memory and output size of a
//! case ([`hvi_case::sizes::Sizes`]) against the memory available and the free disk
//! under the output folder, or the `--max-memory` / `--max-disk` given; and the
//! thread count against the cores.
use std::path::Path;

use hvi_case::sizes::Sizes;

use crate::CliError;

/// Most worker threads per core: more only adds start-up time and context switches
/// (`--threads 100000` spent minutes spawning threads).
pub const THREADS_PER_CORE: usize = 4;

/// `--max-memory` and `--max-disk`: limits that replace the machine's.
#[derive(Clone, Debug, Default, clap::Args)]
pub struct BudgetArgs {
    /// Largest estimated peak memory to accept, in bytes (suffixes k, M, G, T and Ki,
    /// Mi, Gi, Ti) [default: the memory available now].
    #[arg(long = "max-memory", value_name = "BYTES", value_parser = parse_bytes)]
    pub max_memory: Option<f64>,
    /// Largest estimated output size to accept, in bytes (suffixes as --max-memory)
    /// [default: the free space under the output folder].
    #[arg(long = "max-disk", value_name = "BYTES", value_parser = parse_bytes)]
    pub max_disk: Option<f64>,
}

/// A byte count: a non-negative finite number with an optional decimal (`k`, `M`, `G`,
/// `T`) or binary (`Ki`, `Mi`, `Gi`, `Ti`) suffix and an optional `B`.
pub fn parse_bytes(text: &str) -> Result<f64, String> {
    let t = text.trim();
    let t = t.strip_suffix(['B', 'b']).unwrap_or(t);
    let units: [(&str, f64); 8] = [
        ("Ki", 1024.0),
        ("Mi", 1024f64.powi(2)),
        ("Gi", 1024f64.powi(3)),
        ("Ti", 1024f64.powi(4)),
        ("k", 1e3),
        ("M", 1e6),
        ("G", 1e9),
        ("T", 1e12),
    ];
    let (number, scale) = units
        .iter()
        .find_map(|(suffix, scale)| t.strip_suffix(suffix).map(|n| (n, *scale)))
        .unwrap_or((t, 1.0));
    match number.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 && (v * scale).is_finite() => Ok(v * scale),
        _ => Err(format!(
            "`{text}` is not a byte count (a number ≥ 0, optionally with k, M, G, T, Ki, Mi, Gi or Ti)"
        )),
    }
}

/// Memory available to a new process (B): `MemAvailable` of /proc/meminfo; `None`
/// where that cannot be read (then no memory limit applies unless given).
pub fn available_memory() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024.0)
}

/// Free space for an unprivileged user on the file system that holds `path` or, if it
/// does not exist yet, its nearest existing ancestor (B).
pub fn free_disk(path: &Path) -> Option<f64> {
    let absolute = std::path::absolute(path).ok()?;
    let existing = absolute.ancestors().find(|p| p.exists())?;
    let stat = rustix::fs::statvfs(existing).ok()?;
    Some(stat.f_bavail as f64 * stat.f_frsize as f64)
}

/// `bytes` for people: `1.5e14 B (140 TiB)`.
pub fn fmt_bytes(bytes: f64) -> String {
    let units = ["B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut v = bytes;
    let mut unit = 0;
    while v >= 1024.0 && unit + 1 < units.len() {
        v /= 1024.0;
        unit += 1;
    }
    format!("{bytes:.3e} B ({v:.1} {})", units[unit])
}

/// `need` ≤ `limit`, and `need` a number (NaN does not fit).
fn fits(need: f64, limit: f64) -> bool {
    matches!(
        need.partial_cmp(&limit),
        Some(std::cmp::Ordering::Less | std::cmp::Ordering::Equal)
    )
}

impl BudgetArgs {
    /// Refuses a case whose estimated peak memory or output size exceeds the limit
    /// (`--max-memory`, `--max-disk`, else the machine's); one line with the numbers.
    pub fn check(&self, sizes: &Sizes, out: &Path) -> Result<(), CliError> {
        let counts = format!(
            "{:.3e} particles, {:.3e} FE elements, {:.0} frames",
            sizes.particles, sizes.elements, sizes.frames
        );
        let memory = self
            .max_memory
            .map(|m| (m, "--max-memory"))
            .or_else(|| available_memory().map(|m| (m, "the memory available")));
        if let Some((limit, what)) = memory
            && !fits(sizes.memory_bytes, limit)
        {
            return Err(CliError::Usage(format!(
                "the case needs about {} of memory ({counts}), more than {what}, {}; \
                 coarsen it, or set --max-memory to run anyway",
                fmt_bytes(sizes.memory_bytes),
                fmt_bytes(limit)
            )));
        }
        let disk = self
            .max_disk
            .map(|d| (d, "--max-disk".to_owned()))
            .or_else(|| {
                free_disk(out).map(|d| (d, format!("the free space under {}", out.display())))
            });
        if let Some((limit, what)) = disk
            && !fits(sizes.disk_bytes, limit)
        {
            return Err(CliError::Usage(format!(
                "the outputs would take about {} ({counts}), more than {what}, {}; \
                 write fewer frames (time.output_interval), or set --max-disk to run anyway",
                fmt_bytes(sizes.disk_bytes),
                fmt_bytes(limit)
            )));
        }
        Ok(())
    }
}

/// Worker threads: `threads` (1 to [`THREADS_PER_CORE`] × the cores), or every core.
pub fn thread_count(threads: Option<usize>) -> Result<usize, CliError> {
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let most = THREADS_PER_CORE * cores;
    match threads {
        Some(0) => Err(CliError::Usage("--threads must be at least 1".into())),
        Some(n) if n > most => Err(CliError::Usage(format!(
            "--threads {n} is more than {THREADS_PER_CORE} per core ({cores} cores): at most {most}"
        ))),
        Some(n) => Ok(n),
        None => Ok(cores),
    }
}

/// A time in seconds from the command line as a [`std::time::Duration`]: finite, > 0 and
/// at most a year; `option` names the flag in the error.
pub fn duration(option: &str, seconds: f64) -> Result<std::time::Duration, CliError> {
    const YEAR_S: f64 = 365.25 * 86400.0;
    if seconds.is_finite() && seconds > 0.0 && seconds <= YEAR_S {
        Ok(std::time::Duration::from_secs_f64(seconds))
    } else {
        Err(CliError::Usage(format!(
            "{option} must be a number of seconds in (0, {YEAR_S:.0}] (a year), got {seconds:e}"
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn byte_counts_parse_with_suffixes() {
        assert_eq!(parse_bytes("1000").unwrap(), 1000.0);
        assert_eq!(parse_bytes("2G").unwrap(), 2e9);
        assert_eq!(parse_bytes("1.5 GiB").unwrap(), 1.5 * 1024f64.powi(3));
        assert_eq!(parse_bytes("3kB").unwrap(), 3000.0);
        for bad in ["", "-1", "x", "1e400", "NaN", "inf", "5Q"] {
            assert!(parse_bytes(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn sizes_over_a_limit_are_refused_with_the_numbers() {
        let sizes = Sizes {
            particles: 1e11,
            memory_bytes: 1.5e14,
            disk_bytes: 1.0,
            frames: 11.0,
            ..Sizes::default()
        };
        let tight = BudgetArgs {
            max_memory: Some(1e9),
            max_disk: Some(1e12),
        };
        let e = tight.check(&sizes, Path::new(".")).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        let shown = e.to_string();
        assert!(
            shown.contains("1.500e14 B") && shown.contains("1.000e11 particles"),
            "{shown}"
        );
        let roomy = BudgetArgs {
            max_memory: Some(1e15),
            max_disk: Some(1e12),
        };
        roomy.check(&sizes, Path::new(".")).unwrap();
        let no_disk = BudgetArgs {
            max_memory: Some(1e15),
            max_disk: Some(0.5),
        };
        assert!(
            no_disk
                .check(&sizes, Path::new("."))
                .unwrap_err()
                .to_string()
                .contains("--max-disk")
        );
    }

    #[test]
    fn the_machine_reports_memory_and_disk() {
        assert!(available_memory().is_some_and(|m| m > 0.0));
        assert!(free_disk(Path::new("no/such/folder/yet")).is_some_and(|d| d > 0.0));
    }

    #[test]
    fn threads_are_capped_at_a_multiple_of_the_cores() {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        assert_eq!(
            thread_count(Some(THREADS_PER_CORE * cores)).unwrap(),
            THREADS_PER_CORE * cores
        );
        let e = thread_count(Some(100_000)).unwrap_err();
        assert!(e.to_string().contains("at most"), "{e}");
    }

    #[test]
    fn durations_are_range_checked() {
        assert_eq!(duration("--deadline-s", 2.5).unwrap().as_millis(), 2500);
        for bad in [1e300, 0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(duration("--deadline-s", bad).is_err(), "{bad}");
        }
    }
}
