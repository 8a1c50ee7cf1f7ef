//! A run owns its output folder ([`RunFolder`]): nothing lost, nothing mixed.
//!
//! - A folder that holds anything is refused (exit 2) unless the run was told `--force`
//!   (the folder is cleared first) or `--restart` (the run continues the outputs in it).
//! - An advisory lock (`flock`) on [`LOCK_FILE`] holds the folder for the run's
//!   lifetime; a second run into it is refused naming the first run's pid. The kernel
//!   drops the lock when its process dies, so the lock of a killed run is taken over.
//! - [`RunFolder::begin`] removes what looks like a result (`metrics.json`,
//!   `report.md`, `FAILED`, `plots/`) and writes [`RUN_FILE`]; a restart calls it only
//!   once its checkpoint was accepted, so a refused restart changes nothing.
//! - [`RunFolder::fail`] leaves `FAILED` and nothing that looks like a result.
//!
//! `run.json` says what ran: the version, the command line, the resolved case (the
//! preset and every `--set` applied), the threads, the transport, the machine, and the
//! start and end times (UTC).
use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Write};
use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};
use std::time::SystemTime;

use hvi_case::LoadedCase;
use serde_json::{Value, json};

use crate::CliError;

/// The lock file in an output folder while a run holds it (removed when the run ends).
pub const LOCK_FILE: &str = ".hvi.lock";

/// What a run writes about itself into its output folder.
pub const RUN_FILE: &str = "run.json";

/// Files and folders of a previous run that look like a result, removed by
/// [`RunFolder::begin`] and [`RunFolder::fail`].
const RESULTS: [&str; 3] = ["metrics.json", "report.md", "plots"];

/// The version of this build: the package version, and the git commit the binaries
/// were built from where the build could ask git (`0.1.0 (git 7ff5e15a1b2c)`).
pub fn version() -> String {
    match option_env!("HVI_GIT_COMMIT") {
        Some(commit) if !commit.is_empty() => {
            format!("{} (git {commit})", env!("CARGO_PKG_VERSION"))
        }
        _ => env!("CARGO_PKG_VERSION").to_owned(),
    }
}

/// How a run may treat an output folder that already holds files.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Claim {
    /// The folder must be missing or empty.
    Fresh,
    /// `--force`: whatever the folder holds is removed first.
    Force,
    /// `--restart FILE`: the run continues the outputs in the folder, which must be
    /// empty or the folder that holds FILE (a restart never mixes its outputs into
    /// another run's).
    Restart(PathBuf),
}

/// What [`RunFolder::begin`] records in `run.json` besides the command line, the
/// machine and the times.
#[derive(Clone, Copy, Debug)]
pub struct RunRecord<'a> {
    /// The case as run.
    pub case: &'a LoadedCase,
    /// Worker threads (of each solver).
    pub threads: usize,
    /// Transport between coupled solvers: `threads`, `shm`, or `none` for one solver.
    pub transport: &'a str,
}

/// An output folder held by this run; dropping it releases the lock.
#[derive(Debug)]
pub struct RunFolder {
    dir: PathBuf,
    lock: File,
    run_json: Option<Value>,
    /// The claim created the folder (a run refused before it began removes it again).
    created: bool,
}

fn io_error(path: &Path, e: std::io::Error) -> CliError {
    CliError::Failed(format!("{}: {e}", path.display()))
}

