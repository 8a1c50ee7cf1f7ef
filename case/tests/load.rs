//! The case loader: a valid case, each kind of malformed case (file, key and line of the
//! error), presets, overrides and their addressing.
use crate::common;

use approx::assert_relative_eq;
use common::*;
use hvi_case::{LoadOptions, MetricsSettings, load, load_with};

// ---------------------------------------------------------------- valid cases

#[test]
fn minimal_valid_case_loads() {
    let path = write_case("valid", CASE);
    let loaded = load(&path, None, &[]).unwrap();
    assert_eq!(loaded.case.name, "mini");
    assert_eq!(loaded.path, *path);
    assert_eq!(loaded.resolution, None);
    assert_eq!(loaded.source_text, CASE);
    assert_eq!(loaded.case.parts.len(), 2);
    assert_eq!(loaded.part_index("plate"), Some(1));
    assert_eq!(loaded.part_index("nope"), None);
    assert_relative_eq!(loaded.part_spacing(0), 4e-4);
    assert_relative_eq!(loaded.part_spacing(1), 2e-4);
    assert_eq!(
        loaded.materials.keys().collect::<Vec<_>>(),
        vec!["al", "steel"]
    );
    assert_relative_eq!(loaded.material_of(0).density, 2700.0);
    assert_relative_eq!(loaded.material_of(1).density, 7850.0);
    assert_eq!(loaded.known_resolutions(), vec!["coarse", "fine"]);
    // Defaults where the file says nothing.
    assert_relative_eq!(loaded.case.sph.cfl, 0.3);
    assert_eq!(loaded.case.sph.spacing, None);
    assert!(matches!(
        loaded.case.metrics,
        MetricsSettings::DebrisCloud(_)
    ));
    // Line lookup for later checks.
    assert_eq!(
        loaded.line_of("parts.plate.spacing"),
        Some(line(CASE, "spacing = 2e-4"))
    );
    let e = loaded.error("parts[1].spacing", "too coarse for the plate");
    assert_eq!(
        e.to_string(),
        format!(
            "{}:{}: key `parts[1].spacing`: too coarse for the plate",
            path.display(),
            line(CASE, "spacing = 2e-4")
        )
    );
}

#[test]
fn sph_spacing_is_the_fallback_spacing() {
    let text = edit("spacing = 4e-4\n", "");
    let text = edit_text(&text, "[sph]\n", "[sph]\nspacing = 5e-4\n");
    let path = write_case("fallback", &text);
    let loaded = load(&path, None, &[]).unwrap();
    assert_relative_eq!(loaded.part_spacing(0), 5e-4);
    assert_relative_eq!(loaded.part_spacing(1), 2e-4);
}

#[test]
fn case_materials_shadow_the_library() {
    let text = format!(
        "{CASE}\n[materials.steel]\ndensity = 8000.0\nshear_modulus = 80e9\nspecific_heat = 460.0\n\
         reference_temperature = 293.0\neos = {{ type = \"linear\", bulk_modulus = 1.6e11 }}\n\
         strength = {{ type = \"elastic\" }}\n"
    );
    let path = write_case("shadow", &text);
    let loaded = load(&path, None, &[]).unwrap();
    assert_relative_eq!(loaded.material_of(1).density, 8000.0);
    assert_relative_eq!(loaded.material_of(0).density, 2700.0);
}

#[test]
fn no_library_needed_when_the_case_defines_every_material() {
    let text = edit("material = \"al\"", "material = \"steel\"");
    let text = format!(
        "{text}\n[materials.steel]\ndensity = 8000.0\nshear_modulus = 80e9\nspecific_heat = 460.0\n\
         reference_temperature = 293.0\neos = {{ type = \"linear\", bulk_modulus = 1.6e11 }}\n\
         strength = {{ type = \"elastic\" }}\n"
    );
    let path = write_files("nolib", &text, None);
    let loaded = load(&path, None, &[]).unwrap();
    assert_eq!(loaded.materials.len(), 1);
}

// ---------------------------------------------------------------- malformed files

#[test]
fn unknown_key_top_level() {
    let text = edit("description = ", "colour = \"red\"\ndescription = ");
    let path = write_case("unknown-top", &text);
    let err = fails(load(&path, None, &[]));
    assert_at(&err, &path, Some("colour"), Some(line(&text, "colour")));
    assert_says(&err, &["unknown key `colour`", "expected one of"]);
}

