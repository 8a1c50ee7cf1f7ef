//! Builds the FE mesh of a case: every `[[fem.parts]]` entry from its generator or file,
//! appended in order (conformal parts merged at coincident nodes), then checked for
//! inverted or degenerate elements before anything runs.
use std::path::Path;

use hvi_case::fem::{FemModel, MeshSource};

use crate::error::{FemError, MeshError};
use crate::mesh::{Mesh, generate, gmsh, keyword};

/// The assembled mesh and the reader warnings (one per skipped keyword, etc.).
#[derive(Clone, Debug)]
pub struct BuiltMesh {
    /// The mesh of all FE parts, appended in part order.
    pub mesh: Mesh,
    /// Reader warnings, one per skipped keyword or element type.
    pub warnings: Vec<String>,
}

/// Reads a mesh file by extension: `.k`, `.key`, `.dyn` (LS-DYNA keyword) or `.msh`
/// (Gmsh 4 ASCII).
pub fn read_mesh_file(path: &Path) -> Result<(Mesh, Vec<String>), MeshError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let text = std::fs::read_to_string(path).map_err(|e| MeshError {
        file: path.to_path_buf(),
        line: None,
        message: format!("cannot read: {e}"),
    })?;
    match ext.as_str() {
        "k" | "key" | "dyn" => keyword::parse(&text, path),
        "msh" => gmsh::parse(&text, path),
        _ => Err(MeshError {
            file: path.to_path_buf(),
            line: None,
            message:
                "unknown mesh format: use .k/.key/.dyn (LS-DYNA keyword) or .msh (Gmsh 4 ASCII)"
                    .into(),
        }),
    }
}

/// Builds the mesh of `fem` for the case file at `case_path` (file meshes are relative
/// to its folder).
pub fn build_mesh(case_path: &Path, fem: &FemModel) -> Result<BuiltMesh, FemError> {
    if fem.parts.is_empty() {
        return Err(FemError::case(
            case_path,
            "fem.parts",
            "the FE model has no parts",
        ));
    }
    let mut mesh = Mesh::default();
    let mut warnings = Vec::new();
    for (k, part) in fem.parts.iter().enumerate() {
        let key = |sub: &str| format!("fem.parts[{k}].mesh.{sub}");
        let m = match &part.mesh {
            MeshSource::Box {
                min,
                max,
                elements,
                grading,
                opening,
            } => generate::block(*min, *max, *elements, *grading, opening.as_ref())
                .map_err(|e| FemError::case(case_path, key(e.key), e.message))?,
            MeshSource::Cylinder {
                base,
                axis,
                radius,
                length,
                elements_square,
                elements_radial,
                elements_axial,
                sector,
            } => generate::cylinder(
                *base,
                *axis,
                *radius,
                *length,
                *elements_square,
                *elements_radial,
                *elements_axial,
                *sector,
            )
            .map_err(|e| FemError::case(case_path, key(e.key), e.message))?,
            MeshSource::File { path } => {
                let dir = case_path.parent().unwrap_or(Path::new("."));
                let file = dir.join(path);
                let (m, w) = read_mesh_file(&file)?;
                warnings.extend(w);
                m
            }
        };
        let (lo, hi) = m.bounds();
        let size = (0..3).map(|i| hi[i] - lo[i]).fold(0.0, f64::max);
        mesh.append(
            m,
            k as u32,
            &part.name,
            fem.merge_nodes,
            1e-9 * size.max(f64::MIN_POSITIVE),
        );
    }
    // File meshes were checked by their readers (with file and line); this catches the
    // generators' inputs (e.g. a grading that collapses an element).
    if let Some(bad) = mesh.find_bad_element() {
        let part = mesh.element_part[bad.index] as usize;
        return Err(FemError::case(
            case_path,
            format!("fem.parts[{part}].mesh"),
            format!(
                "element {} of part `{}` is inverted or degenerate (corner Jacobian ratio {:.3})",
                mesh.element_ids[bad.index], fem.parts[part].name, bad.quality
            ),
        ));
    }
    Ok(BuiltMesh { mesh, warnings })
}

/// Loads a case and writes its FE mesh to `out` as an LS-DYNA keyword file
/// ([`keyword::write`]); a later case can read it back with `mesh = { type = "file" }`.
pub fn export_keyword(
    case: &Path,
    resolution: Option<&str>,
    overrides: &[String],
    out: &Path,
) -> Result<(), FemError> {
    let loaded = hvi_case::load(case, resolution, overrides)?;
    let fem = loaded
        .case
        .fem
        .as_ref()
        .ok_or_else(|| FemError::case(case, "fem", "the case has no [fem] table"))?;
    let built = build_mesh(case, fem)?;
    let text = keyword::write(&built.mesh, &loaded.case.name);
    std::fs::write(out, text).map_err(|e| FemError::io(out, e))
}
