//! The fault campaign (`coupler stress --faults`): runs are disturbed the ways real
//! runs are — a signal, a kill, a second run into the same folder, a damaged
//! checkpoint — each as `coupler run` child processes, and every case must come out
//! with **0 panics, 0 hangs, 0 leaks, 0 data lost**:
//!
//! * panic: `panicked` on a child's standard error;
//! * hang: a child still running after the case's wall-clock limit (it is killed);
//! * leak: a /dev/shm file or iceoryx2 folder of the case's runs left once the case is
//!   over (named `hvi_<pid>_…`, see `hvi_protocol::shm::ShmRun`);
//! * data lost: a folder that presents something it should not (metrics of a run that
//!   did not complete, no `FAILED` after a failure, a torn `history.csv` row, a second
//!   run's files mixed into the first's, a refused restart that changed the folder), or
//!   a wrong exit code (0 done, 1 failed, 2 bad input, 130 interrupted).
//!
//! [`cases`] lists the campaign; `quick` picks the short form of the test command.
//! [`SIZE_CASES`] is the slot for the size cases (huge or empty inputs), which come
//! with the input checks.
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// Where the campaign runs: the coupler executable, the cases folder, the output
/// folder (one sub-folder a case) and the longest wait for any one child.
#[derive(Clone, Debug)]
pub struct Campaign {
    /// The `coupler` executable.
    pub exe: PathBuf,
    /// Folder of the case files.
    pub cases: PathBuf,
    /// Output folder: OUT/<case>/ for each case and OUT/faults.md.
    pub out: PathBuf,
    /// Wall-clock limit of one child process; past it the case counts as hung.
    pub limit: Duration,
}

/// What one case found.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Findings {
    /// Children that panicked (their first panic line).
    pub panics: Vec<String>,
    /// Children killed at the wall-clock limit.
    pub hangs: Vec<String>,
    /// Shared-memory files and folders left behind.
    pub leaks: Vec<String>,
    /// What the output folder or the exit code got wrong.
    pub lost: Vec<String>,
}

impl Findings {
    /// No panic, hang, leak or lost data.
    pub fn passed(&self) -> bool {
        self.panics.is_empty()
            && self.hangs.is_empty()
            && self.leaks.is_empty()
            && self.lost.is_empty()
    }
}

/// One case of the campaign.
#[derive(Clone, Copy, Debug)]
pub struct FaultCase {
    /// Short unique name (also its output folder's name).
    pub name: &'static str,
    /// What it disturbs: `signal`, `kill`, `concurrency`, `bit-flip` or `size`.
    pub kind: &'static str,
    /// Part of the short form (`--quick`, the test command's).
    pub quick: bool,
    /// Runs the case in its folder and says what it found.
    pub run: fn(&Campaign, &Path) -> Findings,
}

/// The size cases: inputs too large or empty for the solvers. The input checks add
/// their cases here (kind `size`); [`cases`] runs them with the others.
pub const SIZE_CASES: &[FaultCase] = &[
    FaultCase {
        name: "size-sph-spacing",
        kind: "size",
        quick: true,
        run: huge_sph,
    },
    FaultCase {
        name: "size-fe-mesh",
        kind: "size",
        quick: true,
        run: huge_fe,
    },
    FaultCase {
        name: "size-frames",
        kind: "size",
        quick: true,
        run: too_many_frames,
    },
];

/// A run that must be refused before it allocates: exit 2 with one `error:` line, no
/// panic, no hang, and no result in its folder.
fn refused_before_allocating(c: &Campaign, dir: &Path, case: &str, args: &[&str]) -> Findings {
    let mut found = Findings::default();
    let out = dir.join("run");
    let (code, stderr) = c.run(case, &out, args, &mut found);
    let errors = stderr.lines().filter(|l| l.starts_with("error:")).count();
    if code != Some(2) || errors != 1 {
        found.lost.push(format!(
            "{case} {args:?}: exit {code:?} with {errors} error line(s), not one refusal (exit 2)"
        ));
    }
    for result in ["metrics.json", "report.md", "history.csv"] {
        if out.join(result).exists() {
            found.lost.push(format!("a refused run wrote {result}"));
        }
    }
    found
}

