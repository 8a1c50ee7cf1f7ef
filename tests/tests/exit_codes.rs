//! The exit codes are the same in every binary: 0 done, 1 run failed, 2 bad input, 130
//! interrupted (the signal tests check 130).
use std::process::Command;

use hvi_e2e::{binary, scratch, workspace};

fn code(exe: &str, args: &[&str]) -> (Option<i32>, String) {
    let o = Command::new(binary(exe))
        .args(args)
        .current_dir(workspace())
        .output()
        .unwrap_or_else(|e| panic!("{exe}: {e}"));
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn bad_input_exits_2_in_every_binary() {
    let out = scratch("exit-codes");
    let o = out.join("x");
    let o = o.to_str().expect("utf-8 path");
    let fe = "cases/elastic-wave-fe.toml";
    for (exe, args) in [
        (
            "fem-solver",
            vec!["run", "cases/no-such-case.toml", "--out", o],
        ),
        (
            "fem-solver",
            vec!["run", fe, "--out", o, "--set", "fem.no_such_key=1"],
        ),
        ("fem-solver", vec!["run", fe, "--out", o, "--threads", "0"]),
        (
            "fem-solver",
            vec!["run", fe, "--out", o, "--checkpoint-every", "-1"],
        ),
        (
            "fem-solver",
            vec!["mesh", "cases/no-such-case.toml", "--out", o],
        ),
        (
            "sph-solver",
            vec!["run", "cases/no-such-case.toml", "--out", o],
        ),
        (
            "coupler",
            vec!["run", "cases/no-such-case.toml", "--out", o],
        ),
        (
            "coupler",
            vec!["run", fe, "--out", o, "--set", "fem.no_such_key=1"],
        ),
    ] {
        let (code, stderr) = code(exe, &args);
        assert_eq!(code, Some(2), "{exe} {args:?}: {stderr}");
        assert_eq!(
            stderr.lines().filter(|l| l.starts_with("error:")).count(),
            1,
            "{stderr}"
        );
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_completed_fe_run_exits_0_in_both_binaries() {
    let out = scratch("exit-codes-done");
    for exe in ["fem-solver", "coupler"] {
        let dir = out.join(exe);
        let dir = dir.to_str().expect("utf-8 path");
        let (code, stderr) = code(
            exe,
            &[
                "run",
                "cases/elastic-wave-fe.toml",
                "--resolution",
                "coarse",
                "--quiet",
                "--out",
                dir,
            ],
        );
        assert_eq!(code, Some(0), "{exe}: {stderr}");
    }
    let _ = std::fs::remove_dir_all(&out);
}
