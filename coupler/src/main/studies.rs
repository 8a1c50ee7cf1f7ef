//! The commands that run many `coupler run` children or measure other runs: the stress
//! suite and the fault campaign (`coupler stress [--faults]`), `coupler bench`,
//! `coupler peer-metrics` and `coupler ballistic-limit`. Each reads as its stages; the
//! work itself lives in the library (`hvi_coupler::{stress, faults, bench, peer,
//! ballistic}`).
use hvi_case::LoadOptions;
use hvi_cli::CliError;

/// The coupler's own executable, which the suites and studies start as children.
pub(crate) fn coupler_exe() -> Result<std::path::PathBuf, CliError> {
    std::env::current_exe()
        .map_err(|e| CliError::Failed(format!("cannot find the coupler executable: {e}")))
}

/// A suite of child runs whose table goes to a markdown file of its output folder.
struct Suite {
    /// File name of the table in the output folder.
    file: &'static str,
    /// Heading of the file.
    title: &'static str,
    /// What the suite counts, plural (`stress variants`).
    what: &'static str,
}

impl Suite {
    /// Writes `table` to `out/file` under its heading (marked quick), prints it, and
    /// fails when `failed` of `total` did.
    fn finish(
        &self,
        out: &std::path::Path,
        quick: bool,
        table: &str,
        failed: usize,
        total: usize,
    ) -> Result<(), CliError> {
        let path = out.join(self.file);
        let quick = if quick { " (quick)" } else { "" };
        std::fs::write(&path, format!("# {}{quick}\n\n{table}", self.title))
            .map_err(|e| CliError::Failed(format!("{}: {e}", path.display())))?;
        say!("{table}");
        if failed > 0 {
            return Err(CliError::Failed(format!(
                "{failed} of {total} {} failed (see {})",
                self.what,
                path.display()
            )));
        }
        Ok(())
    }
}

/// `coupler stress`: runs the suite's variants one after the other and writes the table.
pub(crate) fn stress(
    out: &std::path::Path,
    quick: bool,
    cases: &std::path::Path,
    only: Option<&str>,
    timeout_s: f64,
) -> Result<(), CliError> {
    use hvi_coupler::stress;
    let timeout = hvi_cli::budget::duration("--timeout-s", timeout_s)?;
    let exe = coupler_exe()?;
    std::fs::create_dir_all(out)
        .map_err(|e| CliError::Failed(format!("{}: {e}", out.display())))?;
    let mut results = Vec::new();
    for v in stress::variants(quick)
        .into_iter()
        .filter(|v| only.is_none_or(|o| v.name.contains(o)))
    {
        let r = stress::run_variant(&exe, cases, out, &v, timeout);
        eprintln!(
            "{:<28} {:>7.1} s  {}",
            v.name,
            r.wall_s,
            match &r.outcome {
                stress::Outcome::Completed { energy_error, .. } =>
                    format!("completed, energy error {:.3} %", 100.0 * energy_error),
                stress::Outcome::Stopped { message } => format!("stopped: {message}"),
                stress::Outcome::Failed { reason } => format!("FAILED: {reason}"),
            }
        );
        results.push(r);
    }
    let failed = results.iter().filter(|r| !r.outcome.passed()).count();
    let suite = Suite {
        file: "stress.md",
        title: "Stress-test suite",
        what: "stress variants",
    };
    suite.finish(out, quick, &stress::table(&results), failed, results.len())
}

/// `coupler stress --faults`: runs the fault campaign and writes its table.
pub(crate) fn fault_campaign(
    out: &std::path::Path,
    quick: bool,
    cases: &std::path::Path,
    only: Option<&str>,
    timeout_s: f64,
) -> Result<(), CliError> {
    use hvi_coupler::faults;
    let limit = hvi_cli::budget::duration("--timeout-s", timeout_s)?;
    let campaign = faults::Campaign {
        exe: coupler_exe()?,
        cases: cases.to_owned(),
        out: out.to_owned(),
        limit,
    };
    std::fs::create_dir_all(out)
        .map_err(|e| CliError::Failed(format!("{}: {e}", out.display())))?;
    let selected: Vec<_> = faults::cases(quick)
        .into_iter()
        .filter(|c| only.is_none_or(|o| c.name.contains(o)))
        .collect();
    let results = faults::run(&campaign, &selected);
    let failed = results.iter().filter(|(_, f)| !f.passed()).count();
    let suite = Suite {
        file: "faults.md",
        title: "Fault campaign",
        what: "fault cases",
    };
    suite.finish(out, quick, &faults::table(&results), failed, results.len())
}

