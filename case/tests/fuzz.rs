//! Fuzzing of the case-file loader: mutated real cases (`cases/*.toml`), random text,
//! with random `--set` overrides and `--resolution` names. Oracle: no panic, an answer
//! within the harness's time limit, and every error one line naming its file (the case
//! or the material library), with a line inside that file, and a line for every TOML
//! syntax error. `fuzz/corpus/case/` holds the inputs that found bugs and a few others,
//! re-checked by `corpus_cases_keep_the_contract`.
#[path = "../../fuzz/harness.rs"]
mod harness;

use std::path::{Path, PathBuf};
use std::sync::LazyLock;

use hvi_case::{CaseError, LoadOptions, load_text};
use proptest::prelude::*;
use proptest::sample::Index;

use harness::{COMMON_TOKENS, Verdict, corpus, fuzz, text_inputs};

/// Inputs per run of `cargo test` (a few seconds in release on two cores).
const DEFAULT_CASES: u64 = 3000;

fn cases_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../cases")
}

/// Name the inputs are loaded under: in `cases/`, so a mutated case finds the real
/// material library beside it.
static CASE_PATH: LazyLock<PathBuf> = LazyLock::new(|| cases_dir().join("fuzz-input.toml"));

/// TOML syntax and case-schema words for the mutations.
const TOML_TOKENS: &[&str] = &[
    "[[parts]]",
    "[sph]",
    "[time]",
    "[metrics]",
    "[fem]",
    "[[fem.parts]]",
    "[resolutions.fine]",
    "[materials.x]",
    "[reference]",
    "=",
    "= =",
    "\"",
    "'",
    "'''",
    "\"\"\"",
    "#",
    "[",
    "]",
    "{",
    "}",
    "[]",
    "{}",
    "true",
    "\"text\"",
    "[1, 2, 3]",
    "[[1], [2]]",
    "{ a = 1 }",
    "{ box = { min = [0, 0, 0], max = [0, 0, 0] } }",
    "1979-05-27T07:32:00Z",
    "07:32:00",
    "name = \"x\"",
    "kind = \"shock\"",
    "type = \"box\"",
    "material = \"nope\"",
    "material_library = \"\"",
    "default_resolution = \"nope\"",
    "\"sph.cfl\" = 2",
    "\"parts[9].spacing\" = 1",
    "\"a..b\" = 1",
    "\\u0000",
    "\\",
    ".",
    "a.b",
];

/// Key paths for `--set` (valid, out of range, malformed).
const OVERRIDE_KEYS: &[&str] = &[
    "sph.cfl",
    "sph.spacing",
    "sph",
    "time.end",
    "time",
    "parts.0.spacing",
    "parts[1].velocity",
    "parts.plate.spacing",
    "parts[99999999999999999999].spacing",
    "fem.parts[0].mesh.elements",
    "fem.parts[0].mesh",
    "materials.x.density",
    "materials.\"a.b\".density",
    "metrics.kind",
    "resolutions.fine",
    "symmetry.0.axis",
    "name",
    "a..b",
    "\"unterminated",
    "parts[",
    "parts[x]",
    ".",
    "",
];

/// One load: the case text, the `--set` overrides and the `--resolution` name.
#[derive(Clone, Debug)]
struct CaseInput {
    text: String,
    overrides: Vec<String>,
    resolution: Option<String>,
}

fn seeds() -> Vec<String> {
    let mut seeds: Vec<String> = std::fs::read_dir(cases_dir())
        .expect("cases/ folder")
        .filter_map(|e| {
            let path = e.ok()?.path();
            (path.extension()? == "toml").then(|| std::fs::read_to_string(&path).ok())?
        })
        .collect();
    seeds.sort();
    seeds
}

fn override_text() -> impl Strategy<Value = String> {
    let values: Vec<&'static str> = COMMON_TOKENS.iter().chain(TOML_TOKENS).copied().collect();
    prop_oneof![
        4 => (any::<Index>(), any::<Index>()).prop_map(move |(k, v)| {
            format!("{}={}", k.get(OVERRIDE_KEYS), v.get(&values))
        }),
        1 => any::<String>(),
    ]
}

fn case_inputs() -> impl Strategy<Value = CaseInput> {
    let resolution = prop_oneof![
        3 => Just(None),
        1 => prop::sample::select(vec!["coarse", "medium", "fine", "", "nope"])
            .prop_map(|r| Some(r.to_owned())),
    ];
    (
        text_inputs(seeds(), TOML_TOKENS),
        prop_oneof![
            3 => Just(Vec::new()),
            1 => prop::collection::vec(override_text(), 1..4),
        ],
        resolution,
    )
        .prop_map(|(text, overrides, resolution)| CaseInput {
            text,
            overrides,
            resolution,
        })
}

fn load(input: &CaseInput) -> Result<hvi_case::LoadedCase, CaseError> {
    load_text(
        &CASE_PATH,
        &input.text,
        input.resolution.as_deref(),
        &input.overrides,
        &LoadOptions::default(),
    )
}

/// The error contract: one line, naming the case file or the material library it read,
/// with a line inside the case text when it is the case file's.
fn check_error(e: &CaseError, text: &str) -> Verdict {
    let shown = e.to_string();
    let library = cases_dir().join("materials.toml");
    if e.file != *CASE_PATH && e.file != library {
        return Err(format!("error names file {}: {shown}", e.file.display()));
    }
    if !shown.starts_with(&e.file.display().to_string()) {
        return Err(format!("error does not start with its file: {shown}"));
    }
    if shown.contains('\n') || e.message.trim().is_empty() {
        return Err(format!("error is not one non-empty line: {shown:?}"));
    }
    if e.file == *CASE_PATH
        && let Some(line) = e.line
        && (line == 0 || line > text.lines().count() + 1)
    {
        return Err(format!(
            "line {line} is outside the case ({} lines): {shown}",
            text.lines().count()
        ));
    }
    if e.line.is_none() && text.parse::<toml::Table>().is_err() {
        return Err(format!("TOML syntax error without a line: {shown}"));
    }
    Ok(())
}

fn check(input: &CaseInput) -> Verdict {
    match load(input) {
        Ok(_) => Ok(()),
        Err(e) => check_error(&e, &input.text),
    }
}

#[test]
fn case_loader_survives_fuzzing() {
    fuzz(
        "case",
        DEFAULT_CASES,
        env!("CARGO_TARGET_TMPDIR"),
        case_inputs(),
        check,
    );
}

/// `ok-*` files load; `err-*` files are rejected with the file and the line.
#[test]
fn corpus_cases_keep_the_contract() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz/corpus/case");
    for (name, text) in corpus(&dir) {
        let input = CaseInput {
            text,
            overrides: Vec::new(),
            resolution: None,
        };
        let result = load(&input);
        if name.starts_with("ok-") {
            if let Err(e) = result {
                panic!("{name}: {e}");
            }
        } else {
            assert!(name.starts_with("err-"), "{name}: name it ok-* or err-*");
            let e = result.err().unwrap_or_else(|| panic!("{name}: loaded"));
            assert!(e.line.is_some(), "{name}: no line in `{e}`");
            if let Err(broken) = check_error(&e, &input.text) {
                panic!("{name}: {broken}");
            }
        }
    }
}
