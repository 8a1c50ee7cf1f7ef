//! The fuzz harness shared by the parser targets (`case/tests/fuzz.rs`,
//! `fem-solver/tests/fuzz_mesh.rs`; both include this file by path, so the parsers need
//! no common dev crate): input strategies that mutate valid seed files or make random
//! text, and a runner that calls the parser on a worker thread with a time limit, counts
//! the inputs tried and turns a panic, a hang or a broken error contract into a failed
//! test with the shrunk input saved to a file.
//!
//! Budget: `HVI_FUZZ_CASES` inputs per target (default: the target's own, sized for
//! `cargo test`), or, with `HVI_FUZZ_SECONDS`, as many as fit in that time (then
//! `HVI_FUZZ_CASES`, if also set, is a cap). `PROPTEST_RNG_SEED` fixes the inputs.

use std::cell::{Cell, RefCell};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender, channel};
use std::time::{Duration, Instant};

use proptest::prelude::*;
use proptest::sample::Index;
use proptest::test_runner::{Config, TestCaseError, TestRunner};

/// Longest a parser may take on one input. Valid inputs take milliseconds; anything near
/// this is a hang (an unbounded loop or a quadratic blow-up on a crafted input).
pub const TIME_LIMIT: Duration = Duration::from_secs(2);

/// Stack of the worker thread: that of a program's main thread, where the solvers read
/// their input, so deep nesting that would overflow there overflows here too.
const WORKER_STACK: usize = 8 << 20;

/// Inputs per proptest runner; a fresh runner (new random seed) per chunk lets a timed
/// run stop between chunks.
const CHUNK: u32 = 500;

/// Largest text a mutation may make: long lines and repeated blocks well past what the
/// formats meet in practice, while mutations that compound (a line repeated thousands of
/// times, then that block again) stay cheap to make and to shrink.
const MAX_INPUT: usize = 1 << 20;

/// Outcome of one parser call: `Err` says how the error contract was broken.
pub type Verdict = Result<(), String>;

type Job = Box<dyn FnOnce() -> Verdict + Send>;

/// A thread that runs parser calls, so that a hang can be timed out and a panic caught.
struct Worker {
    jobs: Sender<Job>,
    verdicts: Receiver<Result<Verdict, String>>,
}

impl Worker {
    fn spawn() -> Self {
        let (jobs, job_rx) = channel::<Job>();
        let (verdict_tx, verdicts) = channel();
        std::thread::Builder::new()
            .name("fuzz-worker".into())
            .stack_size(WORKER_STACK)
            .spawn(move || {
                for job in job_rx {
                    let outcome = catch_unwind(AssertUnwindSafe(job)).map_err(|p| {
                        p.downcast_ref::<String>()
                            .cloned()
                            .or_else(|| p.downcast_ref::<&str>().map(|s| (*s).to_owned()))
                            .unwrap_or_else(|| "non-string panic payload".to_owned())
                    });
                    if verdict_tx.send(outcome).is_err() {
                        return;
                    }
                }
            })
            .expect("spawn the fuzz worker thread");
        Self { jobs, verdicts }
    }

    /// Runs `job`: its verdict, or a failure for a panic or a call over [`TIME_LIMIT`]
    /// (after which the stuck thread is abandoned and a fresh one takes over).
    fn run(&mut self, job: Job) -> Verdict {
        let start = Instant::now();
        if self.jobs.send(job).is_err() {
            *self = Self::spawn();
            return Err("the fuzz worker thread died".to_owned());
        }
        match self.verdicts.recv_timeout(TIME_LIMIT) {
            Ok(Ok(verdict)) => verdict,
            Ok(Err(panic)) => Err(format!("panicked: {panic}")),
            Err(RecvTimeoutError::Timeout) => {
                *self = Self::spawn();
                Err(format!(
                    "no answer after {:.1} s (hang)",
                    start.elapsed().as_secs_f64()
                ))
            }
            Err(RecvTimeoutError::Disconnected) => {
                *self = Self::spawn();
                Err("the fuzz worker thread died".to_owned())
            }
        }
    }
}

/// How many inputs a target tries: from the environment, else `default_cases`.
struct Budget {
    cases: Option<u64>,
    until: Option<Instant>,
}

