//! `coupler bench` once as a smoke test: the coupled Sibeaud case at the coarse preset,
//! cut to its first half microsecond, gives bench.md and bench.json with one row; an
//! unknown preset is refused before anything runs.
use hvi_e2e::{coupler, scratch};

#[test]
fn bench_writes_a_table_row_per_resolution() {
    let out = scratch("bench");
    let out_s = out.to_string_lossy().into_owned();
    let o = coupler(&[
        "bench",
        "cases/sibeaud.toml",
        "--resolutions",
        "coarse",
        "--out",
        &out_s,
        "--threads",
        "1",
        "--set",
        "time.end=0.5e-6",
        "--set",
        "time.measure=0.4e-6",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("bench.md")).unwrap_or_default();
    assert!(md.contains("| coarse | 3556 | 23625 |"), "{md}");
    assert!(md.contains("crater_diameter_mm"), "{md}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("bench.json")).unwrap_or_default())
            .expect("bench.json is JSON");
    assert_eq!(json["rows"].as_array().map(Vec::len), Some(1));
    assert!(json["rows"][0]["wall_s"].as_f64().is_some_and(|w| w > 0.0));
    assert!(out.join("coarse").join("metrics.json").exists());
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn an_unknown_preset_is_refused_naming_the_case() {
    let o = coupler(&[
        "bench",
        "cases/sibeaud.toml",
        "--resolutions",
        "coarse,huge",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("cases/sibeaud.toml") && err.contains("`huge`"),
        "{err}"
    );
}