/// A 0.1 µm spacing: 1.5e14 bytes of particles (the allocation aborted the process).
fn huge_sph(c: &Campaign, dir: &Path) -> Findings {
    refused_before_allocating(
        c,
        dir,
        "elastic-wave-sph.toml",
        &["--set", "sph.spacing=1e-7"],
    )
}

/// A 10¹⁵-element generated mesh (the allocation aborted the process).
fn huge_fe(c: &Campaign, dir: &Path) -> Findings {
    refused_before_allocating(
        c,
        dir,
        "flyer-plate-fe.toml",
        &["--set", "fem.parts[0].mesh.elements=[100000,100000,100000]"],
    )
}

/// A frame every picosecond: millions of frames, hundreds of GB (it filled the disk).
fn too_many_frames(c: &Campaign, dir: &Path) -> Findings {
    refused_before_allocating(
        c,
        dir,
        "sibeaud-sph.toml",
        &["--set", "time.output_interval=1e-12"],
    )
}

/// Every case of the campaign (only the short form with `quick`).
pub fn cases(quick: bool) -> Vec<FaultCase> {
    let all = [
        FaultCase {
            name: "sigterm-sph",
            kind: "signal",
            quick: true,
            run: signal_sph,
        },
        FaultCase {
            name: "sighup-fe",
            kind: "signal",
            quick: true,
            run: signal_fe,
        },
        FaultCase {
            name: "second-sigint",
            kind: "signal",
            quick: true,
            run: second_sigint,
        },
        FaultCase {
            name: "sigterm-coupled-shm",
            kind: "signal",
            quick: false,
            run: signal_coupled,
        },
        FaultCase {
            name: "kill-coupled-shm",
            kind: "kill",
            quick: false,
            run: kill_coupled,
        },
        FaultCase {
            name: "two-runs-one-folder",
            kind: "concurrency",
            quick: true,
            run: two_runs,
        },
        FaultCase {
            name: "bit-flip-fe",
            kind: "bit-flip",
            quick: true,
            run: flip_fe,
        },
        FaultCase {
            name: "bit-flip-sph",
            kind: "bit-flip",
            quick: false,
            run: flip_sph,
        },
        FaultCase {
            name: "bit-flip-coupled",
            kind: "bit-flip",
            quick: false,
            run: flip_coupled,
        },
    ];
    all.into_iter()
        .chain(SIZE_CASES.iter().copied())
        .filter(|c| c.quick || !quick)
        .collect()
}

/// The markdown table of the campaign's results.
pub fn table(results: &[(FaultCase, Findings)]) -> String {
    let mut t = String::from(
        "| case | kind | panics | hangs | leaks | data lost | result |\n|---|---|---|---|---|---|---|\n",
    );
    let mut total = Findings::default();
    for (case, f) in results {
        let detail: Vec<&str> = f
            .panics
            .iter()
            .chain(&f.hangs)
            .chain(&f.leaks)
            .chain(&f.lost)
            .map(String::as_str)
            .collect();
        let _ = writeln!(
            t,
            "| {} | {} | {} | {} | {} | {} | {} |",
            case.name,
            case.kind,
            f.panics.len(),
            f.hangs.len(),
            f.leaks.len(),
            f.lost.len(),
            if f.passed() {
                "ok".to_owned()
            } else {
                format!("**FAILED**: {}", detail.join("; "))
            }
        );
        total.panics.extend(f.panics.iter().cloned());
        total.hangs.extend(f.hangs.iter().cloned());
        total.leaks.extend(f.leaks.iter().cloned());
        total.lost.extend(f.lost.iter().cloned());
    }
    let _ = writeln!(
        t,
        "| **total** ({} cases) | | {} | {} | {} | {} | {} |",
        results.len(),
        total.panics.len(),
        total.hangs.len(),
        total.leaks.len(),
        total.lost.len(),
        if total.passed() { "ok" } else { "**FAILED**" }
    );
    t
}