impl Budget {
    fn from_env(default_cases: u64) -> Self {
        let number = |name: &str| {
            std::env::var(name).ok().map(|v| {
                v.trim()
                    .parse::<u64>()
                    .unwrap_or_else(|_| panic!("{name}={v}: expected a whole number"))
            })
        };
        let seconds = number("HVI_FUZZ_SECONDS");
        let cases = number("HVI_FUZZ_CASES");
        match seconds {
            Some(s) => Self {
                cases,
                until: Some(Instant::now() + Duration::from_secs(s)),
            },
            None => Self {
                cases: Some(cases.unwrap_or(default_cases)),
                until: None,
            },
        }
    }

    /// Inputs the next runner may try, after `tried`; 0 when the budget is spent.
    fn next_chunk(&self, tried: u64) -> u32 {
        if self.until.is_some_and(|t| Instant::now() >= t) {
            return 0;
        }
        let left = self.cases.map_or(u64::MAX, |c| c.saturating_sub(tried));
        left.min(u64::from(CHUNK)) as u32
    }
}

/// Runs target `name`: inputs from `inputs`, each checked by `check` (called on the
/// worker thread) for no panic, an answer within [`TIME_LIMIT`] and a [`Verdict`] of
/// `Ok`. Prints how many inputs it tried; fails with the shrunk input, which it also
/// writes to `failures/NAME-*` under `tmp_dir` (give it `env!("CARGO_TARGET_TMPDIR")`).
pub fn fuzz<S, F>(name: &str, default_cases: u64, tmp_dir: &str, inputs: S, check: F)
where
    S: Strategy,
    S::Value: Clone + Send + 'static,
    F: Fn(&S::Value) -> Verdict + Copy + Send + 'static,
{
    let budget = Budget::from_env(default_cases);
    let worker = RefCell::new(Worker::spawn());
    let tried = Cell::new(0u64);
    let start = Instant::now();
    loop {
        let chunk = budget.next_chunk(tried.get());
        if chunk == 0 {
            break;
        }
        let mut runner = TestRunner::new(Config {
            cases: chunk,
            failure_persistence: None,
            ..Config::default()
        });
        let result = runner.run(&inputs, |input| {
            tried.set(tried.get() + 1);
            let job: Job = Box::new(move || check(&input));
            worker.borrow_mut().run(job).map_err(TestCaseError::fail)
        });
        if let Err(e) = result {
            let saved = save_failure(name, tmp_dir, &format!("{e}"));
            panic!(
                "fuzz {name}: {e}\n(after {} inputs; saved to {})",
                tried.get(),
                saved.display()
            );
        }
    }
    println!(
        "fuzz {name}: {} inputs in {:.1} s, no failure",
        tried.get(),
        start.elapsed().as_secs_f64()
    );
}

/// Writes a failure report (it holds the shrunk input's `Debug` form) for turning into a
/// corpus file.
fn save_failure(name: &str, tmp_dir: &str, report: &str) -> PathBuf {
    let dir = Path::new(tmp_dir).join("failures");
    let path = dir.join(format!("{name}-{}", std::process::id()));
    if std::fs::create_dir_all(&dir).is_ok() && std::fs::write(&path, report).is_ok() {
        path
    } else {
        PathBuf::from("(not saved)")
    }
}

/// Tokens any text format chokes on: numbers out of every range, non-numbers where
/// numbers go, separators, control characters and non-ASCII text.
pub const COMMON_TOKENS: &[&str] = &[
    "",
    " ",
    "0",
    "-0",
    "1",
    "-1",
    "-2",
    "1.",
    "0.5",
    "1e18",
    "-1e18",
    "1e308",
    "-1e308",
    "1e309",
    "1e-320",
    "NaN",
    "nan",
    "-nan",
    "inf",
    "-inf",
    "+inf",
    "infinity",
    "4294967295",
    "4294967296",
    "9223372036854775807",
    "9223372036854775808",
    "-9223372036854775808",
    "18446744073709551615",
    "18446744073709551616",
    "99999999999999999999999999",
    "0x10",
    "1_000",
    "1.5-3",
    "1e",
    "--1",
    "abc",
    ",",
    ",,,,,,,,",
    "\t",
    "\r",
    "\r\n",
    "\n",
    "\u{0}",
    "\u{7f}",
    "\u{feff}",
    "é",
    "Ω",
    "中文",
    "𝄞",
    "\u{202e}",
];

