//! Shared by the integration tests: the project's material library.
#![allow(dead_code)]

use std::collections::BTreeMap;

use hvi_materials::Material;

/// Path of `cases/materials.toml`.
pub const LIBRARY: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../cases/materials.toml");

/// All materials of the library.
pub fn library() -> BTreeMap<String, Material> {
    let text = std::fs::read_to_string(LIBRARY).expect("read cases/materials.toml");
    toml::from_str::<BTreeMap<String, Material>>(&text).expect("parse cases/materials.toml")
}

/// One material of the library by name.
pub fn material(name: &str) -> Material {
    library()
        .remove(name)
        .unwrap_or_else(|| panic!("{name} missing from cases/materials.toml"))
}