impl RunFolder {
    /// Creates `dir` if missing, takes its lock, and checks it holds nothing (or clears
    /// it, for [`Claim::Force`]). A folder held by a live run, or one that holds files
    /// of another run without `--force` or `--restart`, is refused (exit 2) on one line
    /// naming the folder.
    pub fn claim(dir: &Path, claim: Claim) -> Result<Self, CliError> {
        let created = !dir.exists();
        std::fs::create_dir_all(dir).map_err(|e| io_error(dir, e))?;
        let lock = take_lock(dir)?;
        let folder = Self {
            dir: dir.to_owned(),
            lock,
            run_json: None,
            created,
        };
        let others = folder.entries()?;
        match claim {
            _ if others.is_empty() => {}
            Claim::Restart(file) if holds(dir, &file) => {}
            Claim::Restart(file) => {
                return Err(CliError::Usage(format!(
                    "{}: output folder not empty and not the folder of the checkpoint {}; a \
                     restart continues the run in its own folder or writes into an empty one",
                    dir.display(),
                    file.display()
                )));
            }
            Claim::Fresh => {
                return Err(CliError::Usage(format!(
                    "{}: output folder not empty ({} entries, e.g. `{}`); --force clears it, \
                     --restart continues a run in it",
                    dir.display(),
                    others.len(),
                    others[0].file_name().unwrap_or_default().to_string_lossy()
                )));
            }
            Claim::Force => {
                refuse_to_clear_ancestor(dir)?;
                for path in others {
                    let removed = if path.is_dir() && !path.is_symlink() {
                        std::fs::remove_dir_all(&path)
                    } else {
                        std::fs::remove_file(&path)
                    };
                    removed.map_err(|e| io_error(&path, e))?;
                }
            }
        }
        Ok(folder)
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Everything in the folder but the lock file.
    fn entries(&self) -> Result<Vec<PathBuf>, CliError> {
        let mut found = Vec::new();
        for entry in std::fs::read_dir(&self.dir).map_err(|e| io_error(&self.dir, e))? {
            let entry = entry.map_err(|e| io_error(&self.dir, e))?;
            if entry.file_name() != LOCK_FILE {
                found.push(entry.path());
            }
        }
        found.sort();
        Ok(found)
    }

    /// The run starts: removes what looks like the result of a previous run (and a
    /// `FAILED`) and writes `run.json` with no end time yet.
    pub fn begin(&mut self, record: &RunRecord<'_>) -> Result<(), CliError> {
        for name in RESULTS.iter().chain(&["FAILED"]) {
            remove(&self.dir.join(name))?;
        }
        let case = &record.case;
        let mut resolved = serde_json::to_value(&case.case).unwrap_or(Value::Null);
        if let Value::Object(map) = &mut resolved {
            map.remove("resolutions");
        }
        self.run_json = Some(json!({
            "version": version(),
            "command": std::env::args().collect::<Vec<_>>(),
            "working_dir": std::env::current_dir().ok(),
            "pid": std::process::id(),
            "case_file": case.path,
            "resolution": case.resolution,
            "set": case.overrides,
            "case": resolved,
            "threads": record.threads,
            "transport": record.transport,
            "machine": {
                "hostname": hostname(),
                "cores": std::thread::available_parallelism().map_or(1, |n| n.get()),
                "os": std::env::consts::OS,
                "arch": std::env::consts::ARCH,
            },
            "start": utc_now(),
            "end": Value::Null,
            "outcome": "running",
        }));
        crate::mark_on_second_signal(Some(self.dir.clone()));
        self.write_run_json()
    }

    /// The run completed: `run.json` gets its end time and the outcome `done`.
    pub fn done(&mut self) -> Result<(), CliError> {
        self.end("done")
    }

    /// The run did not complete: writes `FAILED` with `message` (unless the run wrote
    /// its own), removes anything that looks like a result, and ends `run.json` with
    /// `outcome` (`failed` or `interrupted`). Errors are ignored: the run has failed
    /// already, and its own error is the one to report.
    pub fn fail(&mut self, outcome: &str, message: &str) {
        for name in RESULTS {
            let _ = remove(&self.dir.join(name));
        }
        let failed = self.dir.join("FAILED");
        if !failed.exists() {
            let _ = std::fs::write(&failed, format!("{message}\n"));
        }
        let _ = self.end(outcome);
    }

    fn end(&mut self, outcome: &str) -> Result<(), CliError> {
        crate::mark_on_second_signal(None);
        if let Some(Value::Object(map)) = &mut self.run_json {
            map.insert("end".into(), utc_now().into());
            map.insert("outcome".into(), outcome.into());
        }
        self.write_run_json()
    }

    fn write_run_json(&self) -> Result<(), CliError> {
        let Some(doc) = &self.run_json else {
            return Ok(());
        };
        let path = self.dir.join(RUN_FILE);
        let text =
            serde_json::to_string_pretty(doc).map_err(|e| CliError::Failed(e.to_string()))?;
        let tmp = self.dir.join(format!(".{RUN_FILE}.tmp"));
        std::fs::write(&tmp, text + "\n").map_err(|e| io_error(&tmp, e))?;
        std::fs::rename(&tmp, &path).map_err(|e| io_error(&path, e))
    }
}

/// A run that owns its output folder `dir`, as named stages: claim the folder (the
/// lock; refused if it holds files and `claim` is [`Claim::Fresh`]), check a restart's
/// checkpoint with `check` before anything in the folder changes, begin (old results
/// and `FAILED` removed, `run.json` written), run `body`, and end `run.json`; a `body`
/// that fails leaves `FAILED` and nothing that looks like a result.
pub fn run_in<T>(
    dir: &Path,
    claim: Claim,
    record: &RunRecord<'_>,
    check: impl FnOnce() -> Result<(), CliError>,
    body: impl FnOnce() -> Result<T, CliError>,
) -> Result<T, CliError> {
    // The signal handler first: a signal from here on stops the run cleanly.
    let _ = crate::stop_flag();
    let mut folder = RunFolder::claim(dir, claim)?;
    check()?;
    folder.begin(record)?;
    match body() {
        Ok(value) => {
            folder.done()?;
            Ok(value)
        }
        Err(e) => {
            folder.fail(e.outcome(), &e.to_string());
            Err(e)
        }
    }
}

impl Drop for RunFolder {
    fn drop(&mut self) {
        crate::mark_on_second_signal(None);
        // Unlink while still holding the lock: a run that opened the old file sees
        // it unlinked once it gets the lock, and tries again (see `take_lock`).
        let _ = std::fs::remove_file(self.dir.join(LOCK_FILE));
        let _ = self.lock.unlock();
        if self.created && self.run_json.is_none() {
            // Refused before it began: leave no trace (fails unless empty).
            let _ = std::fs::remove_dir(&self.dir);
        }
    }
}

/// What a second signal leaves in the folder `dir` of the run it ends at once:
/// `FAILED`, and `run.json` ending `interrupted`.
pub(crate) fn mark_interrupted(dir: &Path) {
    let _ = std::fs::write(
        dir.join("FAILED"),
        "interrupted: a second signal ended the process at once\n",
    );
    let path = dir.join(RUN_FILE);
    let doc = std::fs::read_to_string(&path)
        .ok()
        .and_then(|text| serde_json::from_str::<Value>(&text).ok());
    if let Some(Value::Object(mut map)) = doc {
        map.insert("end".into(), utc_now().into());
        map.insert("outcome".into(), "interrupted".into());
        if let Ok(text) = serde_json::to_string_pretty(&map) {
            let _ = std::fs::write(&path, text + "\n");
        }
    }
}

/// Removes the file or folder `path` if it is there.
fn remove(path: &Path) -> Result<(), CliError> {
    let removed = if path.is_dir() && !path.is_symlink() {
        std::fs::remove_dir_all(path)
    } else {
        std::fs::remove_file(path)
    };
    match removed {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(io_error(path, e)),
        _ => Ok(()),
    }
}

/// Opens and locks `dir/LOCK_FILE`, writing this process's pid into it. The lock is
/// `flock`, held by the open file: it goes with the process, so a lock file left by a
/// killed run is taken over, and the pid in it only names a live holder.
fn take_lock(dir: &Path) -> Result<File, CliError> {
    let path = dir.join(LOCK_FILE);
    for _ in 0..8 {
        let mut file = OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(|e| io_error(&path, e))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                let mut pid = String::new();
                let _ = file.read_to_string(&mut pid);
                let pid = pid.trim();
                return Err(CliError::Usage(format!(
                    "{}: output folder in use by the run of pid {} (lock {})",
                    dir.display(),
                    if pid.is_empty() { "unknown" } else { pid },
                    path.display()
                )));
            }
            Err(TryLockError::Error(e)) => return Err(io_error(&path, e)),
        }
        // The holder before us may have unlinked the file as we opened it.
        let same = match (file.metadata(), std::fs::metadata(&path)) {
            (Ok(held), Ok(named)) => held.dev() == named.dev() && held.ino() == named.ino(),
            _ => false,
        };
        if !same {
            continue;
        }
        file.set_len(0)
            .and_then(|()| writeln!(file, "{}", std::process::id()))
            .and_then(|()| file.flush())
            .map_err(|e| io_error(&path, e))?;
        return Ok(file);
    }
    Err(CliError::Failed(format!(
        "{}: cannot take the lock: it keeps changing hands",
        path.display()
    )))
}

