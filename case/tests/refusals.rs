//! Cases that load as TOML but cannot run, refused at load with the file, key and line
//! (issue 31 part B): parts with no particles, overlapping parts, parts outside the
//! deactivation box, case names that are not plain file names.
use crate::common;

use common::*;
use hvi_case::load;

const PLATE: &str = "shape = { box = { min = [-5e-3, -5e-3, 0.0], max = [5e-3, 5e-3, 1e-3] } }";

#[test]
fn a_part_wholly_behind_a_symmetry_plane_is_refused() {
    let path = write_case("behind-plane", CASE);
    let set = "parts.projectile.shape.sphere.center=[-5e-3, 0.0, -2e-3]";
    let err = fails(load(&path, None, &sets(&[set])));
    assert_at(&err, &path, Some("parts[0].shape"), None);
    assert_says(
        &err,
        &["`projectile` yields no particles", "symmetry planes", set],
    );
}

#[test]
fn a_sphere_smaller_than_the_spacing_is_refused() {
    let text = edit("radius = 1e-3", "radius = 1e-9");
    let path = write_case("tiny-sphere", &text);
    let err = fails(load(&path, None, &[]));
    assert_at(
        &err,
        &path,
        Some("parts[0].shape"),
        Some(line(&text, "radius = 1e-9")),
    );
    assert_says(&err, &["`projectile` yields no particles", "too small"]);
}

#[test]
fn two_identical_parts_are_refused_as_overlapping() {
    let text = format!(
        "{CASE}\n[[parts]]\nname = \"plate-again\"\nmaterial = \"steel\"\nspacing = 2e-4\n{PLATE}\n"
    );
    let path = write_case("overlap", &text);
    let err = fails(load(&path, None, &[]));
    assert_at(
        &err,
        &path,
        Some("parts[2].shape"),
        Some(nth_line(&text, PLATE, 1)),
    );
    assert_says(
        &err,
        &[
            "`plate-again` overlaps part `plate` (`parts[1]`)",
            "1.000e-3 m",
        ],
    );
}

#[test]
fn a_sphere_sunk_into_a_plate_is_refused_but_one_touching_it_loads() {
    let path = write_case("sunk", CASE);
    let sunk = "parts.projectile.shape.sphere.center=[0.0, 0.0, 0.5e-3]";
    let err = fails(load(&path, None, &sets(&[sunk])));
    assert_says(&err, &["`plate` overlaps part `projectile`"]);
    let touching = "parts.projectile.shape.sphere.center=[0.0, 0.0, -1e-3]";
    load(&path, None, &sets(&[touching])).unwrap();
}

#[test]
fn a_flyer_on_its_target_is_not_an_overlap() {
    let text = edit(
        "shape = { sphere = { center = [0.0, 0.0, -2e-3], radius = 1e-3 } }",
        "shape = { box = { min = [-5e-3, -5e-3, -1e-3], max = [5e-3, 5e-3, 0.0] } }",
    );
    let path = write_case("flyer-on-target", &text);
    load(&path, None, &[]).unwrap();
}

#[test]
fn a_part_outside_the_deactivation_box_is_refused() {
    let text =
        format!("{CASE}\n[deactivation_box]\nmin = [-1.0, -1.0, -1.0]\nmax = [1.0, 1.0, -0.5]\n");
    let path = write_case("outside-box", &text);
    let err = fails(load(&path, None, &[]));
    assert_at(
        &err,
        &path,
        Some("parts[0].shape"),
        Some(line(&text, "radius = 1e-3")),
    );
    assert_says(
        &err,
        &["`projectile` lies wholly outside the deactivation box"],
    );
    let inside = "deactivation_box.max=[1.0, 1.0, 1.0]";
    load(&path, None, &sets(&[inside])).unwrap();
}

#[test]
fn the_case_name_must_be_a_plain_file_name() {
    let path = write_case("names", CASE);
    for bad in ["../x", "a/b", "", ".hidden", "-x", "a\\\\b", "a b", "ü"] {
        let set = format!("name=\"{bad}\"");
        let err = fails(load(&path, None, &[set]));
        assert_at(&err, &path, Some("name"), None);
        assert_says(&err, &["not a safe file name"]);
    }
    for good in ["whipple-7.1", "sibeaud_sph", "A.b-c_9"] {
        let loaded = load(&path, None, &[format!("name=\"{good}\"")]).unwrap();
        assert_eq!(loaded.case.name, good);
    }
}
