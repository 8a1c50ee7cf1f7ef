//! Every case under `cases/` passes `coupler check` at each of its presets: it loads,
//! its FE model meshes and its interfaces find their parts and face sets. The Whipple
//! shields carry the hybrid ring of the issue (tied to the SPH zones, failed elements
//! turning into particles of their plate) with ordinary FE beyond it.
use hvi_e2e::{coupler, workspace};

/// The presets a case file names (`[resolutions.NAME]`); none: the case has no presets.
fn presets(text: &str) -> Vec<String> {
    text.lines()
        .filter_map(|l| l.trim().strip_prefix("[resolutions.")?.strip_suffix(']'))
        .map(str::to_owned)
        .collect()
}

fn check(case: &str, preset: Option<&str>) -> String {
    let mut args = vec!["check", case];
    if let Some(p) = preset {
        args.extend(["--resolution", p]);
    }
    let o = coupler(&args);
    assert!(
        o.status.success(),
        "coupler {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn every_shipped_case_passes_check_at_every_preset() {
    let mut cases: Vec<String> = std::fs::read_dir(workspace().join("cases"))
        .expect("cases/")
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml") && n != "materials.toml")
        .collect();
    cases.sort();
    assert!(cases.len() >= 15, "{cases:?}");
    let mut checked = 0;
    for name in &cases {
        let case = format!("cases/{name}");
        let text = std::fs::read_to_string(workspace().join(&case)).expect("case text");
        let presets = presets(&text);
        if presets.is_empty() {
            check(&case, None);
            checked += 1;
        }
        for p in &presets {
            let out = check(&case, Some(p));
            assert!(out.contains(&format!("({p})")), "{case} {p}: {out}");
            checked += 1;
        }
    }
    assert!(checked > cases.len(), "{checked} checks");
}

#[test]
fn the_whipple_plates_have_a_hybrid_ring_tied_to_their_sph_zones() {
    for v in ["2.9", "5.4", "7.1"] {
        let out = check(&format!("cases/whipple-{v}.toml"), None);
        for (ring, plate) in [("bumper-ring", "bumper"), ("wall-ring", "rear-wall")] {
            assert!(
                out.lines().any(|l| l.contains(&format!("FE part {ring} "))
                    && l.contains(&format!("become particles of `{plate}`"))),
                "{v}: {ring}\n{out}"
            );
            let ties = out
                .lines()
                .filter(|l| {
                    l.contains(&format!("tied, slaves of `{plate}`"))
                        && l.ends_with(&format!("onto `{ring}.opening`"))
                })
                .count();
            assert_eq!(ties, 2, "{v}: {ring} ties (along x and y)\n{out}");
        }
        for outer in ["bumper-fe", "wall-fe"] {
            let line = out
                .lines()
                .find(|l| l.contains(&format!("FE part {outer} ")))
                .unwrap_or_else(|| panic!("{v}: {outer}\n{out}"));
            assert!(!line.contains("hybrid"), "{v}: {line}");
        }
        assert!(!out.contains("(bonded)"), "{v}: a bonded tie\n{out}");
    }
}