/// Whether `file` lies in the folder `dir` (the same folder, however named).
fn holds(dir: &Path, file: &Path) -> bool {
    let parent = match file.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    match (dir.canonicalize(), parent.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// `--force` never clears the working folder or a folder above it.
fn refuse_to_clear_ancestor(dir: &Path) -> Result<(), CliError> {
    let (Ok(dir), Ok(cwd)) = (dir.canonicalize(), std::env::current_dir()) else {
        return Ok(());
    };
    let cwd = cwd.canonicalize().unwrap_or(cwd);
    if cwd.starts_with(&dir) {
        return Err(CliError::Usage(format!(
            "{}: --force will not clear the working folder or a folder above it",
            dir.display()
        )));
    }
    Ok(())
}

/// The machine's host name (Linux: /proc/sys/kernel/hostname).
fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::fs::read_to_string("/etc/hostname"))
        .map(|s| s.trim().to_owned())
        .unwrap_or_default()
}

/// Now as `YYYY-MM-DDThh:mm:ss.mmmZ` (UTC).
fn utc_now() -> String {
    let since = SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .unwrap_or_default();
    utc_text(since.as_secs(), since.subsec_millis())
}

/// `secs` seconds and `millis` ms after 1970-01-01T00:00:00Z, as ISO 8601 text. The
/// civil date from the day count is H. Hinnant's `civil_from_days` (proleptic
/// Gregorian calendar, eras of 400 years = 146 097 days).
fn utc_text(secs: u64, millis: u32) -> String {
    let days = secs / 86_400;
    let rest = secs % 86_400;
    let z = days + 719_468;
    let era = z / 146_097;
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + u64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}.{millis:03}Z",
        rest / 3600,
        rest / 60 % 60,
        rest % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("hvi-cli-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn utc_text_matches_known_dates() {
        assert_eq!(utc_text(0, 0), "1970-01-01T00:00:00.000Z");
        assert_eq!(utc_text(951_782_400, 5), "2000-02-29T00:00:00.005Z");
        assert_eq!(utc_text(1_798_072_496, 999), "2026-12-24T00:34:56.999Z");
    }

    #[test]
    fn a_non_empty_folder_is_refused_unless_forced_or_restarted() {
        let dir = scratch("claim");
        drop(RunFolder::claim(&dir, Claim::Fresh).unwrap());
        assert!(
            !dir.exists(),
            "a folder claimed but never begun is not left behind"
        );
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("metrics.json"), "{}").unwrap();
        std::fs::create_dir(dir.join("sph")).unwrap();
        let e = RunFolder::claim(&dir, Claim::Fresh).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains(&dir.display().to_string()), "{e}");
        assert!(
            dir.join("metrics.json").exists(),
            "a refusal removes nothing"
        );
        assert!(!dir.join(LOCK_FILE).exists(), "a refusal leaves no lock");
        let foreign = std::env::temp_dir()
            .join("elsewhere")
            .join("checkpoint.bin");
        let e = RunFolder::claim(&dir, Claim::Restart(foreign)).unwrap_err();
        assert!(
            e.to_string().contains("not the folder of the checkpoint"),
            "{e}"
        );
        drop(RunFolder::claim(&dir, Claim::Restart(dir.join("checkpoint.bin"))).unwrap());
        assert!(
            dir.join("metrics.json").exists(),
            "a restart claim keeps the files"
        );
        drop(RunFolder::claim(&dir, Claim::Force).unwrap());
        assert_eq!(
            std::fs::read_dir(&dir).unwrap().count(),
            0,
            "--force clears"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_held_folder_is_refused_with_the_holders_pid() {
        let dir = scratch("lock");
        let first = RunFolder::claim(&dir, Claim::Fresh).unwrap();
        let e = RunFolder::claim(&dir, Claim::Restart(dir.join("checkpoint.bin"))).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(
            e.to_string()
                .contains(&format!("pid {}", std::process::id())),
            "{e}"
        );
        drop(first);
        assert!(!dir.join(LOCK_FILE).exists());
        drop(RunFolder::claim(&dir, Claim::Fresh).unwrap());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_lock_file_nobody_holds_is_taken_over() {
        let dir = scratch("stale");
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(LOCK_FILE), "999999999\n").unwrap();
        let held = RunFolder::claim(&dir, Claim::Fresh).unwrap();
        let pid = std::fs::read_to_string(dir.join(LOCK_FILE)).unwrap();
        assert_eq!(pid.trim(), std::process::id().to_string());
        drop(held);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn force_never_clears_the_working_folder() {
        let cwd = std::env::current_dir().unwrap();
        assert!(refuse_to_clear_ancestor(&cwd).is_err());
        assert!(refuse_to_clear_ancestor(Path::new("/")).is_err());
        assert!(refuse_to_clear_ancestor(&cwd.join("runs-that-do-not-exist")).is_ok());
    }
}