#[test]
fn unknown_key_nested() {
    let text = edit("h_factor = 1.2", "h_factor = 1.2\ncfll = 0.3");
    let path = write_case("unknown-nested", &text);
    let err = fails(load(&path, None, &[]));
    assert_at(&err, &path, Some("sph.cfll"), Some(line(&text, "cfll")));
    assert_says(&err, &["unknown key `cfll`", "`cfl`"]);
}

#[test]
fn unknown_key_in_tagged_metrics_table() {
    let text = edit("target = \"plate\"", "target = \"plate\"\nfront_cut = 0.1");
    let path = write_case("unknown-metrics", &text);
    let err = fails(load(&path, None, &[]));
    assert_at(
        &err,
        &path,
        Some("metrics.front_cut"),
        Some(line(&text, "front_cut")),
    );
}

#[test]
fn unknown_key_in_an_array_element() {
    let text = edit("velocity = [0.0, 0.0, 6000.0]", "speed = 6000.0");
    let path = write_case("unknown-part", &text);
    let err = fails(load(&path, None, &[]));
    assert_at(
        &err,
        &path,
        Some("parts[0].speed"),
        Some(line(&text, "speed = 6000")),
    );
}

#[test]
fn wrong_type() {
    let text = edit("spacing = 2e-4", "spacing = \"fine\"");
    let path = write_case("wrong-type", &text);
    let err = fails(load(&path, None, &[]));
    assert_at(
        &err,
        &path,
        Some("parts[1].spacing"),
        Some(line(&text, "\"fine\"")),
    );
    assert_says(&err, &["invalid type", "expected f64"]);
}

#[test]
fn wrong_type_in_tagged_metrics_table() {
    let text = edit("target = \"plate\"", "target = 1");
    let path = write_case("wrong-type-metrics", &text);
    let err = fails(load(&path, None, &[]));
    assert_at(
        &err,
        &path,
        Some("metrics.target"),
        Some(line(&text, "target = 1")),
    );
}

#[test]
fn missing_key() {
    let text = edit("measure = 5e-6\n", "");
    let path = write_case("missing", &text);
    let err = fails(load(&path, None, &[]));
    assert_at(&err, &path, Some("time"), Some(line(&text, "[time]")));
    assert_says(&err, &["missing key `measure`"]);
}

#[test]
fn negative_spacing() {
    let text = edit("spacing = 2e-4", "spacing = -2e-4");
    let path = write_case("negative-spacing", &text);
    let err = fails(load(&path, None, &[]));
    assert_at(
        &err,
        &path,
        Some("parts[1].spacing"),
        Some(line(&text, "-2e-4")),
    );
    assert_says(&err, &["> 0", "-0.0002"]);
}

#[test]
fn zero_spacing_via_set() {
    let path = write_case("zero-spacing", CASE);
    let err = fails(load(&path, None, &sets(&["parts.plate.spacing=0"])));
    assert_at(&err, &path, Some("parts[1].spacing"), None);
    assert_says(&err, &["> 0", "(from --set parts.plate.spacing=0)"]);
}

#[test]
fn part_without_any_spacing() {
    let text = edit("spacing = 4e-4\n", "");
    let path = write_case("no-spacing", &text);
    let err = fails(load(&path, None, &[]));
    assert_at(
        &err,
        &path,
        Some("parts[0].spacing"),
        Some(nth_line(&text, "[[parts]]", 0)),
    );
}

#[test]
fn unknown_material() {
    let text = edit("material = \"al\"", "material = \"unobtainium\"");
    let path = write_case("unknown-material", &text);
    let err = fails(load(&path, None, &[]));
    assert_at(
        &err,
        &path,
        Some("parts[0].material"),
        Some(line(&text, "unobtainium")),
    );
    assert_says(
        &err,
        &["unknown material `unobtainium`", "known: al, steel"],
    );
}

#[test]
fn end_time_before_measurement_time() {
    let text = edit("measure = 5e-6", "measure = 16e-6");
    let path = write_case("end-before-measure", &text);
    let err = fails(load(&path, None, &[]));
    assert_at(
        &err,
        &path,
        Some("time.measure"),
        Some(line(&text, "measure = 16e-6")),
    );
    assert_says(
        &err,
        &["time.measure (16 µs after contact) is after time.end (10 µs)"],
    );
}

