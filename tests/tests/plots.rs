//! `coupler plots`: the PNGs of a finished coupled run folder.

use hvi_e2e::{coupler, scratch};

#[test]
fn plots_of_a_coupled_run() {
    let out = scratch("plots-interface-pulse");
    let dir = out.to_str().unwrap_or_default();
    let o = coupler(&[
        "run",
        "cases/interface-pulse.toml",
        "--resolution",
        "coarse",
        "--quiet",
        "--out",
        dir,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = coupler(&["plots", dir, "--case", "cases/interface-pulse.toml"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let listed = String::from_utf8_lossy(&o.stdout);
    let names: Vec<&str> = listed
        .lines()
        .filter_map(|l| std::path::Path::new(l).file_name()?.to_str())
        .collect();
    for expected in [
        "energy.png",
        "gauges_sph.png",
        "gauges_fem.png",
        "side_view_part_0.png",
        "side_view_velocity_4.5.png",
        "von_mises_4.5.png",
    ] {
        assert!(names.contains(&expected), "{expected} not in {names:?}");
    }
    for line in listed.lines() {
        let bytes = std::fs::read(line).unwrap_or_else(|e| panic!("{line}: {e}"));
        assert!(
            bytes.starts_with(b"\x89PNG\r\n\x1a\n"),
            "{line} is not a PNG"
        );
    }
    let missing = out.join("no-such-run");
    let o = coupler(&["plots", missing.to_str().unwrap_or_default()]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("no-such-run"));
    let _ = std::fs::remove_dir_all(out);
}