/// A `coupler run` child of the campaign, with its standard error in a file beside
/// its output folder.
struct Run {
    child: Child,
    stderr: PathBuf,
}

impl Campaign {
    /// Starts `coupler run CASE --out OUT --quiet --threads 1 ARGS…`; a child that
    /// cannot start is booked as lost data.
    fn start(&self, case: &str, out: &Path, args: &[&str], found: &mut Findings) -> Option<Run> {
        // One file a child: two children may share an output folder.
        static CHILDREN: AtomicUsize = AtomicUsize::new(0);
        let n = CHILDREN.fetch_add(1, Ordering::Relaxed);
        let stderr = out.with_extension(format!("{n}.stderr.txt"));
        let file = std::fs::File::create(&stderr).ok();
        let mut command = Command::new(&self.exe);
        command
            .arg("run")
            .arg(self.cases.join(case))
            .arg("--out")
            .arg(out)
            .args(["--quiet", "--threads", "1"])
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(file.map_or_else(Stdio::null, Stdio::from));
        match command.spawn() {
            Ok(child) => Some(Run { child, stderr }),
            Err(e) => {
                found
                    .lost
                    .push(format!("cannot start {}: {e}", self.exe.display()));
                None
            }
        }
    }

    /// Waits for `run` to end (killing it at the limit) and books a panic or a hang.
    fn wait(&self, mut run: Run, what: &str, found: &mut Findings) -> (Option<ExitStatus>, String) {
        let start = Instant::now();
        let status = loop {
            match run.child.try_wait() {
                Ok(Some(status)) => break Some(status),
                Ok(None) if start.elapsed() > self.limit => {
                    let _ = run.child.kill();
                    let _ = run.child.wait();
                    found.hangs.push(format!(
                        "{what}: no end within {:.0} s",
                        self.limit.as_secs_f64()
                    ));
                    break None;
                }
                Ok(None) => std::thread::sleep(Duration::from_millis(20)),
                Err(_) => break None,
            }
        };
        let stderr = std::fs::read_to_string(&run.stderr).unwrap_or_default();
        if let Some(line) = stderr.lines().find(|l| l.contains("panicked")) {
            found.panics.push(format!("{what}: {line}"));
        }
        (status, stderr)
    }

    /// Runs to its end and books what [`Self::wait`] books.
    fn run(
        &self,
        case: &str,
        out: &Path,
        args: &[&str],
        found: &mut Findings,
    ) -> (Option<i32>, String) {
        let Some(run) = self.start(case, out, args, found) else {
            return (None, String::new());
        };
        let (status, stderr) = self.wait(run, case, found);
        (status.and_then(|s| s.code()), stderr)
    }