#[test]
fn measurement_after_end_counting_contact_time() {
    let text = edit(
        "target = \"plate\"",
        "target = \"plate\"\ncontact_time = 6e-6",
    );
    let path = write_case("contact-time", &text);
    let err = fails(load(&path, None, &[]));
    assert_at(
        &err,
        &path,
        Some("time.measure"),
        Some(line(&text, "measure = 5e-6")),
    );
    assert_says(&err, &["5 µs after contact at 6 µs", "time.end (10 µs)"]);
}

#[test]
fn duplicate_part_name() {
    let text = edit("name = \"plate\"", "name = \"projectile\"");
    let text = edit_text(&text, "target = \"plate\"", "target = \"projectile\"");
    let path = write_case("duplicate-name", &text);
    let err = fails(load(&path, None, &[]));
    let second = nth_line(&text, "name = \"projectile\"", 1);
    assert_at(&err, &path, Some("parts[1].name"), Some(second));
    assert_says(&err, &["duplicate part name `projectile`", "parts[0].name"]);
}

#[test]
fn metrics_name_a_missing_part() {
    let text = edit("target = \"plate\"", "target = \"plat\"");
    let path = write_case("metrics-part", &text);
    let err = fails(load(&path, None, &[]));
    assert_at(
        &err,
        &path,
        Some("metrics.target"),
        Some(line(&text, "\"plat\"")),
    );
    assert_says(&err, &["no part named `plat`", "projectile, plate"]);
}

#[test]
fn third_symmetry_plane_on_an_axis() {
    let text = format!(
        "{CASE}\n[[symmetry]]\naxis = \"x\"\nkeep = \"below\"\nposition = 1.0\n\n[[symmetry]]\naxis = \"x\"\nposition = 2.0\n"
    );
    let path = write_case("symmetry", &text);
    let err = fails(load(&path, None, &[]));
    assert_eq!(err.key.as_deref(), Some("symmetry[3].axis"));
    assert_eq!(err.line, Some(text.lines().count() - 1));
}

#[test]
fn box_min_not_below_max() {
    let text = edit("max = [5e-3, 5e-3, 1e-3]", "max = [5e-3, 5e-3, 0.0]");
    let path = write_case("box", &text);
    let err = fails(load(&path, None, &[]));
    assert_at(
        &err,
        &path,
        Some("parts[1].shape.box.max"),
        Some(line(&text, "max = [5e-3")),
    );
}

#[test]
fn non_finite_reference_value() {
    let text = edit("front_speed_km_s = 6.0", "front_speed_km_s = nan");
    let path = write_case("reference", &text);
    let err = fails(load(&path, None, &[]));
    assert_at(
        &err,
        &path,
        Some("reference.front_speed_km_s"),
        Some(line(&text, "nan")),
    );
}

#[test]
fn malformed_toml_syntax() {
    let text = edit("output_interval = 1e-6", "output_interval = 1e-6 us");
    let path = write_case("syntax", &text);
    let err = fails(load(&path, None, &[]));
    assert_at(&err, &path, None, Some(line(&text, "1e-6 us")));
    assert_says(&err, &["(at `1e-6 us`)"]);
    let text = edit("[metrics]", "[metrics");
    let path = write_case("syntax2", &text);
    let err = fails(load(&path, None, &[]));
    assert_at(&err, &path, None, Some(line(&text, "[metrics")));
}

#[test]
fn duplicate_key_is_a_syntax_error_with_line() {
    let text = edit("h_factor = 1.2", "h_factor = 1.2\nh_factor = 1.3");
    let path = write_case("dup-key", &text);
    let err = fails(load(&path, None, &[]));
    assert_at(&err, &path, None, Some(line(&text, "h_factor = 1.3")));
    assert_says(&err, &["duplicate key `h_factor`"]);
}

/// toml gives no position for a dotted key past its recursion limit (found by fuzzing).
#[test]
fn too_deeply_dotted_key_names_its_line() {
    let deep = format!("{}x = 1", "a.".repeat(80));
    let text = edit("h_factor = 1.2", &format!("h_factor = 1.2\n{deep}"));
    let path = write_case("deep-key", &text);
    let err = fails(load(&path, None, &[]));
    assert_at(&err, &path, None, Some(line(&text, &deep)));
    assert_says(&err, &["recursion limit"]);
}