/// Text made from `seeds` (valid files of the format) by a few structural mutations,
/// from the format's `tokens` and [`COMMON_TOKENS`], or entirely at random.
pub fn text_inputs(
    seeds: Vec<String>,
    tokens: &'static [&'static str],
) -> impl Strategy<Value = String> {
    assert!(!seeds.is_empty(), "a fuzz target needs at least one seed");
    let vocabulary: Vec<&'static str> = COMMON_TOKENS.iter().chain(tokens).copied().collect();
    let mutated = (any::<Index>(), prop::collection::vec(mutation(), 1..6)).prop_map(
        move |(seed, mutations)| {
            let mut text = seed.get(&seeds).clone();
            for m in &mutations {
                let next = m.apply(&text, &vocabulary);
                if next.len() <= MAX_INPUT {
                    text = next;
                }
            }
            text
        },
    );
    let vocabulary: Vec<&'static str> = COMMON_TOKENS.iter().chain(tokens).copied().collect();
    let token_soup =
        prop::collection::vec((any::<Index>(), "[ \n,=]{0,2}"), 0..200).prop_map(move |parts| {
            parts
                .iter()
                .map(|(t, sep)| format!("{}{sep}", t.get(&vocabulary)))
                .collect::<String>()
        });
    prop_oneof![
        8 => mutated,
        2 => token_soup,
        1 => any::<String>(),
        1 => prop::collection::vec(any::<u8>(), 0..2000)
            .prop_map(|b| String::from_utf8_lossy(&b).into_owned()),
    ]
}

/// One edit of a text.
#[derive(Clone, Debug)]
enum Mutation {
    DeleteLines {
        at: Index,
        count: usize,
    },
    DuplicateLine {
        at: Index,
        times: usize,
    },
    SwapLines(Index, Index),
    Truncate(Index),
    ReplaceChar {
        at: Index,
        with: char,
    },
    InsertToken {
        at: Index,
        token: Index,
    },
    /// Replaces a number of the text (a run of `[0-9.eE+-]` with a digit).
    ReplaceNumber {
        which: Index,
        token: Index,
    },
    /// Replaces a word (a run between blanks, `,`, `=` and brackets).
    ReplaceWord {
        which: Index,
        token: Index,
    },
    LongLine {
        at: Index,
        token: Index,
        repeat: usize,
    },
    /// Nested brackets, inline tables, dotted keys or table headers, `depth` deep.
    DeepNesting {
        at: Index,
        style: u8,
        depth: usize,
    },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        1 => (any::<Index>(), 1..4usize).prop_map(|(at, count)| Mutation::DeleteLines { at, count }),
        1 => (any::<Index>(), prop_oneof![1..3usize, 100..5000usize])
            .prop_map(|(at, times)| Mutation::DuplicateLine { at, times }),
        1 => (any::<Index>(), any::<Index>()).prop_map(|(a, b)| Mutation::SwapLines(a, b)),
        1 => any::<Index>().prop_map(Mutation::Truncate),
        1 => (any::<Index>(), any::<char>()).prop_map(|(at, with)| Mutation::ReplaceChar { at, with }),
        1 => (any::<Index>(), any::<Index>()).prop_map(|(at, token)| Mutation::InsertToken { at, token }),
        3 => (any::<Index>(), any::<Index>())
            .prop_map(|(which, token)| Mutation::ReplaceNumber { which, token }),
        2 => (any::<Index>(), any::<Index>())
            .prop_map(|(which, token)| Mutation::ReplaceWord { which, token }),
        1 => (any::<Index>(), any::<Index>(), 1000..20_000usize)
            .prop_map(|(at, token, repeat)| Mutation::LongLine { at, token, repeat }),
        1 => (any::<Index>(), 0..5u8, prop_oneof![10..200usize, 1000..20_000usize])
            .prop_map(|(at, style, depth)| Mutation::DeepNesting { at, style, depth }),
    ]
}

/// Byte offsets of the line starts of `text`, and its length.
fn line_starts(text: &str) -> Vec<usize> {
    std::iter::once(0)
        .chain(text.match_indices('\n').map(|(i, _)| i + 1))
        .filter(|&i| i < text.len())
        .chain(std::iter::once(text.len()))
        .collect()
}

/// Byte offset of a char boundary of `text` picked by `at`.
fn boundary(text: &str, at: &Index) -> usize {
    let n = text.chars().count();
    text.char_indices()
        .map(|(i, _)| i)
        .chain(std::iter::once(text.len()))
        .nth(at.index(n + 1))
        .unwrap_or(text.len())
}