    /// Waits until `file` exists (a run is stepping) or the limit passes.
    fn until_exists(&self, file: &Path) -> bool {
        let start = Instant::now();
        while !file.exists() {
            if start.elapsed() > self.limit {
                return false;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        true
    }
}

/// Sends `signal` (`TERM`, `HUP`, `INT`, `KILL`) to `pid` with the `kill` utility.
fn send(signal: &str, pid: u32) -> bool {
    Command::new("kill")
        .arg(format!("-{signal}"))
        .arg(pid.to_string())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// `pid` in the base-36 digits of run prefixes.
fn base36(mut v: u32) -> String {
    let mut d = Vec::new();
    loop {
        d.push(char::from_digit(v % 36, 36).unwrap_or('0'));
        v /= 36;
        if v == 0 {
            break;
        }
    }
    d.iter().rev().collect()
}

/// Shared-memory files and iceoryx2 folders of the runs of coupler process `pid`.
fn leftovers(pid: u32) -> Vec<String> {
    let prefix = format!("hvi_{}_", base36(pid));
    let mut found = Vec::new();
    for dir in ["/dev/shm", "/tmp/iceoryx2"] {
        for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with(&prefix) {
                found.push(format!("{dir}/{name}"));
            }
        }
    }
    found
}

/// Checks the folder of a run that did not complete: `FAILED`, no metrics or report,
/// `run.json` ending in `outcome`, whole `history.csv` rows, and the exit `code`.
fn check_unfinished(
    out: &Path,
    code: Option<i32>,
    expected: i32,
    outcome: &str,
    found: &mut Findings,
) {
    let name = out
        .file_name()
        .unwrap_or_default()
        .to_string_lossy()
        .into_owned();
    if code != Some(expected) {
        found
            .lost
            .push(format!("{name}: exit {code:?}, expected {expected}"));
    }
    if !out.join("FAILED").is_file() {
        found.lost.push(format!("{name}: no FAILED"));
    }
    for result in ["metrics.json", "report.md"] {
        if out.join(result).exists() {
            found
                .lost
                .push(format!("{name}: {result} of a run that did not complete"));
        }
    }
    let run_json = std::fs::read_to_string(out.join("run.json")).unwrap_or_default();
    if !run_json.contains(&format!("\"outcome\": \"{outcome}\"")) {
        found
            .lost
            .push(format!("{name}: run.json does not end `{outcome}`"));
    }
    if let Some(torn) = torn_row(&out.join("history.csv")) {
        found.lost.push(format!("{name}: {torn}"));
    }
}

/// A `history.csv` row with another number of fields than its header, if any.
fn torn_row(path: &Path) -> Option<String> {
    let text = std::fs::read_to_string(path).ok()?;
    let mut lines = text.lines();
    let fields = lines.next()?.split(',').count();
    lines
        .enumerate()
        .find(|(_, l)| l.split(',').count() != fields)
        .map(|(i, _)| format!("history.csv row {} is torn", i + 2))
}

/// Signals a run once its first frame is written; it must stop as Ctrl-C stops it.
fn signalled(
    c: &Campaign,
    dir: &Path,
    case: &str,
    args: &[&str],
    frame: &str,
    signals: &[&str],
) -> Findings {
    let mut found = Findings::default();
    let out = dir.join("run");
    let Some(run) = c.start(case, &out, args, &mut found) else {
        return found;
    };
    let pid = run.child.id();
    if c.until_exists(&out.join(frame)) {
        for s in signals {
            send(s, pid);
        }
    }
    let (status, _) = c.wait(run, case, &mut found);
    check_unfinished(
        &out,
        status.and_then(|s| s.code()),
        130,
        "interrupted",
        &mut found,
    );
    found.leaks.extend(leftovers(pid));
    found
}

fn signal_sph(c: &Campaign, dir: &Path) -> Findings {
    signalled(
        c,
        dir,
        "elastic-wave-sph.toml",
        &["--resolution", "coarse"],
        "particles_0000.vtp",
        &["TERM"],
    )
}

fn signal_fe(c: &Campaign, dir: &Path) -> Findings {
    let long = [
        "--resolution",
        "coarse",
        "--set",
        "time.end=1e-2",
        "--set",
        "time.output_interval=1e-3",
    ];
    signalled(
        c,
        dir,
        "elastic-wave-fe.toml",
        &long,
        "fem_0000.vtu",
        &["HUP"],
    )
}

fn second_sigint(c: &Campaign, dir: &Path) -> Findings {
    signalled(
        c,
        dir,
        "elastic-wave-sph.toml",
        &["--resolution", "coarse"],
        "particles_0000.vtp",
        &["INT", "INT"],
    )
}

fn signal_coupled(c: &Campaign, dir: &Path) -> Findings {
    let args = ["--resolution", "coarse", "--transport", "shm"];
    signalled(
        c,
        dir,
        "interface-pulse.toml",
        &args,
        "sph/particles_0000.vtp",
        &["TERM"],
    )
}

/// Kills a coupled shared-memory run outright (no cleanup can run): the next run's
/// start removes its /dev/shm files, and a rerun with `--force` takes its folder over.
fn kill_coupled(c: &Campaign, dir: &Path) -> Findings {
    let mut found = Findings::default();
    let out = dir.join("killed");
    let args = ["--resolution", "coarse", "--transport", "shm"];
    let Some(run) = c.start("interface-pulse.toml", &out, &args, &mut found) else {
        return found;
    };
    let pid = run.child.id();
    if c.until_exists(&out.join("sph/particles_0000.vtp")) {
        send("KILL", pid);
    }
    let (status, _) = c.wait(run, "killed run", &mut found);
    if status.and_then(|s| s.code()).is_some() {
        found
            .lost
            .push("the killed run ended by itself before the kill".into());
    }
    // Its partners notice their parent is gone, and end.
    let start = Instant::now();
    while partners_of(pid) > 0 && start.elapsed() < c.limit {
        std::thread::sleep(Duration::from_millis(50));
    }
    if partners_of(pid) > 0 {
        found
            .hangs
            .push("partners of the killed coupler still run".into());
    }
    let rerun = dir.join("killed");
    let (code, _) = c.run(
        "elastic-wave-fe.toml",
        &rerun,
        &["--resolution", "coarse", "--force"],
        &mut found,
    );
    if code != Some(0) {
        found
            .lost
            .push(format!("rerun into the killed run's folder: exit {code:?}"));
    }
    found.leaks.extend(leftovers(pid));
    found
}

/// Processes whose command line names the run prefix of coupler `pid`.
fn partners_of(pid: u32) -> usize {
    let prefix = format!("hvi_{}_", base36(pid));
    std::fs::read_dir("/proc")
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| {
            std::fs::read(e.path().join("cmdline"))
                .is_ok_and(|c| String::from_utf8_lossy(&c).contains(&prefix))
        })
        .count()
}

/// A second run into the folder of a running one is refused naming the first's pid,
/// and the first's outputs are its own.
fn two_runs(c: &Campaign, dir: &Path) -> Findings {
    let mut found = Findings::default();
    let out = dir.join("shared");
    let Some(first) = c.start(
        "elastic-wave-sph.toml",
        &out,
        &["--resolution", "coarse"],
        &mut found,
    ) else {
        return found;
    };
    let pid = first.child.id();
    if c.until_exists(&out.join("particles_0000.vtp")) {
        let (code, stderr) = c.run(
            "elastic-wave-fe.toml",
            &out,
            &["--resolution", "coarse", "--force"],
            &mut found,
        );
        if code != Some(2) || !stderr.contains(&format!("pid {pid}")) {
            found.lost.push(format!(
                "second run: exit {code:?}, not refused naming pid {pid}"
            ));
        }
        if out.join("fem.pvd").exists() {
            found
                .lost
                .push("the second run wrote into the first's folder".into());
        }
        send("TERM", pid);
    }
    let (status, _) = c.wait(first, "first run", &mut found);
    check_unfinished(
        &out,
        status.and_then(|s| s.code()),
        130,
        "interrupted",
        &mut found,
    );
    found.leaks.extend(leftovers(pid));
    found
}

/// Every file below `dir` with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut files = BTreeMap::new();
    let mut stack = vec![dir.to_owned()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let path = e.path();
            if path.is_dir() {
                stack.push(path);
            } else {
                files.insert(path.clone(), std::fs::read(&path).unwrap_or_default());
            }
        }
    }
    files
}