#[test]
fn missing_case_file() {
    let path = std::env::temp_dir().join("hvi-case-test-no-such-dir/case.toml");
    let err = fails(load(&path, None, &[]));
    assert_at(&err, &path, None, None);
    assert_says(&err, &["cannot read the case file"]);
}

#[test]
fn missing_library_file() {
    let text = edit(
        "description = ",
        "material_library = \"lib/metals.toml\"\ndescription = ",
    );
    let path = write_case("missing-lib", &text);
    let err = fails(load(&path, None, &[]));
    assert_at(
        &err,
        &path,
        Some("material_library"),
        Some(line(&text, "metals.toml")),
    );
    assert_says(&err, &["cannot read the material library", "metals.toml"]);

    // The default library, absent.
    let path = write_files("missing-default-lib", CASE, None);
    let err = fails(load(&path, None, &[]));
    assert_at(&err, &path, Some("material_library"), None);
    assert_says(&err, &["materials.toml (the default"]);
}

#[test]
fn library_errors_name_the_library_file_key_and_line() {
    let lib = edit_text(MATERIALS, "gamma0 = 2.0,", "gamma = 2.0,");
    let path = write_files("lib-unknown-key", CASE, Some(&lib));
    let lib_path = path.with_file_name("materials.toml");
    let err = fails(load(&path, None, &[]));
    assert_at(
        &err,
        &lib_path,
        Some("al.eos.gamma"),
        Some(line(&lib, "gamma = 2.0")),
    );

    let lib = edit_text(MATERIALS, "density = 7850.0", "density = \"heavy\"");
    let path = write_files("lib-wrong-type", CASE, Some(&lib));
    let err = fails(load(&path, None, &[]));
    assert_at(
        &err,
        &path.with_file_name("materials.toml"),
        Some("steel.density"),
        Some(line(&lib, "heavy")),
    );

    // Material::validate, keyed by the material's table path.
    let lib = edit_text(MATERIALS, "density = 7850.0", "density = -7850.0");
    let path = write_files("lib-invalid", CASE, Some(&lib));
    let err = fails(load(&path, None, &[]));
    assert_at(
        &err,
        &path.with_file_name("materials.toml"),
        Some("steel.density"),
        Some(line(&lib, "-7850")),
    );

    let lib = edit_text(MATERIALS, "bulk_modulus = 1.6e11", "bulk_modulus = -1.6e11");
    let path = write_files("lib-invalid-nested", CASE, Some(&lib));
    let err = fails(load(&path, None, &[]));
    assert_at(
        &err,
        &path.with_file_name("materials.toml"),
        Some("steel.eos.bulk_modulus"),
        Some(line(&lib, "-1.6e11")),
    );

    // Syntax error in the library.
    let lib = edit_text(MATERIALS, "[steel.eos]", "[steel.eos");
    let path = write_files("lib-syntax", CASE, Some(&lib));
    let err = fails(load(&path, None, &[]));
    assert_at(
        &err,
        &path.with_file_name("materials.toml"),
        None,
        Some(line(&lib, "[steel.eos")),
    );
}

#[test]
fn invalid_case_material_is_keyed_by_its_table_path() {
    let text = format!(
        "{CASE}\n[materials.steel]\ndensity = 8000.0\nshear_modulus = 80e9\nspecific_heat = -460.0\n\
         reference_temperature = 293.0\neos = {{ type = \"linear\", bulk_modulus = 1.6e11 }}\n\
         strength = {{ type = \"elastic\" }}\n"
    );
    let path = write_case("case-material", &text);
    let err = fails(load(&path, None, &[]));
    assert_at(
        &err,
        &path,
        Some("materials.steel.specific_heat"),
        Some(line(&text, "-460")),
    );
}

// ---------------------------------------------------------------- presets and overrides

#[test]
fn unknown_resolution() {
    let path = write_case("unknown-resolution", CASE);
    let err = fails(load(&path, Some("ultra"), &[]));
    assert_at(
        &err,
        &path,
        Some("resolutions"),
        Some(line(CASE, "[resolutions.coarse]")),
    );
    assert_says(&err, &["ultra", "available: coarse, fine"]);
}

