//! The leftovers of dead runs: /dev/shm files and iceoryx2 root folders of runs whose
//! coupler process is gone ([`remove_dead_runs`]).
use std::path::PathBuf;

use iceoryx2::config::Config;

use super::{SHM_DIR, ShmRun, quiet_iceoryx2, run_config, run_failure};

/// What [`remove_dead_runs`] did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct DeadRuns {
    /// Prefixes of the dead runs whose files were removed.
    pub removed: Vec<String>,
    /// Dead runs whose files could not all be removed, each with the reason on one line.
    pub failed: Vec<String>,
}

/// Removes what hvi runs whose coupler process is gone left behind: /dev/shm files
/// and iceoryx2 root folders named with a run prefix `hvi_<pid>_<stamp>_` (see
/// [`ShmRun`]) whose pid is no live process. A live run's files are never touched: a
/// run whose pid lives is skipped, and one with a partner node still alive is left
/// as [`ShmRun`]'s cleanup leaves it (reported in `failed`).
pub fn remove_dead_runs() -> DeadRuns {
    quiet_iceoryx2();
    let mut prefixes = std::collections::BTreeSet::new();
    let root = PathBuf::from(Config::default().global.root_path().as_str());
    for dir in [PathBuf::from(SHM_DIR), root] {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for entry in entries.flatten() {
            if let Some((prefix, pid)) = run_prefix(&entry.file_name().to_string_lossy())
                && !pid_lives(pid)
            {
                prefixes.insert(prefix);
            }
        }
    }
    let mut done = DeadRuns::default();
    for prefix in prefixes {
        let cleaned = run_config(&prefix).map_err(run_failure).and_then(|config| {
            ShmRun {
                prefix: prefix.clone(),
                config,
                closed: true,
            }
            .clean()
        });
        match cleaned {
            Ok(()) => done.removed.push(prefix),
            Err(e) => done.failed.push(format!("{prefix}: {e}")),
        }
    }
    done
}

/// The run prefix `hvi_<pid>_<stamp>_` that the file or folder `name` starts with,
/// and the pid in it (both numbers in base 36, as [`ShmRun::new`] writes them).
fn run_prefix(name: &str) -> Option<(String, u32)> {
    let rest = name.strip_prefix("hvi_")?;
    let mut parts = rest.splitn(3, '_');
    let (pid, stamp) = (parts.next()?, parts.next()?);
    parts.next()?;
    let digits = |s: &str| {
        !s.is_empty()
            && s.bytes()
                .all(|b| b.is_ascii_digit() || b.is_ascii_lowercase())
    };
    if !digits(pid) || !digits(stamp) {
        return None;
    }
    let number = u32::try_from(u128::from_str_radix(pid, 36).ok()?).ok()?;
    Some((format!("hvi_{pid}_{stamp}_"), number))
}

/// Whether the process `pid` exists (Linux: its /proc entry; a zombie still counts).
fn pid_lives(pid: u32) -> bool {
    pid == std::process::id() || std::path::Path::new(&format!("/proc/{pid}")).exists()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shm::{base36, unique_stamp};

    #[test]
    fn run_prefixes_are_read_from_names() {
        assert_eq!(
            run_prefix("hvi_2s_k3x9_sph_to-coupler.data"),
            Some(("hvi_2s_k3x9_".to_owned(), 100))
        );
        assert_eq!(
            run_prefix("hvi_2s_k3x9_"),
            Some(("hvi_2s_k3x9_".to_owned(), 100))
        );
        for other in ["hvi_2s", "hvi__k3_", "iox2_x", "hvi_2S_k3_", "hvi_2s_k-3_"] {
            assert_eq!(run_prefix(other), None, "{other}");
        }
    }

    #[test]
    fn leftovers_of_dead_runs_go_and_those_of_live_runs_stay() {
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        let stamp = base36(unique_stamp());
        let dead_file = PathBuf::from(format!(
            "{SHM_DIR}/hvi_{}_{stamp}_test.data",
            base36(u128::from(dead))
        ));
        let live_file = PathBuf::from(format!(
            "{SHM_DIR}/hvi_{}_{stamp}_test.data",
            base36(u128::from(std::process::id()))
        ));
        std::fs::write(&dead_file, b"left by a killed run").unwrap();
        std::fs::write(&live_file, b"of a live run").unwrap();
        let done = remove_dead_runs();
        let live_kept = live_file.exists();
        let _ = std::fs::remove_file(&live_file);
        assert!(!dead_file.exists(), "{done:?}");
        assert!(live_kept, "a live run's file was removed");
        assert!(
            done.removed
                .iter()
                .any(|p| p == &format!("hvi_{}_{stamp}_", base36(u128::from(dead)))),
            "{done:?}"
        );
    }
}