/// Byte ranges of the runs of `text` whose chars satisfy `inside`, kept when `keep`.
fn runs(
    text: &str,
    inside: impl Fn(char) -> bool,
    keep: impl Fn(&str) -> bool,
) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, c) in text
        .char_indices()
        .chain(std::iter::once((text.len(), ' ')))
    {
        let is_in = i < text.len() && inside(c);
        match (start, is_in) {
            (None, true) => start = Some(i),
            (Some(s), false) => {
                if keep(&text[s..i]) {
                    out.push((s, i));
                }
                start = None;
            }
            _ => {}
        }
    }
    out
}

fn splice(text: &str, range: (usize, usize), with: &str) -> String {
    format!("{}{with}{}", &text[..range.0], &text[range.1..])
}

impl Mutation {
    fn apply(&self, text: &str, vocabulary: &[&str]) -> String {
        let starts = line_starts(text);
        let lines = starts.len() - 1;
        let line = |at: &Index| {
            let k = at.index(lines.max(1)).min(lines.saturating_sub(1));
            (starts[k], starts[(k + 1).min(lines)])
        };
        match self {
            Mutation::DeleteLines { at, count } => {
                let (a, _) = line(at);
                let k = starts.iter().position(|&s| s == a).unwrap_or(0);
                splice(text, (a, starts[(k + count).min(lines)]), "")
            }
            Mutation::DuplicateLine { at, times } => {
                let (a, b) = line(at);
                splice(text, (a, a), &text[a..b].repeat(*times))
            }
            Mutation::SwapLines(x, y) => {
                let (x, y) = (line(x), line(y));
                let (first, second) = if x.0 <= y.0 { (x, y) } else { (y, x) };
                if first == second {
                    return text.to_owned();
                }
                format!(
                    "{}{}{}{}{}",
                    &text[..first.0],
                    &text[second.0..second.1],
                    &text[first.1..second.0],
                    &text[first.0..first.1],
                    &text[second.1..]
                )
            }
            Mutation::Truncate(at) => text[..boundary(text, at)].to_owned(),
            Mutation::ReplaceChar { at, with } => {
                let a = boundary(text, at);
                let b = text[a..].chars().next().map_or(a, |c| a + c.len_utf8());
                splice(text, (a, b), &with.to_string())
            }
            Mutation::InsertToken { at, token } => {
                let a = boundary(text, at);
                splice(text, (a, a), token.get::<&str>(vocabulary))
            }
            Mutation::ReplaceNumber { which, token } => {
                let numbers = runs(
                    text,
                    |c| c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '+' | '-'),
                    |s| s.chars().any(|c| c.is_ascii_digit()),
                );
                if numbers.is_empty() {
                    return text.to_owned();
                }
                splice(text, *which.get(&numbers), token.get::<&str>(vocabulary))
            }
            Mutation::ReplaceWord { which, token } => {
                let words = runs(
                    text,
                    |c| !c.is_whitespace() && !matches!(c, ',' | '=' | '[' | ']' | '{' | '}'),
                    |_| true,
                );
                if words.is_empty() {
                    return text.to_owned();
                }
                splice(text, *which.get(&words), token.get::<&str>(vocabulary))
            }
            Mutation::LongLine { at, token, repeat } => {
                let (a, _) = line(at);
                let token = match *token.get(vocabulary) {
                    "" | "\n" | "\r\n" => "x",
                    t => t,
                };
                splice(text, (a, a), &format!("{}\n", token.repeat(*repeat)))
            }
            Mutation::DeepNesting { at, style, depth } => {
                let (a, _) = line(at);
                let d = *depth;
                let nested = match style {
                    0 => format!("x = {}{}\n", "[".repeat(d), "]".repeat(d)),
                    1 => format!("x = {}1{}\n", "{ a = ".repeat(d), " }".repeat(d)),
                    2 => format!("{}a = 1\n", "a.".repeat(d)),
                    3 => format!("[{}a]\n", "a.".repeat(d)),
                    _ => format!("x = {}\n", "[".repeat(d)),
                };
                splice(text, (a, a), &nested)
            }
        }
    }
}

/// Every file of corpus folder `dir`, sorted by name, as (file name, text).
pub fn corpus(dir: &Path) -> Vec<(String, String)> {
    let mut files: Vec<(String, String)> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|entry| {
            let path = entry.expect("corpus entry").path();
            let text = std::fs::read_to_string(&path)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
            (name.unwrap_or_default(), text)
        })
        .collect();
    files.sort();
    assert!(!files.is_empty(), "{}: empty corpus folder", dir.display());
    files
}