#[test]
fn unknown_default_resolution() {
    let text = edit(
        "description = ",
        "default_resolution = \"medium\"\ndescription = ",
    );
    let path = write_case("unknown-default-resolution", &text);
    let err = fails(load(&path, None, &[]));
    assert_at(
        &err,
        &path,
        Some("default_resolution"),
        Some(line(&text, "medium")),
    );
    assert_says(&err, &["available: coarse, fine"]);
}

#[test]
fn default_resolution_applies_unless_one_is_named() {
    let text = edit(
        "description = ",
        "default_resolution = \"coarse\"\ndescription = ",
    );
    let path = write_case("default-resolution", &text);
    let loaded = load(&path, None, &[]).unwrap();
    assert_eq!(loaded.resolution.as_deref(), Some("coarse"));
    assert_relative_eq!(loaded.part_spacing(1), 4e-4);
    let loaded = load(&path, Some("fine"), &[]).unwrap();
    assert_eq!(loaded.resolution.as_deref(), Some("fine"));
    assert_relative_eq!(loaded.part_spacing(1), 1e-4);
    assert_relative_eq!(loaded.part_spacing(0), 1e-4);
    assert_relative_eq!(loaded.case.sph.h_factor, 1.3);
}

#[test]
fn preset_then_set_precedence() {
    let path = write_case("precedence", CASE);
    let loaded = load(
        &path,
        Some("fine"),
        &sets(&[
            "parts.plate.spacing=3e-4",
            "sph.h_factor=1.5",
            "sph.h_factor=1.4",
        ]),
    )
    .unwrap();
    // --set beats the preset; later --set beats earlier.
    assert_relative_eq!(loaded.part_spacing(1), 3e-4);
    assert_relative_eq!(loaded.case.sph.h_factor, 1.4);
    // Preset entries not overridden stay.
    assert_relative_eq!(loaded.part_spacing(0), 1e-4);
    assert_eq!(loaded.overrides.len(), 3);
    let keys: Vec<(&str, Option<usize>)> = loaded
        .set_by
        .iter()
        .map(|s| (s.key.as_str(), s.line))
        .collect();
    assert_eq!(
        keys,
        vec![
            (
                "parts[0].spacing",
                Some(line(CASE, "\"parts.projectile.spacing\""))
            ),
            ("parts[1].spacing", None),
            ("sph.h_factor", None),
        ]
    );
    let e = loaded.error("parts[1].spacing", "too coarse");
    assert_eq!(e.line, None);
    assert_eq!(
        e.message,
        "too coarse (from --set parts.plate.spacing=3e-4)"
    );
    let e = loaded.error("parts[0].spacing", "too coarse");
    assert_eq!(e.line, Some(line(CASE, "\"parts.projectile.spacing\"")));
    assert!(e.message.contains("(from resolution `fine`"), "{e}");
}

#[test]
fn error_from_a_preset_gives_the_preset_line() {
    let text = edit("\"sph.h_factor\" = 1.3", "\"sph.h_factor\" = -1.3");
    let path = write_case("preset-error", &text);
    // The file itself is fine without the preset.
    load(&path, None, &[]).unwrap();
    let err = fails(load(&path, Some("fine"), &[]));
    assert_at(&err, &path, Some("sph.h_factor"), Some(line(&text, "-1.3")));
    assert_says(&err, &["(from resolution `fine`"]);

    let text = edit("\"sph.h_factor\" = 1.3", "\"sph.h_fac\" = 1.3");
    let path = write_case("preset-bad-path", &text);
    let err = fails(load(&path, Some("fine"), &[]));
    assert_eq!(err.key.as_deref(), Some("sph.h_fac"));
    assert_eq!(err.line, Some(line(&text, "\"sph.h_fac\"")));
    assert_says(&err, &["resolution `fine`", "unknown key `h_fac`"]);
}