/// Runs `case` with a checkpoint, then restarts it in place from copies of
/// `file` (below the run's folder) with a byte flipped at the start, in the
/// header, in the body and at the end: each restart must be refused with exit 2 on one
/// line naming the file, and leave the folder as it was.
fn flipped(
    c: &Campaign,
    dir: &Path,
    case: &str,
    args: &[&str],
    every: &str,
    file: &str,
) -> Findings {
    let mut found = Findings::default();
    let out = dir.join("run");
    let mut first = args.to_vec();
    first.extend(["--checkpoint-every", every]);
    let (code, _) = c.run(case, &out, &first, &mut found);
    let master = out.join("checkpoint.bin");
    let target = out.join(file);
    let Ok(bytes) = std::fs::read(&target) else {
        found
            .lost
            .push(format!("{case}: no {file} written (exit {code:?})"));
        return found;
    };
    let n = bytes.len();
    for at in [0, 9, 17, n / 3, n / 2, n - 5, n - 1] {
        let mut damaged = bytes.clone();
        damaged[at] ^= 0x5a;
        let _ = std::fs::write(&target, &damaged);
        let before = snapshot(&out);
        let mut restart = args.to_vec();
        let master_arg = master.to_string_lossy().into_owned();
        restart.extend(["--restart", &master_arg]);
        let (code, stderr) = c.run(case, &out, &restart, &mut found);
        let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error:")).collect();
        if code != Some(2) || errors.len() != 1 || !errors[0].contains(file) {
            found.lost.push(format!(
                "{file} byte {at} flipped: exit {code:?}, {errors:?}"
            ));
        }
        if snapshot(&out) != before {
            found.lost.push(format!(
                "{file} byte {at} flipped: the refused restart changed the folder"
            ));
        }
    }
    let _ = std::fs::write(&target, &bytes);
    found
}