pub(crate) fn bench(
    case: &std::path::Path,
    resolutions: &[String],
    out: &std::path::Path,
    threads: Option<usize>,
    set: &[String],
) -> Result<(), CliError> {
    use hvi_coupler::bench;
    let loaded = hvi_case::load_with(
        case,
        None,
        set,
        &LoadOptions {
            allow_unsafe: false,
        },
    )?;
    for r in resolutions {
        if !loaded.case.resolutions.contains_key(r) {
            return Err(CliError::Usage(format!(
                "{}: no resolution preset `{r}`; presets: {}",
                case.display(),
                loaded
                    .case
                    .resolutions
                    .keys()
                    .cloned()
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
    }
    let spec = bench::BenchSpec {
        exe: coupler_exe()?,
        case: case.to_owned(),
        resolutions: resolutions.to_vec(),
        out: out.to_owned(),
        threads: hvi_cli::thread_count(threads)?,
        set: set.to_vec(),
    };
    let mut rows = Vec::new();
    for r in &spec.resolutions {
        eprintln!("{}: running `{r}` ...", loaded.case.name);
        let row = bench::run_resolution(&spec, r).map_err(|e| CliError::Failed(e.to_string()))?;
        eprintln!("{}: `{r}` took {:.1} s", loaded.case.name, row.wall_s);
        rows.push(row);
    }
    let machine = bench::machine();
    let table = bench::table(&loaded.case.name, &machine, &rows);
    let write = |name: &str, text: String| {
        let path = out.join(name);
        std::fs::write(&path, text)
            .map_err(|e| CliError::Failed(format!("{}: {e}", path.display())))
    };
    write("bench.md", table.clone())?;
    hvi_coupler::report::bench_plot(out, &loaded.case.name, &rows)
        .map_err(|e| CliError::Failed(e.to_string()))?;
    write(
        "bench.json",
        serde_json::to_string_pretty(&serde_json::json!({
            "case": loaded.case.name,
            "machine": machine,
            "rows": rows,
        }))
        .map_err(|e| CliError::Failed(e.to_string()))?,
    )?;
    say!("{table}");
    Ok(())
}

pub(crate) fn peer_metrics(
    case: &std::path::Path,
    resolution: Option<&str>,
    dump: &std::path::Path,
    parts: &[String],
    time_s: f64,
    json: Option<&std::path::Path>,
) -> Result<(), CliError> {
    use hvi_coupler::peer;
    let usage = |e: peer::PeerError| CliError::Usage(e.to_string());
    let loaded = hvi_case::load(case, resolution, &[])?;
    let particles = peer::read_lammps_dump(dump).map_err(usage)?;
    let report = peer::peer_metrics(&loaded, &particles, parts, time_s).map_err(usage)?;
    if let Some(path) = json {
        let text =
            serde_json::to_string_pretty(&report).map_err(|e| CliError::Failed(e.to_string()))?;
        std::fs::write(path, text)
            .map_err(|e| CliError::Failed(format!("{}: {e}", path.display())))?;
    }
    say!("{}", hvi_analysis::report::metrics_table(&report));
    Ok(())
}

/// `coupler ballistic-limit`: the study, its files, its table on standard output.
pub(crate) fn ballistic_limit(spec: hvi_coupler::ballistic::StudySpec) -> Result<(), CliError> {
    use hvi_coupler::ballistic::{self, StudyError};
    let usage = |m: String| CliError::Usage(m);
    if !(spec.tolerance.is_finite() && spec.tolerance > 0.0) {
        return Err(usage(format!(
            "--tolerance must be positive, got {}",
            spec.tolerance
        )));
    }
    if let Some(v) = spec
        .velocities_km_s
        .iter()
        .find(|v| !(v.is_finite() && **v > 0.0))
    {
        return Err(usage(format!(
            "--velocities: {v} km/s is not a positive speed"
        )));
    }
    let failed = |e: StudyError| match e {
        StudyError::Case(m) => CliError::Usage(m),
        other => CliError::Failed(other.to_string()),
    };
    let loaded = ballistic::load(&spec).map_err(failed)?;
    let projectile = ballistic::Projectile::of(&loaded).map_err(failed)?;
    let limits = ballistic::run_study(&spec, &projectile).map_err(failed)?;
    let tests = ballistic::report::airbus_tests(&spec.case);
    let name = &loaded.case.name;
    ballistic::report::write(
        &spec.out,
        name,
        spec.tolerance,
        &projectile,
        &limits,
        &tests,
    )
    .map_err(failed)?;
    let new = limits
        .iter()
        .flat_map(|l| &l.tries)
        .filter(|t| !t.reused)
        .count();
    say!(
        "{}",
        ballistic::report::markdown(name, spec.tolerance, &limits, &tests)
    );
    say!("{new} new run(s); files in {}", spec.out.display());
    Ok(())
}