#[test]
fn override_addressing_by_name_and_index() {
    let path = write_case("addressing", CASE);
    let by_name = load(&path, None, &sets(&["parts.plate.spacing=1.5e-4"])).unwrap();
    let by_index = load(&path, None, &sets(&["parts.1.spacing=1.5e-4"])).unwrap();
    let by_bracket = load(&path, None, &sets(&["parts[1].spacing=1.5e-4"])).unwrap();
    for loaded in [&by_name, &by_index, &by_bracket] {
        assert_relative_eq!(loaded.part_spacing(1), 1.5e-4);
        assert_relative_eq!(loaded.part_spacing(0), 4e-4);
    }
    assert_eq!(by_name.case, by_index.case);
    let loaded = load(
        &path,
        None,
        &sets(&[
            "parts.projectile.velocity=[0, 0, 7000]",
            // A plane normal to z that keeps the projectile (z < 0) and half the plate.
            "symmetry.1.axis=z",
            "symmetry.1.position=0.5e-3",
            "symmetry.1.keep=below",
            "description=quick look",
        ]),
    )
    .unwrap();
    assert_relative_eq!(loaded.case.parts[0].velocity[2], 7000.0);
    assert_eq!(loaded.case.symmetry[1].axis, hvi_case::Axis::Z);
    assert_eq!(loaded.case.description, "quick look");
}

#[test]
fn override_of_keys_absent_from_the_file() {
    let path = write_case("absent-keys", CASE);
    let loaded = load(
        &path,
        None,
        &sets(&[
            "sph.spacing=2e-4",
            "sph.cfl=0.5",
            "time.history_interval=1e-7",
        ]),
    )
    .unwrap();
    assert_eq!(loaded.case.sph.spacing, Some(2e-4));
    assert_relative_eq!(loaded.case.sph.cfl, 0.5);
    assert_relative_eq!(loaded.case.time.history_interval, 1e-7);
    // A whole table that the file lacks.
    let text = edit("[sph]\nh_factor = 1.2\n", "");
    let path = write_case("absent-table", &text);
    let loaded = load(&path, None, &sets(&["sph.cfl=0.2"])).unwrap();
    assert_relative_eq!(loaded.case.sph.cfl, 0.2);
    assert_relative_eq!(loaded.case.sph.h_factor, 1.2);
}

#[test]
fn cfl_above_one_needs_allow_unsafe() {
    let path = write_case("cfl", CASE);
    let overrides = sets(&["sph.cfl=3.0"]);
    let err = fails(load(&path, None, &overrides));
    assert_at(&err, &path, Some("sph.cfl"), None);
    assert_says(&err, &["(0, 1]", "(from --set sph.cfl=3.0)"]);
    let unsafe_ok = LoadOptions { allow_unsafe: true };
    let loaded = load_with(&path, None, &overrides, &unsafe_ok).unwrap();
    assert_relative_eq!(loaded.case.sph.cfl, 3.0);
    // Only the upper limit is lifted.
    let err = fails(load_with(&path, None, &sets(&["sph.cfl=0"]), &unsafe_ok));
    assert_eq!(err.key.as_deref(), Some("sph.cfl"));
}

#[test]
fn fem_cfl_above_one_needs_allow_unsafe() {
    let text = format!(
        "{CASE}\n[fem]\ncfl = 0.9\n[[fem.parts]]\nname = \"bar\"\nmaterial = \"al\"\n\
         mesh = {{ type = \"box\", min = [0.0, 0.0, 0.0], max = [1e-3, 1e-3, 1e-2], elements = [2, 2, 20] }}\n"
    );
    let path = write_case("fem-cfl", &text);
    let overrides = sets(&["fem.cfl=1.5"]);
    let err = fails(load(&path, None, &overrides));
    assert_at(&err, &path, Some("fem.cfl"), None);
    assert_says(&err, &["(0, 1]", "(from --set fem.cfl=1.5)"]);
    let unsafe_ok = LoadOptions { allow_unsafe: true };
    let loaded = load_with(&path, None, &overrides, &unsafe_ok).unwrap();
    assert_relative_eq!(loaded.case.fem.unwrap().cfl, 1.5);
    let err = fails(load_with(&path, None, &sets(&["fem.cfl=-1"]), &unsafe_ok));
    assert_eq!(err.key.as_deref(), Some("fem.cfl"));
}

