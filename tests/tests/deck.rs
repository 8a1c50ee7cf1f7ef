//! A user's LS-DYNA deck: `coupler check` prints each FE part's element count, mass and
//! bounding box (a deck in millimetres read as metres shows at once), and the keywords
//! the reader skips are listed in one summary line, saying that the case's TOML
//! material applies, in `check` and in a run, `--quiet` included.
use std::path::{Path, PathBuf};

use hvi_e2e::{coupler, scratch, workspace};

/// `cases/meshes/plate.k` (20 × 20 × 2 mm, SI) with a Johnson–Cook and a Grüneisen
/// card, which the reader does not read, and an FE-only case on it in `dir`.
fn deck_case(dir: &Path) -> PathBuf {
    let plate = std::fs::read_to_string(workspace().join("cases/meshes/plate.k"))
        .unwrap_or_else(|e| panic!("plate.k: {e}"));
    let cards = "*MAT_JOHNSON_COOK\n1, 2703.0, 26.0e9\n*EOS_GRUNEISEN\n1, 5240.0, 1.4\n*NODE\n";
    let deck = plate.replacen("*NODE\n", cards, 1);
    std::fs::write(dir.join("plate-jc.k"), deck).unwrap_or_else(|e| panic!("deck: {e}"));
    let library = workspace().join("cases/materials.toml");
    let case = format!(
        r#"name = "deck-plate"
material_library = {library:?}

[time]
end = 0.2e-6
measure = 0.2e-6
output_interval = 0.2e-6

[metrics]
kind = "taylor_bar"
part = "plate"
axis = "z"

[fem]
[[fem.parts]]
name = "plate"
material = "Al6061-T6"
mesh = {{ type = "file", path = "plate-jc.k" }}
"#,
        library = library.display().to_string()
    );
    let path = dir.join("deck.toml");
    std::fs::write(&path, case).unwrap_or_else(|e| panic!("case: {e}"));
    path
}

fn assert_summary(text: &str) {
    let lines: Vec<&str> = text
        .lines()
        .filter(|l| l.contains("unsupported keyword"))
        .collect();
    assert_eq!(lines.len(), 1, "one summary line in {text}");
    let line = lines[0];
    assert!(
        line.contains("skipped 2 unsupported keywords")
            && line.contains("*EOS_GRUNEISEN (line ")
            && line.contains("*MAT_JOHNSON_COOK (line ")
            && line.contains("TOML material"),
        "{line}"
    );
}

#[test]
fn check_prints_fe_masses_and_boxes_and_the_skipped_keywords() {
    let dir = scratch("deck-check");
    let case = deck_case(&dir);
    let o = coupler(&["check", case.to_str().unwrap_or_default()]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let part = stdout
        .lines()
        .find(|l| l.contains("FE part plate"))
        .unwrap_or_else(|| panic!("no FE part line in {stdout}"));
    // 24 × 24 × 3 hexahedra of Al 6061-T6 (2703 kg/m³) over 20 × 20 × 2 mm: 2.1624 g.
    assert!(part.contains("1728 elements"), "{part}");
    assert!(part.contains("mass 2.1624 g"), "{part}");
    assert!(
        part.contains("box [0.0000, 0.0000, 0.0000] .. [20.0000, 20.0000, 2.0000] mm"),
        "{part}"
    );
    assert_summary(&stdout);

    let out = dir.join("out");
    let o = coupler(&[
        "run",
        case.to_str().unwrap_or_default(),
        "--quiet",
        "--out",
        out.to_str().unwrap_or_default(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert_summary(&stderr);
    let _ = std::fs::remove_dir_all(&dir);
}