fn flip_fe(c: &Campaign, dir: &Path) -> Findings {
    flipped(
        c,
        dir,
        "elastic-wave-fe.toml",
        &["--resolution", "coarse"],
        "1.7e-6",
        "checkpoint.bin",
    )
}

fn flip_sph(c: &Campaign, dir: &Path) -> Findings {
    let args = [
        "--resolution",
        "coarse",
        "--set",
        "time.end=1e-6",
        "--set",
        "time.measure=1e-6",
    ];
    flipped(
        c,
        dir,
        "elastic-wave-sph.toml",
        &args,
        "5e-7",
        "checkpoint.bin",
    )
}

fn flip_coupled(c: &Campaign, dir: &Path) -> Findings {
    let mut found = Findings::default();
    for file in ["checkpoint.bin", "sph/checkpoint.bin", "fem/checkpoint.bin"] {
        let sub = dir.join(file.replace('/', "-"));
        let f = flipped(
            c,
            &sub,
            "interface-pulse.toml",
            &["--resolution", "coarse"],
            "2.5e-6",
            file,
        );
        found.panics.extend(f.panics);
        found.hangs.extend(f.hangs);
        found.leaks.extend(f.leaks);
        found.lost.extend(f.lost);
    }
    found
}

/// Runs every case of `cases` in `campaign.out/<name>/` and gives what each found.
pub fn run(campaign: &Campaign, cases: &[FaultCase]) -> Vec<(FaultCase, Findings)> {
    cases
        .iter()
        .map(|case| {
            let dir = campaign.out.join(case.name);
            let _ = std::fs::remove_dir_all(&dir);
            let _ = std::fs::create_dir_all(&dir);
            (*case, (case.run)(campaign, &dir))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_quick_form_covers_every_kind_but_the_kill() {
        let quick = cases(true);
        for kind in ["signal", "concurrency", "bit-flip", "size"] {
            assert!(quick.iter().any(|c| c.kind == kind), "{kind}");
        }
        let all = cases(false);
        assert!(all.iter().any(|c| c.kind == "kill"));
        let mut names: Vec<_> = all.iter().map(|c| c.name).collect();
        names.dedup();
        assert_eq!(names.len(), all.len(), "names are unique");
    }

    #[test]
    fn a_torn_history_row_is_found() {
        let dir = std::env::temp_dir().join(format!("hvi-faults-torn-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("history.csv");
        std::fs::write(&path, "a,b,c\n1,2,3\n4,5,6\n").unwrap();
        assert_eq!(torn_row(&path), None);
        std::fs::write(&path, "a,b,c\n1,2,3\n4,5\n").unwrap();
        assert_eq!(
            torn_row(&path).as_deref(),
            Some("history.csv row 3 is torn")
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_table_counts_and_totals() {
        let ok = (cases(true)[0], Findings::default());
        let bad = (
            cases(true)[1],
            Findings {
                leaks: vec!["/dev/shm/hvi_x_y_z".into()],
                ..Findings::default()
            },
        );
        let t = table(&[ok, bad]);
        assert!(
            t.contains("| sigterm-sph | signal | 0 | 0 | 0 | 0 | ok |"),
            "{t}"
        );
        assert!(
            t.contains("| **total** (2 cases) | | 0 | 0 | 1 | 0 | **FAILED** |"),
            "{t}"
        );
    }
}