#[test]
fn fem_quiet_thresholds_default_and_are_checked() {
    let text = format!(
        "{CASE}\n[fem]\nquiet = {{ velocity = 2e-3 }}\n[[fem.parts]]\nname = \"bar\"\nmaterial = \"al\"\n\
         mesh = {{ type = \"box\", min = [0.0, 0.0, 0.0], max = [1e-3, 1e-3, 1e-2], elements = [2, 2, 20] }}\n"
    );
    let path = write_case("fem-quiet", &text);
    let quiet = load(&path, None, &[])
        .unwrap()
        .case
        .fem
        .unwrap()
        .quiet
        .unwrap();
    assert_eq!((quiet.velocity, quiet.stress), (2e-3, 1e3));
    let err = fails(load(&path, None, &sets(&["fem.quiet.stress=-1"])));
    assert_at(&err, &path, Some("fem.quiet.stress"), None);
    assert_says(&err, &["(from --set fem.quiet.stress=-1)"]);
}

#[test]
fn guard_limits_are_settable_and_checked() {
    let path = write_case("guards", CASE);
    let loaded = load(&path, None, &[]).unwrap();
    assert_eq!(
        loaded.case.guards,
        hvi_case::guards::GuardSettings::default()
    );
    let text = format!("{CASE}\n[guards]\nenergy_growth = 0.05\nmax_neighbours = 300\n");
    let path = write_case("guards-table", &text);
    let loaded = load(&path, None, &sets(&["guards.dt_floor=1e-4"])).unwrap();
    assert_relative_eq!(loaded.case.guards.energy_growth, 0.05);
    assert_eq!(loaded.case.guards.max_neighbours, 300);
    assert_relative_eq!(loaded.case.guards.dt_floor, 1e-4);
    assert_relative_eq!(loaded.case.guards.density_max, 10.0);
    for (set, key) in [
        ("guards.energy_growth=0", "guards.energy_growth"),
        ("guards.dt_floor=1.5", "guards.dt_floor"),
        ("guards.max_neighbours=0", "guards.max_neighbours"),
        ("guards.density_min=-1", "guards.density_min"),
        ("guards.density_max=0.5", "guards.density_max"),
        ("guards.speed_factor=1", "guards.speed_factor"),
    ] {
        let err = fails(load(&path, None, &sets(&[set])));
        assert_at(&err, &path, Some(key), None);
    }
}

#[test]
fn bad_override_path() {
    let path = write_case("bad-override", CASE);
    let err = fails(load(&path, None, &sets(&["sph.foo=1"])));
    assert_at(&err, &path, Some("sph.foo"), None);
    assert!(
        err.message
            .starts_with("--set sph.foo=1: unknown key `foo`"),
        "{err}"
    );

    let err = fails(load(&path, None, &sets(&["metrics.nope=1"])));
    assert_at(&err, &path, Some("metrics.nope"), None);
    assert_says(&err, &["--set metrics.nope=1", "unknown key `nope`"]);

    let err = fails(load(&path, None, &sets(&["parts.hull.spacing=1e-4"])));
    assert_at(&err, &path, Some("parts.hull.spacing"), None);
    assert_says(
        &err,
        &[
            "--set parts.hull.spacing=1e-4",
            "no element named `hull`",
            "projectile, plate",
        ],
    );

    let err = fails(load(&path, None, &sets(&["parts.7.spacing=1e-4"])));
    assert_says(&err, &["has 2 elements"]);

    let err = fails(load(&path, None, &sets(&["name.first=x"])));
    assert_says(&err, &["`name` is a string"]);

    let err = fails(load(&path, None, &sets(&["sph.cfl"])));
    assert_says(&err, &["--set sph.cfl: expected `key.path=value`"]);

    let err = fails(load(&path, None, &sets(&["sph..cfl=1"])));
    assert_says(&err, &["empty key"]);
}

#[test]
fn override_value_of_wrong_type() {
    let path = write_case("override-type", CASE);
    let err = fails(load(&path, None, &sets(&["sph.cfl=fast"])));
    assert_at(&err, &path, Some("sph.cfl"), None);
    assert_says(
        &err,
        &[
            "--set sph.cfl=fast",
            "invalid type: string \"fast\", expected f64",
        ],
    );

    let err = fails(load(&path, None, &sets(&["parts.plate.velocity=[1, 2]"])));
    assert_eq!(err.key.as_deref(), Some("parts[1].velocity"));
    assert_says(&err, &["--set parts.plate.velocity=[1, 2]"]);

    let err = fails(load(&path, None, &sets(&["metrics.target=3"])));
    assert_at(&err, &path, Some("metrics.target"), None);
    assert_says(&err, &["--set metrics.target=3", "invalid type"]);
}

