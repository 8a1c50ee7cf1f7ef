//! Fuzzing of the run options (issue 31 part B, item 5): random option values and
//! random `--set key=value` pairs on a shipped case go through what `coupler run` does
//! before it builds anything — clap's parse, the load, the size estimate and the
//! budget, the thread count, the checkpoint interval and the deadline. Oracle: no
//! panic, and every refusal is one line (clap's usage errors aside, which clap prints
//! itself with exit 2).
use std::path::PathBuf;

use clap::Parser;
use proptest::prelude::*;

use crate::RunArgs;

#[derive(Debug, Parser)]
struct Cli {
    #[command(flatten)]
    args: RunArgs,
    #[arg(long = "deadline-s", default_value_t = 120.0)]
    deadline_s: f64,
}

/// Option names and the values they get.
const OPTIONS: &[&str] = &[
    "--threads",
    "--checkpoint-every",
    "--max-memory",
    "--max-disk",
    "--deadline-s",
    "--resolution",
];
const VALUES: &[&str] = &[
    "0",
    "1",
    "2",
    "-1",
    "1e300",
    "-1e300",
    "1e-300",
    "nan",
    "inf",
    "-inf",
    "100000",
    "18446744073709551616",
    "1k",
    "1Gi",
    "5Q",
    "",
    "coarse",
    "fine",
    "nope",
    "0.5",
    "1e9",
];
/// `--set` keys (the mock-wall case's, and some that are not) and values.
const KEYS: &[&str] = &[
    "sph.spacing",
    "sph.cfl",
    "sph.h_factor",
    "time.end",
    "time.output_interval",
    "time.history_interval",
    "time.measure",
    "parts[0].velocity",
    "parts[0].spacing",
    "parts[0].shape.box.min",
    "parts[0].shape.box.max",
    "parts[0].shape",
    "parts.bar.shape.sphere.radius",
    "mock.position",
    "guards.energy_error",
    "guards.penetration",
    "guards.dt_floor",
    "name",
    "deactivation_box.min",
    "symmetry[0].position",
    "nope.nope",
];
const SET_VALUES: &[&str] = &[
    "0",
    "1",
    "-1",
    "1e-300",
    "1e300",
    "1e-7",
    "1e-12",
    "nan",
    "inf",
    "\"x\"",
    "\"../x\"",
    "[0,0,0]",
    "[1e300,0,0]",
    "[-1,-1,-1]",
    "[0,0,-15000]",
    "{ sphere = { center = [0,0,0], radius = 1e-9 } }",
    "{}",
    "[]",
    "true",
    "0.75",
    "3.0",
];

fn case_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../cases/mock-wall.toml")
}

/// What `coupler run` checks before building: the error text, if any.
fn preflight(argv: &[String]) -> Option<String> {
    let cli = match Cli::try_parse_from(argv) {
        Ok(cli) => cli,
        // clap's own usage error (exit 2 from clap).
        Err(_) => return None,
    };
    let args = &cli.args;
    let result = args
        .load()
        .and_then(|_| args.thread_count())
        .and_then(|_| args.checkpoint_options())
        .and_then(|_| crate::budget::duration("--deadline-s", cli.deadline_s));
    result.err().map(|e| e.to_string())
}

fn argv() -> impl Strategy<Value = Vec<String>> {
    let option = (prop::sample::select(OPTIONS), prop::sample::select(VALUES))
        .prop_map(|(o, v)| vec![format!("{o}={v}")]);
    let set = (prop::sample::select(KEYS), prop::sample::select(SET_VALUES))
        .prop_map(|(k, v)| vec!["--set".to_owned(), format!("{k}={v}")]);
    prop::collection::vec(prop_oneof![option, set], 0..5).prop_map(|pieces| {
        let mut argv = vec!["run".to_owned(), case_path().to_string_lossy().into_owned()];
        argv.extend(pieces.into_iter().flatten());
        argv.push("--out=/nonexistent/hvi-fuzz".to_owned());
        argv
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn options_and_overrides_never_panic_and_refuse_in_one_line(argv in argv()) {
        if let Some(error) = preflight(&argv) {
            prop_assert!(!error.contains('\n'), "{argv:?}: {error}");
            prop_assert!(!error.is_empty(), "{argv:?}");
        }
    }
}

/// The inputs of the issue, each refused in one line.
#[test]
fn the_reported_inputs_are_refused() {
    let case = case_path().to_string_lossy().into_owned();
    for extra in [
        vec!["--deadline-s=1e300"],
        vec!["--threads=100000"],
        vec!["--set", "time.output_interval=1e-12"],
        vec!["--set", "sph.spacing=1e-7"],
        vec!["--set", "name=\"../x\""],
    ] {
        let mut argv: Vec<String> = vec!["run".into(), case.clone()];
        argv.extend(extra.iter().map(|s| (*s).to_owned()));
        let error = preflight(&argv);
        assert!(
            error.as_ref().is_some_and(|e| !e.contains('\n')),
            "{extra:?}: {error:?}"
        );
    }
}