#[test]
fn override_that_names_a_missing_part_in_metrics() {
    let path = write_case("override-metrics", CASE);
    let err = fails(load(&path, None, &sets(&["metrics.target=hull"])));
    assert_at(&err, &path, Some("metrics.target"), None);
    assert_says(
        &err,
        &["no part named `hull`", "(from --set metrics.target=hull)"],
    );
}

// ---------------------------------------------------------------- FE parts, robustness

#[test]
fn fe_part_materials_are_resolved_and_names_shared_with_sph_parts() {
    let text = edit(
        "[metrics]\nkind = \"debris_cloud\"\nprojectile = \"projectile\"\ntarget = \"plate\"",
        "[metrics]\nkind = \"taylor_bar\"\npart = \"bar\"",
    );
    let text = format!(
        "{text}\n[[fem.parts]]\nname = \"bar\"\nmaterial = \"al\"\n\
         mesh = {{ type = \"box\", min = [0.0, 0.0, 0.0], max = [1e-3, 1e-3, 1e-2], elements = [2, 2, 20] }}\n"
    );
    let text = edit_text(
        &text,
        "material = \"al\"\nvelocity",
        "material = \"steel\"\nvelocity",
    );
    let path = write_case("fem", &text);
    let loaded = load(&path, None, &[]).unwrap();
    assert!(loaded.materials.contains_key("al"));
    assert!(loaded.materials.contains_key("steel"));

    let bad = edit_text(
        &text,
        "name = \"bar\"\nmaterial = \"al\"",
        "name = \"bar\"\nmaterial = \"alu\"",
    );
    let path = write_case("fem-material", &bad);
    let err = fails(load(&path, None, &[]));
    assert_at(
        &err,
        &path,
        Some("fem.parts[0].material"),
        Some(line(&bad, "\"alu\"")),
    );

    let dup = edit_text(&text, "name = \"bar\"", "name = \"plate\"");
    let path = write_case("fem-name", &dup);
    let err = fails(load(&path, None, &[]));
    assert_eq!(err.key.as_deref(), Some("fem.parts[0].name"));
}

/// Mutilated files and odd overrides give errors, never panics.
#[test]
fn no_panic_on_mutilated_input() {
    let path = write_case("mutilated", CASE);
    let lines: Vec<&str> = CASE.lines().collect();
    let replacements = [
        "", "x", "= 1", "-1", "0", "nan", "inf", "\"s\"", "[]", "{}", "[[", "1e999",
    ];
    for i in 0..lines.len() {
        let mut variants = Vec::new();
        let mut removed = lines.clone();
        removed.remove(i);
        variants.push(removed.join("\n"));
        let mut doubled = lines.clone();
        doubled.insert(i, lines[i]);
        variants.push(doubled.join("\n"));
        if let Some((key, _)) = lines[i].split_once('=') {
            for r in replacements {
                let mut changed = lines.clone();
                let new = format!("{key}= {r}");
                changed[i] = &new;
                variants.push(changed.join("\n"));
            }
        }
        for v in variants {
            std::fs::write(&*path, v).unwrap();
            let _ = load(&path, None, &[]);
            let _ = load(&path, Some("fine"), &sets(&["sph.spacing=1e-4"]));
        }
    }
    std::fs::write(&*path, CASE).unwrap();
    let odd = [
        "",
        "=",
        "a=",
        ".=1",
        "parts.=1",
        "[0]=1",
        "parts[0]=1",
        "parts=[]",
        "parts.0=1",
        "\"=1",
        "a\"b=1",
        "parts[x].spacing=1",
        "parts[1.spacing=1",
        "symmetry.x.axis=x",
        "parts.plate={spacing=1e-4}",
        "sph={}",
        "metrics={}",
        "metrics.kind=shock",
        "time=1",
        "reference.x=nan",
        "resolutions.fine=1",
        "materials.al.density=1",
        "parts.plate.shape={sphere={center=[0,0,0],radius=1}}",
        "=1",
        "sph.cfl==1",
    ];
    for o in odd {
        match load(&path, None, &sets(&[o])) {
            Ok(_) => {}
            Err(e) => assert!(!e.to_string().contains('\n'), "{e}"),
        }
    }
}
